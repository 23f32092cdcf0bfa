import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from cpm3prc import TABLE1, TABLE2, ConvergenceError, ParameterError, UnreachablePositionError
from cpm3prc import kinematics as kin
from cpm3prc import workspace

D_MAX = TABLE2.amplification * TABLE2.stroke  # 160 um

strokes = hnp.arrays(float, 3, elements=st.floats(0.0, 1.0)).map(lambda u: u * D_MAX)


@given(d=strokes)
def test_forward_inverse_identity_over_workspace(d):
    """Round trip to round-off: forward stops one Newton step after |residual| <= 1e-14 l,
    so the error is set by the arithmetic of Eq. 4 (~ eps * l ~ 2e-17 m), far below 1e-15 m."""
    p = kin.forward(TABLE2, d)
    assert np.allclose(kin.inverse(TABLE2, p), d, rtol=0, atol=1e-15)
    assert workspace.contains(TABLE2, p)


@given(p=hnp.arrays(float, 3, elements=st.floats(-0.3, 0.3)).map(lambda u: u * TABLE1.l))
def test_inverse_forward_identity_geometric(p):
    """Geometric model (no stroke limit): forward(inverse(p)) = p over a large region."""
    d = kin.inverse(TABLE1, p, within_stroke=False)
    assert np.allclose(kin.forward(TABLE1, d, within_stroke=False), p, rtol=0, atol=1e-13)


@given(p=hnp.arrays(float, 3, elements=st.floats(-0.5, 0.5)).map(lambda u: u * TABLE1.l))
@settings(max_examples=50)
def test_jacobian_matches_finite_differences(p):
    jac = kin.jacobian(TABLE1, p)
    h = 1e-7
    fd = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd[:, j] = (kin.inverse(TABLE1, p + e, within_stroke=False) - kin.inverse(TABLE1, p - e, within_stroke=False)) / (2 * h)
    assert np.allclose(jac, fd, atol=1e-7), f"J = {jac}, finite differences = {fd}"


def test_printed_jacobian_is_wrong():
    """Eq. 6 as printed (J_i = x_i + l - d_i) disagrees with finite differences; x_i + l + d_i agrees."""
    p = np.array([-0.01, -0.02, -0.015])
    d = kin.inverse(TABLE1, p, within_stroke=False)
    s_printed = p + TABLE1.l - d
    s_right = p + TABLE1.l + d
    jac = kin.jacobian(TABLE1, p)
    assert jac[0, 1] == pytest.approx(-p[1] / s_right[0], rel=1e-12)
    assert abs(jac[0, 1] - (-p[1] / s_printed[0])) > 1e-4


def test_micro_motion_jacobian_is_minus_identity():
    p = kin.forward(TABLE2, np.full(3, D_MAX))
    assert np.allclose(kin.jacobian(TABLE2, p), kin.jacobian_micro(), atol=2e-3)  # |p|/l ~ 1.6e-3
    assert np.allclose(kin.jacobian(TABLE2, np.zeros(3)), -np.eye(3), atol=0)
    assert np.allclose(kin.inverse(TABLE2, -np.array([1e-6, 2e-6, 3e-6])), [1e-6, 2e-6, 3e-6], rtol=1e-4)


def test_batched_equals_scalar(rng):
    d = rng.uniform(0, D_MAX, size=(7, 2, 3))
    p = kin.forward(TABLE2, d)
    jac = kin.jacobian(TABLE2, p)
    assert p.shape == (7, 2, 3) and jac.shape == (7, 2, 3, 3)
    for i in range(7):
        for j in range(2):
            assert np.allclose(kin.forward(TABLE2, d[i, j]), p[i, j], rtol=0, atol=1e-18)
            assert np.array_equal(kin.jacobian(TABLE2, p[i, j]), jac[i, j])
            assert np.array_equal(kin.inverse(TABLE2, p[i, j]), kin.inverse(TABLE2, p)[i, j])


def test_outside_stroke_is_refused():
    with pytest.raises(UnreachablePositionError, match=r"outside the stroke 0 <= q <= Q"):
        kin.inverse(TABLE2, [-1e-3, 0.0, 0.0])  # needs d1 = 1 mm > 160 um
    with pytest.raises(UnreachablePositionError, match="stroke"):
        kin.forward(TABLE2, [0.0, 2 * D_MAX, 0.0])
    with pytest.raises(UnreachablePositionError, match="stroke"):
        kin.forward(TABLE2, [-1e-6, 0.0, 0.0])
    assert not workspace.contains(TABLE2, [-1e-3, 0.0, 0.0])


def test_geometrically_unreachable_is_refused():
    with pytest.raises(UnreachablePositionError, match=r"radius l = .*no real solution"):
        kin.inverse(TABLE1, [0.0, 0.08, 0.08], within_stroke=False)
    with pytest.raises(UnreachablePositionError):
        kin.jacobian(TABLE1, [0.2, 0.0, 0.0])
    with pytest.raises(UnreachablePositionError):
        kin.forward(TABLE1, [0.0, 0.5, 0.5], within_stroke=False)


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0]])
def test_non_finite_inputs(bad):
    with pytest.raises(ParameterError, match="not finite"):
        kin.inverse(TABLE2, bad)
    with pytest.raises(ParameterError, match="not finite"):
        kin.forward(TABLE2, bad)


def test_wrong_shape():
    with pytest.raises(ParameterError, match=r"expected \(\.\.\., 3\)"):
        kin.inverse(TABLE2, [0.0, 0.0])


def test_round_trip_at_the_point_hypothesis_found():
    """The case that once failed: converged at the tolerance edge, round trip 1.02e-15 m."""
    d = np.array([0.2265625, 0.0, 0.228515625]) * D_MAX
    assert np.max(np.abs(kin.inverse(TABLE2, kin.forward(TABLE2, d)) - d)) < 1e-16


def test_convergence_error_is_reported():
    with pytest.raises(ConvergenceError, match="did not converge"):
        kin.forward(TABLE1, [0.01, 0.01, 0.01], within_stroke=False, max_iter=1)
