"""``cpm3prc optimize --verify fe3d``: the FE-verified loop from the command line, its exit codes and
the evidence every other command shows.

The 3D FE is replaced by a stand-in truth (the geometric model scaled by known factors,
cpm3prc.design.verified.problem_truth) so that these tests take seconds; the loop itself is the
library's (tests/test_verified.py tests its logic; benchmarks/verified.py runs it on the 3D FE).
"""

import json

import numpy as np
import pytest

from conftest import run_cli
from cpm3prc.design import verified as V
from cpm3prc.design.designfile import load_design_file, save_design_file
from cpm3prc.design.optimize import _result
from cpm3prc.design.problem import Problem

GEO = Problem(model="geometric")
X_GEO = np.array([133.6, 133.6, 0.917, 2.3, 10.0])


def _truth(problem=GEO):
    b = problem.base
    return V.problem_truth(problem.replace(base=b.replace(E=0.9 * b.E, sigma_y=0.9 * b.sigma_y, rho=1.05 * b.rho)))


@pytest.fixture
def start(tmp_path):
    path = tmp_path / "start.json"
    save_design_file(path, [_result(GEO, X_GEO, "converged", 0, 0, (), "slsqp")], GEO)
    return path


@pytest.fixture
def start_hard(tmp_path):
    """A start designed under f_ctrl = 60 Hz (2 f_ctrl / eta = 141 Hz: no design in the bounds reaches it)."""
    hard = GEO.replace(f_ctrl=60.0)
    path = tmp_path / "start_hard.json"
    save_design_file(path, [_result(hard, X_GEO, "converged", 0, 0, (), "slsqp")], hard)
    return path


@pytest.fixture
def stand_in(monkeypatch):
    monkeypatch.setattr(V, "fe3d_truth", _truth())


def test_a_verified_run_saves_every_check_and_exits_0(start, stand_in, tmp_path, capsys):
    out = tmp_path / "v.json"
    code, printed, err = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                                  "--out", str(out)], capsys)
    assert code == 0, err
    assert "FE-verified design (converged" in printed and "FE check 0" in err
    f = load_design_file(out)
    assert f.run().method == "fe-verified" and f.run().feasible
    assert f.problem.fe_correction is not None and len(f.fe_checks) >= 2
    assert f.fe_checks[-1].meets and not f.fe_checks[0].meets


def test_json_output(start, stand_in, capsys):
    code, printed, _ = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                                "--json", "--quiet"], capsys)
    data = json.loads(printed)
    assert code == 0 and data["verified"]["stop_reason"] == "converged" and data["verified"]["feasible"]
    assert all("fe" not in c for c in data["verified"]["checks"])


def test_an_unreachable_frequency_exits_3_with_the_best_check_saved(start_hard, monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(V, "fe3d_truth", _truth(GEO.replace(f_ctrl=60.0)))
    out = tmp_path / "v.json"
    code, _, err = run_cli(["optimize", "--model", "geometric", "--set", "f_ctrl=60", "--start", str(start_hard),
                            "--verify", "fe3d", "--fe-budget", "2", "--out", str(out)], capsys)
    assert code == 3 and "did not converge in 2 FE check(s)" in err
    f = load_design_file(out)
    assert len(f.fe_checks) == 2 and f.evidence["fe_verification"]["stop_reason"] == "budget"
    assert f.run().x in [c.x for c in f.fe_checks]


def test_ctrl_c_keeps_every_finished_check(start, monkeypatch, tmp_path, capsys):
    inner, calls = _truth(), []

    def truth(design, level):
        calls.append(level)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return inner(design, level)

    monkeypatch.setattr(V, "fe3d_truth", truth)
    out = tmp_path / "v.json"
    code, _, err = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                            "--out", str(out)], capsys)
    assert code == 130 and "1 finished FE check(s) kept" in err
    assert len(load_design_file(out).fe_checks) == 1


@pytest.mark.parametrize("argv, match", [
    (["--model", "paper", "--verify", "fe3d"], "needs --model network or geometric"),
    (["--model", "geometric", "--verify", "fe3d", "--margin", "0.7"], "margin"),
    (["--model", "geometric", "--verify", "fe3d", "--fe-budget", "0"], "fe-budget"),
])
def test_bad_input_exits_2(argv, match, start, stand_in, capsys):
    code, _, err = run_cli(["optimize", *argv, "--start", str(start)], capsys)
    assert code == 2 and match in err


