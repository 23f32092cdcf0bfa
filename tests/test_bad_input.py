"""Bad input to public functions and the CLI: a clear ValueError (or exit 2), never numpy's."""

import json

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, FormulaDomainError, ParameterError, flexure, kinematics, parasitic, statics
from cpm3prc import workspace
from cpm3prc.cli import main
from cpm3prc.design.optimize import PSOSettings, optimize, solve_slsqp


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
    with pytest.raises(ParameterError, match=r"unknown field(\(s\))? 'iterations'.*valid fields: n_particles"):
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
    from cpm3prc import plot
    from cpm3prc.design import tolerance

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


# =============================================================================================
# Issue 12: one row per case of each class, with the message each must contain.
# Ids start with the class number (c1 .. c6) so that `pytest -rA` counts them by class.
# =============================================================================================

import warnings  # noqa: E402

from cpm3prc import CPMParameters, CPMValueError, dynamics
from cpm3prc.fem import hinge2d
from cpm3prc.compliance import hinges
from cpm3prc.design import sweep, tolerance  # noqa: E402
from cpm3prc.errors import UnitsWarning  # noqa: E402
from cpm3prc.cli import _common as C  # noqa: E402
from cpm3prc.errors import FormulaDomainError as FDE  # noqa: E402


class Quantity:
    """A pint-like quantity: .magnitude, .units and .to(unit) (pint itself is not a dependency)."""

    FACTORS = {("GPa", "Pa"): 1e9, ("mm", "m"): 1e-3, ("m", "m"): 1.0, ("Pa", "Pa"): 1.0, ("um", "m"): 1e-6}

    def __init__(self, magnitude, units):
        self.magnitude, self.units = magnitude, units

    def to(self, unit):
        if (self.units, unit) not in self.FACTORS:
            raise ValueError(f"cannot convert from {self.units} to {unit}")
        return Quantity(np.asarray(self.magnitude) * self.FACTORS[(self.units, unit)], unit)

    def __repr__(self):
        return f"<Quantity({self.magnitude}, '{self.units}')>"


def _raises(exc, match):
    def check(fn):
        with pytest.raises(exc, match=match):
            fn()
    return check


