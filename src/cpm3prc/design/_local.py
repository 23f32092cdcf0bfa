"""A local constrained solve from a start, with batched finite-difference gradients (SLSQP).

:func:`solve_slsqp` states the problem through :func:`cpm3prc.design.adapters.to_scipy`, whose
``fun`` and constraints are each one design per call: under ``model="network"`` a gradient then
costs 2 x 5 network solves of one design, and SciPy's default step (1.5e-8 of the unit cube) sits
in the network's round-off.  :func:`local_solve` evaluates a design and its forward-difference
neighbours in **one** batched call (:meth:`Problem.evaluate` on 5 rows) with a step of
:data:`FD_STEP` of each variable's range, on the four free variables (a, t, r, w) with l1 = a
(constraint (3) eliminated, as :func:`cpm3prc.design.adapters.to_pymoo` ``reduce=True``).
Used by the FE-verified loop (:mod:`cpm3prc.design.verified`), which re-optimises near a known
design.  Not public.
"""

from __future__ import annotations

import numpy as np

from .problem import Problem

#: Forward-difference step of each free variable, as a fraction of its range [-] (1e-5 of
#: 100 mm is 1 um of a; of 1.7 mm, 17 nm of t): far above the network's round-off (~1e-12
#: relative), far below the curvature's scale.
FD_STEP = 1e-5


def _expand(U: np.ndarray, lo: np.ndarray, span: np.ndarray) -> np.ndarray:
    """Unit-cube rows of (a, t, r, w) -> designs (n, 5) [a, l1, t, r, w] in mm with l1 = a."""
    X4 = lo[[0, 2, 3, 4]] + U * span[[0, 2, 3, 4]]
    return np.column_stack([X4[:, 0], X4[:, 0], X4[:, 1], X4[:, 2], X4[:, 3]])


def local_solve(problem: Problem, x_start, *, maxiter: int = 200, ftol: float = 1e-12) -> np.ndarray:
    """The design [mm] SLSQP reaches from ``x_start`` = [a, l1, t, r, w] in mm (l1 set to a) on
    ``problem``: min F subject to every column of G <= 0 and the bounds; returns the final design
    (5,) [mm] (the caller judges it; SLSQP's own success flag is not trusted)."""
    from scipy.optimize import minimize

    lo, hi = problem.bounds_mm
    span = hi - lo
    x = np.asarray(x_start, dtype=float).reshape(5).copy()
    x[1] = x[0]
    u0 = np.clip((x[[0, 2, 3, 4]] - lo[[0, 2, 3, 4]]) / span[[0, 2, 3, 4]], 0.0, 1.0)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
    scale = [1.0]

    def point(u):
        key = np.asarray(u, dtype=float).tobytes()
        if key not in cache:
            U = np.vstack([u, u + FD_STEP * np.eye(4)])
            F, G = problem.evaluate(_expand(np.clip(U, 0.0, 1.0 + FD_STEP), lo, span))
            G = np.where(np.isfinite(G), G, 1e3)
            F = np.where(np.isfinite(F), F, 1e3)
            cache.clear()
            cache[key] = (F[0], (F[1:] - F[0]) / FD_STEP, G[0], (G[1:] - G[0]) / FD_STEP)
        return cache[key]

    f0 = point(u0)[0]
    scale[0] = 1.0 / f0 if np.isfinite(f0) and f0 > 0 else 1.0  # SLSQP's ftol is absolute: cost ~1
    sol = minimize(lambda u: point(u)[0] * scale[0], u0, jac=lambda u: point(u)[1] * scale[0], method="SLSQP",
                   bounds=[(0.0, 1.0)] * 4,
                   constraints=[{"type": "ineq", "fun": lambda u: -point(u)[2], "jac": lambda u: -point(u)[3].T}],
                   options={"maxiter": maxiter, "ftol": ftol})
    return _expand(np.clip(sol.x, 0.0, 1.0)[None, :], lo, span)[0]
