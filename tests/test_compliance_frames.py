"""cpm3prc.compliance.frames: the stage's bodies as frames of beams (beam_stiffness, body_frame).

The stage's network with links="frames" (its stiffness, amplification and masses) is tested
in tests/test_stage.py.
"""

import numpy as np
import pytest

from cpm3prc import TABLE2_LEVER, ParameterError, solid
from cpm3prc._rigid import MOTIONS
from cpm3prc.compliance.frames import beam_stiffness, body_frame
from cpm3prc.compliance.network import Joint, Network
from cpm3prc.compliance.stage import assemble, hinge_stiffness
from cpm3prc.solid import Body, Box

#: Where each of the six motions sits in the network's coordinates.
AT = {name: k for k, name in enumerate(MOTIONS)}


def test_cantilever_tip_deflection():
    """A uniform beam joint referred to its centre gives the cantilever's L^3/(3EI) + shear."""
    E, nu, L, w, h = 70e9, 0.33, 0.1, 0.01, 0.005
    net = Network(2)
    # beam along global z, across (local y) = global y, width (local x) = global x
    net.add(Joint(0, 1, np.array([0, 0, L / 2]), np.eye(3), beam_stiffness(E, nu, L, w, h)))
    F = 1.0
    q = net.solve({1: Network.force_at([0, 0, L], [0, F, 0])})
    tip = Network.motion_at(q[1], [0, 0, L])
    G = E / (2 * (1 + nu))
    expected = F * L**3 / (3 * E * w * h**3 / 12) + F * L / (5 / 6 * G * w * h)
    assert tip[1] == pytest.approx(expected, rel=1e-10)


def _bar(lo, hi):
    return Body("bar", "link", 0, (Box(np.array(lo, float), np.array(hi, float)),), 2700.0)


@pytest.mark.parametrize("stations", [[0.0, 0.1], [0.0, 0.03, 0.1]], ids=["two nodes", "three nodes"])
def test_frame_of_one_box_is_the_timoshenko_cantilever(stations):
    """A body of one box, clamped at one end (its first node is the ground) and loaded at the
    other, is the Euler-Bernoulli + Timoshenko cantilever, however many nodes it has; the load
    applied 5 mm off the axis acts through a rigid offset (its moment is F e)."""
    E, nu, L, b, h = 70e9, 0.33, 0.1, 0.012, 0.008  # beam along x, b along y, h along z
    body = _bar([0.0, -b / 2, -h / 2], [L, b / 2, h / 2])
    att = [(f"p{k}", 0, np.array([s, 0.0, 0.0])) for k, s in enumerate(stations)]
    fr = body_frame(body, att, 0)
    assert fr.axes == (0,) and fr.stations == (tuple(stations),)
    net = Network(len(stations))
    for joint in fr.beams(E, nu):
        net.add(joint)
    F, e = 2.0, 0.005
    tip = fr.attach[f"p{len(stations) - 1}"]
    q = net.solve({tip: Network.force_at([L, 0.0, e], [0.0, 0.0, F])})  # along z, bending across h
    G = E / (2 * (1 + nu))
    I = b * h**3 / 12
    assert Network.motion_at(q[tip], [L, 0, 0])[2] == pytest.approx(F * L**3 / (3 * E * I) + F * L / (5 / 6 * G * b * h),
                                                                       rel=1e-9)
    q = net.solve({tip: Network.force_at([L, 0.0, e], [F, 0.0, 0.0])})  # axial, and the moment F e
    assert q[tip][AT["theta_y"]] == pytest.approx(F * e * L / (E * I), rel=1e-9)  # rotation about y: M L / EI
    assert Network.motion_at(q[tip], [L, 0, 0])[0] == pytest.approx(F * L / (E * b * h), rel=1e-9)


def test_frame_nodes_sit_at_hinge_projections_and_box_junctions():
    """Table 2's output block m1 (a C-frame of two boxes): its bar facing D has nodes at the two
    R-R hinges and at the junction with the top bar; the top bar at the two lever tips and the
    junction, which both boxes share; a lever arm keeps the three nodes of links='lever_beams'."""
    g = solid.build(TABLE2_LEVER)
    asm = assemble(g, hinge_stiffness(TABLE2_LEVER, "exact_euler_bernoulli"), "frames", None)
    d = g.dims
    m1 = asm.frames["limb0.m1"]
    assert m1.axes == (2, 0)  # the bar facing D along z, the top bar along x
    top = d["zm1_top"] + d["bd"] / 2
    assert np.allclose(m1.stations[0], [-d["zR"], d["zR"], top])
    assert np.allclose(m1.stations[1], [d["xarm_out"], d["xarm_in"], d["xF"] - d["bd"]])
    assert m1.nodes[0][2] == m1.nodes[1][2] and len(m1.node_ids) == 5
    assert m1.attach["hinge:limb0.rr_hinge_upper_m1"] == m1.nodes[0][1]
    assert m1.attach["hinge:limb0.lever_tip_outer"] == m1.nodes[1][0]
    arm = assemble(g, hinge_stiffness(TABLE2_LEVER, "exact_euler_bernoulli"), "lever_beams", None).frames
    assert set(arm) == {f"limb{k}.arm_{s}" for k in range(3) for s in ("outer", "inner")}
    r = TABLE2_LEVER.r
    assert np.allclose(arm["limb0.arm_outer"].stations, [[d["zpiv"] + r, d["zin"]], [d["zin"], d["ztip"] - r]])
    assert len(arm["limb0.arm_outer"].node_ids) == 3


def test_beam_stiffness_bad_input():
    with pytest.raises(ParameterError, match=r"beam length = 0(\.0)? m is invalid: allowed range is finite and > 0 m"):
        beam_stiffness(70e9, 0.33, 0.0, 0.01, 0.01)
    with pytest.raises(ParameterError, match="beam E"):
        beam_stiffness(float("nan"), 0.33, 0.1, 0.01, 0.01)


def test_frame_of_a_disconnected_or_unattached_body_is_a_geometry_error():
    from cpm3prc.errors import GeometryError

    a, b = Box(np.zeros(3), np.array([0.1, 0.01, 0.01])), Box(np.array([0.2, 0, 0]), np.array([0.3, 0.01, 0.01]))
    two = Body("two", "link", 0, (a, b), 2700.0)
    with pytest.raises(GeometryError, match="two: its boxes do not form one connected body"):
        body_frame(two, [("p", 0, np.zeros(3)), ("q", 1, np.array([0.3, 0, 0]))], 1)
    with pytest.raises(GeometryError, match="two: box 1 carries no hinge and touches no other box"):
        body_frame(two, [("p", 0, np.zeros(3))], 1)