def _cli(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


# --- class 1: silently wrong or silently invalid numbers ---------------------------------------


def _c1_sweep_nan_e_terms():
    res = sweep.sample({"l": [1e-4, 0.103]})  # l = 0.1 mm < A_p Q = 0.16 mm: asin(d/l) undefined
    assert res.valid.tolist() == [False, True] and res.invalid_reasons["arm_shorter_than_stroke"] == 1
    assert np.isnan(res["e1"][0]) and np.isfinite(res["e1"][1])


def _c1_tolerance_nan_e_terms():
    res = tolerance.study(TABLE2, {"a": tolerance.Uniform(0.1199)}, samples=4000, seed=1)
    assert res.n_invalid == res.invalid_reasons["arm_shorter_than_stroke"] > 0
    assert all(np.isfinite(s.mean) and np.isfinite(s.std) for s in res.stats.values())  # over valid samples


def _c1_quantity_converted():
    q = flexure.k_rot(Quantity(71.7, "GPa"), Quantity(10, "mm"), Quantity(1.19, "mm"), Quantity(2.97, "mm"))
    assert q == pytest.approx(flexure.k_rot(71.7e9, 10e-3, 1.19e-3, 2.97e-3), rel=1e-14)


def _c1_quantity_in_params():
    assert TABLE2.replace(t=Quantity(1.19, "mm")).t == pytest.approx(1.19e-3)


def _c1_from_display_warns_on_metres():
    shown = TABLE2.to_display_units()
    values = {k: (x / 1000 if unit == "mm" else x) for k, (x, unit) in shown.items()}  # the lengths in metres
    with pytest.warns(UnitsWarning, match="if these are metres, from_display_units takes mm"):
        CPMParameters.from_display_units(**values)


CLASS1 = [
    ("c1-sweep-nan-e-terms-marked-invalid", _c1_sweep_nan_e_terms, None),
    ("c1-tolerance-nan-e-terms-counted", _c1_tolerance_nan_e_terms, None),
    ("c1-complex-formula", lambda: flexure.k_rot(71.7e9 + 1j, 0.01, 1e-3, 3e-3), (ParameterError, "is complex")),
    ("c1-complex-field", lambda: TABLE2.replace(t=1.19e-3 + 0j), (ParameterError, "is complex")),
    ("c1-complex-kinematics", lambda: kinematics.inverse(TABLE2, [0, 0, -1e-5 + 1e-9j]), (ParameterError, "complex")),
    ("c1-complex-sweep-axis", lambda: sweep.grid({"t": [1e-3 + 1j]}), (ParameterError, "complex")),
    ("c1-complex-hinge-nu", lambda: hinges.stiffness_summary("exact_euler_bernoulli", 70e9, 0.3 + 0j, 1e-3, 3e-3, 0.01),
     (ParameterError, "complex")),
    ("c1-quantity-converted", _c1_quantity_converted, None),
    ("c1-quantity-in-params", _c1_quantity_in_params, None),
    ("c1-quantity-wrong-dimension", lambda: flexure.k_rot(Quantity(71.7, "s"), 0.01, 1e-3, 3e-3),
     (ParameterError, "cannot be converted to Pa.*pass a plain number in Pa")),
    ("c1-si-numbers-in-display-api", lambda: CPMParameters.from_display_units(
        **{k: v for k, v in TABLE2.model_dump().items()}), (ParameterError, "looks like a value in SI")),
    ("c1-si-lengths-in-display-api", _c1_from_display_warns_on_metres, None),
    ("c1-true-as-length", lambda: TABLE2.replace(t=True), (ParameterError, "bool")),
    ("c1-true-as-length-formula", lambda: flexure.k_rot(71.7e9, True, 1e-3, 3e-3), (ParameterError, "bool")),
    ("c1-true-in-display-api", lambda: CPMParameters.from_display_units(w=True), (ParameterError, "bool")),
    ("c1-yield-above-E", lambda: TABLE2.replace(sigma_y=80e9), (ParameterError, "allowed range is sigma_y < E")),
    ("c1-yield-equal-E", lambda: TABLE2.replace(sigma_y=TABLE2.E), (ParameterError, "sigma_y < E")),
    ("c1-density-too-low", lambda: TABLE2.replace(rho=2.8), (ParameterError, r"500 \.\. 25000 kg/m\^3.*wrong unit")),
    ("c1-density-too-high", lambda: TABLE2.replace(rho=2.8e6), (ParameterError, "engineering solids")),
    ("c1-density-si-in-display", lambda: TABLE2.from_display_units(rho=2810.0),
     (ParameterError, r"looks like a value in SI \(kg/m\^3\)")),
]


# --- class 2: results lost after the work is done ------------------------------------------------


def _c2_saved_beside(tmp_path):
    target = tmp_path / "out.json"
    seen = []

    def write(p):
        seen.append(p)
        if p == target:
            raise OSError(28, "No space left on device")
        p.write_text("{}")

    assert C.write_output(target, write) is False
    assert seen[1].parent == tmp_path and seen[1].exists()


def _c2_numpy_int_seed(tmp_path):
    from cpm3prc.design.results import OptimizationResult

    r = optimize(seed=np.int64(3), settings=PSOSettings(max_iter=2), progress=False)
    r.save(tmp_path / "r.json")
    assert OptimizationResult.load(tmp_path / "r.json").seed == 3


def _c2_mode_kept(tmp_path):
    import stat

    from cpm3prc._io import write_json_atomic

    p = tmp_path / "x.json"
    p.write_text("{}")
    p.chmod(0o644)
    write_json_atomic(p, {"a": 1})
    assert stat.S_IMODE(p.stat().st_mode) == 0o644


CLASS2 = [
    ("c2-out-empty", lambda tmp: _cli(["optimize", "--out", ""]), (2, "empty path")),
    ("c2-out-directory", lambda tmp: _cli(["optimize", "--out", str(tmp)]), (2, "is a directory")),
    ("c2-out-missing-dir", lambda tmp: _cli(["optimize", "--out", str(tmp / "no" / "x.json")]),
     (2, "does not exist or is not writable")),
    ("c2-figures-onto-file", lambda tmp: (tmp / "f").write_text("x") and _cli(["reproduce", "--figures", str(tmp / "f")]),
     (2, "exists and is not a directory")),
    ("c2-figures-empty", lambda tmp: _cli(["reproduce", "--figures", ""]), (2, "empty path")),
    ("c2-write-fails-saved-beside", _c2_saved_beside, None),
    ("c2-numpy-int-seed-save", _c2_numpy_int_seed, None),
    ("c2-replace-keeps-mode", _c2_mode_kept, None),
]


# --- class 3: long work without an exit ----------------------------------------------------------

CLASS3 = [
    ("c3-tolerance-1e10-refused-with-estimate", lambda: _cli(["tolerance", "--samples", "10000000000"]),
     (2, r"would take about .* samples/s\), more than --max-seconds")),
    ("c3-tolerance-estimate-states-size", lambda: tolerance.estimate(samples=10**10), None),
    ("c3-fe-level-upper-limit", lambda: hinge2d.estimate_size(1e-3, 3e-3, level=13),
     (ParameterError, r"level \(mesh refinement level\) = 13 is invalid: allowed range is 0 \.\. 12")),
    ("c3-fe-memory-refused-with-numbers", lambda: hinge2d.check_memory(1e-3, 3e-3, level=12),
     (ParameterError, r"GiB estimated, .* GiB available")),
    ("c3-cli-fe-level-refused", lambda: _cli(["hinge", "--t", "1.19", "--r", "2.97", "--w", "10", "--E", "71.7",
                                              "--nu", "0.33", "--fe", "--fe-level", "12"]),
     (2, "too large for this machine")),
    ("c3-long-run-announced", lambda: _cli(["tolerance", "--samples", "2e6", "--json"]), (0, "samples in 31 block")),
]


# --- class 4: errors from deep inside numpy, scipy, pydantic or Python ---------------------------

PARAMS_FUNCTIONS = [
    lambda p: flexure.rotational_stiffness(p), lambda p: flexure.buckling_load(p),
    lambda p: statics.actuation_stiffness(p), lambda p: statics.limb_stiffness(p),
    lambda p: kinematics.inverse(p, [0, 0, 0]), lambda p: kinematics.forward(p, [0, 0, 0]),
    lambda p: workspace.workspace_edge(p), lambda p: workspace.contains(p, [0, 0, 0]),
    lambda p: parasitic.translations(p, 1e-5), lambda p: tolerance.study(p, samples=10),
    lambda p: sweep.grid({"t": [1e-3]}, base=p), lambda p: tolerance.sensitivities(p, ["t"]),
]

CLASS4 = [
    ("c4-forward-max-iter-0", lambda: kinematics.forward(TABLE2, [0, 0, 0], max_iter=0),
     (ParameterError, r"max_iter \(Newton iteration limit\) = 0 is invalid: allowed range is 1 \.\. 10000")),
    ("c4-forward-rtol-negative", lambda: kinematics.forward(TABLE2, [0, 0, 0], rtol=-1.0), (ParameterError, "rtol")),
    ("c4-display-units-string", lambda: CPMParameters.from_display_units(t="1.19"),
     (ParameterError, "t = '1.19' is a string: from_display_units takes numbers \\(in mm\\): pass t=1.19")),
    ("c4-params-string", lambda: TABLE2.replace(t="0.001"), (ParameterError, "is not a number")),
    ("c4-tolerance-seed-negative", lambda: tolerance.study(seed=-1, samples=10), (ParameterError, "seed = -1")),
    ("c4-tolerance-seed-float", lambda: tolerance.study(seed=0.5, samples=10), (ParameterError, "seed = 0.5")),
    ("c4-tolerance-seed-string", lambda: tolerance.study(seed="x", samples=10), (ParameterError, "seed = 'x'")),
    ("c4-tolerance-chunk-0", lambda: tolerance.study(samples=10, chunk_size=0), (ParameterError, "chunk_size = 0")),
    ("c4-tolerance-backend", lambda: tolerance.study(samples=10, backend="ray"), (ParameterError, "backend = 'ray'")),
    ("c4-sweep-chunk-float", lambda: sweep.grid({"t": [1e-3]}, chunk_size=2.5), (ParameterError, "chunk_size = 2.5")),
    ("c4-sweep-chunk-huge", lambda: sweep.grid({"t": [1e-3]}, chunk_size=10**12), (ParameterError, "chunk_size")),
    ("c4-batch-error-names-row", lambda: kinematics.inverse(TABLE2, [[0, 0, 0], [np.nan, 0, 0]]),
     (ParameterError, r"at row 1")),
    ("c4-broadcast-shapes", lambda: statics.actuation_force(TABLE1, np.zeros((2, 3)), np.zeros((3, 3))),
     (ParameterError, "must broadcast")),
    ("c4-problem-batch-shape", lambda: __import__("cpm3prc.design.problem").design.problem.Problem().evaluate(np.zeros((3, 4))),
     (ParameterError, r"expected \(\.\.\., 5\)")),
    ("c4-fe-level-bool", lambda: hinge2d.estimate_size(1e-3, 3e-3, level=True), (ParameterError, "level")),
    ("c4-flag-not-bool", lambda: kinematics.inverse(TABLE2, [0, 0, -1e-5], within_stroke="no"),
     (ParameterError, "within_stroke = 'no' is invalid: allowed values are True, False")),
    ("c4-problem-dict", lambda: tolerance.study(samples=10, problem={"f_ctrl": 25}),
     (ParameterError, "problem must be a cpm3prc.design.problem.Problem, not dict")),
    ("c4-fe-levels-not-numbers", lambda: hinge2d.convergence_study(70e9, 0.3, 1e-3, 3e-3, 1e-2, levels="ab"),
     (ParameterError, "levels")),
    ("c4-positional-params", lambda: CPMParameters(1), (ParameterError, "keyword arguments only")),
    ("c4-sweep-axes-not-mapping", lambda: sweep.grid([("t", [1e-3])]), (ParameterError, "axes must be a mapping")),
    ("c4-samples-float", lambda: tolerance.study(samples=1e3), (ParameterError, "whole number")),
    ("c4-massless-platform-modal", lambda: dynamics.modal_analysis(TABLE2.replace(platform_ratio=1e-12)), None),
    *[(f"c4-dict-for-params-{i}", (lambda f: lambda: f(TABLE2.model_dump()))(f),
       (ParameterError, "must be a CPMParameters, not dict")) for i, f in enumerate(PARAMS_FUNCTIONS)],
]


# --- class 5: the CLI's own conventions ----------------------------------------------------------


def _c5_json_error(capsys):
    code = _cli(["hinge", "--t", "1.19", "--r", "2.97", "--w", "1e308", "--E", "71.7", "--nu", "0.33", "--json"])
    err = json.loads(capsys.readouterr().out)["error"]
    assert code == 2 and err["field"] == "w" and err["type"] == "UsageError" and "1e+308" in err["message"]


CLASS5 = [
    ("c5-set-without-equals", lambda: _cli(["optimize", "--set", "f_ctrl"]), (2, "no value; give --set f_ctrl=VALUE")),
    ("c5-set-repeated", lambda: _cli(["optimize", "--set", "f_ctrl=20", "--set", "f_ctrl=25"]),
     (2, "--set f_ctrl is given twice")),
    ("c5-tol-repeated", lambda: _cli(["tolerance", "--tol", "t=0.01", "--tol", "t=0.02"]), (2, "--tol t is given twice")),
    ("c5-option-repeated", lambda: _cli(["tolerance", "--seed", "1", "--seed", "2"]), (2, "--seed is given twice")),
    ("c5-out-empty", lambda: _cli(["optimize", "--out", ""]), (2, "empty path")),
    ("c5-hinge-extreme-json", _c5_json_error, None),
    ("c5-hinge-extreme-E", lambda: _cli(["hinge", "--t", "1.19", "--r", "2.97", "--w", "10", "--E", "1e300",
                                         "--nu", "0.33", "--json"]), (2, "from 1e-06 to 10000 GPa")),
    ("c5-whole-number-refuses-float", lambda: _cli(["optimize", "--runs", "2.5"]), (2, "is not a whole number")),
    ("c5-no-abbreviation", lambda: _cli(["optimize", "--se", "1"]), (2, "unrecognized arguments")),
]


# --- class 6: extreme magnitudes inside the declared domain ---------------------------------------


def _c6_sweep_w_1e103():
    res = sweep.grid({"w": [1e103, 0.01]})
    assert res.valid.ravel().tolist() == [False, True] and res.invalid_reasons["outside_domain"] == 1


CLASS6 = [
    ("c6-l2-1e-170", lambda: TABLE2.replace(l2=1e-170), (ParameterError, r"l2 .* allowed range is finite and >= 1e-06")),
    ("c6-sweep-w-1e103", _c6_sweep_w_1e103, None),
    ("c6-actuation-force-1e308", lambda: statics.actuation_force(TABLE1, [0, 1e308, 0], [0, 0.2e-3, 0]),
     (FDE, r"f \(actuation force\) is not finite")),
    ("c6-k-rot-w-1e308", lambda: flexure.k_rot(71.7e9, 1e308, 1e-3, 3e-3), (FDE, "k_rot .* is not finite")),
    ("c6-p-cr-overflow", lambda: flexure.p_cr(1e200, 1e200, 1e-3, 3e-3), (FDE, "is not finite")),
    ("c6-eps2-tiny-w", lambda: flexure.eps2(1e-3, 3e-3, 1e-300), (FDE, r"eps2 \(Eq. 19\) is not finite")),
    ("c6-hinge-w-1e308", lambda: hinges.stiffness_summary("exact_euler_bernoulli", 70e9, 0.3, 1e-3, 3e-3, 1e308),
     (ParameterError, "w \\(hinge width\\) = 1e\\+308 m is invalid")),
    ("c6-E-1e308-field", lambda: TABLE2.replace(E=1e308), (ParameterError, "E \\(Young's modulus\\)")),
    ("c6-tolerance-huge-spread", lambda: tolerance.study(TABLE2, {"w": tolerance.Uniform(1e100)}, samples=100), None),
]


def _run_case(fn, expect, tmp_path, capsys):
    import inspect

    params = inspect.signature(fn).parameters
    args = [tmp_path] if "tmp" in params or "tmp_path" in params else [capsys] if "capsys" in params else []
    if expect is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = fn(*args)
        if hasattr(out, "frequencies"):
            assert np.all(np.isfinite(out.frequencies))
        if isinstance(out, tolerance.StudyEstimate):
            assert out.seconds > 1000 and out.memory_bytes > 0 and out.n_blocks > 1
        if isinstance(out, tolerance.ToleranceResult):
            assert out.n_invalid == sum(out.invalid_reasons.values())
        return
    if isinstance(expect[0], int):
        code = fn(*args)
        out, err = capsys.readouterr()
        assert code == expect[0], (out, err)
        assert re.search(expect[1], err), err
        assert "Traceback" not in err
        return
    with pytest.raises(expect[0], match=expect[1]) as exc:
        fn(*args)
    assert isinstance(exc.value, CPMValueError)


import re  # noqa: E402

ALL_CASES = CLASS1 + CLASS2 + CLASS3 + CLASS4 + CLASS5 + CLASS6


@pytest.mark.parametrize("fn, expect", [pytest.param(f, e, id=i) for i, f, e in ALL_CASES])
def test_issue12_case(fn, expect, tmp_path, capsys):
    _run_case(fn, expect, tmp_path, capsys)
