import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, ParameterError, dynamics, statics
from cpm3prc.design.identify import identify_mass_model, table2_on_active_set
from cpm3prc.presets import MASS_MODEL
from cpm3prc.design.problem import Problem


def test_table1_frequency_eq44():
    """Eq. 44: 12.6 Hz for Table 1, within 1 % (an identification target; see test_identify)."""
    f = dynamics.natural_frequencies(TABLE1)
    assert f.shape == (3,)
    assert f[0] == pytest.approx(12.6, rel=0.01)


def test_three_equal_frequencies_and_translation_modes(design):
    """Section 6.2: the first three modes are translations along x, y, z with the same frequency."""
    modal = dynamics.modal_analysis(design)
    assert np.allclose(modal.frequencies, modal.frequencies[0], rtol=1e-12)
    M = dynamics.mass_matrix(design)
    assert np.allclose(modal.shapes.T @ M @ modal.shapes, np.eye(3), atol=1e-12)


def test_mass_and_stiffness_positive_definite(design):
    for mat in (dynamics.mass_matrix(design), dynamics.stiffness_matrix(design)):
        assert np.allclose(mat, mat.T)
        assert np.all(np.linalg.eigvalsh(mat) > 0)


def test_eq38_coefficients_from_kinetic_energy():
    """T = 1/2 M qdot^2 with A_p = 2: translating with d counts A_p^2 = 4; a bar pivoting at one end
    with tip speed d' counts A_p^2 / 3; moving with q counts 1 (docs/theory/dynamics.md)."""
    ap2 = TABLE1.amplification**2
    translate, pivot = ap2, ap2 / 3
    # m0 and m1 translate; two lever arms pivot; m3 moves with q; four legs pivot and two translate.
    expected = (translate, translate, 2 * pivot, 1.0, 4 * pivot + 2 * translate)
    assert dynamics.MASS_COEFFICIENTS == pytest.approx(expected)


def test_frequency_uses_eq39_stiffness():
    K = dynamics.stiffness_matrix(TABLE1)[0, 0]
    assert K == pytest.approx(statics.actuation_stiffness(TABLE1, "eq39"))
    M = dynamics.mass_matrix(TABLE1)[0, 0]
    assert dynamics.natural_frequencies(TABLE1)[0] == pytest.approx(np.sqrt(K / M) / (2 * np.pi))


def test_part_masses_from_geometry_scale_with_density_and_size():
    m = dynamics.part_masses(TABLE2)
    heavier = dynamics.part_masses(TABLE2.replace(rho=2 * TABLE2.rho))
    assert np.allclose(np.array(heavier), 2 * np.array(m))
    longer = dynamics.part_masses(TABLE2.replace(a=2 * TABLE2.a))
    assert longer.m4 == pytest.approx(2 * m.m4) and longer.m0 == m.m0
    assert m.m2 == pytest.approx(TABLE2.rho * TABLE2.l1 * TABLE2.w**2)


def test_gravity_eq40():
    m = dynamics.part_masses(TABLE1)
    G = dynamics.gravity_vector(TABLE1)
    assert G[0] == 0 and G[2] == 0
    assert G[1] == pytest.approx(2 * (m.m0 + 3 * m.m1 + 6 * m.m2 + 3 * m.m3 + 6 * m.m4) * 9.80665)
    with pytest.raises(ParameterError, match="g"):
        dynamics.gravity_vector(TABLE1, g=-1.0)


def test_batched_part_masses_equal_scalar(rng):
    a = rng.uniform(0.06, 0.16, 6)
    w = rng.uniform(0.01, 0.016, 6)
    batched = dynamics.part_masses_from_dimensions(2810.0, a, a, 0.024, 0.092, w, 0.1, 5.0)
    for i in range(6):
        single = dynamics.part_masses(TABLE2.replace(a=a[i], l1=a[i], w=w[i], leg_depth=0.1, platform_ratio=5.0))
        assert np.allclose([x[i] for x in batched], single, rtol=1e-14)


def test_bad_mass_inputs():
    with pytest.raises(ParameterError, match="rho"):
        dynamics.part_masses_from_dimensions(-1.0, 0.1, 0.1, 0.02, 0.09, 0.01, 0.1, 5.0)
    with pytest.raises(ParameterError, match="M \\(mass\\)"):
        dynamics.frequency(1e5, 0.0)


# --- identification --------------------------------------------------------------------


@pytest.fixture(scope="module")
def identified():
    return identify_mass_model()


def test_identification_reruns_to_the_presets(identified):
    """The presets store the identification's result: rerunning it gives it back."""
    assert identified.leg_depth == pytest.approx(MASS_MODEL["leg_depth_mm"] * 1e-3, rel=1e-9)
    assert identified.platform_ratio_table1 == pytest.approx(MASS_MODEL["platform_ratio_table1"], rel=1e-9)
    assert identified.platform_ratio_table2 == pytest.approx(MASS_MODEL["platform_ratio_table2"], rel=1e-9)
    assert TABLE1.leg_depth == TABLE2.leg_depth == pytest.approx(identified.leg_depth, rel=1e-9)


