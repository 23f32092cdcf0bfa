"""The PSO of Section 7 and the problem behind it."""

import json

import numpy as np
import pytest

from cpm3prc import ParameterError
from cpm3prc.cli import main
from cpm3prc.design.optimize import PSOSettings, fitness, optimize, solve_slsqp
from cpm3prc.design.problem import INEQUALITIES, INFEASIBLE_OFFSET, VARIABLES, Problem
from cpm3prc.paper import FIG15_COST, TABLE2_OPTIMUM
from cpm3prc.design.results import OptimizationResult
from cpm3prc.reproduce import COST_RTOL, OPTIMUM_RTOL, OPTIMUM_W_ATOL, protocol_runs

TABLE2_X = np.array([TABLE2_OPTIMUM[n] for n in VARIABLES])


# --- the problem ----------------------------------------------------------------------------


def test_cost_at_table2_matches_fig15():
    """Eq. 45 with e_i in um and t, r, w in mm at Table 2 (the reading's check: 0.06154 with l = 103 mm)."""
    f, g = Problem().evaluate(TABLE2_X[None, :])
    assert f.shape == (1,) and g.shape == (1, len(INEQUALITIES))
    assert f[0] == pytest.approx(0.06154, abs=0.000005)
    assert f[0] == pytest.approx(FIG15_COST, rel=COST_RTOL)


def test_evaluate_is_batched_and_agrees_with_rows(rng):
    problem = Problem()
    lo, hi = problem.bounds_mm
    X = lo + rng.random((50, 5)) * (hi - lo)
    f, g = problem.evaluate(X)
    for i in range(0, 50, 7):
        fi, gi = problem.evaluate(X[i : i + 1])
        assert fi[0] == f[i] and np.array_equal(gi[0], g[i])


def test_cost_is_far_below_the_infeasible_offset(rng):
    """Deb's rules need every feasible cost below INFEASIBLE_OFFSET: sample the whole box."""
    problem = Problem()
    lo, hi = problem.bounds_mm
    f, _ = problem.evaluate(lo + rng.random((200_000, 5)) * (hi - lo))
    assert f.max() < 2.0 < INFEASIBLE_OFFSET


def test_fitness_orders_feasible_before_infeasible():
    problem = Problem()
    feasible = np.array([[120.0, 120.0, 1.19, 2.975, 10.0]])
    infeasible = np.array([[120.0, 120.0, 0.5, 2.975, 10.0]])  # frequency far too low
    assert fitness(problem, feasible)[0] < 1 < INFEASIBLE_OFFSET < fitness(problem, infeasible)[0]


def test_problem_bad_input():
    with pytest.raises(ParameterError, match=r"expected \(\.\.\., 5\)"):
        Problem().evaluate(np.ones(4))
    with pytest.raises(ParameterError, match=r"X\[0, 2\] \(t\) = -1.0 mm is invalid"):
        Problem().evaluate(np.array([[100, 100, -1.0, 3, 10]]))
    with pytest.raises(ParameterError, match="not finite"):
        Problem().evaluate(np.array([[100, 100, np.nan, 3, 10]]))
    with pytest.raises(ParameterError, match=r"unknown field\(s\) 'fctrl' for Problem; valid fields: base, model"):
        Problem(fctrl=20.0)
    with pytest.raises(ParameterError, match="lower 12 mm must be below upper 10 mm"):
        Problem(w_min=12e-3, w_max=10e-3)


# --- the paper's protocol -------------------------------------------------------------------


@pytest.fixture(scope="module")
def runs():
    return protocol_runs()


def _within(x):
    ok = {n: abs(x[j] - TABLE2_X[j]) <= OPTIMUM_RTOL[n] * TABLE2_X[j] for j, n in enumerate(VARIABLES[:4])}
    ok["w"] = abs(x[4] - TABLE2_X[4]) <= OPTIMUM_W_ATOL
    return ok


def test_every_run_is_feasible_with_l1_exactly_a_and_fig15_cost(runs):
    assert len(runs) == 10
    for r in runs:
        assert r.feasible and r.x[0] == r.x[1], r
        assert r.cost == pytest.approx(FIG15_COST, rel=COST_RTOL), r
        assert _within(r.x)["w"], r
        assert {"freq_low", "l1_equals_a", "w_min"} <= set(r.active), r
        assert r.stop_reason in ("tolerance", "stall", "max_iter")
        assert len(r.history) == r.n_iter and all(np.diff(r.history) <= 0)


