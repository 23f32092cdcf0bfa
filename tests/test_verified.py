"""The FE-verified loop's logic (cpm3prc.design.verified), with stand-in truths of known answer.

The 3D FE itself is too slow for these tests; a stand-in truth is another problem's model
(:func:`problem_truth`).  A truth that differs from the fast model by constant factors has a
constant correction, so output space mapping is first-order consistent there: the loop must
reach the stand-in's own optimum.  A truth that differs by a correction varying with the design
(the network against the geometric model, 17 % apart in f1) must still end FE-feasible with the
margin.
"""

import json

import numpy as np
import pytest

from cpm3prc.design._local import local_solve
from cpm3prc.design.correction import FE_JUDGED, FECorrection, fe_constraints, identify
from cpm3prc.design.designfile import load_design_file
from cpm3prc.design.problem import Problem
from cpm3prc.design.verified import StandIn, problem_truth, verified
from cpm3prc.errors import ParameterError

GEO = Problem(model="geometric")
X_GEO = np.array([133.6, 133.6, 0.917, 2.3, 10.0])  # near the geometric optimum [mm]


def _scaled_truth():
    """The geometric model with E and sigma_y x 0.9 (K x 0.9, alpha_allow unchanged) and rho x 1.05
    (f x sqrt(0.9 / 1.05)): a truth whose correction is constant in the design."""
    b = GEO.base
    return GEO.replace(base=b.replace(E=0.9 * b.E, sigma_y=0.9 * b.sigma_y, rho=1.05 * b.rho))


def test_a_constant_correction_converges_to_the_stand_ins_own_optimum():
    truth = _scaled_truth()
    res = verified(GEO, X_GEO, truth=problem_truth(truth), margin=0.01, g_tol=2e-3)
    assert res.converged and res.n_checks <= 3
    # the stand-in's own optimum, with the same margin the candidates are designed to (m + g_tol)
    own = local_solve(truth.replace(fe_correction=FECorrection(margin=0.012)), X_GEO)
    f_own = float(truth.evaluate(own)[0])
    f_loop = float(truth.evaluate(np.array(res.result.x))[0])
    assert f_loop == pytest.approx(f_own, rel=1e-8)  # measured 2e-12
    np.testing.assert_allclose(res.result.x[2:], own[2:], atol=5e-3)  # t, r, w [mm]; a lies in the flat valley
    # the identified correction is the known one
    c = res.problem.fe_correction
    assert c.stiffness == pytest.approx(0.9, rel=1e-9)
    assert c.frequency == pytest.approx(np.sqrt(0.9 / 1.05), rel=1e-9)
    assert c.elastic == pytest.approx(0.0, abs=1e-9)


def test_the_returned_design_meets_every_constraint_of_the_truth_with_the_margin():
    truth = _scaled_truth()
    res = verified(GEO, X_GEO, truth=problem_truth(truth), margin=0.02)
    g_truth = dict(zip(truth.inequalities, truth.evaluate(np.array(res.result.x))[1]))
    assert all(g_truth[n] <= -0.02 for n in FE_JUDGED)
    assert res.result.feasible  # judged by the corrected problem it was designed with, at the margin
    assert res.checks[-1].meets and res.checks[-1].x == res.result.x


def test_a_varying_correction_still_ends_feasible_with_the_margin():
    net = Problem(model="network")
    res = verified(GEO, X_GEO, truth=problem_truth(net, "network"), margin=0.01, max_checks=6)
    assert res.converged, res.to_pandas()
    g_net = dict(zip(net.inequalities, net.evaluate(np.array(res.result.x))[1]))
    assert max(g_net[n] for n in FE_JUDGED) <= -0.01
    # the geometric model alone puts its optimum 17 % too low in f1 by the network: the first check fails
    assert not res.checks[0].meets and res.checks[0].g_fe["freq_low"] > 0.1


def test_an_unreachable_frequency_stops_at_the_budget_with_the_best_checked_design():
    hard = GEO.replace(f_ctrl=60.0)  # 2 f_ctrl / eta = 141 Hz: no design in the bounds reaches it
    res = verified(hard, X_GEO, truth=problem_truth(_scaled_truth().replace(f_ctrl=60.0)), max_checks=3)
    assert res.stop_reason == "budget" and res.n_checks == 3 and not res.result.feasible
    worst = [c.worst for c in res.checks]
    assert res.result.x == res.checks[int(np.argmin(worst))].x  # the least violated by the truth


def test_every_check_is_evidence_in_the_design_file(tmp_path):
    saved = []
    res = verified(GEO, X_GEO, truth=problem_truth(_scaled_truth()),
                   on_check=lambda check, partial: (partial.save(tmp_path / "p.json"), saved.append(check.index)))
    assert saved == list(range(res.n_checks))
    res.save(tmp_path / "v.json")
    f = load_design_file(tmp_path / "v.json")
    assert f.problem.fe_correction == res.problem.fe_correction
    assert [c.x for c in f.fe_checks] == [c.x for c in res.checks]
    assert f.run().method == "fe-verified" and f.run().x == res.result.x
    assert f.evidence["fe_verification"]["stop_reason"] == "converged"
    assert len(res.to_pandas()) == len(res.checks)
    assert "FE check" in repr(res) and "<table>" in res._repr_html_()
    # a partial file written after the first check already holds it
    assert len(load_design_file(tmp_path / "p.json").fe_checks) == res.n_checks


