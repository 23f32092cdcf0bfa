r"""Fused, unchecked kernels behind :meth:`Problem.evaluate`, :mod:`cpm3prc.design.sweep`,
:mod:`cpm3prc.design.tolerance` and the compiled path :mod:`cpm3prc.design._fast`.

Each formula of the paper is written **once**, here, without checks.  The public
formula functions (:mod:`cpm3prc.flexure`, :mod:`cpm3prc.statics`,
:mod:`cpm3prc.dynamics`) validate their arguments and then call these kernels;
:meth:`Problem.evaluate`, :mod:`cpm3prc.design.sweep` and :mod:`cpm3prc.design.tolerance`
validate their inputs once and call the kernels directly (per-call checks would
cost ~80 % of the time at a swarm of 40 designs).

Everything is SI and broadcasts over leading axes; nothing here loops over designs.
The functions are plain arithmetic on scalars or arrays, so that numba can compile
the very same code (:mod:`cpm3prc.design._fast`): numpy calls them with columns of designs,
the compiled path with one design's scalars.  This module imports nothing of the
package (tests/test_layers.py checks it).  Not public: import the public functions instead.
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


def notch_integrals(t, r):
    """(I1 [-], I3 [m^-2], J1 [m^2], J3 [-]): the closed-form profile integrals of a right-circular
    notch of thinnest thickness t [m] and radius r [m], as :func:`cpm3prc.compliance.hinges.notch_integrals`."""
    A = t + 2.0 * r
    B = 2.0 * r
    D = t * (t + 4.0 * r)  # A^2 - B^2, written without cancellation
    L0 = np.pi
    Lm1 = 4.0 / np.sqrt(D) * np.arctan(np.sqrt((t + 4.0 * r) / t))
    Lm2 = (2.0 * B / A + A * Lm1) / D  # recurrence with n = 1
    Lm3 = (2.0 * B / A**2 - Lm1 + 3.0 * A * Lm2) / (2.0 * D)  # n = 2
    I1 = 0.5 * (A * Lm1 - L0)
    I3 = 0.5 * (A * Lm3 - Lm2)
    J1 = r**3 / B**3 * ((A**2 - 0.5 * B**2) * np.pi + 2.0 * A * B - A * D * Lm1)
    J3 = r**3 / B**3 * (L0 - 3.0 * A * Lm1 + (3.0 * A**2 - B**2) * Lm2 - A * D * Lm3)
    return I1, I3, J1, J3


def k_exact(E, w, t, r):
    """The exact (Euler-Bernoulli) working-axis stiffness E w / (12 I3) of a notch hinge [N m/rad]
    (E [Pa]; w, t, r [m]): 1 / C_thx-Mx of :func:`cpm3prc.compliance.hinges.compliance`."""
    return E * w / (12.0 * notch_integrals(t, r)[1])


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


def mass_coefficients(ap):
    """Factors of m0..m4 in Eq. 38 for a lever ratio A_p [-]: A_p^2, A_p^2, 2 A_p^2 / 3, 1, 10 A_p^2 / 3
    (the paper's 4, 4, 8/3, 1, 40/3 at A_p = 2; docs/theory/dynamics.md)."""
    a2 = ap * ap
    return (a2, a2, 2.0 * a2 / 3.0, 1.0, 10.0 * a2 / 3.0)


def mass_sum(parts, ap=2.0):
    """Eq. 38: sum of c_i m_i with :func:`mass_coefficients` (written out, so numba compiles it too) [kg]."""
    c = mass_coefficients(ap)
    return c[0] * parts[0] + c[1] * parts[1] + c[2] * parts[2] + c[3] * parts[3] + c[4] * parts[4]


def effective_mass(rho, a, l1, l2, l3, w, leg_depth, platform_ratio, ap=2.0):
    """Eq. 38 with the part masses of :func:`part_masses` [kg], for a lever ratio A_p [-]."""
    return mass_sum(part_masses(rho, a, l1, l2, l3, w, leg_depth, platform_ratio), ap)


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
    """Smith's compliance factor f(beta) of Eq. 23 [-] (shared subexpressions computed once)."""
    b2 = b**2
    s = 2.0 * b + b2
    b1 = 1.0 + b
    return (
        (3.0 + 4.0 * b + 2.0 * b2) / (b1 * s)
        + 6.0 * b1 / s**1.5 * np.arctan(np.sqrt((2.0 + b) / b))
    ) / s


def stress_per_rad(E, t, r):
    """E (1+beta)^(9/20) / (beta^2 f(beta)) of Eq. 22 [Pa/rad], beta = t/(2r)."""
    b = t / (2.0 * r)
    return E * (1.0 + b) ** 0.45 / (b**2 * f_beta(b))


def alpha_max(E, sigma_y, t, r, n_a):
    """Allowable hinge rotation of Eqs. 21-22 [rad], as :func:`cpm3prc.flexure.alpha_max`."""
    return sigma_y / n_a / stress_per_rad(E, t, r)


# --- the Section 7 problem, assembled once ---------------------------------------------------
#
# The problem's outputs are assembled here, and only here: Problem.evaluate (numpy, columns of
# designs), the named outputs of sweep/tolerance, and the numba path (one design's scalars)
# all call :func:`assemble`.  A *model* supplies the three model-dependent numbers
# (l2, the hinge stiffness k, the effective mass M); :func:`paper_model` is the paper's.


def l2_rule(l1, ap, l2_fixed, lever):
    """The input arm l2 [m]: l1 / A_p where ``lever`` (the lever keeps the ratio A_p), else
    ``l2_fixed`` (the paper's reading of Table 2: l2 held at Table 1's 24 mm)."""
    return l1 / ap if lever else l2_fixed


def eq24_displacement(stroke, ap, output):
    """The displacement in Eq. 24 [m]: the stroke Q as printed, or the output A_p Q (``output``)."""
    return ap * stroke if output else stroke


def l_min(d, alpha_allow):
    """Eq. 24: shortest arm L_min = d / alpha_max that keeps the hinge elastic [m]."""
    return d / alpha_allow


def shortest_arm(l, l1, a):
    """min(l, l1, a) [m], the arm constraint (4) compares with L_min."""
    return np.minimum(np.minimum(l, l1), a)


def eps2(eps_1, w):
    """Eq. 19 from Eq. 18: eps2 = 12 eps1 / w^2 [-]."""
    return 12.0 / w**2 * eps_1


def objective_terms(l, l1, a, t, r, w, d):
    """The five terms of Eq. 45: e1^2, e2^2, e3^2 [um^2], eps1^2 [mm^4], eps2^2 [-].

    e_i = L_i (1 - cos(d / L_i)) in um at the output stroke d = A_p Q [m] (the small-angle
    form of Eqs. 12-14), eps1 of Eq. 18 in mm^2, eps2 of Eq. 19 (the units that give the
    cost 0.061652 of Fig. 15 at Table 2).
    """
    ep1 = eps1(t, r)
    return (
        arm_error_um(l, d) ** 2,
        arm_error_um(l1, d) ** 2,
        arm_error_um(a, d) ** 2,
        (ep1 * _MM2) ** 2,
        eps2(ep1, w) ** 2,
    )


def objective(l, l1, a, t, r, w, d):
    """Eq. 45: the sum of :func:`objective_terms`, in their order [-]."""
    e1, e2, e3, p1, p2 = objective_terms(l, l1, a, t, r, w, d)
    return e1 + e2 + e3 + p1 + p2


#: Names of the inequality constraints G <= 0, in the order :func:`assemble` returns them (this
#: module imports nothing of the package: the constraints are stated in
#: :data:`cpm3prc.design.problem.CONSTRAINT_TABLE`, whose order a test holds to this one).
INEQUALITIES = ("stiffness", "freq_low", "freq_high", "elastic", "validity")


def actuation_g(Kq, fm, k_pzt, eta, f_ctrl, f_max):
    """The normalised constraints (1) and (2) of Sec. 7 on an actuation stiffness Kq [N/m] and a first
    natural frequency fm [Hz]: (g_stiffness, g_freq_low, g_freq_high), feasible where <= 0, i.e.
    K_q / eta <= K_PZT and 2 f_ctrl <= eta f_mech <= f_max / 15 (every model's, and the 3D FE's)."""
    return Kq / (eta * k_pzt) - 1.0, 1.0 - eta * fm / (2.0 * f_ctrl), eta * fm / (f_max / 15.0) - 1.0


def assemble(a, l1, t, r, w, l, l2, ap, stroke, E, sigma_y, k, M, k_pzt, eta, f_ctrl, f_max, n_a, eq24_output):
    """The Section 7 problem at designs (a, l1, t, r, w) [m] given the model's l2 [m], k [N m/rad], M [kg].

    Returns ``(f, g_stiffness, g_freq_low, g_freq_high, g_elastic, g_validity, K39, K33, f_mech,
    alpha_allow, L_min, L_short)``: the objective of Eq. 45, the five normalised inequalities
    (feasible where <= 0, in the order of :data:`INEQUALITIES`; each is stated in
    :data:`cpm3prc.design.problem.CONSTRAINT_TABLE`) and the intermediates they are made of.
    """
    K39 = stiffness_eq39(k, l, l2, a, ap)
    K33 = stiffness_eq33(k, l, l1, a, ap)
    fm = frequency(K39, M)
    f = objective(l, l1, a, t, r, w, ap * stroke)
    aa = alpha_max(E, sigma_y, t, r, n_a)
    lmin = l_min(eq24_displacement(stroke, ap, eq24_output), aa)
    short = shortest_arm(l, l1, a)
    g_stiffness, g_freq_low, g_freq_high = actuation_g(K33, fm, k_pzt, eta, f_ctrl, f_max)
    return (
        f,
        g_stiffness,
        g_freq_low,
        g_freq_high,
        lmin / short - 1.0,
        t / (2.0 * r) / VALIDITY_LIMIT - 1.0,
        K39, K33, fm, aa, lmin, short,
    )


#: Order of the problem's scalars in the constants vector ``c`` of :func:`paper_outputs`.
CONSTANTS = ("E", "rho", "sigma_y", "l", "l2", "l3", "amplification", "stroke", "leg_depth",
             "platform_ratio", "k_pzt", "lever", "eq24_output", "eta", "f_ctrl", "f_max", "n_a")


def paper_model(a, l1, t, r, w, E, rho, l2_fixed, l3, ap, leg_depth, platform_ratio, lever):
    """The paper's model of Section 7: (l2 [m], k of Eq. 27 [N m/rad], M of Eq. 38 for the lever
    ratio A_p [kg]) with the part masses of Fig. 6 (:func:`part_masses`; leg_depth and
    platform_ratio identified)."""
    l2 = l2_rule(l1, ap, l2_fixed, lever)
    return l2, k_rot(E, w, t, r), effective_mass(rho, a, l1, l2, l3, w, leg_depth, platform_ratio, ap)


def paper_outputs(a, l1, t, r, w, c):
    """:func:`assemble` under :func:`paper_model`, the scalars in ``c`` (order :data:`CONSTANTS`)."""
    E, rho, sy, l, l2f, l3, ap, stroke, hL, n0 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9]
    kpzt, lever, out24, eta, fctrl, fmax, na = c[10], c[11], c[12], c[13], c[14], c[15], c[16]
    l2, k, M = paper_model(a, l1, t, r, w, E, rho, l2f, l3, ap, hL, n0, lever)
    return assemble(a, l1, t, r, w, l, l2, ap, stroke, E, sy, k, M, kpzt, eta, fctrl, fmax, na, out24)


