"""CAD files of the stage for machining (optional extra ``[cad]``: gmsh + ezdxf).

* :func:`export_step` -- the whole stage as a STEP solid (gmsh's OpenCASCADE
  kernel, :mod:`cpm3prc.solid.occ`), in millimetres.
* :func:`export_dxf` -- one DXF drawing per planar plate of each limb
  (:class:`~cpm3prc.solid.Profile`, plates "P" and "A"), in millimetres: the
  outline as closed LWPOLYLINEs whose notch segments are true circular arcs
  (bulge -1, a semicircle), so the file can go straight to wire EDM, and the
  fixing holes as CIRCLEs.
* :func:`profile_outline` -- the outline itself (closed loops of vertices and
  bulges, in m), computed exactly from the profile's rectangles and notches.

Every file is written whole or not at all: to a temporary file in the target's
directory, then renamed into place (``os.replace``).  The output path is checked
before any work; a path that cannot be written raises
:class:`~cpm3prc.errors.CPMValueError` naming it.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Literal

import numpy as np

from .._optional import require
from .. import _validate as v
from .._io import probe_writable, publish, temp_beside
from ..errors import CPMValueError, GeometryError
from ..units import MM, TO_DISPLAY

__all__ = ["export_step", "export_dxf", "profile_outline", "Loop", "read_step_volume", "dxf_area"]

#: Coordinates closer than this are the same point when outlines are traced [m].
_SNAP = 1e-9
_MM = TO_DISPLAY["mm"]  # the files' and messages' unit: m -> mm


# --------------------------------------------------------------------------------------
# Paths
# --------------------------------------------------------------------------------------


def _check_file(path: str | os.PathLike, what: str) -> Path:
    """Refuse now a file path that the final atomic write would fail on."""
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise CPMValueError(f"{what} path {path!r} is invalid: give a file name")
    p = Path(path).expanduser()
    if p.is_dir():
        raise CPMValueError(f"{what} path {str(p)!r} is a directory: give a file name")
    _probe(p.resolve().parent, f"{what} path {str(p)!r}")
    return p


def _check_dir(path: str | os.PathLike, what: str) -> Path:
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise CPMValueError(f"{what} directory {path!r} is invalid: give a directory name")
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise CPMValueError(f"{what} directory {str(p)!r} exists and is not a directory")
    _probe(p if p.is_dir() else p.resolve().parent, f"{what} directory {str(p)!r}")
    return p


def _probe(directory: Path, label: str) -> None:
    if not directory.is_dir():
        raise CPMValueError(f"{label}: directory {str(directory)!r} does not exist")
    try:
        probe_writable(directory, "cpm3prc-probe")
    except OSError as exc:
        raise CPMValueError(f"{label}: directory {str(directory)!r} is not writable "
                            f"({exc.strerror or exc})") from None


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence OpenCASCADE's STEP translator, which prints to the C-level stdout
    whatever gmsh's General.Terminal says."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # stdout replaced by a non-file object
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
        yield
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


# --------------------------------------------------------------------------------------
# STEP
# --------------------------------------------------------------------------------------


def export_step(geom: Any, path: str | os.PathLike, *,
                solids: Literal["fused", "fragmented"] = "fused") -> Path:
    """Write the stage's solid to a STEP file (AP214, unit mm).

    Parameters
    ----------
    geom : cpm3prc.solid.StageGeometry
        The solid model (SI, [m]); written in mm.
    path : str or path-like
        The ``.step`` file to write (atomically: a temporary file in the same
        directory, then ``os.replace``; nothing is left behind on failure).
    solids : {"fused", "fragmented"}
        ``"fused"`` (default): one monolithic solid, what the stage is machined
        from.  ``"fragmented"``: one solid per box of each body and per hinge, with
        conforming shared faces (for finite-element pre-processors).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    CPMValueError
        ``path`` is a directory or its directory is missing or not writable
        (checked before any work), or ``solids`` is unknown.
    GeometryError
        The solids do not fuse into one (the geometry is not one connected part).
    """
    v.choice("solids", solids, ("fused", "fragmented"))
    target = _check_file(path, "STEP")
    from .occ import build_occ, gmsh_session

    tmp = temp_beside(target, ".step")
    try:
        with gmsh_session("cpm3prc-step") as gmsh:
            occ_model = build_occ(geom, fragment=(solids == "fragmented"), scale=_MM)
            if solids == "fused":
                vols = [(3, t) for t in occ_model.volumes]
                out, _ = gmsh.model.occ.fuse(vols[:1], vols[1:])
                gmsh.model.occ.synchronize()
                if len([d for d, _ in out if d == 3]) != 1:
                    raise GeometryError(
                        f"the stage's solids fuse into {len(out)} separate solids, not one: "
                        "some part is not connected to the rest")
            # The model is in mm; OpenCASCADE keeps the unit of the last STEP import
            # (Geometry.OCCTargetUnit) for the writer too, so always say it.
            gmsh.option.setString("Geometry.OCCTargetUnit", "MM")
            with _quiet_stdout():
                gmsh.write(str(tmp))
        if tmp.stat().st_size == 0:
            raise OSError(f"gmsh wrote an empty STEP file for {str(target)!r}")
        publish(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target


def read_step_volume(path: str | os.PathLike) -> tuple[float, int]:
    """Re-import a STEP file with gmsh (``occ.importShapes``, coordinates converted to
    metres) and return (total volume [m^3], number of solids)."""
    from .occ import gmsh_session

    with gmsh_session("cpm3prc-step-read") as gmsh:
        # OpenCASCADE keeps the last target unit between sessions: always set it.
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")
        with _quiet_stdout():
            out = gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        vols = [t for d, t in out if d == 3]
        return float(sum(gmsh.model.occ.getMass(3, t) for t in vols)), len(vols)


# --------------------------------------------------------------------------------------
# Outline of a planar profile
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Loop:
    """A closed outline: vertices ``(u, v)`` [m] and, per vertex, the bulge of the
    segment to the next vertex (DXF convention: bulge = tan(included angle / 4),
    positive for a counter-clockwise arc; 0 a straight segment; -1 a clockwise
    semicircle, which bulges to the left of travel, i.e. into the material: a notch).
    Material lies on the left of the direction of travel, so outer loops run
    counter-clockwise and the loops of inner voids clockwise."""

    points: tuple[tuple[float, float], ...]
    bulges: tuple[float, ...]

    @property
    def area(self) -> float:
        """Signed area [m^2] (positive counter-clockwise), arc segments included."""
        return _loop_area(np.asarray(self.points), np.asarray(self.bulges))


def _loop_area(pts: np.ndarray, bulges: np.ndarray) -> float:
    """Signed area of a closed polyline with bulges: the shoelace sum over the chords
    plus, for each arc, the circular segment between chord and arc, r^2/2 (theta - sin
    theta) with theta = 4 atan|b|, added for b > 0 (the arc runs counter-clockwise)."""
    q = np.roll(pts, -1, axis=0)
    area = 0.5 * float(np.sum(pts[:, 0] * q[:, 1] - q[:, 0] * pts[:, 1]))
    for (p0, p1, b) in zip(pts, q, bulges):
        if b == 0:
            continue
        c = float(np.hypot(*(p1 - p0)))
        theta = 4.0 * math.atan(abs(b))
        rad = c / (2.0 * math.sin(theta / 2.0))
        area += math.copysign(0.5 * rad * rad * (theta - math.sin(theta)), b)
    return area


def _cluster(values: list[float]) -> np.ndarray:
    vs = np.sort(np.asarray(values, float))
    out = [vs[0]]
    for x in vs[1:]:
        if x - out[-1] > _SNAP:
            out.append(x)
    return np.asarray(out)


def profile_outline(profile: Any) -> list[Loop]:
    """The exact outline of a :class:`~cpm3prc.solid.Profile`: the union of its
    rectangles minus its semicircular notches, as closed loops (material on the left).

    The rectangles are rasterised on the grid of their own edge coordinates (exact for
    axis-aligned rectangles), the boundary cell edges are chained into loops (at a
    vertex where two parts touch only at a corner, the loop turns left, so the parts
    stay separate), collinear edges merged, and each notch's diameter segment replaced
    by a semicircular arc into the material (bulge -1).  The holes are not loops:
    :func:`export_dxf` writes them as circles.

    Raises
    ------
    GeometryError
        A notch does not lie on the outline (it would cut an inner face).
    """
    rects = np.asarray(profile.rects, float)
    if rects.size == 0:
        return []
    us = _cluster(list(rects[:, 0]) + list(rects[:, 1]))
    vs = _cluster(list(rects[:, 2]) + list(rects[:, 3]))
    iu = lambda x: int(np.argmin(np.abs(us - x)))  # noqa: E731
    iv = lambda x: int(np.argmin(np.abs(vs - x)))  # noqa: E731
    occ = np.zeros((len(us) + 1, len(vs) + 1), bool)  # padded by one cell
    for u0, u1, v0, v1 in rects:
        occ[iu(u0):iu(u1), iv(v0):iv(v1)] = True
    # directed boundary edges between grid vertices (i, j), material on the left
    nxt: dict[tuple[int, int], list[tuple[int, int]]] = {}

    def edge(a, b):
        nxt.setdefault(a, []).append(b)

    I, J = np.nonzero(occ)
    for i, j in zip(I.tolist(), J.tolist()):
        if j == 0 or not occ[i, j - 1]:
            edge((i, j), (i + 1, j))  # bottom, travelling +u
        if not occ[i + 1, j]:
            edge((i + 1, j), (i + 1, j + 1))  # right, +v
        if not occ[i, j + 1]:
            edge((i + 1, j + 1), (i, j + 1))  # top, -u
        if i == 0 or not occ[i - 1, j]:
            edge((i, j + 1), (i, j))  # left, -v
    remaining = {(a, b) for a, bs in nxt.items() for b in bs}
    loops_idx: list[list[tuple[int, int]]] = []
    while remaining:
        a, b = min(remaining)
        remaining.discard((a, b))
        path = [a]
        prev, cur = a, b
        while cur != a:
            path.append(cur)
            cands = [c for c in nxt.get(cur, []) if (cur, c) in remaining]
            if not cands:
                raise GeometryError(f"profile {profile.name}: its outline does not close at "
                                    f"({us[cur[0]]:.6g}, {vs[cur[1]]:.6g}) m")
            d_in = (cur[0] - prev[0], cur[1] - prev[1])

            def turn(c, d_in=d_in, cur=cur):  # leftmost first, then straight on, right last
                d = (c[0] - cur[0], c[1] - cur[1])
                return (d_in[0] * d[1] - d_in[1] * d[0], d_in[0] * d[0] + d_in[1] * d[1])

            c = max(cands, key=turn)
            remaining.discard((cur, c))
            prev, cur = cur, c
        loops_idx.append(path)
    # notch endpoints must stay vertices
    notch_ends: dict[tuple[float, float], None] = {}
    notches = [tuple(map(float, n)) for n in profile.notches]
    for nu, nv, r in notches:
        for du, dv in ((r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)):
            notch_ends[(nu + du, nv + dv)] = None
    ends = np.array(list(notch_ends)) if notch_ends else np.zeros((0, 2))

    def is_end(p):
        return ends.size and bool(np.any(np.all(np.abs(ends - p) <= 1e3 * _SNAP, axis=1)))

    used = [False] * len(notches)
    out: list[Loop] = []
    for path in loops_idx:
        pts = np.array([(us[i], vs[j]) for i, j in path])
        n = len(pts)
        keep = []
        for k in range(n):
            d0 = pts[k] - pts[k - 1]
            d1 = pts[(k + 1) % n] - pts[k]
            corner = abs(d0[0] * d1[1] - d0[1] * d1[0]) > 0
            if corner or is_end(pts[k]):
                keep.append(k)
        pts = pts[keep]
        bulges = np.zeros(len(pts))
        for k in range(len(pts)):
            p0, p1 = pts[k], pts[(k + 1) % len(pts)]
            mid, half = 0.5 * (p0 + p1), 0.5 * float(np.hypot(*(p1 - p0)))
            for m, (nu, nv, r) in enumerate(notches):
                if not used[m] and abs(half - r) <= 1e3 * _SNAP and np.hypot(mid[0] - nu, mid[1] - nv) <= 1e3 * _SNAP:
                    bulges[k] = -1.0  # semicircle to the left of travel: into the material
                    used[m] = True
                    break
        out.append(Loop(tuple((float(a), float(b)) for a, b in pts), tuple(float(b) for b in bulges)))
    missing = [notches[m] for m in range(len(notches)) if not used[m]]
    if missing:
        nu, nv, r = missing[0]
        raise GeometryError(f"profile {profile.name}: {len(missing)} notch(es) do not lie on its outline, "
                            f"e.g. the notch of radius {r * _MM:.4g} mm at ({nu * _MM:.6g}, {nv * _MM:.6g}) mm")
    return out


# --------------------------------------------------------------------------------------
# DXF
# --------------------------------------------------------------------------------------


def _require_ezdxf():
    return require("ezdxf", "cad", "DXF export")


def _profile_doc(profile: Any):
    ezdxf = _require_ezdxf()
    from ezdxf import units

    doc = ezdxf.new("R2010", setup=False)
    doc.units = units.MM  # $INSUNITS = 4
    doc.header["$MEASUREMENT"] = 1  # metric
    doc.layers.add("OUTLINE", color=7)
    doc.layers.add("HOLES", color=1)
    msp = doc.modelspace()
    for loop in profile_outline(profile):
        pts = [(u * _MM, v * _MM, b) for (u, v), b in zip(loop.points, loop.bulges)]
        msp.add_lwpolyline(pts, format="xyb", close=True, dxfattribs={"layer": "OUTLINE"})
    for u, v, r in profile.holes:
        msp.add_circle((u * _MM, v * _MM), r * _MM, dxfattribs={"layer": "HOLES"})
    return doc


def export_dxf(geom: Any, directory: str | os.PathLike) -> list[Path]:
    """Write one DXF drawing (unit mm, ``$INSUNITS = 4``) per planar profile of the
    stage (``geom.profiles``: plates "P" and "A" of each limb), named ``NAME.dxf``.

    Each outline is a closed LWPOLYLINE on layer OUTLINE whose notch segments are
    true semicircular arcs (bulge -1), and each fixing hole a CIRCLE on layer HOLES.
    The plate's thickness (``Profile.thickness``, = w) is not in the drawing.

    Parameters
    ----------
    geom : cpm3prc.solid.StageGeometry
        The solid model (SI, [m]).
    directory : str or path-like
        Created if missing (its parent must exist).  All files are first written to
        temporary files there and renamed into place only when every drawing has been
        made, so a failure leaves no partial file.

    Returns
    -------
    list[pathlib.Path]
        The files written, in the order of ``geom.profiles``.
    """
    target = _check_dir(directory, "DXF")
    docs = [(p, _profile_doc(p)) for p in geom.profiles]  # all the work, before any file
    target.mkdir(exist_ok=True)
    temps: list[tuple[Path, Path]] = []
    try:
        for p, doc in docs:
            final = target / f"{p.name}.dxf"
            tmp = temp_beside(final, ".dxf")
            temps.append((tmp, final))
            doc.saveas(tmp)
        for tmp, final in temps:
            publish(tmp, final)
    except BaseException:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
        raise
    return [final for _, final in temps]


def dxf_area(path: str | os.PathLike) -> dict[str, Any]:
    """Read a DXF drawing written by :func:`export_dxf` back with ezdxf.

    Returns ``{"area": [m^2], "closed": bool, "n_arcs": int, "n_circles": int,
    "types": set of entity types}``: the area is the sum of the closed outlines'
    areas (arc segments exact), each counted negative when it lies inside an odd
    number of other outlines, minus the circles' areas.
    """
    ezdxf = _require_ezdxf()
    doc = ezdxf.readfile(str(path))
    k = {4: MM, 6: 1.0}.get(int(doc.header.get("$INSUNITS", 4)), MM)
    msp = doc.modelspace()
    polys = []
    closed, n_arcs = True, 0
    for e in msp.query("LWPOLYLINE"):
        closed &= bool(e.closed)
        pts = np.array([(x, y) for x, y, *_ in e.get_points("xy")]) * k
        bul = np.array([b for (b,) in e.get_points("b")])
        n_arcs += int(np.count_nonzero(bul))
        polys.append((pts, _loop_area(pts, bul)))
    area = 0.0
    for i, (pts, a) in enumerate(polys):
        inside = sum(_point_in(pts[0] + 1e-7 * (pts[1] - pts[0]), other)
                     for j, (other, _) in enumerate(polys) if j != i)
        area += (-1.0 if inside % 2 else 1.0) * abs(a)
    circles = list(msp.query("CIRCLE"))
    area -= sum(math.pi * (c.dxf.radius * k) ** 2 for c in circles)
    return {"area": area, "closed": closed, "n_arcs": n_arcs, "n_circles": len(circles),
            "types": {e.dxftype() for e in msp}, "insunits": int(doc.header.get("$INSUNITS", 0))}


def _point_in(p: np.ndarray, poly: np.ndarray) -> bool:
    x, y = p
    inside = False
    q = np.roll(poly, -1, axis=0)
    for (x0, y0), (x1, y1) in zip(poly, q):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside
