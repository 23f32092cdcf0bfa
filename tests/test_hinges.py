"""Tests of cpm3prc.compliance.hinges (closed forms vs quadrature, limits, errors) and cpm3prc.cli.hinge."""

import argparse
import json

import numpy as np
import pytest
from scipy.integrate import quad

from cpm3prc import flexure
from cpm3prc.compliance import hinges
from cpm3prc.errors import FormulaDomainError, FormulaValidityWarning, ParameterError

EXACT = "exact_euler_bernoulli"
SIMPLE = "paros_weisbord_simplified"
TABLE1 = dict(E=113.8e9, nu=0.342, t=0.5e-3, r=5e-3, w=16e-3)
TABLE2 = dict(E=71.7e9, nu=0.33, t=1.19e-3, r=2.97e-3, w=10e-3)
BETAS = [1e-3, 0.01, 0.05, 0.2, 0.5, 0.9, 0.99]


def _quad(f, r):
    return quad(f, -r, r, points=[0.0], limit=500, epsabs=0.0, epsrel=1e-13)[0]


# --- closed forms against quadrature --------------------------------------------------


@pytest.mark.parametrize("beta", BETAS)
def test_notch_integrals_match_quad(beta):
    r = 3e-3
    t = 2 * r * beta
    n = hinges.notch_integrals(t, r)
    h = lambda z: float(hinges.thickness(z, t, r))  # noqa: E731
    ref = {
        "I1": _quad(lambda z: 1 / h(z), r),
        "I3": _quad(lambda z: h(z) ** -3, r),
        "J1": _quad(lambda z: z * z / h(z), r),
        "J3": _quad(lambda z: z * z / h(z) ** 3, r),
    }
    for key, q in ref.items():
        err = abs(float(getattr(n, key)) / q - 1)
        assert err < 1e-9, f"{key} at t/(2r) = {beta}: closed form vs quad rel. error {err:.3e}"


@pytest.mark.parametrize("beta", [0.01, 0.2, 0.7])
def test_compliance_matrix_matches_unit_load_integrals(beta):
    """Every 6x6 entry against the complementary-energy integral evaluated by quad."""
    E, nu, r, w = 70e9, 0.33, 2e-3, 8e-3
    t = 2 * r * beta
    G = E / (2 * (1 + nu))
    ks = hinges.SHEAR_COEFFICIENT
    h = lambda z: float(hinges.thickness(z, t, r))  # noqa: E731
    Ix = lambda z: w * h(z) ** 3 / 12  # noqa: E731
    Iy = lambda z: h(z) * w**3 / 12  # noqa: E731
    A = lambda z: w * h(z)  # noqa: E731
    d = lambda z: r - z  # noqa: E731  load point at z = +r
    ref = np.zeros((6, 6))
    ref[0, 0] = _quad(lambda z: d(z) ** 2 / (E * Iy(z)) + 1 / (ks * G * A(z)), r)
    ref[1, 1] = _quad(lambda z: d(z) ** 2 / (E * Ix(z)) + 1 / (ks * G * A(z)), r)
    ref[2, 2] = _quad(lambda z: 1 / (E * A(z)), r)
    ref[3, 3] = _quad(lambda z: 1 / (E * Ix(z)), r)
    ref[4, 4] = _quad(lambda z: 1 / (E * Iy(z)), r)
    ref[5, 5] = _quad(lambda z: 1 / (G * w * h(z) ** 3 / 3), r)
    ref[1, 3] = ref[3, 1] = _quad(lambda z: -d(z) / (E * Ix(z)), r)
    ref[0, 4] = ref[4, 0] = _quad(lambda z: d(z) / (E * Iy(z)), r)
    C = hinges.compliance_matrix(EXACT, E, nu, t, r, w)
    nz = ref != 0
    rel = np.abs(C[nz] / ref[nz] - 1)
    assert rel.max() < 1e-9, f"max rel. error {rel.max():.3e}"
    assert np.all(C[~nz] == 0)
    assert np.all(np.linalg.eigvalsh(C) > 0), "compliance matrix must be positive definite"


