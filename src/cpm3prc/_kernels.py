r"""Fused, unchecked numpy kernels behind :meth:`Problem.evaluate`, :mod:`cpm3prc.sweep`
and :mod:`cpm3prc.tolerance`.

The public formula functions (:mod:`cpm3prc.flexure`, :mod:`cpm3prc.statics`,
:mod:`cpm3prc.dynamics`) validate every argument on every call, which is right
for a person calling them and costs ~36 array checks per :meth:`Problem.evaluate`
call: at a swarm of 40 designs that is 80 % of the time.  Callers here validate
their inputs once, then call these kernels, which repeat the **same expressions
in the same order** (so the same floating-point results: tests/test_sweep.py
checks them against the public functions) without any check.

Everything is SI and broadcasts over leading axes; nothing here loops over designs.
Not public: import the public functions instead.
"""

from __future__ import annotations

import numpy as np

#: (2 + pi)/pi of Eqs. 18-19, as in :mod:`cpm3prc.flexure`.
_PW = (2.0 + np.pi) / np.pi
_UM = 1e6  # m -> um (Eq. 45 takes e_i in um)
_MM2 = 1.0 / 1e-3**2  # m^2 -> mm^2 (Eq. 45 takes eps1 in mm^2)
#: Factors of m0..m4 in Eq. 38 (as dynamics.MASS_COEFFICIENTS).
_MASS = (4.0, 4.0, 8.0 / 3.0, 1.0, 40.0 / 3.0)


def k_rot(E, w, t, r):
    """Eq. 27, as :func:`cpm3prc.flexure.k_rot` [N m/rad]."""
    return 2.0 * E * w * t**2.5 / (9.0 * np.pi * np.sqrt(r))


def stiffness_eq39(k, l, l2, a, ap):
    """Eq. 39 from the hinge stiffness k, as :func:`cpm3prc.statics.stiffness_eq39` [N/m]."""
    ap2 = ap**2
    return k * (4.0 * ap2 / l**2 + 5.0 / l2**2 + 4.0 * ap2 / a**2)


def stiffness_eq33(k, l, l1, a, ap):
    """Eq. 33 from the hinge stiffness k, as :func:`cpm3prc.statics.stiffness_eq33` [N/m]."""
    return ap * k * (4.0 / l**2 + 5.0 / l1**2 + 4.0 / a**2)


def effective_mass(rho, a, l1, l2, l3, w, leg_depth, platform_ratio):
    """Eq. 38 with the part masses of :func:`cpm3prc.dynamics.part_masses_from_dimensions` [kg]."""
    bar = rho * w * w
    parts = (
        rho * (platform_ratio * w) ** 3,
        bar * l3,
        bar * l1,
        bar * l2,
        rho * a * w * leg_depth,
    )
    return sum(c * m for c, m in zip(_MASS, parts))


def frequency(K, M):
    """Eq. 44, sqrt(K/M)/(2 pi) [Hz]."""
    return np.sqrt(K / M) / (2.0 * np.pi)


def arm_error_um(L, d):
    """L (1 - cos(d/L)) [um], the form used by Eq. 45 (L, d in m)."""
    return _UM * L * (1.0 - np.cos(d / L))


def eps1(t, r):
    """Eq. 18 [m^2], as :func:`cpm3prc.flexure.eps1`."""
    return t**2 / 9.0 * (2.0 - _PW * np.sqrt(t / r))


def stress_per_rad(E, t, r):
    """E (1+beta)^(9/20) / (beta^2 f(beta)) of Eq. 22 [Pa/rad], beta = t/(2r)."""
    b = t / (2.0 * r)
    s = 2.0 * b + b**2
    fb = (
        (3.0 + 4.0 * b + 2.0 * b**2) / ((1.0 + b) * s)
        + 6.0 * (1.0 + b) / s**1.5 * np.arctan(np.sqrt((2.0 + b) / b))
    ) / s
    return E * (1.0 + b) ** 0.45 / (b**2 * fb)


def alpha_max(E, sigma_y, t, r, n_a):
    """Allowable hinge rotation of Eqs. 21-22 [rad], as :func:`cpm3prc.flexure.alpha_max`."""
    return sigma_y / n_a / stress_per_rad(E, t, r)
