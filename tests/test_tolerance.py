"""Monte-Carlo tolerance study: reproducibility, chunking, the paper's wire-EDM case, bad input."""

import argparse

import numpy as np
import pytest

from cpm3prc import ParameterError, TABLE2
from cpm3prc.design import sweep
from cpm3prc.design import tolerance as T
from cpm3prc.cli.tolerance import configure_parser as register

WIRE_EDM = {"t": T.plus_minus(0.01e-3)}  # Section 7: t +- 0.01 mm


def _same(r1, r2, rtol=1e-12):
    assert (r1.n_valid, r1.n_invalid, r1.invalid_reasons) == (r2.n_valid, r2.n_invalid, r2.invalid_reasons)
    assert r1.p_violation == r2.p_violation and r1.p_any_violation == r2.p_any_violation
    for o, s in r1.stats.items():
        u = r2.stats[o]
        scale = abs(s.mean)
        for attr in ("mean", "std", "min", "max", "nominal"):
            assert abs(getattr(s, attr) - getattr(u, attr)) <= rtol * scale, (o, attr)
        for p, v in s.percentiles.items():
            assert abs(v - u.percentiles[p]) <= rtol * scale, (o, p)


def test_seeded_study_is_reproducible_and_seed_dependent():
    a = T.study(TABLE2, WIRE_EDM, samples=30_000, seed=3)
    b = T.study(TABLE2, WIRE_EDM, samples=30_000, seed=3)
    c = T.study(TABLE2, WIRE_EDM, samples=30_000, seed=4)
    assert a.stats == b.stats and a.p_violation == b.p_violation
    assert a.stats["f_mech"].mean != c.stats["f_mech"].mean


def test_chunked_equals_unchunked():
    tol = {"t": T.Normal(0.004e-3), "r": T.Uniform(0.01e-3), "E": T.plus_minus(2e9, "3sigma")}
    whole = T.study(TABLE2, tol, samples=50_000, seed=1, chunk_size=50_000)
    parts = T.study(TABLE2, tol, samples=50_000, seed=1, chunk_size=4_099)
    _same(whole, parts)


def test_wire_edm_frequency_violation_probability():
    """t +- 0.01 mm (uniform) at Table 2: eta f_mech = 36 Hz is active, f ~ t^1.25.

    g_freq_low(nominal) = -4.2e-4 (Table 2 is just feasible), so the violation is
    t < t* = 1.19 mm (1 + 4.2e-4)^(-1/1.25): P = (t* - 1.18) / 0.02 ~ 0.48, not
    exactly 0.5.  The validity constraint t/(2r) <= 0.2 is violated for t > 1.188 mm
    (Table 2 rounds r to 2.97 mm: t/(2r) = 0.2003), so every sample violates one of the two.
    """
    res = T.study(TABLE2, WIRE_EDM, samples=200_000, seed=0)
    g0 = res.nominal_g["freq_low"]
    assert -1e-3 < g0 < 0
    t_star = 1.19e-3 * (1.0 / (1.0 - g0)) ** (1 / 1.25)
    p_expected = (t_star - 1.18e-3) / 0.02e-3
    se = np.sqrt(p_expected * (1 - p_expected) / res.n_valid)
    assert abs(res.p_violation["freq_low"] - p_expected) < 5 * se, (res.p_violation["freq_low"], p_expected)
    assert 0.45 < res.p_violation["freq_low"] < 0.5
    assert res.p_violation["validity"] == pytest.approx((1.20 - 1.188) / 0.02, abs=5 * se)
    assert res.p_any_violation == 1.0
    assert res.p_violation["stiffness"] == 0.0 and res.n_invalid == 0
    # spread: f ~ t^1.25, uniform t -> std(f)/f ~ 1.25 * 0.01 / 1.19 / sqrt(3)
    s = res.stats["f_mech"]
    assert s.std / s.nominal == pytest.approx(1.25 * 0.01 / 1.19 / np.sqrt(3), rel=0.01)
    assert res.sensitivities["t"]["K_eq39"] == pytest.approx(2.5, rel=1e-6)
    assert res.sensitivities["t"]["f_mech"] == pytest.approx(1.25, rel=1e-6)
    assert res.sensitivities["r"]["K_eq39"] == pytest.approx(-0.5, rel=1e-6)


def test_percentiles_within_their_resolution_of_numpy():
    tol = {"t": T.Normal(0.005e-3)}
    res = T.study(TABLE2, tol, samples=40_000, seed=2, percentiles=(1, 50, 99))
    plan = T._Plan(TABLE2, res.problem, tol, 40_000, 2, ("f_mech",))
    f = sweep.sample({"t": plan.columns(0, 40_000)["t"]}, outputs=("f_mech",))["f_mech"]
    s = res.stats["f_mech"]
    for p in (1, 50, 99):
        assert abs(s.percentiles[p] - np.percentile(f, p)) <= s.resolution
    assert s.mean == pytest.approx(f.mean(), rel=1e-13) and s.std == pytest.approx(f.std(ddof=1), rel=1e-10)


def test_invalid_samples_are_counted_not_dropped():
    """A 3-sigma band wider than t: some samples have t <= 0 (counted by reason)."""
    res = T.study(TABLE2, {"t": T.Normal(0.6e-3)}, samples=20_000, seed=0)
    # P(t <= 0) = Phi(-1.19/0.6); P(t >= 2r = 5.94 mm) is negligible
    from scipy.stats import norm

    p = norm.cdf(-1.19 / 0.6)
    assert res.invalid_reasons["not_positive"] == res.n_invalid
    assert res.n_invalid + res.n_valid == 20_000
    assert abs(res.n_invalid / 20_000 - p) < 5 * np.sqrt(p * (1 - p) / 20_000)
    assert res.stats["f_mech"].min > 0


