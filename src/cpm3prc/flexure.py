r"""Right-circular notch flexure hinge: stiffness, compliance ratios, stress, buckling.

Two layers:

* formula functions named after the paper's symbols (:func:`k_rot`, :func:`eps1`,
  :func:`eps2`, :func:`f_beta`, :func:`sigma_max`, :func:`alpha_max`, :func:`p_cr`)
  take plain numbers or numpy arrays in SI units and broadcast over leading axes;
* design-level functions (:func:`rotational_stiffness`, :func:`stiffness_ratios`,
  :func:`allowable_rotation`, :func:`buckling_load`, :func:`buckling_stroke`) take
  one :class:`~cpm3prc.params.CPMParameters`.

Notation: ``t`` thinnest thickness, ``r`` notch radius, ``w`` width, all [m];
``beta = t/(2r)`` [-].
"""

from __future__ import annotations

import warnings
from typing import cast

import numpy as np

from . import _kernels
from . import _validate as v
from .errors import FormulaValidityWarning
from .paper import SAFETY_FACTOR
from .params import CPMParameters

__all__ = [
    "k_rot",
    "eps1",
    "eps2",
    "validity_ratio",
    "check_validity",
    "f_beta",
    "sigma_max",
    "alpha_max",
    "p_cr",
    "rotational_stiffness",
    "stiffness_ratios",
    "allowable_rotation",
    "buckling_load",
    "buckling_stroke",
    "VALIDITY_LIMIT",
    "BETA_MAX",
    "EPS_BETA_MAX",
]

#: Upper limit of t/(2r) for the simplified compliances of Eqs. 18-19 (Eq. 20).
VALIDITY_LIMIT = _kernels.VALIDITY_LIMIT
#: Upper limit of beta for Smith's stress formula, Eqs. 22-23.
BETA_MAX = 2.3
#: Coefficient (2 + pi)/pi of the simplified Paros-Weisbord compliances (Eqs. 18-19).
_PW = _kernels.PW
#: Largest t/(2r) at which Eqs. 18-19 stay positive: 2 - _PW sqrt(2 beta) > 0.
EPS_BETA_MAX = 2.0 / _PW**2


def _hinge_args(E, w, t, r):
    """E [Pa], w, t, r [m] as float arrays, each finite and > 0 (else ParameterError)."""
    return (
        v.positive("E (Young's modulus)", E, "Pa"),
        v.positive("w (hinge width)", w, "m"),
        v.positive("t (hinge thickness)", t, "m"),
        v.positive("r (notch radius)", r, "m"),
    )


@v.finite_output('k_rot (rotational stiffness, Eq. 16)', 'N m/rad')
def k_rot(E, w, t, r):
    r"""Rotational stiffness of a right-circular notch hinge about its working axis, Eq. 27.

    .. math:: k = \frac{2 E w t^{5/2}}{9 \pi r^{1/2}}

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa]
    w : float or array_like
        hinge width [m]
    t : float or array_like
        thinnest thickness [m]
    r : float or array_like
        notch radius [m]

    Returns
    -------
    k : rotational stiffness [N m/rad], broadcast shape of the inputs.

    Notes
    -----
    The simplified Paros--Weisbord formula (ref. [19] of the paper), accurate for
    thin hinges (t << r).

    Examples
    --------
    Table 1 hinge (Ti alloy, t = 0.5 mm, r = 5 mm, w = 16 mm):

    >>> round(float(k_rot(113.8e9, 16e-3, 0.5e-3, 5e-3)), 3)
    10.182
    """
    return _kernels.k_rot(*_hinge_args(E, w, t, r))


@v.finite_output('eps1 (Eq. 18)', 'm^2')
def eps1(t, r):
    r"""Stiffness ratio :math:`\varepsilon_1 = K_{\theta x-Mx}/K_{uz-Fz}`, Eqs. 16 and 18.

    .. math:: \varepsilon_1 = \frac{t^2}{9}\left(2 - \frac{2+\pi}{\pi}\sqrt{t/r}\right)

    Parameters
    ----------
    t : float or array_like
        thinnest thickness [m]
    r : float or array_like
        notch radius [m]

    Returns
    -------
    eps1 : [m^2] (rotational over axial stiffness, N m/rad over N/m).

    Raises
    ------
    FormulaDomainError
        For t/(2r) >= 0.7467 (:data:`EPS_BETA_MAX`), where the bracket, and so the
        ratio, is no longer positive.

    Notes
    -----
    The square root is lost in the PDF's text; it follows from the simplified
    Paros--Weisbord compliances and reproduces the cost of Fig. 15
    (docs/theory/flexure.md).  Valid for 0 < t/(2r) <= 0.2 (Eq. 20); this
    function does not warn, :func:`stiffness_ratios` does.

    Examples
    --------
    >>> float(eps1(1.0, 4.0))  # t = 1, r = 4: (1/9)(2 - (2+pi)/pi * 0.5)
    0.1312...
    """
    t = v.positive("t (hinge thickness)", t, "m")
    r = v.positive("r (notch radius)", r, "m")
    # The bracket is positive only for sqrt(t/r) < 2/_PW, i.e. t/(2r) < 2/_PW^2 = 0.7467.
    v.in_open_interval("t/(2r)", t / (2.0 * r), 0.0, EPS_BETA_MAX, "", "Eqs. 18-19 (positive stiffness ratio)")
    return _kernels.eps1(t, r)


