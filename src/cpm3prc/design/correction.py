r"""The fast model corrected by the 3D FE: output space mapping (:class:`FECorrection`).

A :class:`~cpm3prc.design.problem.Problem` with ``fe_correction`` set evaluates its model (the
compliance network, or the geometric model) and maps the model's outputs onto the 3D FE's at one
design, the *anchor* x_k, where the FE was run (output space mapping, Bandler et al. 2004,
Sec. IV-B; Koziel, Bandler & Madsen 2006, Eq. 6):

.. math::

    K_q^c(x) = c_K\,K_q(x),\qquad f^c(x) = c_f\,f_{mech}(x),\qquad d^c(x) = c_d\,d(x),\qquad
    g^c_{elastic}(x) = g_{elastic}(x) + \Delta_{el},

with the ratios :math:`c = y_{FE}(x_k)/y(x_k)` and the difference
:math:`\Delta_{el} = g_{elastic,FE}(x_k) - g_{elastic}(x_k)`, so that the corrected model equals the
FE at the anchor (zeroth-order consistency).  With a ``gradient`` J (4 x 5, [1/mm]) the terms vary
about the anchor, :math:`\ln c_i(x) = \ln c_i + J_i (x - x_k)` (and :math:`\Delta_{el} + J_4 (x - x_k)`):
the loop estimates J from its successive checks by Broyden's rank-one secant update (Broyden
1965; the update of Bandler et al. 2004, Sec. III-C), so that the correction tends to first-order
consistency without the FE's gradients.  K_q is the actuation stiffness of constraint (1),
f_mech the first natural frequency of constraint (2), d the output stroke in Eq. 45's parasitic
motions; the FE's elastic constraint is its notch-neck stress at full stroke against
sigma_y / n_a (:func:`fe_constraints`).  Constraints (1), (2) and (4) are recomputed from the
corrected outputs (:func:`cpm3prc._kernels.actuation_g`) and held to a **margin** m:
:math:`g^c + m \le 0` (:data:`FE_JUDGED`).  The validity constraint (5) and the solid's fit rules
are geometry, the same for every model: they are neither corrected nor given the margin.

:func:`cpm3prc.design.verified.verified` identifies the correction at each FE check and re-optimises.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from pydantic import Field

from .. import _kernels as K
from .._frozen import FrozenModel
from ..units import MM

__all__ = ["FECorrection", "FE_JUDGED", "TRUST", "MIN_STEP", "fe_constraints", "identify"]

#: How far the secant model of a correction is trusted about its anchor: each term's first-order change
#: (ln c, or the elastic difference) is clipped to +-TRUST [-] (a 22 % change of a ratio at most).
TRUST = 0.2
#: The smallest step between two anchors, as a fraction of the variables' ranges [-], that updates the
#: correction's gradient (smaller: the FE's discretisation noise would dominate the secant).
MIN_STEP = 1e-3
#: The constraints the 3D FE judges (their outputs come from the FE), in the order of G; the
#: correction maps them and the margin holds them.  Validity (5) and the fit rules are geometry.
FE_JUDGED = ("stiffness", "freq_low", "freq_high", "elastic")


class FECorrection(FrozenModel):
    """The output space mapping of a fast model onto the 3D FE (frozen; see the module docstring).

    ``stiffness``, ``frequency`` and ``stroke`` are ratios FE / model at the anchor [-], ``elastic``
    the difference of the elastic constraint's normalised value FE - model there [-], ``margin``
    the margin [-] every constraint of :data:`FE_JUDGED` is held to (g + margin <= 0).  ``anchor``
    [mm] and ``level`` (the FE mesh level) record where the correction was identified.
    The identity correction (all defaults) changes nothing but the margin.
    """

    stiffness: float = Field(1.0, gt=0, le=10, description="actuation stiffness ratio K_FE / K_model [-]")
    frequency: float = Field(1.0, gt=0, le=10, description="first natural frequency ratio f_FE / f_model [-]")
    stroke: float = Field(1.0, gt=0, le=10, description="output stroke ratio d_FE / d_model [-]")
    elastic: float = Field(0.0, ge=-10, le=10, description="g_elastic,FE - g_elastic,model [-]")
    margin: float = Field(0.0, ge=0, lt=0.5, description="margin of the FE-judged constraints, g + m <= 0 [-]")
    anchor: Optional[tuple[float, float, float, float, float]] = Field(
        None, description="the design [a, l1, t, r, w] where the correction was identified [mm]")
    level: Optional[int] = Field(None, ge=0, le=8, description="the FE mesh level it was identified at [-]")
    gradient: Optional[tuple[tuple[float, float, float, float, float], ...]] = Field(
        None, description="d(ln c_K, ln c_f, ln c_d, elastic)/dx about the anchor, 4 rows x (a, l1, t, r, w), in 1/mm")

    def terms(self, a, l1, t, r, w):
        """(c_K, c_f, c_d, Delta_el) at designs a, l1, t, r, w [m] (arrays broadcast): the constants,
        or, with a gradient, their first-order variation about the anchor."""
        if self.gradient is None or self.anchor is None:
            return self.stiffness, self.frequency, self.stroke, self.elastic
        J = np.asarray(self.gradient, dtype=float)
        dx = [np.asarray(xi) / MM - x0 for xi, x0 in zip((a, l1, t, r, w), self.anchor)]
        # the secant model is trusted to TRUST about the anchor: farther, its terms are held there
        lin = [np.clip(sum(J[i, j] * dx[j] for j in range(5)), -TRUST, TRUST) for i in range(4)]
        return (self.stiffness * np.exp(lin[0]), self.frequency * np.exp(lin[1]), self.stroke * np.exp(lin[2]),
                self.elastic + lin[3])

    def secant(self, previous: "FECorrection", scale=None) -> "FECorrection":
        """This correction (identified at its anchor) with the gradient of ``previous`` (identified at its
        own anchor) updated by Broyden's rank-one secant rule in the variables scaled by ``scale``
        (their ranges [mm], e.g. the bounds' xu - xl; default 1 mm): J += (y - J s) (W s)^T / (s^T W s),
        W = diag(1 / scale^2), s the step between the anchors [mm] and y the change of
        (ln c_K, ln c_f, ln c_d, elastic).  A step below :data:`MIN_STEP` of the ranges (where the
        FE's discretisation noise, ~0.5 %, would dominate y) keeps the previous gradient."""
        if previous.anchor is None or self.anchor is None:
            return self
        s = np.asarray(self.anchor) - np.asarray(previous.anchor)
        W = 1.0 / np.square(np.ones(5) if scale is None else np.asarray(scale, dtype=float))
        ss = float(s @ (W * s))
        if not np.sqrt(ss) > MIN_STEP:
            return self.replace(gradient=previous.gradient)
        y = np.array([np.log(self.stiffness / previous.stiffness), np.log(self.frequency / previous.frequency),
                      np.log(self.stroke / previous.stroke), self.elastic - previous.elastic])
        J = np.zeros((4, 5)) if previous.gradient is None else np.asarray(previous.gradient, dtype=float)
        J = J + np.outer(y - J @ s, W * s) / ss
        return self.replace(gradient=tuple(tuple(float(v) for v in row) for row in J))


def corrected(out: tuple, d, correction: FECorrection, l, l1, a, t, r, w, k_pzt, eta, f_ctrl, f_max) -> tuple:
    """:func:`cpm3prc._kernels.assemble`'s tuple ``out`` of a model, its output stroke ``d`` [m], mapped
    by ``correction``: f of Eq. 45 with the corrected stroke, g (1), (2), (4) corrected and held to
    the margin, K39, K33 [N/m] and f_mech [Hz] corrected; validity (5) and the rest unchanged."""
    m = correction.margin
    cK, cf, cd, de = correction.terms(a, l1, t, r, w)
    K39, K33, fm = out[6] * cK, out[7] * cK, out[8] * cf
    g_st, g_lo, g_hi = K.actuation_g(K33, fm, k_pzt, eta, f_ctrl, f_max)
    f = K.objective(l, l1, a, t, r, w, np.asarray(d) * cd)
    return (f, g_st + m, g_lo + m, g_hi + m, out[4] + de + m, out[5], K39, K33, fm, *out[9:])


def fe_constraints(problem, fe) -> dict[str, float]:
    """The FE-judged constraints (:data:`FE_JUDGED`) of a 3D FE result ``fe``
    (:class:`cpm3prc.fem.stage3d.Stage3DResult`, or anything with ``actuation_stiffness`` [N/m],
    ``frequencies`` [Hz], ``von_mises_max`` and ``sigma_allowed`` [Pa]) under ``problem``'s
    constraints (1), (2) (:func:`cpm3prc._kernels.actuation_g`, the largest of the three PZTs'
    stiffnesses, the first mode) and (4): the peak notch stress at full stroke against
    sigma_y / n_a, g = sigma_max / sigma_allowed - 1.  Normalised, feasible where <= 0, no margin."""
    Kq = float(np.max(fe.actuation_stiffness))
    g = K.actuation_g(Kq, float(fe.frequencies[0]), problem.base.k_pzt, problem.eta, problem.f_ctrl, problem.f_max)
    elastic = float(np.max(fe.von_mises_max)) / float(fe.sigma_allowed) - 1.0
    return dict(zip(FE_JUDGED, (*(float(x) for x in g), elastic)))


def identify(problem, x_mm, fe, margin: float = 0.0, level: int | None = None) -> FECorrection:
    """The correction that maps ``problem``'s own model (its ``fe_correction`` ignored) onto the 3D FE
    result ``fe`` at design ``x_mm`` = [a, l1, t, r, w] in mm: the ratios of stiffness, frequency and
    stroke (``fe.workspace_edge`` [m]) and the elastic constraint's difference, with ``margin`` [-]."""
    plain = problem.replace(fe_correction=None)
    y = plain.model_outputs(np.asarray(x_mm, dtype=float))
    g_fe = fe_constraints(plain, fe)
    return FECorrection(
        stiffness=float(np.max(fe.actuation_stiffness)) / y["K_q"], frequency=float(fe.frequencies[0]) / y["f_mech"],
        stroke=float(fe.workspace_edge) / y["stroke"], elastic=g_fe["elastic"] - y["g_elastic"], margin=margin,
        anchor=tuple(float(v) for v in x_mm), level=level)