def test_t_ge_2r_and_eps_undefined_reasons():
    """r = 2.97 +- 2.5 mm with t = 1.19 mm: t >= 2r for r <= 0.595 mm (2.5 % of the samples);
    Eqs. 18-19 are undefined for t/(2r) >= 0.7467, i.e. 0.595 < r <= 0.797 mm (4.0 %)."""
    res = T.study(TABLE2, {"r": T.Uniform(2.5e-3)}, samples=20_000, seed=0)
    n_t, n_eps = res.invalid_reasons["t_ge_2r"], res.invalid_reasons["eps_undefined"]
    assert n_t + n_eps == res.n_invalid
    lo = 2.97e-3 - 2.5e-3
    p_t = (1.19e-3 / 2 - lo) / 5e-3
    p_eps = (1.19e-3 / (2 * 0.746679810018114) - 1.19e-3 / 2) / 5e-3
    for n, p in ((n_t, p_t), (n_eps, p_eps)):
        se = np.sqrt(p * (1 - p) / 20_000)
        assert abs(n / 20_000 - p) < 5 * se, (n, p)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"tolerances": {"tt": T.Uniform(1e-5)}}, r"unknown toleranced field.*'tt'.*valid fields.*\bt \[m\]"),
        ({"samples": 0}, r"samples = 0 is invalid: allowed range is >= 1"),
        ({"samples": 1000.0}, r"samples = 1000.0 is invalid: it must be a whole number"),
        ({"samples": True}, r"whole number"),
        ({"tolerances": {"t": 0.01}}, r"must be a Uniform or Normal"),
        ({"percentiles": (50, 101)}, r"percentiles = 101.0 % at index 1 is invalid: allowed range is finite and 0 % <= percentiles <= 100 %"),
        ({"seed": -1}, r"seed = -1 is invalid: give a whole number >= 0"),
        ({"seed": "a"}, r"seed = 'a' is invalid"),
        ({"seed": 1.5}, r"seed = 1.5 is invalid"),
        ({"design": {"t": 1e-3}}, r"design must be a CPMParameters, not dict"),
        ({"backend": "ray"}, r"backend = 'ray' is invalid: allowed values are 'numpy', 'dask'"),
        ({"chunk_size": -3}, r"chunk_size = -3"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        T.study(**kwargs)


def test_negative_spread_is_rejected():
    for make in (lambda: T.Uniform(-1e-5), lambda: T.Normal(-1.0), lambda: T.plus_minus(-1e-5, "3sigma"),
                 lambda: T.Normal(float("nan"))):
        with pytest.raises(ParameterError, match="spread must be a finite number >= 0"):
            make()
    with pytest.raises(ParameterError, match="interpretation = 'gauss' is invalid: allowed values are 'uniform', '3sigma'"):
        T.plus_minus(1e-5, "gauss")


def test_plus_minus_interpretations():
    assert T.plus_minus(3e-5) == T.Uniform(3e-5)
    assert T.plus_minus(3e-5, "3sigma") == T.Normal(1e-5)


def _cli(argv):
    parser = argparse.ArgumentParser(prog="cpm3prc")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_json(capsys):
    import json

    assert _cli(["tolerance", "--tol", "t=0.01", "--samples", "5000", "--seed", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_samples"] == 5000 and out["tolerances"]["t"] == ["Uniform", pytest.approx(1e-5)]
    assert 0.4 < out["p_violation"]["freq_low"] < 0.56


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--tol", "tt=0.01"], "unknown field 'tt'; valid fields: a [mm]"),
        (["--tol", "t=-0.01"], "must be finite and >= 0"),
        (["--tol", "t=abc"], "is not a number"),
        (["--tol", "t=0.01:gauss"], "kind 'gauss'"),
        (["--samples", "0"], "0 is invalid: allowed range is >= 1"),
        (["--samples", "1.5"], "is not a whole number"),
    ],
)
def test_cli_bad_input_exits_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        _cli(["tolerance", *argv])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_tolerance_save_load_with_no_valid_sample(tmp_path):
    from cpm3prc import TABLE2
    from cpm3prc.design import tolerance

    res = tolerance.study(TABLE2, {"nu": tolerance.Uniform(100.0)}, samples=20, seed=0)
    assert res.n_valid == 0 and np.isnan(res.stats["f_mech"].min) and np.isnan(res.stats["f_mech"].max)
    path = tmp_path / "none.json"
    res.save(path)
    back = tolerance.ToleranceResult.load(path)
    assert back.n_invalid == 20 and np.isnan(back.stats["f_mech"].mean) and np.isnan(back.p_any_violation)
    assert back.nominal_g == res.nominal_g


def test_tolerance_result_save_load_round_trip(tmp_path):
    from cpm3prc import TABLE2
    from cpm3prc.design import tolerance

    res = tolerance.study(TABLE2, {"t": tolerance.plus_minus(0.01e-3)}, samples=2000, seed=3)
    path = tmp_path / "tol.json"
    res.save(path)
    back = tolerance.ToleranceResult.load(path)
    assert back.p_violation == res.p_violation and back.n_valid == res.n_valid
    assert back.stats["f_mech"] == res.stats["f_mech"] and back.tolerances == res.tolerances
    assert back.design == res.design and back.sensitivities == res.sensitivities
