"""The parametric solid model of the stage (cpm3prc.solid: layout, parts, construction, mass, checks)."""

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, TABLE2_LEVER, GeometryWarning, ParameterError, dynamics, statics
from cpm3prc.compliance import stage
from cpm3prc.errors import GeometryError
from cpm3prc.solid import LAYOUT_SOURCES, Box, Layout, build, stage_effective_mass

DESIGNS = [TABLE1, TABLE2_LEVER]
IDS = ["TABLE1", "TABLE2 l2=l1/A_p"]


@pytest.fixture(params=DESIGNS, ids=IDS)
def geom(request):
    return build(request.param)


def test_counts_and_names(geom):
    """Three limbs of 13 hinges (4 P joint, 4 R-R legs, 5 amplifier: Fig. 6), six fixing holes (Sec. 7.3)."""
    assert len(geom.hinges) == 39 and len(geom.holes) == 6 and len(geom.pzt) == 3
    assert len({h.name for h in geom.hinges}) == 39 and len({b.name for b in geom.bodies}) == len(geom.bodies)
    assert geom.body("platform").kind == "platform"
    assert np.allclose(geom.reference_point, 0.0)
    with pytest.raises(ParameterError, match="no body named 'nothing'"):
        geom.body("nothing")


def test_paper_lengths_are_hinge_centre_distances(geom):
    """Sec. 3.2: l, a, l1, l2 are distances between the centres of the notch hinges concerned."""
    p = geom.params
    h = {x.name: x for x in geom.hinges}
    dist = lambda a, b: float(np.linalg.norm(h[a].centre - h[b].centre))  # noqa: E731
    for limb in range(3):
        pre = f"limb{limb}."
        assert dist(pre + "p_hinge_upper_platform", pre + "p_hinge_upper_D") == pytest.approx(p.l, rel=1e-12)
        assert dist(pre + "rr_hinge_upper_D", pre + "rr_hinge_upper_m1") == pytest.approx(p.a, rel=1e-12)
        assert dist(pre + "lever_pivot_outer", pre + "lever_tip_outer") == pytest.approx(p.l1, rel=1e-12)
        assert dist(pre + "lever_pivot_outer", pre + "lever_pivot_inner") == pytest.approx(p.l3, rel=1e-12)
        # the input arm, measured along the arm: l2 = l1 / A_p
        piv, inp = h[pre + "lever_pivot_outer"], h[pre + "lever_input"]
        along = float((inp.centre - piv.centre) @ piv.along)
        assert along == pytest.approx(p.l1 / p.amplification, rel=1e-12)
        # R-R legs b apart
        assert dist(pre + "rr_hinge_upper_D", pre + "rr_hinge_lower_D") == pytest.approx(p.b, rel=1e-12)


def test_limb_axes_meet_at_the_reference_point(geom):
    """Step 1 of Sec. 3.1: the three actuation axes intersect at one point (the platform's P).

    The limb axes (the lines of the three output blocks' motion, through the middle of each
    limb's R-R legs and P joint) pass through P and are mutually orthogonal; each PZT pushes
    along its limb's axis, offset from it by the lever (the same offset for the three limbs)."""
    for limb, seat in enumerate(geom.pzt):
        hs = {h.name.split(".", 1)[1]: h for h in geom.hinges if h.limb == limb}
        mid_rr = 0.5 * (hs["rr_hinge_upper_m1"].centre + hs["rr_hinge_lower_m1"].centre)
        mid_p = 0.5 * (hs["p_hinge_upper_D"].centre + hs["p_hinge_lower_D"].centre)
        for point in (mid_rr, mid_p):  # on the limb axis through P: no component across it
            assert np.linalg.norm(point - (point @ seat.axis) * seat.axis) < 1e-12
        off = seat.contact - (seat.contact @ seat.axis) * seat.axis
        off0 = geom.pzt[0].contact - (geom.pzt[0].contact @ geom.pzt[0].axis) * geom.pzt[0].axis
        assert np.linalg.norm(off) == pytest.approx(np.linalg.norm(off0), rel=1e-12)
    axes = np.array([s.axis for s in geom.pzt])
    assert np.allclose(np.abs(axes), np.eye(3))


