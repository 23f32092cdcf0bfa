"""How the 3D FE refuses a wrong answer instead of returning it.

* :class:`FESolveError`: a mesh or a solve failed (gmsh error, a mesh that is not
  conforming, a singular stiffness, CG not converged, a backward error too large);
* :func:`check_held`: the free-model check, made before a direct factorisation -- a model
  free to move rigidly (any combination of the six rigid-body motions) is refused;
* :func:`check_backward_error`: the normwise backward error of a direct solve.

Both checks take the reduced stiffness and plain arrays (no model), so every solver of
:mod:`cpm3prc.fem.solvers` and every model of :mod:`cpm3prc.fem.elasticity` shares them.
"""

from __future__ import annotations

import numpy as np

from .._rigid import MOTIONS

__all__ = ["FESolveError", "check_held", "check_backward_error", "BACKWARD_ERROR_LIMIT"]

#: Largest normwise backward error accepted of a direct solve [-].
BACKWARD_ERROR_LIMIT = 1e-8


class FESolveError(RuntimeError):
    """A mesh or a solve failed (gmsh error, singular stiffness, CG not converged)."""


def check_held(K, B: np.ndarray) -> None:
    """Refuse a model free to move rigidly.

    Parameters
    ----------
    K : scipy.sparse matrix
        The reduced stiffness (n_q, n_q) [N/m, N m/rad].
    B : np.ndarray
        The six rigid-body motions in the reduced unknowns (n_q, 6), [u (m); theta (rad)]
        about the origin, in the order of :data:`cpm3prc._rigid.MOTIONS`.

    Raises
    ------
    FESolveError
        A rigid-body motion b (any combination of the six) has ||K b|| <= sqrt(eps)
        ||K||_1 ||b||: it is in K's null space to half the working precision.

    Notes
    -----
    A held model is far from it: clamps, held master DOFs and springs make K b of order
    1e-6 .. 1e-4 of ||K|| ||b|| even for the thinnest hinges of the tests, a free one
    leaves 1e-17.  Checked directly, not through the residual: tiny pivots can hide a free
    motion from the factorisation, and the residual of a regular but ill-conditioned model
    (a 0.04 mm neck between 1000 E blocks: relative residual 0.3 with SuperLU and PARDISO
    alike, both solvers agreeing to 4e-5) says nothing about it.
    """
    import scipy.linalg
    from scipy.sparse.linalg import norm as spnorm

    KB = K @ B
    # over every combination b = B c of the six motions (a rotation about any point, not
    # only the basis's translations and rotations about the origin): the smallest
    # |K B c| / |B c| is the square root of the smallest eigenvalue of
    # (KB)^T KB c = lam B^T B c
    lam, vec = scipy.linalg.eigh(KB.T @ KB, B.T @ B)
    ratio = float(np.sqrt(max(lam[0], 0.0))) / (spnorm(K, 1) + 1e-300)
    if ratio <= np.sqrt(np.finfo(float).eps):
        c = vec[:, 0] / np.abs(vec[:, 0]).max()
        free = " + ".join(f"{v:+.2g} {n}" for n, v in zip(MOTIONS, c) if abs(v) > 1e-3)
        raise FESolveError(f"the model is not held against a rigid-body motion (free: {free}, about "
                           f"the origin: |K b| / (|K| |b|) = {ratio:.3g}, allowed > sqrt(eps))")


def check_backward_error(K, Q: np.ndarray, F: np.ndarray) -> None:
    """Refuse a direct solve whose normwise backward error exceeds :data:`BACKWARD_ERROR_LIMIT`.

    Parameters
    ----------
    K : scipy.sparse matrix
        The reduced stiffness (n_q, n_q) [N/m, N m/rad].
    Q : np.ndarray
        The solutions (n_q, n_cases) [m, rad].
    F : np.ndarray
        The loads (n_q, n_cases) [N, N m].

    Raises
    ------
    FESolveError
        The backward error |K q - F| / (|K| |q| + |F|) (Rigal & Gaches 1967) of a load case
        exceeds the limit.

    Notes
    -----
    A stable factorisation leaves ~1e-15 even for an ill-conditioned K, whose plain relative
    residual can be large; 1e-8 flags a factorisation gone wrong.
    """
    from scipy.sparse.linalg import norm as spnorm

    kn = spnorm(K, 1)
    berr = np.linalg.norm(K @ Q - F, 1, axis=0) / (
        kn * np.linalg.norm(Q, 1, axis=0) + np.linalg.norm(F, 1, axis=0) + 1e-300)
    if np.any(berr > BACKWARD_ERROR_LIMIT):
        raise FESolveError(f"the direct solve's backward error is {float(berr.max()):.3g} "
                           f"(allowed <= {BACKWARD_ERROR_LIMIT:g}): the stiffness is singular to rounding "
                           "or the factorisation failed")
