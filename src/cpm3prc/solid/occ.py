"""The stage's solid in gmsh's OpenCASCADE kernel (optional extra ``[cad]``).

:func:`build_occ` turns a :class:`~cpm3prc.solid.StageGeometry` into OCC
volumes inside the current gmsh model: every body's boxes (the fixing blocks
with their fixing holes cut), every notch hinge as its blank
``2r x (t + 2r) x w`` minus the two notch cylinders of radius r (Fig. 6).  The
solids of different bodies and hinges touch only at faces (their interiors are
disjoint, :meth:`~cpm3prc.solid.StageGeometry.check`), so they are *fragmented*, not fused:
each stays a separate volume entity and shared faces are conforming, which is
what a 3D finite-element mesh of the monolithic stage needs
(:mod:`cpm3prc.fem.mesh`).  The union's volume equals ``geom.volume``.

Use inside :func:`gmsh_session`::

    with gmsh_session():
        occ = build_occ(geom)
        gmsh.model.mesh.generate(3)

All lengths are SI [m], as in :mod:`cpm3prc.solid`.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from .._optional import require
from ..errors import CPMValueError

__all__ = ["OccModel", "build_occ", "add_hinge", "gmsh_session", "occ_volume", "require_gmsh"]

#: Cutting tools (notch cylinders, hole cylinders) overrun the solid they cut along
#: their axis by this fraction of their length, so that no cut has coplanar end faces.
_OVERRUN = 0.01


#: gmsh's bounding boxes are enlarged by the OCC tolerance (1e-7 m); faces are matched
#: to planes and holes within this distance [m] (features of the stage are >= 0.1 mm).
_BBOX_TOL = 1e-6


def require_gmsh() -> Any:
    """Import gmsh, or raise an ImportError that names the extra to install."""
    return require("gmsh", "cad", "CAD export", package="gmsh (OpenCASCADE kernel)")


@contextlib.contextmanager
def gmsh_session(name: str = "cpm3prc") -> Iterator[Any]:
    """Initialise gmsh quietly (``General.Terminal = 0``), add a model ``name``, yield
    the ``gmsh`` module, and always finalize (even on an exception).

    If gmsh is already initialised by the caller, the session only adds a model and
    removes it at the end, leaving the caller's gmsh running.  gmsh is initialised
    with ``interruptible=False`` so that Ctrl-C stays Python's ``KeyboardInterrupt``.
    """
    gmsh = require_gmsh()
    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(argv=["cpm3prc"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        if owner:
            gmsh.finalize()
        else:
            with contextlib.suppress(Exception):
                gmsh.model.remove()


@dataclass
class OccModel:
    """Entity tags of the stage's solid in the current gmsh model.

    Attributes
    ----------
    scale : float
        Model units per metre (1: the tags' geometry is in m).
    body_volumes : dict[str, list[int]]
        Body name -> its volume tags (one per box of the body; one per body with
        ``build_occ(..., hexahedral_hinges=True)``).
    hinge_volumes : dict[str, list[int]]
        Hinge name -> its volume tag(s) (the notched blank).
    hole_surfaces : dict[str, list[int]]
        Fixing-hole name -> the surface tags of its cylindrical wall (for clamping).
    pzt_contact : dict[int, list[int]]
        Limb -> surface tags of the input block m3's face at ``PZTSeat.contact``.
    pzt_seat : dict[int, list[int]]
        Limb -> surface tags of the fixing block's seat face at ``PZTSeat.seat``.
    platform_volumes : list[int]
        Volume tags of the mobile platform.
    """

    scale: float = 1.0
    body_volumes: dict[str, list[int]] = field(default_factory=dict)
    hinge_volumes: dict[str, list[int]] = field(default_factory=dict)
    hole_surfaces: dict[str, list[int]] = field(default_factory=dict)
    pzt_contact: dict[int, list[int]] = field(default_factory=dict)
    pzt_seat: dict[int, list[int]] = field(default_factory=dict)
    platform_volumes: list[int] = field(default_factory=list)

    @property
    def volumes(self) -> list[int]:
        """All volume tags (bodies, then hinges)."""
        out = [t for tags in self.body_volumes.values() for t in tags]
        return out + [t for tags in self.hinge_volumes.values() for t in tags]

    def volume(self) -> float:
        """Total volume of the OCC solid [m^3] (``gmsh.model.occ.getMass`` summed)."""
        gmsh = require_gmsh()
        return float(sum(gmsh.model.occ.getMass(3, t) for t in self.volumes)) / self.scale**3


def _add_box(occ: Any, box: Any, k: float) -> int:
    lo, size = k * np.asarray(box.lo, float), k * np.asarray(box.size, float)
    return occ.addBox(*lo, *size)


def _add_cylinder(occ: Any, centre: np.ndarray, axis: np.ndarray, length: float, radius: float,
                  k: float) -> int:
    """A cylinder of ``length`` centred on ``centre`` along unit ``axis``, overrun at both
    ends, all lengths times ``k``."""
    L = k * length * (1.0 + 2.0 * _OVERRUN)
    base = k * np.asarray(centre, float) - 0.5 * L * np.asarray(axis, float)
    d = L * np.asarray(axis, float)
    return occ.addCylinder(*base, *d, k * radius)


def _containing_box(body: Any, point: np.ndarray) -> int:
    for k, bx in enumerate(body.boxes):
        if np.all(point >= bx.lo - 1e-12) and np.all(point <= bx.hi + 1e-12):
            return k
    raise CPMValueError(f"hole centre {point} lies in no box of body {body.name}")


def _seam_outward(gmsh: Any, cyl: int, centre: np.ndarray, axis: np.ndarray, outward: np.ndarray) -> None:
    """Rotate the notch cylinder ``cyl`` about its own axis so that its seam (the line at
    parameter 0 of its circles, where OCC closes the periodic surface) points along
    ``outward``, away from the neck: the seam then lies in the part of the cylinder outside
    the blank, and the notch surface left by the cut is one face, not two (a split notch
    face would make the hinge volume a 7-face solid, which a transfinite mesh refuses)."""
    gmsh.model.occ.synchronize()
    surf = [s for _d, s in gmsh.model.getBoundary([(3, cyl)], oriented=False)
            if gmsh.model.getType(2, s) == "Cylinder"]
    if not surf:
        return
    curve = abs(gmsh.model.getBoundary([(2, surf[0])], oriented=False)[0][1])
    lo, _hi = gmsh.model.getParametrizationBounds(1, curve)
    seam = np.asarray(gmsh.model.getValue(1, curve, [float(lo[0])]), float)
    ax = np.asarray(axis, float) / np.linalg.norm(axis)
    d = seam - np.asarray(centre, float)
    d = d - (d @ ax) * ax
    o = np.asarray(outward, float) - (np.asarray(outward, float) @ ax) * ax
    angle = math.atan2(float(ax @ np.cross(d, o)), float(d @ o))
    if abs(angle) > 1e-12:
        gmsh.model.occ.rotate([(3, cyl)], *np.asarray(centre, float), *ax, angle)


def add_hinge(gmsh: Any, hg: Any, scale: float = 1.0) -> int:
    """Add one notch hinge of the geometry (:class:`cpm3prc.solid.Hinge`) to the current
    gmsh model: its blank less the two notch cylinders, their seams turned away from the neck
    (:func:`_seam_outward`), in model units of ``scale`` per metre.  Returns the volume tag."""
    occ = gmsh.model.occ
    v = _add_box(occ, hg.blank, scale)
    tools = []
    for c in hg.notch_centres:
        cyl = _add_cylinder(occ, c, hg.axis, hg.w, hg.r, scale)
        _seam_outward(gmsh, cyl, scale * np.asarray(c, float), hg.axis, np.asarray(c, float) - hg.centre)
        tools.append((3, cyl))
    out, _ = occ.cut([(3, v)], tools)
    if len(out) != 1:
        raise CPMValueError(f"cutting the notches of {hg.name} gave {len(out)} solids, not 1")
    return out[0][1]


def build_occ(geom: Any, *, fragment: bool = True, scale: float = 1.0,
              hexahedral_hinges: bool = False) -> OccModel:
    """Build the stage's solid in the current gmsh model with ``gmsh.model.occ``.

    Parameters
    ----------
    geom : cpm3prc.solid.StageGeometry
        The solid model (SI, [m]).
    fragment : bool
        Fragment all volumes together (default), so that touching solids share
        conforming faces while staying separate volume entities.  With ``False``
        the volumes are independent (faces duplicated), which is enough for a STEP
        file or a volume check.
    scale : float
        Model units per metre (default 1: the model is in m, as the geometry; 1000
        builds it in mm, for a STEP file).  Scaling at construction keeps the notch and
        hole cylinders exact (``occ.dilate`` would turn them into approximate B-splines).
    hexahedral_hinges : bool
        Fuse each body's boxes into one solid (OCC's union unifies their coplanar faces)
        before fragmenting, so that no seam between two boxes of a body splits a hinge's
        end face: every hinge volume is then a topological hexahedron (2 end faces, 2 notch
        faces, 2 side faces; 12 curves, 8 corners) that a transfinite mesh accepts
        (:mod:`cpm3prc.fem.mesh`).  ``body_volumes`` then holds one tag per body.  Default
        False: one volume per box, as a STEP file lists them.  The notch cylinders' seams
        always point away from the neck (so a notch surface is one face).

    Returns
    -------
    OccModel
        The volume tags per body and per hinge, the fixing-hole wall surfaces, the
        PZT contact and seat surfaces and the platform volumes.

    Must be called inside :func:`gmsh_session` (or an initialised gmsh).
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise CPMValueError(f"scale = {scale!r} model units per metre is invalid: allowed range is 0 < scale < inf")
    gmsh = require_gmsh()
    occ = gmsh.model.occ
    owners: list[tuple[str, str]] = []  # ("body"|"hinge", name) per volume, in creation order
    tags: list[int] = []
    for body in geom.bodies:
        cut_in: dict[int, list[Any]] = {}
        for hole in body.holes:
            cut_in.setdefault(_containing_box(body, np.asarray(hole.centre, float)), []).append(hole)
        for k, bx in enumerate(body.boxes):
            v = _add_box(occ, bx, scale)
            if k in cut_in:
                tools = [(3, _add_cylinder(occ, h.centre, h.axis, h.depth, h.diameter / 2.0, scale))
                         for h in cut_in[k]]
                out, _ = occ.cut([(3, v)], tools)
                if len(out) != 1:
                    raise CPMValueError(f"cutting the fixing holes of {body.name} gave {len(out)} solids, not 1")
                v = out[0][1]
            tags.append(v)
            owners.append(("body", body.name))
        if hexahedral_hinges and len(body.boxes) > 1:
            mine = [(3, t) for t, (_k, n) in zip(tags, owners) if n == body.name]
            out, _ = occ.fuse(mine[:1], mine[1:])
            vols = [t for d, t in out if d == 3]  # boxes touching only along an edge stay apart
            n_keep = len(tags) - len(mine)
            tags = tags[:n_keep] + vols
            owners = owners[:n_keep] + [("body", body.name)] * len(vols)
    for hg in geom.hinges:
        tags.append(add_hinge(gmsh, hg, scale))
        owners.append(("hinge", hg.name))
    if fragment and len(tags) > 1:
        dimtags = [(3, t) for t in tags]
        _, out_map = occ.fragment(dimtags[:1], dimtags[1:])
        new_tags = []
        for k, mapped in enumerate(out_map):
            vols = [t for d, t in mapped if d == 3]
            if len(vols) != 1:
                kind, name = owners[k]
                raise CPMValueError(
                    f"fragmenting the stage split {kind} {name} into {len(vols)} volumes: its solid "
                    "overlaps another one (run StageGeometry.check)")
            new_tags.append(vols[0])
        tags = new_tags
    occ.synchronize()
    model = OccModel(scale=float(scale))
    for (kind, name), t in zip(owners, tags):
        target = model.body_volumes if kind == "body" else model.hinge_volumes
        target.setdefault(name, []).append(t)
    model.platform_volumes = list(model.body_volumes.get(geom.platform, []))
    for hole in geom.holes:
        model.hole_surfaces[hole.name] = _hole_wall(gmsh, hole, model.body_volumes[hole.body], scale)
    for seat in geom.pzt:
        model.pzt_contact[seat.limb] = _faces_on_plane(
            gmsh, model.body_volumes[seat.input_body], scale * seat.contact, seat.axis, scale)
        model.pzt_seat[seat.limb] = _faces_on_plane(
            gmsh, model.body_volumes[seat.seat_body], scale * seat.seat, seat.axis, scale)
    return model


