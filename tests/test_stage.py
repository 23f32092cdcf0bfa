"""The compliance networks and the compliance-matrix model of the whole stage."""

import numpy as np
import pytest

import warnings

from cpm3prc import TABLE1, TABLE2, GeometryWarning, ParameterError, statics
from cpm3prc.network import Joint, Network
from cpm3prc.stage import analyse, beam_stiffness, build_network

KW = np.diag([10.0, 1e9, 1e9, 1e12, 1e12, 1e12])  # a hinge: compliant about its local x only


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


def test_parallelogram_is_4k_over_l_squared():
    """Two legs with two hinges each (Eq. 29's passive P joint): translation stiffness 4k/l^2."""
    l, sep = 0.1, 0.04
    net = Network(4)  # ground, coupler, two legs
    frame = np.column_stack([[0, 0, 1], [0, 1, 0], [1, 0, 0]])  # working axis z, along x
    for leg, y in ((2, sep / 2), (3, -sep / 2)):
        net.add(Joint(0, leg, np.array([0, y, 0]), frame, KW))
        net.add(Joint(leg, 1, np.array([l, y, 0]), frame, KW))
    q = net.solve({1: Network.force_at([l, 0, 0], [0, 1.0, 0])})
    assert 1 / q[1][4] == pytest.approx(4 * 10.0 / l**2, rel=1e-6)
    assert abs(q[1][2]) < 1e-9  # the coupler translates without rotating


def test_network_bad_input():
    net = Network(2)
    with pytest.raises(ParameterError, match="refers to body 5"):
        net.add(Joint(0, 5, np.zeros(3), np.eye(3), KW))
    with pytest.raises(ParameterError, match="finite 6x6"):
        net.add(Joint(0, 1, np.zeros(3), np.eye(3), np.ones((3, 3))))


TABLE2_LEVER = TABLE2.replace(l2=TABLE2.l1 / TABLE2.amplification)


@pytest.mark.parametrize("design", [TABLE1, TABLE2_LEVER], ids=["TABLE1", "TABLE2 l2=l1/A_p"])
def test_prb_limit_reproduces_eq39(design):
    """With only Eq. 27's working-axis compliance and rigid links, the network is the PRB model:
    actuation stiffness = Eq. 39 (with l2 = l1 / A_p) and output/input = A_p, no parasitic motion."""
    res = analyse(design, "prb", links="rigid")
    assert np.allclose(res.actuation_stiffness, statics.actuation_stiffness(design, "eq39"), rtol=1e-3)
    assert np.allclose(res.amplification, design.amplification, rtol=1e-6)
    par = res.parasitic_at_full_stroke()
    # zero up to the conditioning of the "rigid" (x 1e6) directions: 1e-6 of the stroke
    assert abs(par["u_x"]) < 1e-6 * par["u_y"] and abs(par["u_z"]) < 1e-6 * par["u_y"]


def test_three_limbs_are_symmetric_and_platform_compliance_symmetric():
    res = analyse(TABLE1)
    assert np.allclose(res.actuation_stiffness, res.actuation_stiffness[0], rtol=1e-7)
    C = res.platform_compliance
    assert np.allclose(C, C.T, rtol=1e-6, atol=1e-12 * np.abs(C).max())
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) > 0)