@v.finite_output('eps2 (Eq. 19)', '')
def eps2(t, r, w):
    r"""Stiffness ratio :math:`\varepsilon_2 = K_{\theta x-Mx}/K_{\theta y-My}`, Eqs. 17 and 19.

    .. math:: \varepsilon_2 = \frac{12 t^2}{9 w^2}\left(2 - \frac{2+\pi}{\pi}\sqrt{t/r}\right)

    Parameters
    ----------
    t : float or array_like
        thinnest thickness [m]
    r : float or array_like
        notch radius [m]
    w : float or array_like
        hinge width [m]

    Returns
    -------
    eps2 : [-] (ratio of two rotational stiffnesses).

    Raises
    ------
    FormulaDomainError
        For t/(2r) >= 0.7467, as :func:`eps1`.

    Examples
    --------
    >>> float(eps2(1.0, 4.0, 2.0) / eps1(1.0, 4.0))  # = 12 / w^2
    3.0
    """
    w = v.positive("w (hinge width)", w, "m")
    return 12.0 / w**2 * eps1(t, r)


@v.finite_output('t/(2r)', '')
def validity_ratio(t, r):
    """t/(2r) [-], the quantity bounded by Eq. 20 (0 < t/(2r) <= 0.2)."""
    return v.positive("t (hinge thickness)", t, "m") / (2.0 * v.positive("r (notch radius)", r, "m"))


def check_validity(t, r, *, stacklevel: int = 2) -> bool:
    """Warn with :class:`FormulaValidityWarning` where t/(2r) > 0.2 (Eq. 20).

    The paper states Eq. 20 for Eqs. 18-19: within 10 % of the true
    compliances only for 0 < t/(2r) <= 0.2.  Returns True when every value is
    inside that range.  (Eq. 27 rests on the same thin-hinge simplification but
    the paper gives it no range; :mod:`cpm3prc.compliance.hinges` compares it with the exact
    compliance.)
    """
    ratio = validity_ratio(t, r)
    ok = bool(np.all(ratio <= VALIDITY_LIMIT))
    if not ok:
        worst = float(np.max(ratio))
        warnings.warn(
            f"t/(2r) = {worst:.5g} exceeds {VALIDITY_LIMIT} (Eq. 20): the simplified "
            "Paros-Weisbord stiffness ratios (Eqs. 18, 19) may deviate by more than 10 %",
            FormulaValidityWarning,
            stacklevel=stacklevel,
        )
    return ok


@v.finite_output('f(beta) (Eq. 23)', '')
def f_beta(beta):
    r"""Dimensionless compliance factor :math:`f(\beta)` of Smith, Eq. 23.

    .. math::
        f(\beta) = \frac{1}{2\beta+\beta^2}\left[\frac{3+4\beta+2\beta^2}{(1+\beta)(2\beta+\beta^2)}
        + \frac{6(1+\beta)}{(2\beta+\beta^2)^{3/2}}\tan^{-1}\sqrt{\frac{2+\beta}{\beta}}\right]

    Parameters
    ----------
    beta : float or array_like
        t/(2r) [-], 0 < beta < 2.3.

    Raises
    ------
    FormulaDomainError
        Outside 0 < beta < 2.3 (the range stated with Eq. 22).
    """
    b = v.smith_beta(beta, BETA_MAX)
    return _kernels.f_beta(b)


def _stress_per_rad(E, t, r):
    """E (1+beta)^(9/20) / (beta^2 f(beta)) [Pa/rad], the factor of Eq. 22."""
    E = v.positive("E (Young's modulus)", E, "Pa")
    t = v.positive("t (hinge thickness)", t, "m")
    r = v.positive("r (notch radius)", r, "m")
    f_beta(t / (2.0 * r))  # domain check, 0 < beta < 2.3
    return _kernels.stress_per_rad(E, t, r)