def test_centre_matrix_is_diagonal_and_consistent_with_end():
    """Rigid transfer of the end matrix to z = 0 gives the centre matrix."""
    p = TABLE2
    Ce = hinges.compliance_matrix(EXACT, **p)
    Cc = hinges.compliance_matrix(EXACT, **p, at="centre")
    assert np.count_nonzero(Cc - np.diag(np.diag(Cc))) == 0
    r = p["r"]
    # displacement of the centre point: u_c = u_e + theta x (c - e), c - e = (0, 0, -r);
    # wrench at the end from a wrench at the centre: M_e = M_c + (c - e) x F.
    S = np.zeros((3, 3))  # (c - e) x . as a matrix
    S[0, 1], S[1, 0] = r, -r
    T = np.eye(6)
    T[3:, :3] = S
    Cc_from_end = T.T @ Ce @ T
    scale = np.sqrt(np.outer(np.diag(Cc), np.diag(Cc)))  # entries vanish by cancellation
    err = np.max(np.abs(Cc_from_end - Cc) / scale)
    assert err < 1e-12, err


def test_smith_f_beta_is_the_exact_rotation_integral():
    """The paper's Eq. 23 f(beta) equals the exact EB integral: C = 3 f / (2 E w r^2)."""
    beta = np.array([0.01, 0.05, 0.2, 0.5, 0.9])
    E, nu, r, w = 1e9, 0.3, 1e-3, 1e-2
    c = hinges.compliance(EXACT, E, nu, 2 * r * beta, r, w)["thx_Mx"]
    smith = 3 * flexure.f_beta(beta) / (2 * E * w * r**2)
    assert np.allclose(c / smith, 1.0, rtol=1e-12, atol=0), c / smith


# --- the simplified model -------------------------------------------------------------


def test_simplified_reproduces_eq27_and_eqs18_19():
    c = hinges.compliance(SIMPLE, **TABLE1)
    k = flexure.k_rot(TABLE1["E"], TABLE1["w"], TABLE1["t"], TABLE1["r"])
    assert 1 / c["thx_Mx"] == pytest.approx(float(k), rel=1e-14)
    assert c["uz_Fz"] / c["thx_Mx"] == pytest.approx(float(flexure.eps1(TABLE1["t"], TABLE1["r"])), rel=1e-13)
    assert c["thy_My"] / c["thx_Mx"] == pytest.approx(
        float(flexure.eps2(TABLE1["t"], TABLE1["r"], TABLE1["w"])), rel=1e-13)
    assert set(c) == {"thx_Mx", "uz_Fz", "thy_My"}


@pytest.mark.parametrize(
    "beta, tol_rot, tol_axial",
    # measured: |rel. error| = 2.5e-5 / 7.6e-5 at 1e-4; 2.5e-4 / 7.7e-4 at 1e-3; 2.5e-3 / 8.2e-3 at 1e-2
    [(1e-4, 3e-5, 1e-4), (1e-3, 3e-4, 1e-3), (1e-2, 3e-3, 1e-2)],
)
def test_thin_limit_simplified_equals_exact(beta, tol_rot, tol_axial):
    p = dict(TABLE1, t=2 * TABLE1["r"] * beta)
    s = hinges.compliance(SIMPLE, **p)
    x = hinges.compliance(EXACT, **p)
    assert abs(s["thx_Mx"] / x["thx_Mx"] - 1) < tol_rot
    assert abs(s["uz_Fz"] / x["uz_Fz"] - 1) < tol_axial
    assert abs(s["thy_My"] / x["thy_My"] - 1) < tol_axial