def test_best_of_ten_runs_is_table2(runs):
    best = min(runs, key=lambda r: r.cost)
    assert all(_within(best.x).values()), best.x


@pytest.mark.xfail(
    strict=True,
    reason="measured: with the paper's stop rule (|change| <= 1e-6 in 500 consecutive iterations) 10 seeded runs end "
    "anywhere along the flat valley a = l1 in 115.9..122.0 mm (-3.4 %..+1.7 %), t 1.170..1.200 mm, "
    "at costs 0.061581..0.061684 (0.17 % apart); see docs/optimisation.md",
)
def test_every_run_within_1_percent_of_table2(runs):
    bad = {r.seed: np.round(r.x, 3).tolist() for r in runs if not all(_within(r.x).values())}
    assert not bad, f"runs outside 1 % of Table 2: {bad}"


def test_every_polished_run_within_1_percent_of_table2():
    for seed in range(10):
        r = optimize(seed=seed, polish=True, progress=False)
        assert r.method == "pso+slsqp" and all(_within(r.x).values()), (seed, r.x)
        assert r.feasible and r.x[0] == r.x[1]


def test_same_seed_same_result_and_rng_restored():
    state = np.random.get_state()[1].copy()
    settings = PSOSettings(max_iter=200)
    a = optimize(seed=7, settings=settings, progress=False)
    assert np.array_equal(np.random.get_state()[1], state), "global RNG state not restored"
    b = optimize(seed=7, settings=settings, progress=False)
    c = optimize(seed=8, settings=settings, progress=False)
    assert a.x == b.x and a.history == b.history
    assert a.history != c.history


def test_inertia_schedule_is_held_after_1000_epochs():
    s = PSOSettings()
    assert s.inertia(0) == 0.9 and s.inertia(500) == pytest.approx(0.65)
    assert s.inertia(1000) == pytest.approx(0.4) and s.inertia(2999) == pytest.approx(0.4)


# --- the optimiser really optimises ----------------------------------------------------------


@pytest.mark.parametrize("changes", [{"f_ctrl": 25.0}, {"w_min": 12e-3}], ids=["f_ctrl=25Hz", "w_min=12mm"])
def test_pso_agrees_with_multistart_slsqp(changes):
    problem = Problem(**changes)
    reference = solve_slsqp(problem, 10)
    result = optimize(problem, seed=0, progress=False)
    assert reference.feasible and result.feasible
    assert result.cost == pytest.approx(reference.cost, rel=0.01)
    polished = optimize(problem, seed=0, progress=False, polish=True)
    assert np.allclose(polished.x, reference.x, rtol=0.01), (polished.x, reference.x)


def test_infeasible_problem_reports_smallest_violation():
    """f_ctrl = 500 Hz: 2 f_ctrl = 1000 Hz > f_max / 15 = 66.7 Hz, so nothing is feasible.
    The least violation is at eta f = 66.7 Hz: 1 - 66.7/1000 = 0.933."""
    r = optimize(Problem(f_ctrl=500.0), seed=0, progress=False)
    assert not r.feasible
    assert r.max_violation == pytest.approx(1 - (1000 / 15) / 1000, rel=1e-6)


def test_ctrl_c_returns_best_so_far():
    def interrupt(it, best):
        if it == 50:
            raise KeyboardInterrupt

    r = optimize(seed=0, callback=interrupt, progress=False)
    assert r.stop_reason == "interrupted" and r.n_iter == 51 and np.isfinite(r.cost)


def test_result_save_load_round_trip(tmp_path):
    r = optimize(seed=3, settings=PSOSettings(max_iter=100), progress=False)
    path = tmp_path / "run.json"
    r.save(path)
    back = OptimizationResult.load(path)
    assert back.x == r.x and back.cost == r.cost and back.history == r.history
    assert back.design == r.design
    assert not list(tmp_path.glob(".*.tmp"))


# --- CLI ---------------------------------------------------------------------------------------


