r"""Fused, unchecked numpy kernels behind :meth:`Problem.evaluate`, :mod:`cpm3prc.sweep`
and :mod:`cpm3prc.tolerance`.

Each formula of the paper is written **once**, here, without checks.  The public
formula functions (:mod:`cpm3prc.flexure`, :mod:`cpm3prc.statics`,
:mod:`cpm3prc.dynamics`) validate their arguments and then call these kernels;
:meth:`Problem.evaluate`, :mod:`cpm3prc.sweep` and :mod:`cpm3prc.tolerance`
validate their inputs once and call the kernels directly (per-call checks would
cost ~80 % of the time at a swarm of 40 designs).

Everything is SI and broadcasts over leading axes; nothing here loops over designs.
Not public: import the public functions instead.
"""

from __future__ import annotations

import numpy as np

#: Upper limit of t/(2r) for the simplified compliances of Eqs. 18-19 (Eq. 20).
VALIDITY_LIMIT = 0.2
#: Coefficient (2 + pi)/pi of the simplified Paros-Weisbord compliances (Eqs. 18-19).
PW = (2.0 + np.pi) / np.pi
_UM = 1e6  # m -> um (Eq. 45 takes e_i in um)
_MM2 = 1.0 / 1e-3**2  # m^2 -> mm^2 (Eq. 45 takes eps1 in mm^2)
#: Factors of m0..m4 in the effective mass of Eq. 38 (for A_p = 2).
MASS_COEFFICIENTS = (4.0, 4.0, 8.0 / 3.0, 1.0, 40.0 / 3.0)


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


def part_masses(rho, a, l1, l2, l3, w, leg_depth, platform_ratio):
    """m0..m4 [kg] of :func:`cpm3prc.dynamics.part_masses_from_dimensions` (the solids of Fig. 6)."""
    bar = rho * w * w
    return (
        rho * (platform_ratio * w) ** 3,
        bar * l3,
        bar * l1,
        bar * l2,
        rho * a * w * leg_depth,
    )


def mass_sum(parts):
    """Eq. 38: 4 m0 + 4 m1 + (8/3) m2 + m3 + (40/3) m4 [kg] (written out, so numba compiles it too)."""
    c = MASS_COEFFICIENTS
    return c[0] * parts[0] + c[1] * parts[1] + c[2] * parts[2] + c[3] * parts[3] + c[4] * parts[4]


def effective_mass(rho, a, l1, l2, l3, w, leg_depth, platform_ratio):
    """Eq. 38 with the part masses of :func:`part_masses` [kg]."""
    return mass_sum(part_masses(rho, a, l1, l2, l3, w, leg_depth, platform_ratio))


def frequency(K, M):
    """Eq. 44, sqrt(K/M)/(2 pi) [Hz]."""
    return np.sqrt(K / M) / (2.0 * np.pi)


def arm_error_um(L, d):
    """L (1 - cos(d/L)) [um], the form used by Eq. 45 (L, d in m)."""
    return _UM * L * (1.0 - np.cos(d / L))


def one_minus_cos_asin(u):
    """1 - cos(asin(u)) = u^2 / (1 + sqrt(1 - u^2)), without cancellation [-] (Eqs. 9-14)."""
    return u**2 / (1.0 + np.sqrt(1.0 - u**2))


def eps1(t, r):
    """Eq. 18 [m^2], as :func:`cpm3prc.flexure.eps1`."""
    return t**2 / 9.0 * (2.0 - PW * np.sqrt(t / r))


def f_beta(b):
    """Smith's compliance factor f(beta) of Eq. 23 [-]."""
    s = 2.0 * b + b**2
    return (
        (3.0 + 4.0 * b + 2.0 * b**2) / ((1.0 + b) * s)
        + 6.0 * (1.0 + b) / s**1.5 * np.arctan(np.sqrt((2.0 + b) / b))
    ) / s


def stress_per_rad(E, t, r):
    """E (1+beta)^(9/20) / (beta^2 f(beta)) of Eq. 22 [Pa/rad], beta = t/(2r)."""
    b = t / (2.0 * r)
    return E * (1.0 + b) ** 0.45 / (b**2 * f_beta(b))


def alpha_max(E, sigma_y, t, r, n_a):
    """Allowable hinge rotation of Eqs. 21-22 [rad], as :func:`cpm3prc.flexure.alpha_max`."""
    return sigma_y / n_a / stress_per_rad(E, t, r)


# --- the model outputs of one Problem, from field columns -----------------------------------

#: Names of the outputs :func:`outputs` can compute, with their units.
OUTPUT_UNITS: dict[str, str] = {
    "K_eq39": "N/m",
    "K_eq33": "N/m",
    "f_mech": "Hz",
    "mass": "kg",
    "e1": "m",
    "e2": "m",
    "e3": "m",
    "eps1": "m^2",
    "eps2": "1",
    "alpha_allow": "rad",
    "alpha_need": "rad",
    "stress_ratio": "1",
    "stress_margin": "1",
    "sigma_need": "Pa",
    "objective": "1",
}