def test_mass_properties_of_a_box_and_a_body(geom):
    b = Box(np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.02, 0.01]))
    assert b.volume == pytest.approx(2e-5)
    J = b.inertia(2.0)
    assert J[0, 0] == pytest.approx(2.0 / 12 * (0.02**2 + 0.01**2))
    # every body: positive mass, symmetric positive-definite inertia, M_6x6 symmetric PSD with mass m
    for body in geom.bodies:
        assert body.mass > 0
        assert np.allclose(body.inertia, body.inertia.T)
        assert np.all(np.linalg.eigvalsh(body.inertia) > 0)
        M = body.mass_matrix()
        assert np.allclose(M, M.T) and M[0, 0] == pytest.approx(body.mass)  # u_x: [u; theta]
        assert np.all(np.linalg.eigvalsh(M) > -1e-12 * np.abs(M).max())
    # the whole solid: bodies and hinges; hinges are blank minus two semicircles
    h = geom.hinges[0]
    assert h.volume == pytest.approx(h.w * (2 * h.r * (h.t + 2 * h.r) - math.pi * h.r**2))
    assert geom.volume == pytest.approx(sum(b.volume for b in geom.bodies) + sum(x.volume for x in geom.hinges))
    assert geom.mass == pytest.approx(geom.params.rho * geom.volume)


def test_inertia_of_a_body_with_a_hole_against_a_fine_sum():
    """Box minus cylinder: the tensor against a brute-force voxel sum of the same solid."""
    g = build(TABLE1)
    base = g.body("limb0.base")
    hole = base.holes[0]
    # a 24 mm x w x 20 mm block of the fixing bar around the hole, voxels of 0.12 mm
    lo = hole.centre - np.array([0.012, 0.008, 0.010])
    box = Box(lo, hole.centre + np.array([0.012, 0.008, 0.010]))
    n = 200
    xs = [np.linspace(lo, hi, n, endpoint=False) + (hi - lo) / (2 * n) for lo, hi in zip(box.lo, box.hi)]
    X, Y, Z = np.meshgrid(*xs, indexing="ij")
    P = np.stack([X, Y, Z], -1).reshape(-1, 3)
    rel = P - hole.centre
    radial = rel - np.outer(rel @ hole.axis, hole.axis)
    keep = np.linalg.norm(radial, axis=1) > hole.diameter / 2
    dv = np.prod((box.hi - box.lo) / n)
    Pk = P[keep]
    m = base.rho * dv * len(Pk)
    from cpm3prc.solid import Body
    single = Body("t", "ground", 0, (box,), base.rho, (hole,))
    assert single.mass == pytest.approx(m, rel=2e-3)
    c = Pk.mean(axis=0)
    assert np.allclose(single.centroid, c, atol=1e-5)
    d = Pk - c
    J = base.rho * dv * (np.sum(d * d) * np.eye(3) - d.T @ d)
    assert np.allclose(single.inertia, J, rtol=5e-3, atol=5e-3 * np.abs(J).max())


def test_sound_designs_pass_the_check(geom):
    assert geom.check() == []


@pytest.mark.parametrize(
    "change, kind, parts",
    [
        (dict(b=8e-3), "overlap", "rr_leg_upper and limb0.rr_leg_lower overlap by 2.5 mm"),
        (dict(l3=5e-3), "overlap", "limb0.arm_outer and limb0.arm_inner overlap"),
        (dict(l=9e-3), "notch_fit", r"l \(P-joint legs\) = 9 mm leaves -1 mm of link"),
    ],
)
def test_interfering_designs_raise_a_clear_geometry_error(change, kind, parts):
    with pytest.raises(GeometryError, match=parts):
        build(TABLE1.replace(**change))
    found = build(TABLE1.replace(**change), check=False).check(raise_on_error=False)
    assert any(f.kind == kind and f.size > 0 for f in found)


