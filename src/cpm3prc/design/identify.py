"""Identification of the mass-model constants from the paper's published results.

The paper gives no masses (they are in its ref. [23]).  :mod:`cpm3prc.dynamics`
computes each mass from a part geometry; three numbers of that geometry are not
in the paper and are identified here, each from one published result:

==========================  ================================================  ==========================
constant                    published number that fixes it                    how
==========================  ================================================  ==========================
``leg_depth`` (both)        Table 2 is the optimum of the Section 7 problem   the derivative of the cost
                                                                              along the active set
                                                                              {l1 = a, t/2r = 0.2,
                                                                              eta f = 2 f_ctrl} vanishes
                                                                              in a at a = 120 mm
``platform_ratio`` Table 2  the lower frequency bound is active at Table 2    eta f_mech = 2 f_ctrl = 36 Hz
``platform_ratio`` Table 1  f_mech = 12.6 Hz for Table 1 (Eq. 44)             Eq. 44 solved for m0
==========================  ================================================  ==========================

Table 2 is taken on the active set, r = 2.5 t = 2.975 mm (printed: 2.97, a
rounding: 1.19/(2 x 2.97) = 0.2003 would violate Eq. 20).

:func:`identify_mass_model` reruns the identification; the presets store its
result and a test checks that they agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .. import dynamics
from ..errors import ConvergenceError
from ..params import CPMParameters
from ..paper import TABLE2_OPTIMUM
from .problem import Problem, as_problem

__all__ = ["MassModelIdentification", "identify_mass_model", "TABLE1_FREQUENCY", "table2_on_active_set"]

#: Eq. 44: the paper's analytic natural frequency of Table 1 [Hz].
TABLE1_FREQUENCY = 12.6


@dataclass(frozen=True)
class MassModelIdentification:
    """Identified constants and the numbers behind them (SI)."""

    leg_depth: float  #: [m], shared by both designs
    platform_ratio_table1: float  #: [-]
    platform_ratio_table2: float  #: [-]
    mass_table1: float  #: effective mass M of Table 1 [kg]
    mass_table2: float  #: effective mass M of Table 2 [kg]
    frequency_table2: float  #: f_mech at Table 2 [Hz] (= 2 f_ctrl / eta)


def table2_on_active_set() -> np.ndarray:
    """Table 2 with r = 2.5 t (t/2r = 0.2 exactly) [mm]: [a, l1, t, r, w]."""
    t = TABLE2_OPTIMUM["t"]
    return np.array([TABLE2_OPTIMUM["a"], TABLE2_OPTIMUM["l1"], t, t / (2 * 0.2), TABLE2_OPTIMUM["w"]])


def _platform_ratio(design: CPMParameters, mass: float) -> float:
    """platform_ratio making the effective mass of ``design`` equal ``mass`` [kg]."""
    others = dynamics.part_masses(design.replace(platform_ratio=1e-12))._replace(m0=0.0)
    m0 = (mass - float(dynamics.effective_mass(others))) / dynamics.MASS_COEFFICIENTS[0]
    if not m0 > 0:
        raise ConvergenceError(
            f"no positive platform mass fits M = {mass:.6g} kg: the other parts already weigh "
            f"{float(dynamics.effective_mass(others)):.6g} kg (effective)"
        )
    return float((m0 / design.rho) ** (1.0 / 3.0) / design.w)


def _mass_for_frequency(design: CPMParameters, f: float) -> float:
    """Effective mass [kg] giving natural frequency f [Hz] with K of Eq. 39."""
    K = dynamics.stiffness_matrix(design)[0, 0]
    return float(K / (2.0 * np.pi * f) ** 2)


def _cost_on_active_set(problem: Problem, a: float, w: float, f_target: float) -> float:
    """Eq. 45 at l1 = a, r = 2.5 t, with t solving f_mech = f_target (all mm, Hz)."""

    def gap(t):
        return problem.frequency(np.array([[a, a, t, 2.5 * t, w]]))[0] - f_target

    t = brentq(gap, 0.05, 5.0, xtol=1e-13)
    return float(problem.evaluate(np.array([[a, a, t, 2.5 * t, w]]))[0][0])


def identify_mass_model(problem: Problem | None = None, table1: CPMParameters | None = None) -> MassModelIdentification:
    """Identify ``leg_depth`` and the two ``platform_ratio`` values (see module docstring).

    Parameters
    ----------
    problem : Problem | None
        the Section 7 problem (default :class:`Problem` () with base TABLE2).
    table1 : CPMParameters | None
        the Table 1 design (default :data:`cpm3prc.TABLE1`); its mass constants are ignored.
    """
    from ..presets import TABLE1

    problem = as_problem(problem)
    table1 = TABLE1 if table1 is None else table1
    x2 = table2_on_active_set()
    f2 = 2.0 * problem.f_ctrl / problem.eta  # the active lower frequency bound
    design2 = problem.design(x2)
    mass2 = _mass_for_frequency(design2, f2)
    a, w = x2[0], x2[4]
    da = 1e-3  # [mm] central-difference step along the active set

    def with_leg(depth: float) -> Problem:
        d = design2.replace(leg_depth=depth, platform_ratio=1.0)
        return problem.replace(base=problem.base.replace(leg_depth=depth, platform_ratio=_platform_ratio(d, mass2)))

    def slope(depth: float) -> float:
        p = with_leg(depth)
        return (_cost_on_active_set(p, a + da, w, f2) - _cost_on_active_set(p, a - da, w, f2)) / (2 * da)

    # Largest leg depth that leaves a positive platform mass.
    legs_only = dynamics.part_masses(design2.replace(leg_depth=1.0, platform_ratio=1e-12))
    spare = mass2 - float(dynamics.effective_mass(legs_only._replace(m0=0.0, m4=0.0)))
    depth_max = spare / (dynamics.MASS_COEFFICIENTS[4] * float(legs_only.m4)) * (1 - 1e-9)
    lo, hi = 1e-6, depth_max
    if slope(lo) * slope(hi) > 0:
        raise ConvergenceError(
            "no leg depth makes Table 2 stationary in a "
            f"(cost slopes {slope(lo):.3g} and {slope(hi):.3g} per mm at both ends)"
        )
    depth = float(brentq(slope, lo, hi, xtol=1e-13))
    ratio2 = with_leg(depth).base.platform_ratio
    t1 = table1.replace(leg_depth=depth, platform_ratio=1.0)
    mass1 = _mass_for_frequency(t1, TABLE1_FREQUENCY)
    ratio1 = _platform_ratio(t1, mass1)
    return MassModelIdentification(
        leg_depth=depth,
        platform_ratio_table1=ratio1,
        platform_ratio_table2=ratio2,
        mass_table1=mass1,
        mass_table2=mass2,
        frequency_table2=f2,
    )