def test_start_needs_verify_and_its_own_model(start, capsys):
    code, _, err = run_cli(["optimize", "--model", "geometric", "--start", str(start)], capsys)
    assert code == 2 and "--start FILE needs --verify fe3d" in err
    code, _, err = run_cli(["optimize", "--model", "network", "--start", str(start), "--verify", "fe3d"], capsys)
    assert code == 2 and "holds a design of model 'geometric'" in err


def test_stage_and_report_show_the_evidence(start, stand_in, tmp_path, capsys):
    out = tmp_path / "v.json"
    assert run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d", "--out", str(out),
                    "--quiet"], capsys)[0] == 0
    code, printed, _ = run_cli(["stage", "--design-file", str(out)], capsys)
    assert code == 0 and "FE evidence in the design file" in printed
    assert "geometric + 3D FE correction (level 1, margin 0.01) (designed with)" in printed
    code, printed, _ = run_cli(["stage", "--design-file", str(out), "--json"], capsys)
    assert len(json.loads(printed)["fe_evidence"]) == len(load_design_file(out).fe_checks)
    html = tmp_path / "r.html"
    code, _, _ = run_cli(["report", "--design-file", str(out), "--html", str(html), "--no-figures",
                          "--tolerance-samples", "0"], capsys)
    page = html.read_text()
    assert code == 0 and "FE evidence: v.json" in page and "3D FE correction" in page


def test_tol_with_verify_makes_the_verified_design_robust(start, stand_in, tmp_path, capsys):
    out = tmp_path / "v.json"
    code, printed, err = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                                  "--tol", "t=0.01", "--tol", "r=0.01", "--tol", "w=0.01", "--reliability", "0.95",
                                  "--tol-samples", "5000", "--out", str(out)], capsys)
    assert code == 0, err
    assert "robust design of the corrected model" in err
    f = load_design_file(out)
    from cpm3prc.design import tolerance as T

    mc = T.study(f.design(None), {n: T.plus_minus(0.01e-3) for n in ("t", "r", "w")}, samples=20_000, seed=2,
                 problem=f.problem)
    assert mc.p_any_violation <= 0.05


def test_a_verified_design_file_can_start_another_loop(start, stand_in, tmp_path, capsys):
    """Its best run has no seed (the loop's design): the runs' table prints it as '-'."""
    first = tmp_path / "v1.json"
    assert run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d", "--out", str(first),
                    "--quiet"], capsys)[0] == 0
    code, printed, err = run_cli(["optimize", "--model", "geometric", "--start", str(first), "--verify", "fe3d",
                                  "--margin", "0.02", "--out", str(tmp_path / "v2.json")], capsys)
    assert code == 0, err
    assert "*     -" in printed and "FE-verified design (converged" in printed


def test_json_past_the_budget_is_one_document_with_the_error(start_hard, monkeypatch, capsys):
    monkeypatch.setattr(V, "fe3d_truth", _truth(GEO.replace(f_ctrl=60.0)))
    code, printed, err = run_cli(["optimize", "--model", "geometric", "--set", "f_ctrl=60", "--start", str(start_hard),
                                  "--verify", "fe3d", "--fe-budget", "2", "--json", "--quiet"], capsys)
    data = json.loads(printed)  # one document
    assert code == 3 and data["error"]["type"] == "InvalidAnswer" and "did not converge" in data["error"]["message"]
    assert data["verified"]["stop_reason"] == "budget" and "did not converge" in err


def test_finer_checks_are_saved(start, stand_in, tmp_path, capsys):
    out = tmp_path / "v.json"
    code, printed, err = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                                  "--finer", "--out", str(out), "--json", "--quiet"], capsys)
    assert code == 0, err
    checks = load_design_file(out).fe_checks
    assert [c.role for c in checks][-1] == "finer" and checks[-1].level == 2 and checks[-1].g_predicted == {}
    assert json.loads(printed)["verified"]["checks"][-1]["role"] == "finer"


def test_start_under_other_problem_fields_is_refused(start, stand_in, capsys):
    code, _, err = run_cli(["optimize", "--model", "geometric", "--set", "f_ctrl=20", "--start", str(start),
                            "--verify", "fe3d"], capsys)
    assert code == 2 and "other problem fields (f_ctrl)" in err


def test_start_refuses_the_pso_options_it_would_ignore(start, capsys):
    code, _, err = run_cli(["optimize", "--model", "geometric", "--start", str(start), "--verify", "fe3d",
                            "--runs", "3"], capsys)
    assert code == 2 and "--runs and --polish do not apply" in err
