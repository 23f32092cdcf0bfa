"""Optional compiled evaluation of the Section 7 problem, for small swarms (numba).

At 40 designs, :meth:`Problem.evaluate` spends nearly all its time in numpy's fixed
per-operation cost (~60 array operations), so one PSO run costs several times the
pyswarms loop itself.  With ``numba`` installed (``pip install cpm3prc[fast]``),
``optimize(..., backend="numba")`` evaluates the particles with the **same kernel
functions** of :mod:`cpm3prc._kernels`, compiled, in one loop over the rows.  The
results agree with the numpy path to round-off (tests/test_fast.py, 1e-12), not
bit for bit, so a seeded run may follow a different trajectory than with numpy.
"""

from __future__ import annotations

import math
import types

import numpy as np

from . import _kernels as K

_COMPILED = None


def available() -> bool:
    """True if numba can be imported."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _compile():
    global _COMPILED
    if _COMPILED is not None:
        return _COMPILED
    try:
        from numba import njit
    except ImportError as exc:
        raise ImportError('backend="numba" needs numba: pip install "cpm3prc[fast]"') from exc
    # Compile the kernels in dependency order; a kernel calling another kernel gets the
    # compiled one in its globals (numba cannot call a plain Python function).
    j: dict = {}
    for name in ("k_rot", "stiffness_eq39", "stiffness_eq33", "part_masses", "mass_sum", "frequency",
                 "arm_error_um", "eps1", "f_beta", "stress_per_rad", "alpha_max"):
        fn = getattr(K, name)
        copy = types.FunctionType(fn.__code__, {**fn.__globals__, **j}, name, fn.__defaults__, fn.__closure__)
        j[name] = njit(copy)
    k_rot, eq39, eq33, parts, msum, freq = (j[n] for n in ("k_rot", "stiffness_eq39", "stiffness_eq33",
                                                           "part_masses", "mass_sum", "frequency"))
    arm, eps1, amax = j["arm_error_um"], j["eps1"], j["alpha_max"]
    mm2, validity = K._MM2, K.VALIDITY_LIMIT

    @njit
    def evaluate(X, lo, hi, c):
        # c: E, rho, sigma_y, l, l2, l3, ap, stroke, leg_depth, platform_ratio, lever (0/1),
        #    d_eq24, eta, k_pzt, f_ctrl, f_max, n_a
        E, rho, sy, l, l2f, l3, ap, stroke = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
        hL, n0, lever, d24, eta, kpzt, fctrl, fmax, na = c[8], c[9], c[10], c[11], c[12], c[13], c[14], c[15], c[16]
        n = X.shape[0]
        f = np.empty(n)
        g = np.empty((n, 7))
        d = ap * stroke
        e1 = arm(l, d) ** 2
        for i in range(n):
            a, l1, t, r, w = X[i, 0] * 1e-3, X[i, 1] * 1e-3, X[i, 2] * 1e-3, X[i, 3] * 1e-3, X[i, 4] * 1e-3
            l2 = l1 / ap if lever else l2f
            k = k_rot(E, w, t, r)
            fm = freq(eq39(k, l, l2, a, ap), msum(parts(rho, a, l1, l2, l3, w, hL, n0)))
            ep1 = eps1(t, r)
            ep2 = 12.0 / w**2 * ep1
            f[i] = e1 + arm(l1, d) ** 2 + arm(a, d) ** 2 + (ep1 * mm2) ** 2 + ep2**2
            g[i, 0] = eq33(k, l, l1, a, ap) / (eta * kpzt) - 1.0
            g[i, 1] = 1.0 - eta * fm / (2.0 * fctrl)
            g[i, 2] = eta * fm / (fmax / 15.0) - 1.0
            g[i, 3] = abs(l1 - a) / a
            g[i, 4] = d24 / amax(E, sy, t, r, na) / min(min(l, l1), a) - 1.0
            g[i, 5] = t / (2.0 * r) / validity - 1.0
            worst = -math.inf
            for v in range(5):
                span = hi[v] - lo[v]
                worst = max(worst, max(lo[v] - X[i, v], X[i, v] - hi[v]) / span)
            g[i, 6] = worst
        return f, g

    @njit
    def unit_fitness(U, lo, hi, c, l1_lo, l1_hi, offset):
        # The PSO's cost of particles U in the unit cube: x = lo + u (hi - lo), l1 := a
        # clipped to l1's bounds (optimize._repair), then Deb's rule (optimize.fitness).
        X = np.empty(U.shape)
        for i in range(U.shape[0]):
            for v in range(5):
                X[i, v] = lo[v] + U[i, v] * (hi[v] - lo[v])
            X[i, 1] = min(max(X[i, 0], l1_lo), l1_hi)
            X[i, 0] = X[i, 1]
        f, g = evaluate(X, lo, hi, c)
        out = np.empty(U.shape[0])
        for i in range(U.shape[0]):
            viol = 0.0
            for k in range(7):
                viol += max(g[i, k], 0.0)
            out[i] = offset + viol if viol > 0 else f[i]
        return out

    _COMPILED = (evaluate, unit_fitness)
    return _COMPILED


def evaluator(problem):
    """A function X (n, 5) [mm] -> (f, g) for ``problem``, compiled with numba.

    The caller validates X (as :meth:`Problem.evaluate` does); the function is
    compiled on first use (a second or two) and reused for every problem.
    """
    evaluate = _compile()[0]
    consts, lo, hi = _constants(problem)

    def run(X):
        return evaluate(np.ascontiguousarray(X, dtype=float), lo, hi, consts)

    return run


def unit_fitness(problem, offset: float):
    """The PSO cost of particles U (n, 5) in the unit cube, compiled: the numba counterpart of
    ``optimize.fitness(problem, optimize._repair(problem, lo + U (hi - lo)))``."""
    fit = _compile()[1]
    consts, lo, hi = _constants(problem)
    l1_lo, l1_hi = problem.l1_min * 1e3, problem.l1_max * 1e3

    def run(U):
        return fit(np.ascontiguousarray(U, dtype=float), lo, hi, consts, l1_lo, l1_hi, offset)

    return run


def _constants(problem):
    """The problem's scalars in the order ``evaluate`` reads them, and its bounds [mm]."""
    b = problem.base
    d24 = b.stroke if problem.eq24_displacement == "stroke" else b.amplification * b.stroke
    consts = np.array([
        b.E, b.rho, b.sigma_y, b.l, b.l2, b.l3, b.amplification, b.stroke, b.leg_depth, b.platform_ratio,
        1.0 if problem.l2_rule == "lever" else 0.0, d24, problem.eta, problem.k_pzt, problem.f_ctrl,
        problem.f_max, problem.n_a,
    ])
    lo, hi = problem.bounds_mm
    return consts, lo, hi