def test_thin_limit_error_is_first_order_in_beta():
    """Relative error / beta tends to a constant (~0.25 rotation, ~0.76 axial)."""
    betas = np.array([1e-5, 1e-4])
    t = 2 * 1e-3 * betas
    s = hinges.compliance(SIMPLE, 1e9, 0.3, t, 1e-3, 1e-2)
    x = hinges.compliance(EXACT, 1e9, 0.3, t, 1e-3, 1e-2)
    slope_rot = (s["thx_Mx"] / x["thx_Mx"] - 1) / betas
    slope_ax = (s["uz_Fz"] / x["uz_Fz"] - 1) / betas
    assert np.allclose(slope_rot, 0.25, rtol=0.01), slope_rot
    assert np.allclose(slope_ax, -0.757, rtol=0.01), slope_ax


def test_simplified_at_eq20_limit_deviations():
    """At t/(2r) = 0.2: rotation +5.4 %, axial -21.5 % vs exact (Eq. 20's 10 % holds only for rotation).

    A regression snapshot of the two closed forms (both are checked against quadrature
    elsewhere); what it pins is the finding that the axial error exceeds Eq. 20's 10 %.
    """
    p = dict(TABLE2, t=0.4 * TABLE2["r"])
    s = hinges.compliance(SIMPLE, **p)
    x = hinges.compliance(EXACT, **p)
    assert s["thx_Mx"] / x["thx_Mx"] - 1 == pytest.approx(0.0542, abs=5e-4)
    assert s["uz_Fz"] / x["uz_Fz"] - 1 == pytest.approx(-0.2150, abs=5e-4)


def test_simplified_warns_beyond_eq20_and_raises_where_undefined():
    with pytest.warns(FormulaValidityWarning, match="Eq. 20"):
        hinges.compliance(SIMPLE, **dict(TABLE2, t=0.6 * TABLE2["r"]))
    with pytest.raises(FormulaDomainError, match="0.7467"):
        hinges.compliance(SIMPLE, **dict(TABLE2, t=1.6 * TABLE2["r"]))
    with pytest.raises(hinges.UndefinedEntryError, match="defines only"):
        hinges.compliance_matrix(SIMPLE, **TABLE1)


def test_no_nan_and_broadcasting():
    t = np.array([[0.3e-3], [1.0e-3]])
    w = np.array([10e-3, 12e-3, 16e-3])
    for name in hinges.MODELS:
        batch = hinges.stiffness_summary(name, 71.7e9, 0.33, t, 3e-3, w)
        for key, arr in batch.items():
            assert arr.shape == (2, 3) and np.all(np.isfinite(arr)) and np.all(arr > 0), key
            single = hinges.stiffness_summary(name, 71.7e9, 0.33, 1.0e-3, 3e-3, 12e-3)[key]
            assert arr[1, 1] == pytest.approx(float(single), rel=1e-14)


def test_scaling_laws():
    """k_rot ~ E w, k_oop ~ w^3, k_axial ~ w (exact model)."""
    a = hinges.stiffness_summary(EXACT, **TABLE2)
    b = hinges.stiffness_summary(EXACT, **dict(TABLE2, w=2 * TABLE2["w"], E=3 * TABLE2["E"]))
    assert b["k_rot"] / a["k_rot"] == pytest.approx(6.0, rel=1e-13)
    assert b["k_axial"] / a["k_axial"] == pytest.approx(6.0, rel=1e-13)
    assert b["k_rot_out_of_plane"] / a["k_rot_out_of_plane"] == pytest.approx(24.0, rel=1e-13)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(t=-1e-3), r"t \(hinge thinnest thickness\) = -0.001 m .*allowed range"),
        (dict(t=7e-3, r=3e-3), r"t \(hinge thinnest thickness\) = 0.007 m .*0 < t < 2r"),
        (dict(E=float("nan")), r"E \(Young's modulus\) = nan Pa .*allowed range"),
        (dict(nu=0.5), r"nu \(Poisson's ratio\) = 0.5 .*-1 < nu < 0.5"),
        (dict(w=0.0), r"w \(hinge width\) = 0.0 m"),
    ],
)
def test_bad_input_raises_parameter_error(change, match):
    for name in hinges.MODELS:
        with pytest.raises(ParameterError, match=match):
            hinges.compliance(name, **dict(TABLE2, **change))
    assert issubclass(ParameterError, ValueError)


