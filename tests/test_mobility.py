"""Screw-theory mobility (Sec. 4.1, ref. [16]) from the geometry's joint axes."""

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2_LEVER, ParameterError
from cpm3prc._rigid import ROTATION, TRANSLATION
from cpm3prc.compliance import mobility
from cpm3prc.solid import build


def test_reciprocal_product_of_basic_screws():
    # a force along x through the origin does no work on a rotation about x or on translations y, z
    Fx = np.array([1.0, 0, 0, 0, 0, 0])
    assert mobility.reciprocal_product(Fx, mobility.revolute([1, 0, 0], [0, 0, 0])) == 0
    assert mobility.reciprocal_product(Fx, mobility.prismatic([0, 1, 0])) == 0
    assert mobility.reciprocal_product(Fx, mobility.prismatic([1, 0, 0])) == 1
    # a couple about z does work only on a rotation about z
    Mz = np.array([0, 0, 0, 0, 0, 1.0])
    assert mobility.reciprocal_product(Mz, mobility.revolute([0, 0, 1], [5, 3, 0])) == 1
    assert mobility.reciprocal_product(Mz, mobility.prismatic([0, 0, 1])) == 0


def test_two_parallel_revolutes_span_a_rotation_and_a_translation():
    a = mobility.revolute([0, 0, 1], [0, 0, 0])
    b = mobility.revolute([0, 0, 1], [1, 0, 0])
    S = mobility.span([a, b])
    assert S.shape == (6, 2)
    ty = mobility.prismatic([0, 1, 0])
    assert np.linalg.matrix_rank(np.column_stack([S, ty]), tol=1e-9) == 2  # a - b is a translation along y


@pytest.mark.parametrize("design", [TABLE1, TABLE2_LEVER], ids=["TABLE1", "TABLE2_LEVER"])
def test_each_parallelogram_is_a_p_joint_along_the_expected_axis(design):
    g = build(design)
    for limb in range(3):
        R = np.linalg.matrix_power(np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]), limb)
        for legs, axis in ((("arm_outer", "arm_inner"), R @ [1, 0, 0]),
                           (("rr_leg_upper", "rr_leg_lower"), R @ [0, 0, 1]),
                           (("p_leg_upper", "p_leg_lower"), R @ [0, 1, 0])):
            T = mobility.parallelogram_twists(g, limb, legs)
            assert T.shape == (6, 1), legs
            assert np.allclose(T[ROTATION, 0], 0, atol=1e-9)  # no rotation
            assert abs(abs(T[TRANSLATION, 0] @ axis) - 1) < 1e-9


@pytest.mark.parametrize("reading, n_twists, n_wrenches", [("parallelograms", 3, 3), ("prpr", 4, 2)])
def test_platform_has_three_translations(reading, n_twists, n_wrenches):
    res = mobility.platform_mobility(TABLE1, reading)
    assert res.dof == 3 and res.kinds == ("3 translations",) and res.pure_translations
    assert res.actuated_locked_dof == 0
    for T, W in zip(res.limb_twists, res.limb_wrenches):
        assert T.shape[1] == n_twists and W.shape[1] == n_wrenches
        assert np.allclose(W[:3], 0, atol=1e-9)  # constraint wrenches [f; m] are pure couples
        for w in W.T:  # reciprocal to every twist of the limb
            for t in T.T:
                assert abs(mobility.reciprocal_product(w, t)) < 1e-9


def test_c_joint_equivalence_of_fig3g():
    eq = mobility.c_joint_equivalence(TABLE1)
    assert eq["equal"] and eq["prpr_equals_prc"]
    assert abs(abs(eq["axis"] @ eq["p_direction"]) - 1) < 1e-12  # the P is parallel to the R axis


def test_compliance_network_has_three_soft_translations_and_three_stiff_rotations():
    chk = mobility.compliance_check(TABLE1)
    assert chk["soft_are_translations"] and chk["stiff_are_rotations"]
    assert chk["stiffness_ratio"] > 100
    # the soft compliance is the PZT-free translation compliance 1 / (K_eq39-like / A_p^2) scale
    assert 1e-5 < min(chk["soft_compliances_m_per_N"]) < 1e-4


def test_bad_input():
    with pytest.raises(ParameterError, match="reading = 'rrr' is invalid: allowed values are 'parallelograms', 'prpr'"):
        mobility.platform_mobility(TABLE1, "rrr")
    with pytest.raises(ParameterError, match="needs a CPMParameters or a StageGeometry"):
        mobility.platform_mobility({"a": 1})
    with pytest.raises(ParameterError, match="length"):
        mobility.compliance_check(TABLE1, length=-1.0)


def test_negative_control_a_trapezoid_is_not_a_p_joint():
    """Two R-R legs that are not parallel (a trapezoid four-bar): the coupler's twist is a rotation
    about the instantaneous centre where the legs' lines meet, not a translation; so the
    analysis can tell a parallelogram from what is not one."""
    z = [0, 0, 1]
    leg1 = [mobility.revolute(z, [0, 0, 0]), mobility.revolute(z, [0.1, 0.0, 0])]
    leg2 = [mobility.revolute(z, [0, 0.04, 0]), mobility.revolute(z, [0.1, 0.06, 0])]
    T = mobility.intersection(leg1, leg2)
    assert T.shape == (6, 1)
    assert np.linalg.norm(T[ROTATION, 0]) > 0.1  # a rotation
    # and a parallelogram gives a translation
    leg2p = [mobility.revolute(z, [0, 0.04, 0]), mobility.revolute(z, [0.1, 0.04, 0])]
    Tp = mobility.intersection(leg1, leg2p)
    assert np.allclose(Tp[ROTATION, 0], 0, atol=1e-12)


def test_bad_limb_and_layout():
    g = build(TABLE1)
    for limb in (5, -1, 1.5, True):
        with pytest.raises(ParameterError, match=r"limb = .* is invalid: .*allowed range (is )?0 \.\. 2"):
            mobility.limb_twists(g, limb)
    with pytest.raises(ParameterError, match="already has its layout"):
        from cpm3prc.solid import Layout

        mobility.platform_mobility(g, layout=Layout())
