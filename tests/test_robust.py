"""Robust design under machining tolerances (cpm3prc.design.robust): SORA with the PMA inverse MPP,
Bonferroni's allotment, the library's Monte Carlo as the judge.  On the geometric model (fast)."""

import json

import numpy as np
import pytest
from scipy.special import ndtr, ndtri

from cpm3prc.design import robust as RB
from cpm3prc.design import tolerance as T
from cpm3prc.design.optimize import solve_slsqp
from cpm3prc.design.problem import Problem
from cpm3prc.errors import CPMValueError, ParameterError, ReliabilityInfeasible

#: The paper's machining tolerance (Section 7), on the three hinge dimensions [m].
EDM = {k: T.plus_minus(0.01e-3) for k in ("t", "r", "w")}


@pytest.fixture(scope="module")
def problem():
    return Problem(model="geometric")


@pytest.fixture(scope="module")
def optimum(problem):
    """The deterministic optimum (SLSQP from one start near it: the 20-start default takes ~10 s)."""
    return solve_slsqp(problem, starts=np.array([[133.0, 133.0, 0.9, 2.3, 10.0]]))


@pytest.fixture(scope="module")
def robust_edm(problem, optimum):
    """t, r, w +- 0.01 mm uniform, R = 0.95, a Monte Carlo check of 1e5 samples (~5 s)."""
    return RB.robust(problem, EDM, 0.95, x0=optimum, samples=100_000, seed=0)


def test_robust_design_meets_the_target_in_the_monte_carlo(problem, robust_edm):
    res = robust_edm
    assert res.check.samples == 100_000
    assert res.met and res.check.p_any <= 0.05
    assert res.result.feasible and res.result.method == "robust" and res.converged
    # judged again by the library's Monte Carlo with other samples (seed 1): still within the target
    again = T.study(res.design, EDM, samples=100_000, seed=1, problem=problem)
    assert again.n_invalid == 0
    assert again.p_any_violation <= 0.05
    assert again.p_any_violation == pytest.approx(res.check.p_any, abs=0.005)  # ~6.5 standard errors of the difference of two 1e5-sample estimates at p ~ 0.03


def test_deterministic_optimum_fails_the_target(problem, optimum):
    """The optimum sits on its active constraints (freq_low, validity): the tolerances break one of
    them most of the time (the issue measured 100 % with the network model)."""
    st = T.study(optimum.design, EDM, samples=100_000, seed=0, problem=problem)
    assert st.p_any_violation > 0.5
    assert st.p_violation["freq_low"] > 0.4 and st.p_violation["validity"] > 0.4


def test_allotment_is_bonferroni_over_the_constraints_that_can_fail(robust_edm):
    res = robust_edm
    assert set(res.beta) == {n for n, k in res.kind.items() if k == "allotted"}
    assert {"freq_low", "validity"} <= set(res.beta)  # the active constraints that depend on t, r, w
    assert res.kind["hole_wall"] == "deterministic"  # a fit rule that t, r, w do not move
    assert sum(res.risk.values()) <= 1 - res.reliability
    for n, b in res.beta.items():
        assert b == pytest.approx(-ndtri(res.risk[n]), rel=1e-12)
        assert res.performance[n] <= RB.PM_TOL  # every allotted constraint holds at its inverse MPP
        assert res.check.p_violation[n] <= res.risk[n] * 1.5  # FORM's estimate: the MC agrees roughly
    # the shifts s = x - x_MPP move only the toleranced variables, each within its band
    for s in res.shifts.values():
        assert s[0] == 0.0 and s[1] == 0.0
        assert max(abs(v) for v in s[2:]) <= 0.01 + 1e-12
    assert res.cost_increase > 0  # robustness costs something
    assert res.cost_increase == pytest.approx(res.result.cost - res.deterministic.cost)


def test_round_trip_and_views(robust_edm):
    res = robust_edm
    back = RB.RobustResult.from_dict(json.loads(json.dumps(res.to_dict())))
    assert back.x == res.x and back.check == res.check and back.beta == res.beta and back.shifts == res.shifts
    assert back.tolerances == res.tolerances and back.deterministic.x == res.deterministic.x
    df = res.to_pandas()
    assert list(df.index) == list(res.result.problem.inequalities)
    assert df.loc["freq_low", "kind"] == "allotted" and df.loc["freq_low", "p_mc"] == res.check.p_violation["freq_low"]
    assert "RobustResult" in repr(res) and "met" in repr(res)
    assert "<table>" in res._repr_html_()


def test_inverse_mpp_of_known_constraints():
    """The AMV search against closed forms: a linear g of a normal variable (its MPP is exact,
    g(beta) = g(0) + beta sigma / scale) and g = t + r [mm] of two equal uniforms (by symmetry the
    MPP is u = (beta, beta) / sqrt 2, so g = 2 h (2 Phi(beta / sqrt 2) - 1))."""

    class Stand:  # only what robust's search reads: evaluate and inequalities
        inequalities = ("lin", "sum")

        def evaluate(self, X):
            X = np.asarray(X)
            return np.zeros(X.shape[:-1]), np.stack([(X[..., 2] - 1.0) / 0.5, X[..., 2] + X[..., 3] - 3.0], -1)

    space = RB._Space({"t": T.Normal(0.02e-3)})
    x = np.array([100.0, 100.0, 1.0, 2.0, 10.0])
    _, g = RB._inverse_mpp(Stand(), space, x, [0], [3.0])
    assert g[0] == pytest.approx(3.0 * 0.02 / 0.5, rel=1e-9)
    space = RB._Space({"t": T.Uniform(0.01e-3), "r": T.Uniform(0.01e-3)})
    u, g = RB._inverse_mpp(Stand(), space, x, [1], [2.0])
    assert u[0] == pytest.approx([2.0 / np.sqrt(2)] * 2, rel=1e-6)
    assert g[0] == pytest.approx(2 * 0.01 * (2 * ndtr(2.0 / np.sqrt(2)) - 1), rel=1e-9)


