"""CAD export (optional extra [cad]: gmsh + ezdxf; both belong in [test] too).

The OCC solid (cpm3prc._occ), the STEP and DXF round trips (cpm3prc.cad), the
drawing (plot.geometry) and the ``cpm3prc cad`` command.
"""

import gmsh  # noqa: F401  (the [cad] extra; a missing extra must fail, not skip)
import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, geometry
from cpm3prc._occ import build_occ, gmsh_session

DESIGNS = {"table1": TABLE1, "table2_l2_half": TABLE2.replace(l2=TABLE2.l1 / 2)}


@pytest.fixture(scope="module", params=sorted(DESIGNS))
def geom(request):
    return geometry.build(DESIGNS[request.param])


def _boundary(g, vols):
    return {abs(s) for v in vols for _, s in g.model.getBoundary([(3, v)], combined=False, oriented=False)}


def test_occ_volume_equals_geometry_volume(geom):
    with gmsh_session() as g:
        occ = build_occ(geom)
        vols = occ.volumes
        total = sum(g.model.occ.getMass(3, v) for v in vols)
        # every volume entity of the model is accounted for, once
        assert sorted(t for _, t in g.model.getEntities(3)) == sorted(vols)
    assert total == pytest.approx(geom.volume, rel=1e-6)
    assert len(vols) == sum(len(b.boxes) for b in geom.bodies) + len(geom.hinges)


def test_occ_fragment_gives_conforming_shared_faces(geom):
    """Each hinge shares at least one surface entity with each body it joins."""
    with gmsh_session() as g:
        occ = build_occ(geom)
        for hg in geom.hinges:
            faces = _boundary(g, occ.hinge_volumes[hg.name])
            for name in hg.bodies:
                shared = faces & _boundary(g, occ.body_volumes[name])
                assert shared, f"{hg.name} shares no face with {name}"


def test_occ_tags_for_clamping_and_actuation():
    geom = geometry.build(TABLE1)
    with gmsh_session() as g:
        occ = build_occ(geom)
        assert occ.platform_volumes == occ.body_volumes["platform"]
        assert set(occ.hole_surfaces) == {h.name for h in geom.holes}
        for hole in geom.holes:
            walls = occ.hole_surfaces[hole.name]
            assert all(g.model.getType(2, s) == "Cylinder" for s in walls)
            # the wall's area is pi d depth
            area = sum(g.model.occ.getMass(2, s) for s in walls)
            assert area == pytest.approx(np.pi * hole.diameter * hole.depth, rel=1e-6)
        for seat in geom.pzt:
            for faces, point in ((occ.pzt_contact[seat.limb], seat.contact), (occ.pzt_seat[seat.limb], seat.seat)):
                assert faces
                for s in faces:
                    assert g.model.getType(2, s) == "Plane"
                    com = np.array(g.model.occ.getCenterOfMass(2, s))
                    assert abs((com - point) @ seat.axis) < 1e-9
        # the contact face is on m3, the seat face on the fixing block
        m3 = geom.body(geom.pzt[0].input_body).boxes[0]
        area = sum(g.model.occ.getMass(2, s) for s in occ.pzt_contact[0])
        assert area == pytest.approx(m3.size[1] * m3.size[2], rel=1e-9)


def test_gmsh_session_finalizes_on_error():
    with pytest.raises(RuntimeError, match="boom"):
        with gmsh_session():
            raise RuntimeError("boom")
    assert not gmsh.isInitialized()