def test_thin_walls_and_contacts_are_found():
    with pytest.raises(GeometryError, match=r"fixing_hole_0 leaves a wall of 0.5 mm in limb0.base, thinner than "
                                            r"layout.min_wall = 1 mm"):
        build(TABLE1, Layout.from_display_units(hole_diameter=19.0))
    # no clearance between the lever and the output frame: the two touch without a hinge
    found = build(TABLE1, Layout.from_display_units(clearance=1e-9), check=False).check(raise_on_error=False)
    assert any(f.kind in ("contact", "overlap") for f in found)


def test_misplaced_and_coinciding_fixing_holes_are_found():
    found = build(TABLE1, Layout(hole_edge_distance=0.9), check=False).check(raise_on_error=False)
    assert any("lies outside limb0.base" in f.message for f in found)
    half = (build(TABLE1).dims["xbase1"] - build(TABLE1).dims["xbase0"]) / 2
    found = build(TABLE1, Layout(hole_edge_distance=half), check=False).check(raise_on_error=False)
    assert any("fixing_hole_0 and limb0.fixing_hole_1 leave" in f.message for f in found)


def test_layout_refuses_what_is_not_a_length():
    for bad in (True, "2", b"2", [1.0]):
        with pytest.raises(ParameterError, match="is not a length"):
            Layout(clearance=bad)
    with pytest.raises(ParameterError, match=r"Layout.clearance = '2' is not a length: give a number in mm"):
        Layout.from_display_units(clearance="2")
    with pytest.raises(ParameterError, match=r"<= 1 m"):
        Layout(platform_side=10.0)


def test_geometry_is_read_only():
    g = build(TABLE1)
    with pytest.raises(ValueError):
        g.hinges[0].centre[0] = 1.0
    with pytest.raises(ValueError):
        g.bodies[0].boxes[0].lo[0] = 1.0
    with pytest.raises(TypeError):
        g.dims["s"] = 1.0


def test_effective_mass_uses_the_lever_as_built():
    """With Layout(lever="params") TABLE2's lever amplifies by l1/l2 = 5: the effective mass follows,
    and matches the network's modes in the PRB limit as for A_p."""
    layout = Layout(lever="params")
    with pytest.warns(GeometryWarning):
        M = stage_effective_mass(TABLE2, layout)
        K = stage.analyse(TABLE2, "paros_weisbord_simplified", links="rigid", layout=layout).actuation_stiffness[1]
        f_net = stage.modes(TABLE2, 1, hinge_model="paros_weisbord_simplified", links="rigid", layout=layout).frequencies[0]
    assert np.sqrt(K / M) / (2 * np.pi) == pytest.approx(f_net, rel=5e-3)
    with pytest.raises(ParameterError, match="stage_effective_mass needs a CPMParameters"):
        stage_effective_mass({"a": 1.0})
    with pytest.raises(ParameterError, match="layout must be"):
        stage_effective_mass(TABLE1, {"clearance": 1e-3})


def test_arm_shorter_than_its_stroke_is_found():
    tiny = TABLE1.replace(stroke=0.03)  # output stroke A_p Q = 60 mm > l1 = 48 mm
    found = build(tiny, check=False).check(raise_on_error=False)
    assert any(f.kind == "short_arm" and "l1 (lever arm)" in f.message for f in found)
    with pytest.raises(GeometryError, match="not longer than the stroke it carries"):
        build(tiny)


def test_layout_fields_validate_and_say_where_they_come_from():
    for name, src in LAYOUT_SOURCES.items():
        assert src and ("rule" in src or "Sec." in src or "ISO" in src or "Fig." in src), name
    with pytest.raises(ParameterError, match=r"invalid Layout: clearance \(gap between parts .*\) = -1.0 m is invalid: allowed range is finite and > 0 and <= 1 m"):
        Layout(clearance=-1.0)
    with pytest.raises(ParameterError, match=r"unknown field\(s\) 'depth' for Layout"):
        Layout(depth=1.0)
    with pytest.raises(ParameterError, match="layout must be a cpm3prc.solid.Layout"):
        build(TABLE1, {"clearance": 1e-3})
    with pytest.raises(ParameterError, match="params must be a CPMParameters"):
        build({"a": 0.1})
    assert Layout.from_display_units(pzt_length=68).pzt_length == pytest.approx(0.068)