@v.finite_output('sigma_max (Eq. 22)', 'Pa')
def sigma_max(E, t, r, alpha):
    r"""Maximum bending stress of a notch hinge rotated by ``alpha``, Eq. 22.

    .. math:: \sigma_{max} = \frac{E (1+\beta)^{9/20}}{\beta^2 f(\beta)}\,\alpha_{max}

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa]
    t : float or array_like
        thinnest thickness [m]
    r : float or array_like
        notch radius [m]
    alpha : float or array_like
        rotation of the hinge [rad] (its magnitude is used)

    Returns
    -------
    sigma : stress at the outer surface of the thinnest section [Pa].

    Raises
    ------
    FormulaDomainError
        If beta = t/(2r) is outside 0 < beta < 2.3.
    """
    alpha = v.finite("alpha (hinge rotation)", alpha, "rad")
    return _stress_per_rad(E, t, r) * np.abs(alpha)


@v.finite_output('alpha_max (allowable rotation)', 'rad')
def alpha_max(E, sigma_y, t, r, n_a):
    r"""Allowable hinge rotation, Eqs. 21-22: :math:`\sigma_{max} = \sigma_y/n_a`.

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa]
    sigma_y : float or array_like
        yield strength [Pa]
    t, r : float or array_like
        thinnest thickness and notch radius [m]
    n_a : float or array_like
        safety factor [-], n_a > 1 in the paper (any n_a > 0 is accepted)

    Returns
    -------
    alpha : largest rotation keeping the peak stress at sigma_y / n_a [rad].
    """
    sigma_y = v.positive("sigma_y (yield strength)", sigma_y, "Pa")
    n_a = v.positive("n_a (safety factor)", n_a, "")
    return sigma_y / n_a / _stress_per_rad(E, t, r)


@v.finite_output('P_cr (buckling load)', 'N')
def p_cr(E, w, t, r):
    r"""Euler buckling load of a notch hinge taken as a fixed-free column, Eq. 1.

    .. math:: P_{cr} = \frac{\pi^2 E I_{min}}{l_{cr}^2},\quad I_{min} = \frac{w t^3}{12},\quad l_{cr} = 2 \cdot 2r

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa]
    w, t, r : float or array_like
        width, thinnest thickness, notch radius [m]

    Returns
    -------
    P_cr : critical axial load [N].  A lower bound: the notch's mean second
        moment of area exceeds I_min.

    Examples
    --------
    Table 1 (the paper prints 468 N):

    >>> round(float(p_cr(113.8e9, 16e-3, 0.5e-3, 5e-3)), 1)
    468.0
    """
    E, w, t, r = _hinge_args(E, w, t, r)
    i_min = w * t**3 / 12.0
    l_cr = 2.0 * (2.0 * r)  # fixed-free column: twice the hinge length 2r
    return np.pi**2 * E * i_min / l_cr**2


# --- design-level functions --------------------------------------------------------


@v.takes_params
@v.finite_output('k_rot (rotational stiffness)', 'N m/rad')
def rotational_stiffness(params: CPMParameters) -> float:
    """Rotational stiffness k of the design's notch hinges, Eq. 27 [N m/rad]."""
    return float(k_rot(params.E, params.w, params.t, params.r))


@v.takes_params
@v.finite_output('eps1, eps2 (Eqs. 18-19)', '')
def stiffness_ratios(params: CPMParameters) -> tuple[float, float]:
    """(eps1 [m^2], eps2 [-]) of Eqs. 18-19; warns if t/(2r) > 0.2 (Eq. 20)."""
    check_validity(params.t, params.r, stacklevel=3)
    return float(eps1(params.t, params.r)), float(eps2(params.t, params.r, params.w))


@v.takes_params
@v.finite_output('alpha_max (allowable rotation)', 'rad')
def allowable_rotation(params: CPMParameters, n_a: float = SAFETY_FACTOR) -> float:
    """Largest hinge rotation with peak stress sigma_y / n_a, Eqs. 21-23 [rad].

    ``n_a`` [-] is the safety factor (default 1.25, :data:`cpm3prc.paper.SAFETY_FACTOR`, Section 7).
    """
    return float(alpha_max(params.E, params.sigma_y, params.t, params.r, n_a))


@v.takes_params
@v.finite_output('P_cr (buckling load)', 'N')
def buckling_load(params: CPMParameters) -> float:
    """Critical buckling load of one notch hinge, Eq. 1 [N] (Table 1: 468 N)."""
    return float(p_cr(params.E, params.w, params.t, params.r))


@v.takes_params
@v.finite_output('buckling stroke', 'm')
def buckling_stroke(params: CPMParameters, stiffness: float) -> float:
    """Actuation displacement at which the buckling load is reached [m].

    ``stiffness`` [N/m] is the actuation stiffness used to convert force to
    displacement.  Section 3.2 divides 468 N by the FEA stiffness 136 N/mm and
    gets 3.44 mm; pass :func:`cpm3prc.statics.actuation_stiffness` for the
    analytic counterpart.
    """
    k = v.positive("stiffness (actuation stiffness)", stiffness, "N/m")
    out = buckling_load(params) / k
    return float(out) if out.ndim == 0 else cast(float, out)  # an array of stiffnesses gives an array
