"""Bad input to public functions and the CLI: a clear ValueError (or exit 2), never numpy's."""

import json

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, FormulaDomainError, ParameterError, flexure, kinematics, parasitic, statics
from cpm3prc import workspace
from cpm3prc.cli import main
from cpm3prc.optimize import PSOSettings, optimize, solve_slsqp


@pytest.mark.parametrize("seed", [-1, 1.5, "a", True])
def test_bad_seed(seed):
    with pytest.raises(ParameterError, match=r"seed = .* is invalid: give a whole number >= 0"):
        optimize(seed=seed, settings=PSOSettings(max_iter=2), progress=False)


@pytest.mark.parametrize("starts", [0, -1, 2.5, [[1.0, 2.0, 3.0]], np.empty((0, 5))])
def test_bad_slsqp_starts(starts):
    with pytest.raises(ParameterError, match="starts"):
        solve_slsqp(starts=starts)


def test_slsqp_reports_scipy_status():
    assert solve_slsqp(starts=2).stop_reason in ("converged", "not_converged")


def test_pso_settings_errors_name_the_field():
    with pytest.raises(ParameterError, match=r"max_iter \(iteration limit\) = 0"):
        PSOSettings(max_iter=0)
    with pytest.raises(ParameterError, match="unknown field 'iterations'; valid fields: n_particles"):
        PSOSettings(iterations=10)


def test_non_numbers_are_named():
    with pytest.raises(ParameterError, match=r"p \(platform position\) = 'abc' is not a number"):
        kinematics.inverse(TABLE2, "abc")


def test_contains_checks_shape():
    with pytest.raises(ParameterError, match=r"expected \(\.\.\., 3\)"):
        workspace.contains(TABLE2, [0.0, 0.0])


def test_formula_domains():
    with pytest.raises(ParameterError, match="exceeds 1"):
        parasitic.one_minus_cos_asin(2.0)
    with pytest.raises(FormulaDomainError, match=r"t/\(2r\) = 0.8 is outside .* 0 < t/\(2r\) < 0.7466"):
        flexure.eps1(1.6e-3, 1e-3)  # t/(2r) = 0.8: the bracket of Eqs. 18-19 is negative there
    assert flexure.buckling_stroke(TABLE1, np.array([136e3, 113.5e3])).shape == (2,)


def test_stress_functions_take_lists():
    s = flexure.sigma_max(113.8e9, [0.5e-3, 1e-3], [5e-3, 5e-3], 0.01)
    a = flexure.alpha_max(113.8e9, 880e6, [0.5e-3, 1e-3], [5e-3, 5e-3], 1.25)
    assert s.shape == a.shape == (2,) and s[1] > s[0] and a[1] < a[0]


def test_tolerance_plot_unknown_output():
    from cpm3prc import plot, tolerance

    res = tolerance.study(TABLE2, {"t": tolerance.plus_minus(0.01e-3)}, samples=100, seed=0)
    with pytest.raises(ParameterError, match="no sensitivity of 'sigma_need'.*available"):
        plot.tolerance_study(res, outputs=("sigma_need",))


def test_actuation_force_shapes_must_broadcast():
    with pytest.raises(ParameterError, match="must broadcast"):
        statics.actuation_force(TABLE1, np.zeros((2, 3)), np.zeros((3, 3)))


def test_cli_seed_and_out_checked_before_running(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["optimize", "--seed", "-1"])
    assert exc.value.code == 2 and "--seed" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["optimize", "--out", str(tmp_path / "missing" / "runs.json")])
    assert exc.value.code == 2 and "does not exist or is not writable" in capsys.readouterr().err


def test_tolerance_json_is_strict_when_no_sample_is_valid(capsys):
    """nu = 0.33 +- 100 leaves the valid range in every sample: statistics are null, not NaN,
    and the exit code is 3 (the answer is invalid)."""
    assert main(["tolerance", "--tol", "nu=100", "--samples", "5", "--json"]) == 3
    out = capsys.readouterr().out
    data = json.loads(out)  # strict JSON: would fail on NaN
    assert "NaN" not in out and data["n_valid"] == 0 and data["n_invalid"] == 5