def test_lever_follows_amplification_and_warns_when_params_l2_disagrees():
    """The geometry builds the lever with l2 = l1/A_p; TABLE2's held l2 = 24 mm is not used, and
    a GeometryWarning says so, once, at the caller's line."""
    with pytest.warns(GeometryWarning, match=r"l1/l2 = 5 != A_p = 2") as caught:
        res = analyse(TABLE2, "prb", links="rigid")
    geometry = [w for w in caught if issubclass(w.category, GeometryWarning)]
    assert len(geometry) == 1 and geometry[0].filename == __file__
    assert np.allclose(res.amplification, 2.0, rtol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        analyse(TABLE1)


def test_lever_from_params_l2_when_asked_amplifies_by_l1_over_l2():
    from cpm3prc.geometry import Layout

    with pytest.warns(GeometryWarning, match=r"amplifies by l1/l2 = 5, not by A_p = 2"):
        res = analyse(TABLE2, "prb", links="rigid", layout=Layout(lever="params"))
    # PRB "rigid" directions are stage._RIGID times stiffer than the working axis: the limit holds to
    # about 1 / _RIGID (3e-6 measured at 1e4 for this long lever)
    from cpm3prc.stage import _RIGID

    assert np.allclose(res.amplification, 5.0, rtol=0.1 / _RIGID)
    with pytest.warns(GeometryWarning):
        build_network(TABLE2, layout=Layout(lever="params"))


def test_exact_hinges_and_flexible_levers_soften_the_stage():
    prb = analyse(TABLE2_LEVER, "prb", links="rigid").actuation_stiffness[1]
    stress = dict(hinge_state="plane_stress")
    exact_rigid = analyse(TABLE2_LEVER, links="rigid", **stress).actuation_stiffness[1]
    exact_beams = analyse(TABLE2_LEVER, **stress).actuation_stiffness[1]
    strain = analyse(TABLE2_LEVER, hinge_state="plane_strain").actuation_stiffness[1]
    assert exact_beams < exact_rigid < prb  # off-axis compliance, then lever bending
    assert strain == pytest.approx(exact_beams, rel=0.2) and strain > exact_beams


def test_default_hinge_state_is_plane_strain_for_exact_hinges_and_stress_for_prb():
    """The 3D solid FE of one hinge is closer to plane strain (docs/fe3d.md); Eq. 27 keeps E."""
    assert analyse(TABLE1).hinge_state == "plane_strain"
    assert analyse(TABLE1, "prb").hinge_state == "plane_stress"
    assert analyse(TABLE1).actuation_stiffness[1] == pytest.approx(
        analyse(TABLE1, hinge_state="plane_strain").actuation_stiffness[1], rel=1e-12)


def test_bad_options():
    with pytest.raises(ParameterError, match="hinge_model = 'fea' is not known"):
        analyse(TABLE1, "fea")
    with pytest.raises(ParameterError, match="links"):
        build_network(TABLE1, links="flexible")
    with pytest.raises(ParameterError, match="hinge_state"):
        analyse(TABLE1, hinge_state="3d")


# --- the goals against the paper's FEA (Sec. 3.2, 7.3, Fig. 17) --------------------

FEA_STIFFNESS = {"TABLE1": 136.0e3, "TABLE2": 128.6e3}  # N/m
FEA_PARASITIC_UX, FEA_PARASITIC_UZ, FEA_WORKSPACE = 10.9e-6, 0.6e-6, 141e-6  # m, Table 2


@pytest.mark.xfail(
    strict=True,
    reason="measured on the parametric geometry with the default plane-strain hinges: actuation stiffness "
    "128.6 N/mm vs FEA 136.0 (-5.5 %) for Table 1 and 159.0 vs 128.6 (+23.6 %) for Table 2 (l2 = l1/A_p); "
    "plane stress gives -16.5 % / +11.6 %: no one setting is within 10 % for both; the 3D FE of the same "
    "geometry puts the compliance the network misses in its links and blocks (docs/fe3d.md)",
)
def test_compliance_model_stiffness_within_10_percent_of_fea():
    for name, design in (("TABLE1", TABLE1), ("TABLE2", TABLE2_LEVER)):
        k = analyse(design).actuation_stiffness[1]
        assert abs(k / FEA_STIFFNESS[name] - 1) <= 0.10, (name, k)


@pytest.mark.xfail(
    strict=True,
    reason="measured on the parametric geometry: parasitic u_x at full stroke 0.42 um vs FEA 10.9 um (26x "
    "low): the symmetric, linear model has little coupling into x (docs/theory/stage.md)",
)
def test_compliance_model_parasitic_ux_within_factor_2_of_fea():
    ux = abs(analyse(TABLE2_LEVER).parasitic_at_full_stroke(1)["u_x"])
    assert FEA_PARASITIC_UX / 2 <= ux <= 2 * FEA_PARASITIC_UX, ux


@pytest.mark.xfail(
    strict=True,
    reason="measured on the parametric geometry: parasitic u_z at full stroke 0.222 um vs FEA 0.6 um (2.7x "
    "low; the earlier layout without hinge blanks or lever offsets gave 0.67): the R-R legs and the P joint "
    "of this serial layout nearly cancel in z (docs/theory/stage.md)",
)
def test_compliance_model_uz_within_factor_2_of_fea():
    uz = abs(analyse(TABLE2_LEVER).parasitic_at_full_stroke(1)["u_z"])
    assert FEA_PARASITIC_UZ / 2 <= uz <= 2 * FEA_PARASITIC_UZ, uz


def test_compliance_model_workspace_near_fea():
    """What the model does reach: the workspace edge within 5 % (lever bending lowers A_p)."""
    res = analyse(TABLE2_LEVER)
    assert res.amplification[1] * TABLE2.stroke == pytest.approx(FEA_WORKSPACE, rel=0.05)
