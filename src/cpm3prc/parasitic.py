r"""Parasitic translations of the PRB model when one limb is driven, Eqs. 9-15.

When limb 2 alone moves its P joint by d2 (Section 4.3, Figs. 6 and 13):

* limb 1's leg of length l tilts by :math:`\beta_2 = \sin^{-1}(d_2/l)` and
  shortens its projection by :math:`e_1 = l(1-\cos\beta_2)` along -x (Eqs. 9, 12);
* limb 2's lever arm l1 rotates by :math:`\theta_2 = \sin^{-1}(d_2/l_1)`, giving
  :math:`e_2 = l_1(1-\cos\theta_2)` along z (Eqs. 10, 13);
* limb 3's R-R leg of length a tilts by :math:`\gamma_2 = \sin^{-1}(d_2/a)`,
  giving :math:`e_3 = a(1-\cos\gamma_2)` along -z (Eqs. 11, 14).

With the limbs mounted as in Fig. 14, e2 and e3 act in opposite directions, so
the net z error is :math:`e_2 - e_3`, cancelled when l1 = a (Eq. 15).

All lengths in metres; ``d2`` broadcasts.  :math:`1-\cos(\sin^{-1}u)` is
evaluated as :math:`u^2/(1+\sqrt{1-u^2})`, exact and free of cancellation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _kernels
from . import _validate as v
from .errors import ParameterError
from .params import CPMParameters

__all__ = ["ParasiticTranslations", "one_minus_cos_asin", "translations", "arm_error"]


class ParasiticTranslations(NamedTuple):
    """Parasitic translations [m] for limb 2 driven by d2 (Eqs. 9-11 and 15)."""

    e1: np.ndarray  #: along -x, from limb 1 (Eq. 9)
    e2: np.ndarray  #: along z, from the lever of limb 2 (Eq. 10; sign per Fig. 14)
    e3: np.ndarray  #: along -z, from the R-R leg of limb 3 (Eq. 11)

    @property
    def u_x(self) -> np.ndarray:
        """Net parasitic x translation [m]: -e1."""
        return -self.e1

    @property
    def u_z(self) -> np.ndarray:
        """Net parasitic z translation [m] with the Fig. 14 mounting: e2 - e3 (zero if l1 = a)."""
        return self.e2 - self.e3


@v.finite_output('1 - cos(asin u)', '')
def one_minus_cos_asin(u):
    """1 - cos(asin(u)) for |u| <= 1, without cancellation [-]."""
    u = v.finite("u (sine of the arm angle)", u, "")
    if np.any(np.abs(u) > 1.0):
        raise ParameterError(f"|u| = {float(np.max(np.abs(u)))!r} exceeds 1: asin(u) is undefined (Eqs. 12-14)")
    return _kernels.one_minus_cos_asin(u)


@v.finite_output('arm error (Eqs. 12-14)', 'm')
def arm_error(length, d):
    r"""Shortening L(1 - cos(asin(d/L))) of an arm of length L whose tip moves d sideways [m].

    The common form of Eqs. 9-14.

    Parameters
    ----------
    length : float or array_like
        arm length L [m], > 0
    d : float or array_like
        tip displacement [m], |d| <= L
    """
    length = v.positive("arm length", length, "m")
    d = v.finite("d (tip displacement)", d, "m")
    u = d / length
    if np.any(np.abs(u) > 1.0):
        raise ParameterError(
            f"tip displacement |d| = {float(np.max(np.abs(d))):.6g} m exceeds an arm length "
            f"{float(np.min(length)):.6g} m: allowed range is |d| <= L (Eqs. 12-14)"
        )
    return length * _kernels.one_minus_cos_asin(u)


@v.takes_params
@v.finite_output('parasitic translations (Eqs. 12-14)', 'm')
def translations(params: CPMParameters, d2) -> ParasiticTranslations:
    """Parasitic translations e1, e2, e3 [m] for limb 2 driven by ``d2`` [m], Eqs. 9-14.

    Examples
    --------
    At the full output stroke of Table 2 (d2 = 2Q = 160 um), e2 = e3 since l1 = a:

    >>> from cpm3prc import TABLE2
    >>> e = translations(TABLE2, 160e-6)
    >>> round(float(e.e1) * 1e9, 2), float(e.u_z)
    (124.27, 0.0)
    """
    return ParasiticTranslations(
        e1=arm_error(params.l, d2), e2=arm_error(params.l1, d2), e3=arm_error(params.a, d2)
    )