def test_damaged_evidence_is_refused(tmp_path):
    res = verified(GEO, X_GEO, truth=problem_truth(_scaled_truth()), max_checks=2)
    res.save(tmp_path / "v.json")
    data = json.loads((tmp_path / "v.json").read_text())
    del data["evidence"]["fe_verification"]["checks"][0]["g_fe"]
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(ParameterError, match="FE evidence"):
        load_design_file(tmp_path / "bad.json")


def test_ctrl_c_returns_the_finished_checks():
    calls = []
    inner = problem_truth(_scaled_truth())

    def truth(design, level):
        calls.append(level)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return inner(design, level)

    res = verified(GEO, X_GEO, truth=truth, max_checks=5)
    assert res.stop_reason == "interrupted" and res.n_checks == 1
    with pytest.raises(KeyboardInterrupt):  # before any finished check there is nothing to return
        verified(GEO, X_GEO, truth=lambda d, lev: (_ for _ in ()).throw(KeyboardInterrupt()))


def test_the_correction_maps_the_model_onto_the_truth_at_its_anchor():
    truth = problem_truth(Problem(model="network"))
    x = np.array([106.8, 106.8, 0.938, 2.345, 10.0])
    fe = truth(GEO.design(x), 1)
    c = identify(GEO, x, fe, margin=0.0)
    y = GEO.replace(fe_correction=c).model_outputs(x)
    g = fe_constraints(GEO, fe)
    assert y["K_q"] == pytest.approx(float(fe.actuation_stiffness[0]), rel=1e-12)
    assert y["f_mech"] == pytest.approx(float(fe.frequencies[0]), rel=1e-12)
    assert y["stroke"] == pytest.approx(fe.workspace_edge, rel=1e-12)
    for n in FE_JUDGED:
        assert y[f"g_{n}"] == pytest.approx(g[n], abs=1e-12)
    # the margin shifts the FE-judged columns only; the geometry's are untouched
    ym = GEO.replace(fe_correction=c.replace(margin=0.05)).model_outputs(x)
    assert all(ym[f"g_{n}"] == pytest.approx(y[f"g_{n}"] + 0.05, abs=1e-12) for n in FE_JUDGED)
    assert ym["g_validity"] == y["g_validity"] and ym["g_min_wall"] == y["g_min_wall"]


@pytest.mark.parametrize("kw, match", [
    ({"margin": -0.01}, "margin"), ({"margin": 0.7}, "margin"), ({"max_checks": 0}, "max_checks"),
    ({"x_tol": 0.0}, "x_tol"), ({"fe_level": 9}, "fe_level"), ({"g_tol": 0.5}, "g_tol"),
    ({"x0": [1.0, 2.0]}, "x0"), ({"x0": [np.nan] * 5}, "x0"),
])
def test_bad_input_gets_the_librarys_error(kw, match):
    with pytest.raises(ParameterError, match=match):
        verified(GEO, **{"x0": X_GEO, **kw}, truth=problem_truth(GEO))


def test_the_paper_model_has_no_solid_to_check():
    with pytest.raises(ParameterError, match="model with a solid"):
        verified(Problem(), X_GEO, truth=problem_truth(GEO))
    with pytest.raises(ParameterError, match="fe_correction"):
        Problem(fe_correction=FECorrection())


def test_a_stand_in_result_serialises():
    s = StandIn(np.ones(3), np.array([40.0]), np.array([1.0]), 2.0, 1e-4)
    assert json.loads(json.dumps(s.to_dict()))["frequencies_Hz"] == [40.0]


def test_a_correction_varying_with_the_design_converges_to_the_stand_ins_own_optimum():
    """The truth is the geometric model under a known correction that varies with a and t (log-linear,
    exactly what a correction with a gradient represents): with Broyden's secant update the loop ends
    at that truth's own optimum when its cost tolerance is tightened to 1e-4 (measured: cost equal to 4e-16,
    a at its bound 160 mm, 6 checks; at the default 1e-3 it stops 0.35 % above it in 5); zeroth
    order stops at a fixed point of the values only (measured: a = 107.6 mm, cost +24 %)."""
    known = FECorrection(stiffness=0.9, frequency=0.85, stroke=1.0, elastic=0.01, anchor=(120.0, 120.0, 0.92, 2.3, 10.0),
                         gradient=((0.0, 0.0, 0.3, 0.0, 0.0), (0.004, 0.0, 0.2, 0.0, 0.0), (0.0,) * 5, (0.0,) * 5))
    truth = GEO.replace(fe_correction=known)
    own = local_solve(truth.replace(fe_correction=known.replace(margin=0.012)), X_GEO)
    f_own = float(truth.evaluate(own)[0])
    res = verified(GEO, X_GEO, truth=problem_truth(truth), margin=0.01, max_checks=10, f_tol=1e-4, x_tol=1e-3)
    assert res.converged
    x = np.array(res.result.x)
    g = dict(zip(truth.inequalities, truth.evaluate(x)[1]))
    assert max(g[n] for n in FE_JUDGED) <= -0.01
    assert float(truth.evaluate(x)[0]) == pytest.approx(f_own, rel=1e-6)
    zeroth = verified(GEO, X_GEO, truth=problem_truth(truth), margin=0.01, max_checks=8, update="zeroth")
    assert float(truth.evaluate(np.array(zeroth.result.x))[0]) > 1.1 * f_own  # why the secant update is the default