def test_lever_follows_the_amplification_unless_asked():
    with pytest.warns(GeometryWarning, match="builds the lever with l2 = l1/A_p = 60 mm"):
        g = build(TABLE2)
    assert g.dims["l2"] == pytest.approx(0.06)
    with pytest.warns(GeometryWarning, match="amplifies by l1/l2 = 5"):
        g = build(TABLE2, Layout(lever="params"))
    assert g.dims["l2"] == pytest.approx(0.024)
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        build(TABLE1)
        build(TABLE1, Layout(lever="params"))


def test_profiles_areas_are_rectangles_minus_notches(geom):
    for prof in geom.profiles:
        rect = sum((u1 - u0) * (v1 - v0) for u0, u1, v0, v1 in prof.rects)
        assert prof.area == pytest.approx(rect - sum(math.pi * r * r / 2 for *_, r in prof.notches)
                                          - sum(math.pi * r * r for *_, r in prof.holes))
        assert prof.area > 0
    names = sorted(p.name for p in geom.profiles)
    assert names == sorted(f"limb{k}_{pl}" for k in range(3) for pl in "PA")


def test_network_built_from_the_geometry_reproduces_eq39_in_the_prb_limit():
    """The issue's limiting case: rigid links and the paper's hinge formula give Eq. 39 to 0.1 %."""
    for design in DESIGNS:
        res = stage.analyse(design, "paros_weisbord_simplified", links="rigid")
        assert np.allclose(res.actuation_stiffness, statics.actuation_stiffness(design, "eq39"), rtol=1e-3)


def test_vectorised_effective_mass_matches_the_network_modes_in_the_prb_limit():
    """Eq. 38 completed from the solids = the network's modal analysis with PRB hinges and rigid
    links (the same kinetic energy), to 0.5 %."""
    for design in DESIGNS:
        M = stage_effective_mass(design)
        f = np.sqrt(statics.actuation_stiffness(design, "eq39") / M) / (2 * np.pi)
        modes = stage.modes(design, 3, hinge_model="paros_weisbord_simplified", links="rigid")
        assert modes.frequencies == pytest.approx(np.full(3, f), rel=5e-3)


def test_vectorised_effective_mass_broadcasts():
    fields = ("rho", "t", "r", "w", "a", "b", "l", "l1", "l2", "l3", "amplification")
    a = np.array([0.08, 0.10, 0.12])
    ns = SimpleNamespace(**{k: getattr(TABLE2_LEVER, k) for k in fields})
    ns.a = a
    ns.l1 = a
    M = stage_effective_mass(ns)
    assert M.shape == (3,)
    for k in range(3):
        assert M[k] == pytest.approx(stage_effective_mass(TABLE2_LEVER.replace(a=a[k], l1=a[k], l2=a[k] / 2)), rel=1e-12)


def test_geometric_masses_are_plausible_and_lighter_than_identified():
    """The geometric stage weighs a few kg (the identified model's 18.1 kg / 7.25 kg effective
    masses came from 123 mm-deep legs)."""
    g1, g2 = build(TABLE1), build(TABLE2_LEVER)
    assert 1.0 < g1.mass < 10.0 and 0.3 < g2.mass < 5.0
    assert stage_effective_mass(TABLE1) < dynamics.mass_matrix(TABLE1)[0, 0]
    assert stage_effective_mass(TABLE2_LEVER) < dynamics.mass_matrix(TABLE2)[0, 0]


def test_docs_tabulate_every_layout_field():
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "theory" / "geometry.md").read_text()
    for name in Layout.model_fields:
        assert f"| `{name}` |" in page, name
