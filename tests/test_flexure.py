import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cpm3prc import TABLE1, TABLE2, FormulaDomainError, FormulaValidityWarning, ParameterError, flexure

pos = st.floats(min_value=1e-4, max_value=1e-2)


@given(E=st.floats(1e9, 5e11), w=pos, t=pos, r=pos, s=st.floats(0.2, 5.0))
def test_k_scaling_law(E, w, t, r, s):
    """k is linear in E and w, ~ t^2.5 and ~ r^-0.5 (Eq. 27)."""
    k = flexure.k_rot(E, w, t, r)
    assert flexure.k_rot(s * E, w, t, r) == pytest.approx(s * k, rel=1e-12)
    assert flexure.k_rot(E, s * w, t, r) == pytest.approx(s * k, rel=1e-12)
    assert flexure.k_rot(E, w, s * t, r) == pytest.approx(s**2.5 * k, rel=1e-12)
    assert flexure.k_rot(E, w, t, s * r) == pytest.approx(s**-0.5 * k, rel=1e-12)


def test_k_thin_hinge_matches_bending_stress_limit():
    """For beta -> 0, Eq. 22 tends to the beam value sigma = 6 k alpha / (w t^2) built on Eq. 27."""
    E, w, t, r = 70e9, 10e-3, 0.01e-3, 5e-3
    k = flexure.k_rot(E, w, t, r)
    sigma_beam = 6 * k * 1e-3 / (w * t**2)
    assert flexure.sigma_max(E, t, r, 1e-3) == pytest.approx(sigma_beam, rel=0.01)


def test_eps_ratio_and_sign():
    t, r, w = 1.19e-3, 2.97e-3, 10e-3
    assert flexure.eps2(t, r, w) == pytest.approx(12 / w**2 * flexure.eps1(t, r), rel=1e-14)
    assert flexure.eps1(t, r) > 0


def test_eps_at_table2_in_paper_units():
    """Eq. 45's epsilon terms in mm^2 and -: eps1 = (t^2/9)(2 - (2+pi)/pi sqrt(t/r)) with t, r in mm."""
    t, r = 1.19, 2.97
    expected = t**2 / 9 * (2 - (2 + np.pi) / np.pi * np.sqrt(t / r))
    assert flexure.eps1(t * 1e-3, r * 1e-3) * 1e6 == pytest.approx(expected, rel=1e-12)


def test_batched_equals_scalar(rng):
    t = rng.uniform(0.3e-3, 2e-3, size=(4, 5))
    r = rng.uniform(2e-3, 6e-3, size=(4, 5))
    w = rng.uniform(10e-3, 16e-3, size=(5,))
    batched = flexure.k_rot(71.7e9, w, t, r)
    assert batched.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            assert batched[i, j] == flexure.k_rot(71.7e9, w[j], t[i, j], r[i, j])
    eb = flexure.eps2(t, r, w)
    assert eb[2, 3] == flexure.eps2(t[2, 3], r[2, 3], w[3])


def test_f_beta_domain():
    assert np.isfinite(flexure.f_beta(np.array([1e-6, 0.05, 1.0, 2.29]))).all()
    for bad in (0.0, -0.1, 2.3, 5.0, np.nan):
        with pytest.raises(FormulaDomainError, match=r"beta .* 0 < beta < 2.3"):
            flexure.f_beta(bad)


def test_validity_warning_eq20():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert flexure.check_validity(TABLE1.t, TABLE1.r)  # 0.05: fine, silent
        flexure.stiffness_ratios(TABLE1)
    with pytest.warns(FormulaValidityWarning, match=r"t/\(2r\) = 0.3 exceeds 0.2 \(Eq. 20\)"):
        assert not flexure.check_validity(0.6e-3, 1e-3)
    # Table 2 as printed (1.19 / 5.94 = 0.2003) sits just above the limit: it warns, honestly.
    with pytest.warns(FormulaValidityWarning):
        flexure.stiffness_ratios(TABLE2)


@pytest.mark.parametrize("bad", [0.0, -1e-3, np.nan, np.inf])
def test_formula_inputs_checked(bad):
    with pytest.raises(ParameterError, match=r"t \(hinge thickness\) = .* m is invalid: allowed range"):
        flexure.k_rot(70e9, 1e-2, bad, 3e-3)
    with pytest.raises(ParameterError):
        flexure.p_cr(70e9, 1e-2, 1e-3, bad)


def test_buckling_lower_bound_and_stroke():
    assert flexure.buckling_load(TABLE1) == pytest.approx(468.0, abs=0.5)
    assert flexure.buckling_stroke(TABLE1, 136e3) == pytest.approx(3.44e-3, abs=0.005e-3)
    with pytest.raises(ParameterError, match="stiffness"):
        flexure.buckling_stroke(TABLE1, 0.0)


def test_allowable_rotation_consistent_with_stress():
    alpha = flexure.allowable_rotation(TABLE1, n_a=1.25)
    assert flexure.sigma_max(TABLE1.E, TABLE1.t, TABLE1.r, alpha) == pytest.approx(TABLE1.sigma_y / 1.25)
