r"""Pseudo-rigid-body kinematics of the 3-PRC CPM, Eqs. 2-8.

Positions ``p = [x, y, z]`` of the platform reference point P (Fig. 12) and
actuated P-joint displacements ``d = [d1, d2, d3]`` are in metres and broadcast
over leading axes: arrays of shape ``(..., 3)``.  The PZT displacements are
``q = d / A_p`` (Section 4.2).

The inverse kinematics (Eq. 4) is

.. math:: d_i = -x_i - l + \sqrt{l^2 - x_j^2 - x_k^2},

with the root that gives d = 0 at p = 0 (as in the paper, the R-R leg length a
is replaced by the leg length l).  Reachable set: the square roots must be real
and, by default, every PZT must stay within its stroke, 0 <= q_i <= Q (Section
4.4), so that the workspace is the near-cube that the strokes span.  Pass
``within_stroke=False`` for the purely geometric model.

The forward kinematics, which the paper does not give, solves Eq. 4 for p by
Newton's method with the exact Jacobian, started from the micro-motion
approximation p = -d (Eq. 8).
"""

from __future__ import annotations

import numpy as np

from . import _validate as v
from .errors import ConvergenceError, UnreachablePositionError
from .params import CPMParameters

__all__ = ["inverse", "jacobian", "forward", "jacobian_micro", "pzt_displacement"]

# Relative slack on the stroke bounds so that round-tripping a boundary point
# through forward/inverse is not refused for a last-bit difference.
_STROKE_RTOL = 1e-9


def _others_sq(p: np.ndarray) -> np.ndarray:
    """For each axis i, the sum of squares of the two other coordinates, shape (..., 3)."""
    sq = p**2
    return sq.sum(axis=-1, keepdims=True) - sq


def _roots(params: CPMParameters, p: np.ndarray) -> np.ndarray:
    """S_i = sqrt(l^2 - x_j^2 - x_k^2) of Eq. 4 [m]; raises outside the reachable set."""
    arg = params.l**2 - _others_sq(p)
    bad = ~(arg > 0)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise UnreachablePositionError(
            f"position p = {p[idx[:-1]].tolist()} m is outside the reachable set: leg {idx[-1] + 1} "
            f"needs the other two coordinates within a circle of radius l = {params.l:.6g} m "
            "(Eq. 4 has no real solution there)"
        )
    return np.sqrt(arg)


def _outside_stroke(params: CPMParameters, d: np.ndarray) -> np.ndarray:
    """True where a P-joint displacement leaves 0 <= d <= A_p Q (with a last-bit slack)."""
    d_max = params.amplification * params.stroke
    slack = _STROKE_RTOL * d_max
    return ~((d >= -slack) & (d <= d_max + slack))


def _check_stroke(params: CPMParameters, d: np.ndarray, what: str) -> None:
    bad = _outside_stroke(params, d)
    if bad.any():
        d_max = params.amplification * params.stroke
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise UnreachablePositionError(
            f"{what} needs d{idx[-1] + 1} = {d[idx]:.6g} m (PZT q = {d[idx] / params.amplification:.6g} m), "
            f"outside the stroke 0 <= q <= Q = {params.stroke:g} m, i.e. 0 <= d <= A_p Q = {d_max:g} m "
            "(Section 4.4); pass within_stroke=False for the geometric model"
        )


@v.takes_params
@v.finite_output('d (P-joint displacement, Eq. 4)', 'm')
def inverse(params: CPMParameters, p, *, within_stroke: bool = True) -> np.ndarray:
    """Actuated P-joint displacements d for platform position p, Eq. 4.

    Parameters
    ----------
    params : CPMParameters
        the design (uses ``l``; ``amplification`` and ``stroke`` for the check).
    p : float or array_like
        platform position [m], shape (..., 3).
    within_stroke : bool
        if True (default), raise unless 0 <= d_i <= A_p Q.

    Returns
    -------
    d : P-joint displacements [m], shape (..., 3).

    Raises
    ------
    UnreachablePositionError
        If Eq. 4 has no real solution or (``within_stroke``) a stroke is exceeded.

    Examples
    --------
    Close to d = -p (Eq. 8), but not equal: a leg tilted by the other axes' motion
    shortens (in micrometres here):

    >>> from cpm3prc import TABLE2
    >>> (inverse(TABLE2, [-50e-6, -20e-6, -1e-6]) * 1e6).round(3)
    array([49.998, 19.988,  0.986])
    """
    p = v.finite("p (platform position)", p, "m", shape_last=3)
    d = -p - params.l + _roots(params, p)
    if v.flag("within_stroke", within_stroke):
        _check_stroke(params, d, f"position p = {p.tolist() if p.ndim == 1 else '(array)'} m")
    return d