def test_the_robust_optimum_is_fe_verified_too():
    """--tol with --verify: each candidate is the robust design (SORA) of the corrected model; the
    returned design meets the truth's constraints with the margin at the nominal, and the truth's own
    Monte Carlo finds P(any violation) <= 1 - R under the tolerances (measured: 1.4 % at 1e5 samples)."""
    from cpm3prc.design import tolerance as T
    from cpm3prc.design.verified import robust_solver

    truth = _scaled_truth()
    tol = {n: T.plus_minus(0.01e-3) for n in ("t", "r", "w")}
    solve = robust_solver(tol, 0.95, samples=5000)
    res = verified(GEO, X_GEO, truth=problem_truth(truth), solve=solve)
    assert res.converged and solve.last is not None and solve.last.met
    x = np.array(res.result.x)
    g = dict(zip(truth.inequalities, truth.evaluate(x)[1]))
    assert max(g[n] for n in FE_JUDGED) <= -0.01
    mc = T.study(truth.design(x), tol, samples=20_000, seed=1, problem=truth)
    assert mc.p_any_violation <= 0.05
    plain = verified(GEO, X_GEO, truth=problem_truth(truth))  # the deterministic verified design is not robust
    assert T.study(truth.design(np.array(plain.result.x)), tol, samples=20_000, seed=1,
                   problem=truth).p_any_violation > 0.3


def test_with_a_dask_client_the_checks_run_on_the_cluster_and_finer_ones_in_parallel():
    """client=: each FE check is a task of the cluster, and with finer=True the next level's check of
    each candidate runs beside it; the same design comes back as without a client."""
    import distributed
    truth = problem_truth(_scaled_truth())
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        res = verified(GEO, X_GEO, truth=truth, client=client, finer=True)
    alone = verified(GEO, X_GEO, truth=truth)
    assert res.result.x == alone.result.x and res.n_checks == alone.n_checks
    finer = [c for c in res.checks if c.role == "finer"]
    assert len(finer) == res.n_checks and all(c.level == 2 for c in finer)
    assert [c.x for c in finer] == [c.x for c in res.checks if c.role == "candidate"]
    serial = verified(GEO, X_GEO, truth=truth, finer=True)  # without a client: the returned design only
    assert [(c.role, c.level, c.x) for c in serial.checks if c.role == "finer"] == [("finer", 2, serial.result.x)]


def test_a_design_files_default_run_is_the_verified_one_even_when_its_start_is_cheaper(tmp_path):
    """A robust-and-verified file starts from a cheaper feasible design: the default run is still the
    one the file was made for (designfile.PREFERRED_METHODS)."""
    from cpm3prc.design import tolerance as T
    from cpm3prc.design.verified import robust_solver

    truth = _scaled_truth()
    plain = verified(GEO, X_GEO, truth=problem_truth(truth))
    res = verified(GEO, np.array(plain.result.x), truth=problem_truth(truth),
                   solve=robust_solver({"t": T.plus_minus(0.01e-3)}, 0.95, samples=2000))
    res.save(tmp_path / "vr.json")
    f = load_design_file(tmp_path / "vr.json")
    assert [r.method for r in f.runs] == ["start", "fe-verified"]
    assert f.runs[0].feasible and f.runs[0].cost < f.runs[1].cost  # the cheaper start, feasible by the file
    assert f.run().method == "fe-verified" and f.run(0).method == "start"


@pytest.mark.tier2
def test_the_loop_on_the_real_3d_fe_at_the_coarse_level():
    """The network verified by the 3D FE itself at level 0 (about a minute a check): the loop converges,
    its last check meets the margin, each check's evidence is its FE result's, and the second check
    reuses the first one's mesh or factorisation (fem.reuse.StageReuse)."""
    from cpm3prc.fem.stage3d import Stage3DResult

    net = Problem(model="network")
    res = verified(net, [106.788, 106.788, 0.9378, 2.3446, 10.0], fe_level=0, margin=0.01, max_checks=4)
    assert res.converged and res.checks[-1].meets
    for c in res.checks:
        fe = Stage3DResult.from_dict(c.fe)
        assert fe_constraints(net, fe) == pytest.approx(c.g_fe, rel=1e-12)
        assert c.source == "fe3d" and c.level == 0
    if res.n_checks > 1:
        assert res.checks[1].fe["mesh"]["reuse"] != "fresh" or res.checks[1].fe["mesh"]["symbolic_factorisation_reused"]
