import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cpm3prc import TABLE1, TABLE2, ParameterError, parasitic, statics, workspace


@given(a=st.floats(0.06, 0.16), d2=st.floats(0.0, 160e-6))
def test_e2_equals_e3_when_l1_equals_a(a, d2):
    design = TABLE2.replace(a=a, l1=a)
    e = parasitic.translations(design, d2)
    assert e.e2 == e.e3 and e.u_z == 0.0


def test_parasitic_small_angle_and_exact_form():
    d2 = 160e-6
    e = parasitic.translations(TABLE1, d2)
    assert e.e1 == pytest.approx(d2**2 / (2 * TABLE1.l), rel=1e-5)  # Eq. 12's small angle
    assert e.e1 == pytest.approx(TABLE1.l * (1 - np.cos(np.arcsin(d2 / TABLE1.l))), rel=1e-8)
    assert e.u_z == pytest.approx(e.e2 - e.e3) and e.u_z > 0  # l1 = 48 < a = 129: lever dominates
    batched = parasitic.translations(TABLE1, np.array([0.0, d2]))
    assert batched.e1[1] == e.e1 and batched.e1[0] == 0.0


def test_parasitic_bad_input():
    with pytest.raises(ParameterError, match="exceeds an arm length"):
        parasitic.translations(TABLE1, 0.2)
    with pytest.raises(ParameterError, match="not finite"):
        parasitic.translations(TABLE1, np.nan)


def test_eq39_is_energy_consistent_eq33_is_half():
    """With l2 = l1/A_p, Eq. 39 = A_p^2 (K1y + K2y + K3y) = A_p x Eq. 33."""
    design = TABLE1  # l2 = l1 / 2 already
    ks = statics.limb_stiffness(design)
    assert statics.actuation_stiffness(design, "eq39") == pytest.approx(4 * ks.total, rel=1e-12)
    assert statics.actuation_stiffness(design, "eq33") == pytest.approx(2 * ks.total, rel=1e-12)


def test_actuation_force_linear_and_batched(rng):
    F = rng.normal(size=(5, 3))
    q = rng.uniform(0, 80e-6, size=(5, 3))
    f = statics.actuation_force(TABLE2, F, q)
    assert f.shape == (5, 3)
    for i in range(5):
        assert np.allclose(statics.actuation_force(TABLE2, F[i], q[i]), f[i], rtol=1e-13)
    # At q = 0 the PZTs simply carry A_p F (J = -I exactly at the home position).
    assert np.allclose(statics.actuation_force(TABLE2, [1.0, 2.0, 3.0], np.zeros(3)), [2.0, 4.0, 6.0])


def test_actuation_force_bad_input():
    with pytest.raises(ParameterError, match=r"stiffness \(stiffness model\) = 'fea' is invalid: allowed values are 'eq33', 'eq39'; 'eq33' is Eq. 33"):
        statics.actuation_force(TABLE1, [0, 1, 0], [0, 0, 0], stiffness="fea")
    with pytest.raises(ParameterError, match="not finite"):
        statics.actuation_force(TABLE1, [0, np.nan, 0], [0, 0, 0])


def test_workspace_and_elastic_limit():
    assert workspace.workspace_volume(TABLE2) == pytest.approx((160e-6) ** 3)
    assert workspace.output_resolution(TABLE2) == pytest.approx(3.2e-9)
    lmin_paper = workspace.min_arm_length(TABLE2)
    assert workspace.min_arm_length(TABLE2, displacement="output") == pytest.approx(2 * lmin_paper)
    # Eq. 24 holds comfortably for both designs (arms >= 48 mm vs a few mm needed).
    for design in (TABLE1, TABLE2):
        assert min(design.l, design.l1, design.a) > workspace.min_arm_length(design, displacement="output")
        assert workspace.elastic_stroke_limit(design) > workspace.workspace_edge(design)
    with pytest.raises(ParameterError, match="'stroke'.*'output'"):
        workspace.min_arm_length(TABLE2, displacement="full")
    with pytest.raises(ParameterError, match="n_a"):
        workspace.min_arm_length(TABLE2, n_a=0.0)
