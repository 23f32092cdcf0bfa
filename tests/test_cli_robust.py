"""``cpm3prc optimize --tol ... --reliability R``: the robust design from the best run, saved as an
extra run of the design file, its Monte Carlo check printed; exit 3 for a target out of reach."""

import json

import pytest

from conftest import run_cli
from cpm3prc.design import tolerance as T
from cpm3prc.design.designfile import load_design_file

EDM = ["--tol", "t=0.01", "--tol", "r=0.01", "--tol", "w=0.01"]


@pytest.fixture(scope="module")
def robust_run(tmp_path_factory):
    """One geometric PSO run made robust (t, r, w +- 0.01 mm, R = 0.95), as JSON and a design file."""
    import contextlib
    import io

    from cpm3prc.cli import main

    out = tmp_path_factory.mktemp("robust") / "design.json"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["optimize", "--model", "geometric", *EDM, "--reliability", "0.95", "--tol-samples", "20000",
                     "--out", str(out), "--json", "--quiet"])
    return code, json.loads(buf.getvalue()), out


def test_robust_run_is_saved_and_meets_the_target(robust_run):
    code, data, out = robust_run
    assert code == 0
    runs = data["runs"]
    assert [r["method"] for r in runs] == ["pso", "robust"]
    rob = data["robust"]
    assert rob["reliability"] == 0.95 and rob["check"]["samples"] == 20_000
    assert rob["check"]["p_any"] <= 0.05
    assert set(rob["tolerances"]) == {"t", "r", "w"}
    assert runs[1]["feasible"] and runs[1]["cost"] > runs[0]["cost"]
    file = load_design_file(out)
    assert [r.method for r in file.runs] == ["pso", "robust"]
    # the saved robust design, judged by the file's own problem with the library's Monte Carlo
    st = T.study(file.run(1).design, {k: T.plus_minus(0.01e-3) for k in "trw"}, samples=20_000, seed=3,
                 problem=file.problem)
    assert st.p_any_violation <= 0.05
    assert rob["check"]["p_any"] == pytest.approx(st.p_any_violation, abs=0.01)  # ~6 standard errors of the difference of two 2e4-sample estimates at p ~ 0.03


def test_text_output_prints_the_check(capsys, tmp_path):
    code, out, err = run_cli(["optimize", "--model", "geometric", "--tol", "t=0.01", "--tol", "r=0.01",
                              "--tol-samples", "5000", "--quiet"], capsys)
    assert code == 0, err
    assert "robust design" in out and "Monte Carlo check (5000 samples" in out
    assert "P(any violation)" in out


def test_unreachable_target_exits_3_with_the_reason(capsys, tmp_path):
    target = tmp_path / "d.json"
    code, out, err = run_cli(["optimize", "--model", "geometric", "--tol", "t=0.1:sigma", "--reliability",
                              "0.999999999", "--tol-samples", "1000", "--out", str(target), "--json", "--quiet"],
                             capsys)
    assert code == 3
    error = json.loads(out)["error"]
    assert error["type"] == "InvalidAnswer" and error["field"] == "reliability"
    assert "reliability target out of reach" in error["message"] and "beta" in error["message"]
    assert [r.method for r in load_design_file(target).runs] == ["pso"]  # the deterministic run is kept


@pytest.mark.parametrize("value", ["0", "1", "1.5", "-0.2", "nan", "x"])
def test_reliability_outside_the_open_interval_is_a_usage_error(capsys, value):
    code, out, err = run_cli(["optimize", "--model", "geometric", "--reliability", value, "--json"], capsys)
    assert code == 2
    assert json.loads(out)["error"]["field"] == "reliability"


@pytest.mark.parametrize("tol, why", [("t=-0.01", "must be finite and >= 0"), ("t=0", "no spread"),
                                      ("E=1", "not a design variable"), ("t=0.01:box", "kind")])
def test_bad_tolerances_are_usage_errors(capsys, tol, why):
    code, out, err = run_cli(["optimize", "--model", "geometric", "--tol", tol, "--quiet",
                              "--tol-samples", "10"], capsys)
    assert code == 2
    assert why in err