@v.takes_params
@v.finite_output('q (PZT displacement)', 'm')
def pzt_displacement(params: CPMParameters, p, *, within_stroke: bool = True) -> np.ndarray:
    """PZT displacements q = d / A_p [m] for platform position p [m], shape (..., 3)."""
    return inverse(params, p, within_stroke=within_stroke) / params.amplification


def _jacobian_from_roots(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    # Row i of dd/dp: -1 on the diagonal, -x_j / S_i off it (S_i = x_i + l + d_i).
    jac = -p[..., None, :] / s[..., :, None]
    idx = np.arange(3)
    jac[..., idx, idx] = -1.0
    return jac


@v.takes_params
@v.finite_output('J (Jacobian, Eq. 6)', '')
def jacobian(params: CPMParameters, p) -> np.ndarray:
    r"""Exact Jacobian J = dd/dp of Eq. 5 at position p, shape (..., 3, 3).

    .. math::
        J = -\begin{bmatrix} 1 & y/S_1 & z/S_1 \\ x/S_2 & 1 & z/S_2 \\ x/S_3 & y/S_3 & 1\end{bmatrix},
        \quad S_i = \sqrt{l^2 - x_j^2 - x_k^2} = x_i + l + d_i

    Eq. 6 as printed writes :math:`J_i = x_i + l - d_i`; differentiating Eq. 4
    gives :math:`x_i + l + d_i` (checked against finite differences in the
    tests).  For micro motion J -> -I (Eq. 7).

    Parameters
    ----------
    p : float or array_like
        platform position [m], shape (..., 3).

    Returns
    -------
    J : [-] (m/m), shape (..., 3, 3).
    """
    p = v.finite("p (platform position)", p, "m", shape_last=3)
    return _jacobian_from_roots(p, _roots(params, p))


def jacobian_micro() -> np.ndarray:
    """The micro-motion Jacobian J = -I of Eq. 7, shape (3, 3)."""
    return -np.eye(3)


@v.takes_params
@v.finite_output('p (platform position)', 'm')
def forward(
    params: CPMParameters,
    d,
    *,
    within_stroke: bool = True,
    rtol: float = 1e-14,
    max_iter: int = 50,
) -> np.ndarray:
    """Platform position p for actuated P-joint displacements d (inverse of Eq. 4).

    Newton's method on ``inverse(p) - d = 0`` with the exact Jacobian, from
    p0 = -d (Eq. 8), vectorised over leading axes; once the residual is within
    ``rtol * l`` one more step is taken, so the result is at round-off.

    Parameters
    ----------
    params : CPMParameters
        the design (uses ``l``; ``amplification`` and ``stroke`` for the check).
    d : float or array_like
        P-joint displacements [m], shape (..., 3).
    within_stroke : bool
        if True (default), raise unless 0 <= d_i <= A_p Q.
    rtol : float
        convergence tolerance on the residual, relative to l [-], 0 < rtol <= 1e-2.
    max_iter : int
        iteration limit, a whole number 1 .. 10000.

    Returns
    -------
    p : platform position [m], shape (..., 3).

    Raises
    ------
    UnreachablePositionError
        If a stroke is exceeded, or an iterate leaves the set where Eq. 4 is real
        (d too large for the leg length l).
    ConvergenceError
        If Newton's method does not reach ``rtol`` in ``max_iter`` steps.

    Examples
    --------
    >>> from cpm3prc import TABLE2
    >>> d = inverse(TABLE2, [-1e-4, -5e-5, -2e-5])
    >>> forward(TABLE2, d).round(15)
    array([-1.e-04, -5.e-05, -2.e-05])
    """
    d = v.finite("d (P-joint displacement)", d, "m", shape_last=3)
    rtol = float(v.in_range("rtol (relative residual tolerance)", rtol, 0.0, 1e-2, "", low_open=True,
                            why="relative to the leg length l"))
    max_iter = v.whole("max_iter (Newton iteration limit)", max_iter, 1, 10_000)
    if v.flag("within_stroke", within_stroke):
        _check_stroke(params, d, "displacement")
    p = -d.copy()
    tol = rtol * params.l
    for _ in range(max_iter):
        try:
            s = _roots(params, p)
        except UnreachablePositionError:
            raise UnreachablePositionError(
                f"displacement d = {d.tolist() if d.ndim == 1 else '(array)'} m has no platform position: "
                f"Newton's method left the set where Eq. 4 is real (leg length l = {params.l:.6g} m)"
            ) from None
        residual = -p - params.l + s - d
        converged = np.max(np.abs(residual), initial=0.0) <= tol
        step = np.linalg.solve(_jacobian_from_roots(p, s), residual[..., None])[..., 0]
        p = p - step
        if converged:  # one more (quadratically convergent) step: residual down to round-off
            return p
    raise ConvergenceError(
        f"forward kinematics did not converge in {max_iter} Newton steps "
        f"(largest residual {np.max(np.abs(residual)):.3g} m, tolerance {tol:.3g} m)"
    )
