"""Optional compiled evaluation of the Section 7 problem, for small swarms (numba).

At 40 designs, :meth:`Problem.evaluate` spends nearly all its time in numpy's fixed
per-operation cost, so one PSO run costs several times the pyswarms loop itself.
With ``numba`` installed (``pip install cpm3prc[fast]``),
``optimize(..., backend="numba")`` evaluates the particles with the **same code**
as the numpy path: :func:`cpm3prc._kernels.paper_outputs` (and the kernels it calls,
down to :func:`~cpm3prc._kernels.assemble`), :func:`~cpm3prc._kernels.repair` and
:func:`~cpm3prc._kernels.deb_fitness`, compiled by ``numba.njit``; only the loop over
the rows is written here.  The results agree with the numpy path to round-off
(tests/test_fast.py, 1e-12), not bit for bit, so a seeded run may follow a different
trajectory than with numpy.  Only ``model="paper"`` is compiled (the geometric model's
masses come from the solid, :func:`cpm3prc.solid.stage_effective_mass`, which is not a kernel).
"""

from __future__ import annotations

import types

import numpy as np

from .._optional import require
from .. import _kernels as K
from ..errors import ParameterError
from ..units import MM

_COMPILED = None

#: The kernels compiled, in dependency order (a kernel calling another gets the compiled one).
_KERNELS = ("k_rot", "stiffness_eq39", "stiffness_eq33", "part_masses", "mass_coefficients", "mass_sum", "effective_mass", "frequency",
            "arm_error_um", "eps1", "f_beta", "stress_per_rad", "alpha_max", "l2_rule", "eq24_displacement",
            "l_min", "shortest_arm", "eps2", "objective_terms", "objective", "actuation_g", "assemble", "paper_model",
            "paper_outputs", "repair", "violation", "deb_fitness")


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
    njit = require("numba", "fast", 'backend="numba"').njit
    # Compile the kernels of _kernels as they are; each one's globals see the compiled
    # versions of the kernels it calls (numba cannot call a plain Python function).
    j: dict = {}
    for name in _KERNELS:
        fn = getattr(K, name)
        copy = types.FunctionType(fn.__code__, {**fn.__globals__, **j}, name, fn.__defaults__, fn.__closure__)
        j[name] = njit(copy)
    outputs, repair, deb = j["paper_outputs"], j["repair"], j["deb_fitness"]

    @njit
    def evaluate(X, c):
        # the loop over rows; each row is one call of the same paper_outputs as the numpy path
        n = X.shape[0]
        f = np.empty(n)
        g = np.empty((n, 5))
        for i in range(n):
            out = outputs(X[i, 0] * MM, X[i, 1] * MM, X[i, 2] * MM, X[i, 3] * MM, X[i, 4] * MM, c)  # mm -> m
            f[i] = out[0]
            g[i, 0], g[i, 1], g[i, 2], g[i, 3], g[i, 4] = out[1], out[2], out[3], out[4], out[5]
        return f, g

    @njit
    def unit_fitness(U, lo, span, l1_lo, l1_hi, c, offset):
        # Problem.unit_fitness: x = lo + u (hi - lo), repair l1 = a, Deb's rule
        f, g = evaluate(repair(lo + U * span, l1_lo, l1_hi), c)
        return deb(f, g, offset)

    _COMPILED = (evaluate, unit_fitness)
    return _COMPILED


def _paper_only(problem) -> None:
    if problem.model != "paper":
        raise ParameterError(
            f"backend='numba' compiles model='paper' only, not model={problem.model!r}: use backend='numpy'"
        )


def evaluator(problem):
    """A function X (n, 5) [mm] -> (f, g) for ``problem``, compiled with numba.

    The caller validates X (as :meth:`Problem.evaluate` does); the function is
    compiled on first use (a few seconds) and reused for every problem.
    """
    _paper_only(problem)
    evaluate = _compile()[0]
    consts = np.array(problem.constants)

    def run(X):
        return evaluate(np.ascontiguousarray(X, dtype=float), consts)

    return run


def unit_fitness(problem, offset: float):
    """The PSO cost of particles U (n, 5) in the unit cube, compiled: the numba counterpart of
    :meth:`Problem.unit_fitness`."""
    _paper_only(problem)
    fit = _compile()[1]
    consts = np.array(problem.constants)
    lo, span, l1_lo, l1_hi = problem.unit_cube()

    def run(U):
        return fit(np.ascontiguousarray(U, dtype=float), lo, span, l1_lo, l1_hi, consts, offset)

    return run