# --- repair and Deb's feasibility rules (the PSO's cost), once -------------------------------


def repair(X, l1_lo, l1_hi):
    """Designs X (n, 5) [mm] with l1 := a clipped to l1's bounds [mm] and a := l1: the
    equality l1 = a (constraint 3) holds exactly.  Returns a new array."""
    Y = X.copy()
    v = np.minimum(np.maximum(X[:, 0], l1_lo), l1_hi)
    Y[:, 0] = v
    Y[:, 1] = v
    return Y


def paper_fitness(U, lo, span, l1_lo, l1_hi, mm, c, offset):
    """The PSO's cost of particles U (n, 5) in the unit cube of the bounds, under :func:`paper_outputs`
    (scalars ``c``): the designs lo + U span [mm] (lo, span (5,) [mm]) repaired (:func:`repair`, l1's
    bounds l1_lo, l1_hi [mm]), in metres (x ``mm``, a millimetre in m), scored by :func:`deb_fitness`
    with ``offset`` [-]."""
    a, l1, t, r, w = repair(lo + U * span, l1_lo, l1_hi).T * mm  # contiguous columns [m]
    out = paper_outputs(a, l1, t, r, w, c)
    G = np.empty((5, U.shape[0]))
    G[0], G[1], G[2], G[3], G[4] = out[1], out[2], out[3], out[4], out[5]
    return deb_fitness(out[0], G.T, offset)