def test_unreachable_target_raises_with_the_reason(problem, optimum):
    """t with sigma 0.1 mm at R = 1 - 1e-9: t/(2r) <= 0.2 and the frequency cannot both hold 6 sigma
    away within the bounds."""
    with pytest.raises(ReliabilityInfeasible) as info:
        RB.robust(problem, {"t": T.Normal(0.1e-3)}, 1 - 1e-9, x0=optimum, samples=1000, restarts=1)
    exc = info.value
    assert isinstance(exc, CPMValueError)
    assert exc.constraint in problem.inequalities and exc.constraint in str(exc)
    assert exc.beta_reached < exc.beta_target
    assert f"{exc.beta_target:.3g}" in str(exc)


def test_a_reachable_wide_tolerance_is_met(problem, optimum):
    """r +- 1.5 mm: a constraint (notch_fit) that is -1 wherever it holds gives FORM no gradient; the
    search's axis and diagonal starts find its MPP, and the Monte Carlo agrees (20000 samples)."""
    res = RB.robust(problem, {"r": T.plus_minus(1.5e-3)}, 0.95, x0=optimum, samples=20_000, restarts=1)
    assert res.met and res.check.p_any <= 0.05
    assert res.result.x[3] > optimum.x[3] + 1.0  # r moved well away from the deterministic optimum's


@pytest.mark.parametrize("reliability", [0.0, 1.0, -0.1, 1.5, float("nan"), True, "0.95"])
def test_reliability_outside_the_open_interval_is_refused(problem, optimum, reliability):
    with pytest.raises(ParameterError, match="reliability"):
        RB.robust(problem, EDM, reliability, x0=optimum, samples=10)


@pytest.mark.parametrize("tolerances, match", [
    ({}, "non-empty"),
    (None, "non-empty"),
    ({"t": T.Uniform(0.0)}, "no spread"),
    ({"E": T.Normal(1e9)}, "not a design variable"),
    ({"t": 0.01e-3}, "Uniform or tolerance.Normal"),
])
def test_bad_tolerances_are_refused(problem, optimum, tolerances, match):
    with pytest.raises(ParameterError, match=match):
        RB.robust(problem, tolerances, 0.95, x0=optimum, samples=10)


def test_negative_spread_is_refused_by_the_tolerance_classes():
    with pytest.raises(ParameterError, match="spread"):
        T.plus_minus(-0.01e-3)
    with pytest.raises(ParameterError, match="spread"):
        T.Normal(-1e-6)


def test_bad_samples_and_start_are_refused(problem, optimum):
    with pytest.raises(ParameterError, match="samples"):
        RB.robust(problem, EDM, 0.95, x0=optimum, samples=0)
    with pytest.raises(ParameterError, match="x0"):
        RB.robust(problem, EDM, 0.95, x0=[1.0, 2.0], samples=10)


def test_start_from_a_design_or_an_equal_problem(problem, optimum):
    """x0 as a design (5,) [mm] is polished by SLSQP first; a result of an equal Problem object is taken
    as is; a result of another problem is refused."""
    res = RB.robust(problem, {"t": T.plus_minus(0.01e-3)}, 0.95, x0=np.array(optimum.x) * 1.01, samples=5000)
    assert res.deterministic.cost == pytest.approx(optimum.cost, rel=1e-6) and res.met
    same = RB.robust(Problem(model="geometric"), {"t": T.plus_minus(0.01e-3)}, 0.95, x0=optimum, samples=5000)
    assert same.deterministic is optimum and same.x == pytest.approx(res.x, rel=1e-6)
    with pytest.raises(ParameterError, match="another problem"):
        RB.robust(Problem(model="paper"), EDM, 0.95, x0=optimum, samples=10)


def test_docs_table_row_matches_the_computed_design(robust_edm):
    """docs/robust.md's geometric row (t, r, w, R = 0.95) against this run: dimensions and cost to a
    relative 1e-4 (SLSQP's end point), P(any) to 0.5 % absolute (~9 standard errors of one 1e5-sample estimate at p ~ 0.03)."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "robust.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| geometric | t, r, w | 0.95 | robust |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    a, t, r, w = (float(c) for c in cells[4:8])
    assert (a, t, r, w) == pytest.approx((robust_edm.x[0], *robust_edm.x[2:]), rel=1e-4)
    assert float(cells[8].split()[0]) == pytest.approx(robust_edm.result.cost, rel=1e-4)
    assert float(cells[9].split()[0]) / 100 == pytest.approx(robust_edm.check.p_any, abs=0.005)