def test_unknown_model_and_at():
    with pytest.raises(ParameterError, match="allowed values are 'paros_weisbord_simplified'"):
        hinges.compliance("tseytlin", **TABLE1)
    with pytest.raises(ParameterError, match="'end', 'centre'"):
        hinges.compliance(EXACT, **TABLE1, at="middle")


# --- CLI --------------------------------------------------------------------------------


def _parser():
    from cpm3prc.cli import hinge as cli_hinge

    p = argparse.ArgumentParser(prog="cpm3prc")
    sub = p.add_subparsers(dest="command", required=True)
    cli_hinge.configure_parser(sub)
    return p


def _run(argv):
    args = _parser().parse_args(argv)
    return args.func(args)


TABLE2_ARGS = ["hinge", "--t", "1.19", "--r", "2.97", "--w", "10", "--E", "71.7", "--nu", "0.33"]


def test_cli_json(capsys):
    assert _run(TABLE2_ARGS + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    models = out["models"]
    assert set(models) == set(hinges.MODELS)
    assert any("exact" in n for n in models)
    for name, vals in models.items():
        assert set(vals) == {"k_rot", "k_axial", "k_rot_out_of_plane", "sigma_per_rad"}
        ref = hinges.stiffness_summary(name, **TABLE2) if name != SIMPLE else None
        if ref is not None:
            for k in vals:
                assert vals[k] == pytest.approx(float(ref[k]), rel=1e-12)
    assert models[SIMPLE]["k_rot"] == pytest.approx(45.462, abs=5e-4)  # docs/theory/flexure.md
    assert any("Eq. 20" in n for n in out["notes"])  # t/(2r) = 0.20034 > 0.2


def test_cli_table(capsys):
    assert _run(TABLE2_ARGS) == 0
    text = capsys.readouterr().out
    assert "N m/rad" in text and "Pa/rad" in text and EXACT in text
    assert "47.9286" in text  # exact k_rot of the Table 2 hinge


def test_cli_simplified_omitted_where_undefined(capsys):
    argv = ["hinge", "--t", "5", "--r", "3", "--w", "10", "--E", "70", "--nu", "0.3", "--json"]
    assert _run(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert SIMPLE not in out["models"] and EXACT in out["models"]
    assert any(SIMPLE in n and "omitted" in n for n in out["notes"])


@pytest.mark.parametrize(
    "flag, value, match",
    [
        ("--t", "-0.5", r"t \(thinnest thickness\) = -0.5 mm is invalid; allowed range is finite and 0 < t < 2r"),
        ("--t", "6", r"t \(thinnest thickness\) = 6.0 mm is invalid for r = 2.97 mm; allowed range is 0 < t < 2r = 5.94 mm"),
        ("--t", "nan", r"t \(thinnest thickness\) = nan mm"),
        ("--E", "nan", r"E \(Young's modulus\) = nan GPa is invalid; allowed range is finite and > 0 GPa"),
        ("--nu", "0.7", r"nu \(Poisson's ratio\) = 0.7 +is invalid; allowed range is finite and -1 < nu < 0.5"),
        ("--r", "0", r"r \(notch radius\) = 0.0 mm"),
    ],
)
def test_cli_bad_input_exits_2(flag, value, match, capsys):
    argv = list(TABLE2_ARGS)
    argv[argv.index(flag) + 1] = value
    with pytest.raises(SystemExit) as exc:
        _run(argv + ["--json"])
    assert exc.value.code == 2
    import re

    err = capsys.readouterr().err
    assert re.search(match, err), err