def violation(G):
    """Total violation sum(max(G, 0)) of rows G (n, m) [-]; a NaN anywhere counts as +inf."""
    return np.fmin(np.maximum(G, 0.0).sum(axis=1), np.inf)


def deb_fitness(f, G, offset):
    """Deb's rules as one comparable number per row: a feasible design scores f, an infeasible
    one ``offset + violation`` (any feasible beats any infeasible; the smaller violation wins);
    NaN anywhere (f or G) scores +inf, behind everything."""
    v = violation(G)
    return np.where(v > 0.0, offset + v, np.fmin(f, np.inf))


# --- named outputs (sweep, tolerance) ------------------------------------------------------------

#: Names of the outputs :func:`outputs` can compute, with their units.
OUTPUT_UNITS: dict[str, str] = {
    "K_act": "N/m",  # the actuation stiffness by the problem's own model (Eq. 39, or the network's)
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
    "L_min": "m",
    "stress_ratio": "1",
    "stress_margin": "1",
    "sigma_need": "Pa",
    "objective": "1",
}


def outputs(problem, c, names) -> dict:
    """The outputs ``names`` of designs with field columns ``c`` [SI] under ``problem``.

    ``problem`` is a :class:`~cpm3prc.design.problem.Problem` (duck-typed: this module imports
    nothing above it); the assembly is :meth:`Problem.outputs`, which calls :func:`assemble`.
    Constraint columns are named ``"g_<constraint>"``; ``"g"`` gives them stacked on the last axis.
    """
    return problem.outputs(c, names)
