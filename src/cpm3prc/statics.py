r"""Statics of the 3-PRC CPM: limb stiffnesses and actuation forces, Eqs. 25-35 and 39.

Limb stiffnesses per unit P-joint displacement d (Section 5.1, k of Eq. 27):

.. math:: K_{1y} = \frac{4k}{l^2},\quad K_{2y} = \frac{5k}{l_1^2},\quad K_{3y} = \frac{4k}{a^2}

(Eq. 30 prints :math:`l_2` in :math:`K_{2y}`; only :math:`l_1` reproduces the
paper's 27.55 N).  Two actuation stiffnesses per unit PZT displacement q:

``"eq33"`` -- as printed in Eq. 33:
    :math:`K_q = A_p (K_{1y}+K_{2y}+K_{3y})` (= 2 x the sum for A_p = 2).  It is
    the P-joint force per unit q, and is what the paper uses in Eq. 35.
``"eq39"`` -- the energy-consistent stiffness seen by the PZT, Eq. 39:
    :math:`K = k\,(4A_p^2/l^2 + 5/l_2^2 + 4A_p^2/a^2)`, i.e. the paper's
    :math:`16/l^2 + 5/l_2^2 + 16/a^2` for A_p = 2.  When l2 = l1/A_p it equals
    :math:`A_p^2 (K_{1y}+K_{2y}+K_{3y})`, A_p times ``"eq33"`` (twice, for A_p = 2).

The actuation force of Eq. 35, with the sign fixed by virtual work (the PZT
force balancing an external force F on the platform is :math:`-A_p J^{-T} F`;
with J = -I this is +A_p F, which is how the paper reaches 27.55 N):

.. math:: f = -A_p J^{-T}(p)\, F + K\, q
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from . import _kernels
from . import _validate as v
from . import flexure, kinematics
from .errors import ParameterError
from .params import CPMParameters

__all__ = [
    "stiffness_eq33",
    "stiffness_eq39",
    "LimbStiffness",
    "limb_stiffness",
    "actuation_stiffness",
    "actuation_force",
    "STIFFNESS_MODELS",
]

StiffnessModel = Literal["eq33", "eq39"]
STIFFNESS_MODELS: tuple[str, ...] = ("eq33", "eq39")


@v.finite_output('K (Eq. 33)', 'N/m')
def stiffness_eq33(E, w, t, r, l, l1, a, amplification):
    """K_q of Eq. 33 as printed, A_p k (4/l^2 + 5/l1^2 + 4/a^2) [N/m], broadcasting.

    E [Pa]; w, t, r, l, l1, a [m]; amplification A_p [-].
    """
    ap = v.positive("amplification", amplification, "")
    l, l1, a = (v.positive(n, x, "m") for n, x in zip(("l", "l1", "a"), (l, l1, a)))
    return _kernels.stiffness_eq33(flexure.k_rot(E, w, t, r), l, l1, a, ap)


@v.finite_output('K (Eq. 39)', 'N/m')
def stiffness_eq39(E, w, t, r, l, l2, a, amplification):
    """K of Eq. 39, k (4 A_p^2/l^2 + 5/l2^2 + 4 A_p^2/a^2) [N/m], broadcasting.

    The paper's 16/l^2 + 5/l2^2 + 16/a^2 for A_p = 2.  E [Pa]; w, t, r, l, l2,
    a [m]; amplification A_p [-].
    """
    ap = v.positive("amplification", amplification, "")
    l, l2, a = (v.positive(n, x, "m") for n, x in zip(("l", "l2", "a"), (l, l2, a)))
    return _kernels.stiffness_eq39(flexure.k_rot(E, w, t, r), l, l2, a, ap)


class LimbStiffness(NamedTuple):
    """Stiffness of each limb along the actuated direction, per unit d [N/m] (Eqs. 29-30)."""

    K1y: float  #: limb 1: the passive P joint, four hinges turning by d/l (Eq. 29)
    K2y: float  #: limb 2: the actuation P joint, five hinges turning by d/l1 (Eq. 30)
    K3y: float  #: limb 3: the two R-R legs, four hinges turning by d/a (Eq. 30)

    @property
    def total(self) -> float:
        """K1y + K2y + K3y [N/m]."""
        return self.K1y + self.K2y + self.K3y


@v.takes_params
@v.finite_output('limb stiffness', '')
def limb_stiffness(params: CPMParameters) -> LimbStiffness:
    """Limb stiffnesses K1y, K2y, K3y per unit P-joint displacement [N/m], Eqs. 26-30."""
    k = flexure.rotational_stiffness(params)
    return LimbStiffness(
        K1y=4.0 * k / params.l**2,
        K2y=5.0 * k / params.l1**2,
        K3y=4.0 * k / params.a**2,
    )


def _check_model(model: str, name: str) -> None:
    v.choice(f"{name} (stiffness model)", model, STIFFNESS_MODELS,
             hint="'eq33' is Eq. 33 as printed, used by the paper in Eq. 35; 'eq39' is energy-consistent, Eq. 39")


@v.takes_params
@v.finite_output('K (actuation stiffness)', 'N/m')
def actuation_stiffness(params: CPMParameters, model: StiffnessModel = "eq39") -> float:
    """Actuation stiffness per unit PZT displacement q [N/m].

    Parameters
    ----------
    model : StiffnessModel
        ``"eq39"`` (default) the energy-consistent stiffness of Eq. 39, which
        enters the dynamics and is compared with the FEA's actuation stiffness
        (Table 1: 113.5 N/mm vs FEA 136.0 N/mm); ``"eq33"`` K_q as printed in
        Eq. 33 (Table 1: 56.8 N/mm).

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> round(actuation_stiffness(TABLE1) / 1e3, 1), round(actuation_stiffness(TABLE1, "eq33") / 1e3, 2)
    (113.5, 56.77)
    """
    _check_model(model, "model")
    p = params
    if model == "eq33":
        return float(stiffness_eq33(p.E, p.w, p.t, p.r, p.l, p.l1, p.a, p.amplification))
    return float(stiffness_eq39(p.E, p.w, p.t, p.r, p.l, p.l2, p.a, p.amplification))


@v.takes_params
def actuation_force(
    params: CPMParameters, F, q, *, stiffness: StiffnessModel = "eq33"
) -> np.ndarray:
    """PZT forces balancing an external platform force F at PZT displacements q, Eq. 35.

    .. math:: f = -A_p J^{-T}(p) F + K q,\\qquad p = \\mathrm{forward}(A_p q)

    Parameters
    ----------
    params : CPMParameters
        the design.
    F : float or array_like
        external force on the platform [N], shape (3,) or (..., 3).
    q : float or array_like
        PZT displacements [m], shape broadcastable with F.  Not limited to the
        stroke: the paper's example uses q = 0.2 mm with an 80 um PZT.
    stiffness : StiffnessModel
        ``"eq33"`` (default, reproduces the paper's 27.55 N) or
        ``"eq39"`` (energy-consistent; see the module docstring).

    Returns
    -------
    f : actuation forces [N], shape (..., 3).

    Examples
    --------
    Section 5.2 (Table 1, F = [0, 8.1, 0] N, q = [0, 0.2, 0] mm; paper: 27.55 N):

    >>> from cpm3prc import TABLE1
    >>> actuation_force(TABLE1, [0, 8.1, 0], [0, 0.2e-3, 0]).round(2)
    array([ 0.  , 27.55,  0.  ])
    """
    _check_model(stiffness, "stiffness")
    F = v.finite("F (external force)", F, "N", shape_last=3)
    q = v.finite("q (PZT displacement)", q, "m", shape_last=3)
    try:
        F, q = np.broadcast_arrays(F, q)
    except ValueError:
        raise ParameterError(f"F has shape {F.shape} and q has shape {q.shape}: they must broadcast") from None
    p = kinematics.forward(params, params.amplification * q, within_stroke=False)
    jac = kinematics.jacobian(params, p)
    # J^{-T} F solved, not inverted: J^T x = F.
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, by name
        f_ext = np.linalg.solve(np.swapaxes(jac, -1, -2), F[..., None])[..., 0]
        f = -params.amplification * f_ext + actuation_stiffness(params, stiffness) * q
    return v.finite_result("f (actuation force)", f, "N",
                           f"F (largest |F| {np.max(np.abs(F), initial=0.0):.3g} N) or q are too large for "
                           "double precision; allowed is a force whose Eq. 35 balance is finite")