def test_cli_optimize_json(capsys, tmp_path):
    out = tmp_path / "runs.json"
    assert main(["optimize", "--seed", "1", "--runs", "2", "--json", "--out", str(out), "--set", "f_ctrl=25"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in data["runs"]] == [1, 2]
    for r in data["runs"]:
        assert set(r) >= {"seed", "a", "l1", "t", "r", "w", "cost", "stop_reason", "active"}
        assert r["a"] == r["l1"] and 60 <= r["a"] <= 160  # mm
    saved = json.loads(out.read_text())
    assert saved["schema"] == "cpm3prc.design-file" and saved["problem"]["f_ctrl"] == 25.0
    assert saved["runs"][0]["history"] and saved["runs"][1]["seed"] == 2


def test_cli_out_is_atomic(tmp_path, monkeypatch):
    """A failure while writing leaves no partial file and keeps an existing one intact."""
    out = tmp_path / "runs.json"
    out.write_text("old")

    def broken_fsync(fd):  # the data is written, the disk fails before the rename
        raise OSError("disk full")

    monkeypatch.setattr("cpm3prc._io.os.fsync", broken_fsync)
    assert main(["optimize", "--out", str(out), "--set", "f_ctrl=25"]) == 1  # write failed: exit 1
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.json"]


@pytest.mark.parametrize(
    "item, message",
    [("fctrl=20", "unknown field 'fctrl'"), ("f_ctrl=abc", "is not a number"), ("f_ctrl=-3", "allowed range is finite and > 0 Hz"),
     ("l2_rule=both", "'fixed' or 'lever'"), ("f_ctrl", "f_ctrl")],
)
def test_cli_bad_set_exits_2_listing_fields(capsys, item, message):
    with pytest.raises(SystemExit) as exc:
        main(["optimize", "--set", item])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "valid fields: eta, f_ctrl [Hz]" in err and "w_min [mm]" in err


def test_result_displays_as_text_and_markdown():
    r = optimize(seed=0, settings=PSOSettings(max_iter=30), progress=False)
    text = str(r)
    assert "a = " in text and " mm" in text and "cost (Eq. 45)" in text
    assert "| a [mm] |" in r._repr_markdown_()


def test_pso_writes_no_report_log_and_leaves_logging_alone(tmp_path):
    """pyswarms' default logging writes ./report.log and adds root handlers; cpm3prc must not."""
    import subprocess
    import sys

    code = (
        "import logging\n"
        "from cpm3prc.design.optimize import optimize, PSOSettings\n"
        "optimize(seed=0, settings=PSOSettings(max_iter=5), progress=False)\n"
        "assert logging.getLogger().handlers == [], logging.getLogger().handlers\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True)
    assert not (tmp_path / "report.log").exists()


def test_stop_rule_is_psot_consecutive_epochs():
    """PSOt (the paper's ref. [25]): stop once |change of gbest| <= ergrd in ergrdep consecutive epochs."""
    from cpm3prc.design.optimize import _StopRule

    rule = _StopRule(PSOSettings(tol=1e-6, window=3))
    # 1.0 (first, no change) -> big change resets -> three small changes -> "tolerance"
    assert [rule.update(b) for b in (1.0, 0.5, 0.5 - 5e-7, 0.5 - 1e-6, 0.5 - 1.5e-6)] == [None, None, None, None, "tolerance"]
    rule = _StopRule(PSOSettings(tol=1e-6, window=2))
    assert [rule.update(b) for b in (2.0, 2.0, 2.0)] == [None, None, "stall"]
    rule = _StopRule(PSOSettings(tol=1e-6, window=2))
    assert [rule.update(b) for b in (2.0, 2.0, 1.0, 1.0, 1.0)] == [None, None, None, None, "stall"]


# --- issue 11: the lean loop, results, the design file ----------------------------------------


def _pyswarms_loop(cost, ndim: int, settings: PSOSettings, seed: int):
    """The paper's PSO written with pyswarms' own objects (its documented custom-loop pattern):
    the reference the engine is held to.  Returns (best position, history, stop reason)."""
    from cpm3prc.design.adapters import quiet_pyswarms
    from cpm3prc.design.optimize import _StopRule, _global_seed

    with quiet_pyswarms():
        import pyswarms.backend as P
        from pyswarms.backend.handlers import BoundaryHandler, VelocityHandler
        from pyswarms.backend.topology import Star

    unit_bounds = (np.zeros(ndim), np.ones(ndim))
    clamp = (-settings.velocity_clamp, settings.velocity_clamp)
    saved_state = np.random.get_state()
    np.random.seed(_global_seed(seed))
    try:
        swarm = P.create_swarm(n_particles=settings.n_particles, dimensions=ndim,
                               options={"c1": settings.c1, "c2": settings.c2, "w": settings.w_start},
                               bounds=unit_bounds, clamp=clamp)
        with quiet_pyswarms():
            topology = Star()
            bh = BoundaryHandler(strategy="nearest")
            vh = VelocityHandler(strategy="unmodified")
        history, stop, rule = [], "max_iter", _StopRule(settings)
        swarm.pbest_cost = np.full(settings.n_particles, np.inf)
        for it in range(settings.max_iter):
            swarm.options["w"] = settings.inertia(it)
            swarm.current_cost = cost(swarm.position)
            swarm.pbest_pos, swarm.pbest_cost = P.compute_pbest(swarm)
            swarm.best_pos, swarm.best_cost = topology.compute_gbest(swarm)
            history.append(float(swarm.best_cost))
            reason = rule.update(history[-1])
            if reason is not None:
                stop = reason
                break
            swarm.velocity = topology.compute_velocity(swarm, clamp, vh, unit_bounds)
            swarm.position = topology.compute_position(swarm, unit_bounds, bh)
        return np.asarray(swarm.best_pos), history, stop
    finally:
        np.random.set_state(saved_state)


def test_the_engine_is_bit_identical_to_pyswarms_objects():
    """The one PSO loop (one swarm, or several in lockstep) returns what pyswarms' operators return."""
    from cpm3prc.design.optimize import _swarms, _unit_cost

    cost = _unit_cost(Problem(), "numpy")
    s = PSOSettings(max_iter=300, window=50)
    together = _swarms(cost, 5, s, [0, 7])
    for seed, many in zip((0, 7), together):
        ref, one = _pyswarms_loop(cost, 5, s, seed), _swarms(cost, 5, s, [seed])[0]
        for got in (one, many):
            assert np.array_equal(ref[0], got[0]) and ref[1] == got[1] and ref[2] == got[2]


def test_numpy_integer_seed_saves_and_loads(tmp_path):
    r = optimize(seed=np.int64(4), settings=PSOSettings(max_iter=20), progress=False)
    assert type(r.seed) is int and r.seed == 4
    r.save(tmp_path / "r.json")
    assert OptimizationResult.load(tmp_path / "r.json").seed == 4


def test_result_repr_is_short_and_keeps_digits():
    r = optimize(seed=0, settings=PSOSettings(max_iter=30), progress=False)
    text = repr(r)
    assert len(text) < 200 and "\n" not in text and f"a={r.x[0]:.6g}" in text
    import dataclasses

    r2 = dataclasses.replace(r, x=(119.97, 119.97, 1.19, 2.975, 10.0))
    assert "a=119.97" in repr(r2) and "a=120," not in repr(r2)
    assert "<table>" in r._repr_html_() and "119.97" in r2._repr_html_()


def test_to_pandas_on_a_result_and_on_runs():
    from cpm3prc.design.optimize import optimize_many

    runs = optimize_many(seeds=[0, 1], settings=PSOSettings(max_iter=30))
    df = runs.to_pandas()
    assert list(df["seed"]) == [0, 1] and {"a", "l1", "t", "r", "w", "cost", "feasible", "g_freq_low"} <= set(df)
    one = runs[1].to_pandas()
    assert len(one) == 1 and one["cost"][0] == runs[1].cost
    assert runs.best() in runs


def test_design_file_round_trip_and_missing_run(tmp_path):
    from cpm3prc.design.designfile import VERSION, load_design_file, save_design_file
    from cpm3prc.design.optimize import optimize_many

    problem = Problem(f_ctrl=25.0)
    runs = optimize_many(problem, seeds=[2, 3], settings=PSOSettings(max_iter=40))
    path = tmp_path / "design.json"
    save_design_file(path, runs, problem)
    data = json.loads(path.read_text())
    assert data["schema"] == "cpm3prc.design-file" and data["schema_version"] == VERSION
    assert data["units"]["a"] == "mm" and data["problem"]["f_ctrl"] == 25.0
    assert [r["run"] for r in data["runs"]] == [0, 1] and data["runs"][1]["design"]["a"] == runs[1].x[0] * 1e-3
    df = load_design_file(path)
    assert df.problem == problem and [r.x for r in df.runs] == [r.x for r in runs]
    assert df.design(run=1) == runs[1].design and df.design() == runs.best().design
    with pytest.raises(ParameterError, match=r"run = 5 is not in design file .* runs 0\.\.1"):
        df.design(run=5)
    (tmp_path / "other.json").write_text('{"schema": "x", "runs": []}')
    with pytest.raises(ParameterError, match="not a cpm3prc design file"):
        load_design_file(tmp_path / "other.json")
    (tmp_path / "new.json").write_text(json.dumps({**data, "schema_version": VERSION + 1}))
    with pytest.raises(ParameterError, match="upgrade cpm3prc"):
        load_design_file(tmp_path / "new.json")


def test_problem_holds_no_actuator_and_knows_its_models():
    from cpm3prc import TABLE2

    soft = Problem(base=TABLE2.replace(k_pzt=1e6))
    x = TABLE2_X.copy()
    x[3] = 2.975
    assert soft.evaluate(x)[1][0] > Problem().evaluate(x)[1][0]  # K_PZT of the design counts
    with pytest.raises(ParameterError, match="k_pzt .* not a field of Problem.*base=TABLE2.replace"):
        Problem(k_pzt=1e6)
    with pytest.raises(ParameterError, match="model = 'fea' is invalid: allowed values are 'paper', 'geometric'"):
        Problem(model="fea")
    with pytest.raises(ParameterError, match="l2_rule = 'fixed' with model='geometric'"):
        Problem(model="geometric", l2_rule="fixed")


def test_evaluate_contract_single_design_and_h():
    p = Problem()
    x = np.array([120.0, 121.0, 1.19, 2.975, 10.0])
    f, g = p.evaluate(x)
    assert f.shape == () and g.shape == (len(INEQUALITIES),)
    out = p.evaluate_all(np.stack([x, x]))
    assert out["F"].shape == (2,) and out["G"].shape == (2, 5) and out["H"].tolist() == [[1.0], [1.0]]
    np.testing.assert_array_equal(p.xl, [60, 60, 0.3, 2, 10])
    assert not p.is_feasible(x, 1e-9) and p.is_feasible(np.array([120.0, 120.0, 1.19, 2.975, 10.0]), 1e-9)
    assert fitness(p, x[None, :])[0] > INFEASIBLE_OFFSET  # the equality counts in the ranking


def test_cli_optimize_model_and_infeasible_exit_3(capsys, tmp_path):
    from cpm3prc.design.designfile import load_design_file

    out = tmp_path / "d.json"
    assert main(["optimize", "--model", "geometric", "--json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "geometric" and data["runs"][0]["feasible"]
    assert load_design_file(out).problem.model == "geometric"
    # f_ctrl = 500 Hz: nothing is feasible -> exit 3, the least-violated design printed and saved
    assert main(["optimize", "--set", "f_ctrl=500", "--out", str(out)]) == 3
    text = capsys.readouterr().out
    assert "no feasible design: the least violated is seed 0" in text
    assert not load_design_file(out).runs[0].feasible


def test_cli_choices_are_the_libraries():
    """`optimize --model/--backend` and `pareto --model` offer the library's names (typed in the
    CLI, which imports no model to build its parser)."""
    import argparse

    from cpm3prc.cli import optimize as cli_optimize
    from cpm3prc.cli import pareto as cli_pareto
    from cpm3prc.design.optimize import BACKENDS
    from cpm3prc.design.problem import PROBLEM_MODELS

    for module, name in ((cli_optimize, "optimize"), (cli_pareto, "pareto")):
        p = argparse.ArgumentParser()
        module.configure_parser(p.add_subparsers(dest="command"))
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices[name]
        actions = {a.dest: a for a in sub._actions}
        assert tuple(actions["model"].choices) == PROBLEM_MODELS and actions["model"].default == "paper"
        if name == "optimize":
            assert tuple(actions["backend"].choices) == BACKENDS and actions["backend"].default == "numpy"