def _boundary_surfaces(gmsh: Any, volumes: list[int]) -> list[int]:
    out: list[int] = []
    for v in volumes:
        for d, s in gmsh.model.getBoundary([(3, v)], combined=False, oriented=False, recursive=False):
            if abs(s) not in out:
                out.append(abs(s))
    return out


def _hole_wall(gmsh: Any, hole: Any, volumes: list[int], k: float) -> list[int]:
    """Surfaces of ``volumes`` that lie inside the hole's cylinder (its wall)."""
    c, ax = k * np.asarray(hole.centre, float), np.abs(np.asarray(hole.axis, float))
    rad = k * hole.diameter / 2.0
    half = ax * k * hole.depth / 2.0 + (1.0 - ax) * rad
    eps = _BBOX_TOL * max(k, 1.0)
    lo, hi = c - half - eps, c + half + eps
    out = []
    for s in _boundary_surfaces(gmsh, volumes):
        b = np.array(gmsh.model.getBoundingBox(2, s))
        if np.all(b[:3] >= lo) and np.all(b[3:] <= hi):
            out.append(s)
    if not out:
        raise CPMValueError(f"found no wall surface of {hole.name} in the OCC model")
    return out


def _faces_on_plane(gmsh: Any, volumes: list[int], point: np.ndarray, normal: np.ndarray,
                    k: float) -> list[int]:
    """Planar surfaces of ``volumes`` on the plane through ``point`` normal to ``normal``
    (an axis) whose bounding box contains ``point``."""
    p, n = np.asarray(point, float), np.abs(np.asarray(normal, float))
    i = int(np.argmax(n))
    out = []
    for s in _boundary_surfaces(gmsh, volumes):
        b = np.array(gmsh.model.getBoundingBox(2, s))
        tol = _BBOX_TOL * max(k, 1.0)
        if abs(b[i] - p[i]) <= tol and abs(b[3 + i] - p[i]) <= tol:
            others = [j for j in range(3) if j != i]
            if all(b[j] - tol <= p[j] <= b[3 + j] + tol for j in others):
                out.append(s)
    if not out:
        raise CPMValueError(f"found no face through {p} normal to axis {i} in volumes {volumes}")
    return out


def occ_volume(geom: Any, *, fragment: bool = True) -> float:
    """Volume of the OCC solid of ``geom`` [m^3] (builds it in a fresh session)."""
    with gmsh_session():
        return build_occ(geom, fragment=fragment).volume()