def outputs(problem, c, names, x_mm=None) -> dict[str, np.ndarray]:
    """Compute the outputs ``names`` of designs with field columns ``c`` under ``problem``.

    ``c`` maps every :class:`~cpm3prc.params.CPMParameters` field to an array or
    scalar in SI (broadcastable; the caller has validated them).  ``problem`` is a
    :class:`~cpm3prc.problem.Problem` (its eta, f_ctrl, bounds, l2_rule ...).
    ``x_mm`` (..., 5) are the design variables [mm] for the ``bounds`` constraint;
    if omitted they are ``c[a, l1, t, r, w] / 1 mm``.  Constraint columns are
    named ``"g_<constraint>"``; ``"g"`` gives all of them stacked on the last axis.
    Each result has the broadcast shape of the inputs (except scalars that stay scalar).
    """
    memo: dict[str, np.ndarray] = {}
    ap, a, l1, t, r, w, E = c["amplification"], c["a"], c["l1"], c["t"], c["r"], c["w"], c["E"]
    l = c["l"]

    def get(name):
        if name in memo:
            return memo[name]
        try:
            formula = formulas[name]
        except KeyError:
            raise KeyError(name) from None
        memo[name] = val = formula()
        return val

    def l2():
        return l1 / ap if problem.l2_rule == "lever" else c["l2"]

    def exact_arm(L):  # exact Eqs. 12-14 at the full output stroke, as parasitic.arm_error
        return L * one_minus_cos_asin(get("d_out") / L)

    def objective():
        d = get("d_out")
        return (
            arm_error_um(l, d) ** 2
            + arm_error_um(l1, d) ** 2
            + arm_error_um(a, d) ** 2
            + (get("eps1") * _MM2) ** 2
            + get("eps2") ** 2
        )

    def g_all():
        from .problem import CONSTRAINTS  # problem.py imports this module

        return np.stack(np.broadcast_arrays(*(get(f"g_{n}") for n in CONSTRAINTS)), axis=-1)

    def g_bounds():
        X = x_mm
        if X is None:
            X = np.stack(np.broadcast_arrays(a, l1, t, r, w), axis=-1) / 1e-3
        lo, hi = problem.bounds_mm
        return np.max(np.maximum(lo - X, X - hi) / (hi - lo), axis=-1)

    # One entry per output: a dict lookup, not a chain of comparisons (this runs per PSO step).
    formulas = {
        "k": lambda: k_rot(E, w, t, r),
        "K_eq39": lambda: stiffness_eq39(get("k"), l, l2(), a, ap),
        "K_eq33": lambda: stiffness_eq33(get("k"), l, l1, a, ap),
        "mass": lambda: effective_mass(c["rho"], a, l1, l2(), c["l3"], w, c["leg_depth"], c["platform_ratio"]),
        "f_mech": lambda: frequency(get("K_eq39"), get("mass")),
        "e1": lambda: exact_arm(l),
        "e2": lambda: exact_arm(l1),
        "e3": lambda: exact_arm(a),
        "d_out": lambda: ap * c["stroke"],
        "eps1": lambda: eps1(t, r),
        "eps2": lambda: 12.0 / w**2 * get("eps1"),
        "alpha_allow": lambda: alpha_max(E, c["sigma_y"], t, r, problem.n_a),
        "d_eq24": lambda: c["stroke"] if problem.eq24_displacement == "stroke" else ap * c["stroke"],
        "L_min": lambda: get("d_eq24") / get("alpha_allow"),
        "L_short": lambda: np.minimum(np.minimum(l, l1), a),
        "alpha_need": lambda: get("d_eq24") / get("L_short"),
        "stress_ratio": lambda: get("L_short") / get("L_min"),
        "stress_margin": lambda: get("stress_ratio") - 1.0,
        "sigma_need": lambda: stress_per_rad(E, t, r) * get("alpha_need"),
        "objective": objective,
        "g": g_all,
        "g_stiffness": lambda: get("K_eq33") / (problem.eta * problem.k_pzt) - 1.0,
        "g_freq_low": lambda: 1.0 - problem.eta * get("f_mech") / (2.0 * problem.f_ctrl),
        "g_freq_high": lambda: problem.eta * get("f_mech") / (problem.f_max / 15.0) - 1.0,
        "g_l1_equals_a": lambda: np.abs(l1 - a) / a,
        "g_elastic": lambda: get("L_min") / get("L_short") - 1.0,
        "g_validity": lambda: t / (2.0 * r) / VALIDITY_LIMIT - 1.0,
        "g_bounds": g_bounds,
    }

    result = {n: get(n) for n in names}
    memo.clear()  # get/formulas form a reference cycle: free the temporaries now, not at the next GC
    return result