def test_identified_constants_reproduce_their_targets(identified):
    """Each constant fixes one published number; check each is met."""
    # 12.6 Hz with K of Eq. 39 needs M = K / (2 pi 12.6)^2; eta f = 36 Hz at Table 2 likewise.
    K1 = statics.actuation_stiffness(TABLE1, "eq39")
    assert identified.mass_table1 == pytest.approx(K1 / (2 * np.pi * 12.6) ** 2, rel=1e-12)
    assert identified.mass_table1 == pytest.approx(18.1, abs=0.05)  # the 18.1 kg of the project's reading notes
    x2 = table2_on_active_set()
    K2 = statics.actuation_stiffness(Problem().design(x2), "eq39")
    assert identified.mass_table2 == pytest.approx(K2 / (2 * np.pi * 36 / 0.85) ** 2, rel=1e-12)
    problem = Problem()
    x = table2_on_active_set()[None, :]
    assert problem.eta * problem.frequency(x)[0] == pytest.approx(2 * problem.f_ctrl, rel=1e-9)


def test_table1_platform_close_to_table2_platform(identified):
    """A cross-check the identification does not impose: the two platforms come out about the
    same absolute size (Table 1: 52.1 mm, Table 2: 51.2 mm cube side)."""
    side1 = identified.platform_ratio_table1 * TABLE1.w
    side2 = identified.platform_ratio_table2 * TABLE2.w
    assert side1 == pytest.approx(side2, rel=0.03)
    # Table 1 with Table 2's platform side: 12.6 Hz is reproduced to 0.5 %.
    t1 = TABLE1.replace(platform_ratio=side2 / TABLE1.w)
    assert dynamics.natural_frequencies(t1)[0] == pytest.approx(12.6, rel=0.005)


# --- Eq. 38 for any lever ratio, and the geometric mass model (issue 9) ----------------------


def test_eq38_for_any_lever_ratio():
    """A_p = 3 on Table 1: K of Eq. 39 and M of Eq. 38 both with A_p = 3 (l2 held) give 9.50 Hz
    (docs/theory/dynamics.md); the printed coefficients assumed A_p = 2 and gave 14.24 Hz."""
    design = TABLE1.replace(amplification=3.0)
    assert dynamics.mass_coefficients(3.0) == pytest.approx((9.0, 9.0, 6.0, 1.0, 30.0))
    assert dynamics.mass_coefficients(2.0) == pytest.approx(dynamics.MASS_COEFFICIENTS)
    assert dynamics.natural_frequencies(design)[0] == pytest.approx(9.50, abs=0.005)
    # by hand: f = sqrt(K / M) / 2 pi with both at A_p = 3
    m = dynamics.part_masses(design)
    M = 9 * (m.m0 + m.m1 + 2 / 3 * m.m2 + 10 / 3 * m.m4) + m.m3
    K = statics.actuation_stiffness(design, "eq39")
    assert dynamics.natural_frequencies(design)[0] == pytest.approx(np.sqrt(K / M) / (2 * np.pi), rel=1e-12)


# --- the control model (issue 13) ---------------------------------------------------------------


def test_state_space_poles_and_dc_gain():
    import control

    zeta = 0.02
    sys = dynamics.state_space(TABLE1, zeta=zeta, inputs="pzt_force")
    assert (sys.ninputs, sys.noutputs, sys.nstates) == (3, 3, 6)
    wn = np.abs(control.poles(sys))
    f = dynamics.natural_frequencies(TABLE1)[0]
    assert np.allclose(wn / (2 * np.pi), f, rtol=1e-9)  # |pole| = omega_n for a damped oscillator
    assert np.allclose(-np.real(control.poles(sys)) / wn, zeta, rtol=1e-9)
    K = statics.actuation_stiffness(TABLE1, "eq39")
    assert np.allclose(control.dcgain(sys), TABLE1.amplification / K * np.eye(3), rtol=1e-9)  # p = A_p F / K


def test_state_space_with_the_stack_in_series_and_with_coupling():
    import control

    sys = dynamics.state_space(TABLE1)  # pzt_displacement
    K = statics.actuation_stiffness(TABLE1, "eq39")
    gain = TABLE1.amplification * TABLE1.k_pzt / (TABLE1.k_pzt + K)
    assert np.allclose(control.dcgain(sys), gain * np.eye(3), rtol=1e-9)


def test_state_space_bad_input():
    with pytest.raises(ParameterError, match="zeta"):
        dynamics.state_space(TABLE1, zeta=1.5)
    with pytest.raises(ParameterError, match="inputs = 'volts' is invalid"):
        dynamics.state_space(TABLE1, inputs="volts")
    with pytest.raises(ParameterError, match="params must be a CPMParameters"):
        dynamics.state_space({"a": 1})
