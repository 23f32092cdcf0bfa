"""The meshes of the FE models: one notch hinge (2D section, 3D structured), a beam box, and
the whole stage (gmsh), SI throughout (m).

* :func:`hinge_section`: the structured triangle mesh of a notch hinge and its end blocks in
  the (z, y) plane (:mod:`cpm3prc.fem.hinge2d`; extruded by :func:`hinge_mesh`);
* :func:`box_mesh`, :func:`hinge_mesh`: structured tetrahedral meshes (scikit-fem);
* the stage's mesh levels (:data:`STAGE_ACROSS_T`), the divisions of its structured hinge
  blocks (:func:`hinge_divisions`) and the size estimate made before meshing
  (:func:`stage_size`);
* :func:`stage_mesh` (the whole stage) and :func:`stage_hinge_mesh` (one hinge as the stage
  meshes it): gmsh's 10-node tetrahedra on the OpenCASCADE solid of :mod:`cpm3prc.solid`,
  read into a :class:`cpm3prc.fem.elasticity.Solid` after checking the node order and that
  the mesh is conforming (:class:`cpm3prc.fem.checks.FESolveError` otherwise).

Optional extra ``[fe]``: scikit-fem and gmsh are imported inside the functions.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .. import _validate as v
from .. import solid as _solid
from ..errors import ParameterError
from .checks import FESolveError
from .elasticity import Solid
from .resources import require_fe

__all__ = ["hinge_section", "box_mesh", "hinge_mesh", "hinge_mesh_size", "hinge_divisions", "stage_size", "stage_mesh",
           "stage_hinge_mesh", "node_entities", "STAGE_MAX_LEVEL", "STAGE_ACROSS_T", "STAGE_DEFAULT_LEVEL"]


def hinge_section(t: float, r: float, ny: int, block_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Structured triangle mesh of one notch hinge and its two end blocks in the (z, y) plane.

    Parameters
    ----------
    t : float
        Thinnest thickness [m].
    r : float
        Notch radius [m].
    ny : int
        Elements across the thickness at every section [-].
    block_length : float
        Length of each end block [m] (full height t + 2r).

    Returns
    -------
    points : np.ndarray
        Vertices (2, n) [m], rows z and y.
    triangles : np.ndarray
        (3, m) vertex indices.

    Notes
    -----
    The z-nodes in the hinge are uniform in s(z) = int_0^z dz/h(z), so that dz ~ h(z)/ny
    (elements of aspect ratio ~ 1 at every section), z = 0 a node column; each
    quadrilateral is split into two triangles with alternating diagonals.  The caller
    checks the inputs (:func:`cpm3prc.compliance.hinges.check_hinge`).
    """
    H = t + 2.0 * r
    # z-nodes in the hinge: uniform in s(z) = int_0^z dz/h, so that dz ~ h(z) / ny.
    zf = np.linspace(-r, r, 4001)
    hf = t + 2.0 * r - 2.0 * np.sqrt(np.maximum(r**2 - zf**2, 0.0))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (1 / hf[1:] + 1 / hf[:-1]) * np.diff(zf))])
    n_hinge = max(2, int(np.ceil(ny * s[-1])))
    n_hinge += n_hinge % 2  # even, so that z = 0 is a node column
    z_h = np.interp(np.linspace(0.0, s[-1], n_hinge + 1), s, zf)
    z_h[0], z_h[-1], z_h[n_hinge // 2] = -r, r, 0.0
    n_block = max(1, int(np.ceil(ny * block_length / H)))
    z_b = np.linspace(0.0, block_length, n_block + 1)[1:]
    z = np.concatenate([-r - z_b[::-1], z_h, r + z_b])
    h = np.where(np.abs(z) < r, t + 2.0 * r - 2.0 * np.sqrt(np.maximum(r**2 - z**2, 0.0)), H)
    eta = np.linspace(-0.5, 0.5, ny + 1)
    Z = np.repeat(z[:, None], ny + 1, axis=1)
    Y = h[:, None] * eta[None, :]
    points = np.vstack([Z.ravel(), Y.ravel()])
    nz = z.size
    idx = np.arange(nz * (ny + 1)).reshape(nz, ny + 1)
    i, j = np.meshgrid(np.arange(nz - 1), np.arange(ny), indexing="ij")
    a, b = idx[i, j], idx[i + 1, j]
    c, d = idx[i + 1, j + 1], idx[i, j + 1]
    flip = ((i + j) % 2).astype(bool)
    t1 = np.where(flip, np.array([a, b, d]), np.array([a, b, c]))
    t2 = np.where(flip, np.array([b, c, d]), np.array([a, c, d]))
    tri = np.hstack([t1.reshape(3, -1), t2.reshape(3, -1)])
    return points, tri


def _prisms_to_tets(bottom: np.ndarray, offset: int) -> np.ndarray:
    """Split the prisms over triangles ``bottom`` (3, m) (top = bottom + offset) into three
    tetrahedra each, conformingly: each quadrilateral face is cut along the diagonal
    from its lower-numbered bottom vertex to the other's top vertex."""
    a, b, c = np.sort(bottom, axis=0)
    A, B, C = a + offset, b + offset, c + offset
    return np.hstack([np.array([a, b, c, C]), np.array([a, b, B, C]), np.array([a, A, B, C])])


def _extrude(points2: np.ndarray, tri: np.ndarray, xs: np.ndarray):
    """Extrude a 2D triangle mesh in (z, y) along x at the layer positions ``xs``:
    returns vertices (3, n) ordered [x, y, z] and tetrahedra (4, m)."""
    n2 = points2.shape[1]
    P = np.vstack([np.repeat(xs, n2), np.tile(points2[1], xs.size), np.tile(points2[0], xs.size)])
    tets = [_prisms_to_tets(tri + k * n2, n2) for k in range(xs.size - 1)]
    return P, np.hstack(tets)


def _orient(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Reorder tetrahedra to positive volume."""
    d1, d2, d3 = (p[:, t[i]] - p[:, t[0]] for i in (1, 2, 3))
    vol = np.einsum("ij,ij->j", d1, np.cross(d2, d3, axis=0))
    t = t.copy()
    neg = vol < 0
    t[1, neg], t[2, neg] = t[2, neg].copy(), t[1, neg].copy()
    return t


def _layers(w: float, dx_edge: float, dx_max: float, growth: float = 1.25) -> np.ndarray:
    """Layer positions across a width w [m], centred on 0, graded from ``dx_edge`` at both
    free faces (the anticlastic boundary layers) to at most ``dx_max`` inside."""
    if not (np.isfinite(w) and np.isfinite(dx_edge) and np.isfinite(dx_max) and w > 0 and dx_edge > 0
            and dx_max > 0 and growth > 1.0):
        raise ParameterError(f"layers across w = {w!r} m need positive, finite steps (dx_edge = {dx_edge!r} m, "
                             f"dx_max = {dx_max!r} m) and growth > 1")
    half, x, dx, out = w / 2.0, 0.0, dx_edge, [0.0]
    while x + dx < half - 1e-12:
        x += dx
        out.append(x)
        dx = min(dx * growth, dx_max)
    edge = np.array(out)
    if half - edge[-1] < 0.3 * dx_edge and edge.size > 1:
        edge = edge[:-1]
    edge = np.append(edge, half)
    xs = half - edge[::-1]  # from the centre line to the face, fine at the face
    return np.unique(np.concatenate([-xs[::-1], xs]))


def box_mesh(L: float, b: float, h: float, n: tuple[int, int, int]):
    """Structured tetrahedral mesh of the beam box 0 <= x <= L, -b/2 <= y <= b/2,
    -h/2 <= z <= h/2 (``L``, ``b``, ``h`` in m) with ``n`` = (nx, ny, nz) cells, each a whole
    number 1 .. 10000; returns a scikit-fem MeshTet."""
    for name, val in (("L", L), ("b", b), ("h", h)):
        v.positive(name, val, "m")
    if not isinstance(n, (tuple, list)) or len(n) != 3:
        raise ParameterError(f"n = {n!r} is invalid: give three whole numbers of cells, 1 .. 10000 each")
    nx, ny, nz = (v.whole(f"n[{k}] (cells along {'xyz'[k]})", c, 1, 10_000) for k, c in enumerate(n))
    skfem = require_fe()
    # 2D mesh of the (x, z) section... extrude along y: reuse the prism splitter
    X, Z = np.meshgrid(np.linspace(0.0, L, nx + 1), np.linspace(-h / 2, h / 2, nz + 1), indexing="ij")
    p2 = np.vstack([X.ravel(), Z.ravel()])  # (x, z)
    idx = np.arange((nx + 1) * (nz + 1)).reshape(nx + 1, nz + 1)
    i, j = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    a, bb, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
    tri = np.hstack([np.array([a, bb, c]).reshape(3, -1), np.array([a, c, d]).reshape(3, -1)])
    ys = np.linspace(-b / 2, b / 2, ny + 1)
    n2 = p2.shape[1]
    P = np.vstack([np.tile(p2[0], ys.size), np.repeat(ys, n2), np.tile(p2[1], ys.size)])
    t = np.hstack([_prisms_to_tets(tri + k * n2, n2) for k in range(ys.size - 1)])
    return skfem.MeshTet(P, _orient(P, t))


def hinge_mesh(t: float, r: float, w: float, *, ny: int, block_length: float | None = None):
    """Structured P2-ready tetrahedral mesh of one right-circular notch hinge with its two
    end blocks, in the frame of :mod:`cpm3prc.compliance.hinges` (x along the width w, y across the
    notch, z along the hinge, thinnest section at z = 0) [m].

    The (z, y) section is :func:`hinge_section` (``ny`` elements across the thickness at
    every section, element length along z ~ h(z)/ny); it is extruded along x in layers
    graded from t/ny at the two free faces (where the anticlastic boundary layer of a wide
    hinge sits) to at most 2 t inside, each prism split into three tetrahedra.

    ``t``, ``r``, ``w`` and ``block_length`` (the end blocks' length, default r/2) in m;
    ``ny`` 1 .. 64.  Returns ``(MeshTet, is_block)``: ``is_block`` marks the elements of the
    end blocks.
    """
    from ..compliance.hinges import check_hinge

    _, _, t, r, w = (float(x) for x in check_hinge(1.0, 0.3, t, r, w))  # geometry only: E, nu nominal
    ny = v.whole("ny (elements across t)", ny, 1, 64)
    if block_length is not None:
        block_length = float(v.positive("block_length", block_length, "m"))
    skfem = require_fe()
    block_length = 0.5 * r if block_length is None else float(block_length)
    p2, tri = hinge_section(t, r, ny, block_length)
    xs = _layers(w, min(t / ny, w / 2.0), max(2.0 * t, t / ny))
    P, tets = _extrude(p2, tri, xs)
    tets = _orient(P, tets)
    mesh = skfem.MeshTet(P, tets)
    zc = P[2, tets].mean(axis=0)
    return mesh, np.abs(zc) > r


def hinge_mesh_size(t: float, r: float, w: float, *, ny: int, block_length: float) -> int:
    """Displacement unknowns of the P2 field on :func:`hinge_mesh` ``(t, r, w, ny=ny,
    block_length=block_length)`` [m], counted from its 2D section without building it."""
    p2, tri = hinge_section(float(t), float(r), ny, block_length)  # 2D section only: cheap
    nl = _layers(float(w), min(t / ny, w / 2.0), max(2.0 * t, t / ny)).size
    n_v2, n_e2 = p2.shape[1], p2.shape[1] + tri.shape[1] - 1  # Euler: E = V + F - 1 (2D)
    # P2 nodes: vertices and edges of the extruded mesh: each layer's vertices and edges,
    # each prism's vertical edges and the diagonals of its quad faces and interior
    nodes = nl * (n_v2 + n_e2) + (nl - 1) * (n_v2 + n_e2)
    return 3 * nodes


#: Mesh levels of :func:`stage_mesh` (and :func:`cpm3prc.fem.stage3d.solve_stage3d`): level L puts ``STAGE_ACROSS_T[L]`` quadratic elements
#: across t at every section of every notch hinge, whose volume is a structured
#: (transfinite) block of tetrahedra (:func:`hinge_divisions`); the bodies are meshed
#: unstructured, graded from the hinges' end faces to w/2 in the lever arms and w elsewhere.
STAGE_MAX_LEVEL = 3
#: Elements across t at each level (whole numbers: the structured hinge block has n_t cells
#: across every section, from the neck to the end faces).
STAGE_ACROSS_T = (2, 3, 4, 6)
#: Default level of :func:`cpm3prc.fem.stage3d.solve_stage3d`: the coarsest within 2 % of the finest that runs on this
#: machine on stiffness and first frequency -- level 1 (docs/fe3d.md, "mesh convergence":
#: Table 2, level 1 is 0.98 % stiffer than level 2 with a 0.51 % higher f1; level 0 is 3.7 %
#: stiffer; level 3, about 2.5 M unknowns and ~32 GiB estimated, does not fit 24 GB).
STAGE_DEFAULT_LEVEL = 1
#: The bodies' unstructured tetrahedra: _TETS_PER_V_S3 per unit of V/s^3 of a body region
#: meshed at size s, plus _TETS_PER_END_TRIANGLE per triangle of the hinges' end faces (the
#: graded layer next to them).  Least-squares fit to the bodies of four measured meshes
#: (Table 2 levels 0, 1, 2 and Table 1 level 0: 19338, 25012, 31873 and 17131 tetrahedra;
#: the fit is within -13 % .. +5 % of them; benchmarks/fe3d.py).
_TETS_PER_V_S3 = 12.6
_TETS_PER_END_TRIANGLE = 3.8
#: P2 nodes per tetrahedron of the bodies' unstructured mesh, counting the nodes they share
#: with the hinges' end faces (measured 2.15 -- 2.19 on the same four meshes).
_NODES_PER_BODY_TET = 2.19
#: Peak memory model of :func:`cpm3prc.fem.stage3d.solve_stage3d` [B] = _LU_A * n_dofs ** _LU_P (the process's peak RSS:
#: assembly, reduced matrices, PARDISO's Cholesky factors, the modal solve), least-squares fit
#: on Table 2's structured-hinge meshes at levels 0, 1, 2 (301728 unknowns: 3.01 GiB;
#: 543468: 5.88 GiB; 945435: 10.94 GiB; the fit is within 0.3 % of each; benchmarks/fe3d.py).
_LU_A, _LU_P = 2106.0, 1.129


def _bump_count(length: float, s_mid: float, s_end: float) -> tuple[int, float]:
    """Elements and gmsh "Bump" coefficient of a curve of ``length`` [m] whose element size
    varies as a parabola in the arc length from ``s_mid`` at its middle to ``s_end`` at both
    ends (gmsh's Bump law: the size is a parabola, end/middle ratio = coef).

    The count is the integral of ds / size(s): L / s_mid * atan(sqrt(c - 1)) / sqrt(c - 1)
    for c = s_end / s_mid > 1 (refined at the middle), atanh(sqrt(1 - c)) / sqrt(1 - c) for
    c < 1 (refined at the ends), rounded, at least 1."""
    c = s_end / s_mid
    if abs(c - 1.0) < 1e-9:
        return max(1, int(round(length / s_mid))), 1.0
    g = (math.atan(math.sqrt(c - 1.0)) / math.sqrt(c - 1.0) if c > 1.0
         else math.atanh(math.sqrt(1.0 - c)) / math.sqrt(1.0 - c))
    return max(1, int(round(length / s_mid * g))), c


def hinge_divisions(t: float, r: float, w: float, n_t: int) -> dict[str, Any]:
    """Divisions of the structured mesh of one notch hinge of :func:`stage_mesh`: neck thickness
    ``t`` [m], notch radius ``r`` [m], width ``w`` [m] (each finite and > 0), ``n_t``
    elements across t (1 .. 64).

    Each hinge blank (``2r`` long, ``t + 2r`` deep, ``w`` wide, two half-cylinder notches)
    is a topological hexahedron meshed as a transfinite block of ``n_arc x n_t x n_w`` cells,
    each split into 6 tetrahedra (gmsh's transfinite volume, not recombined).  The rule,
    tied to ``n_t`` (elements across t):

    * across the depth: ``n_t`` uniform cells at every section (``t / n_t`` at the neck);
    * along each notch arc (length pi r): size ``t / n_t`` at the neck growing as a
      parabola (gmsh "Bump") to ``min((t + 2r) / n_t, pi r / 8)`` at the end faces -- the
      neck cells are cubes, an end face's cells are about square, and no quadratic edge
      spans more than 22.5 deg of the notch circle;
    * along the width w: ``t / n_t`` at both side faces (the anticlastic boundary layer of a
      wide hinge), growing as a parabola to ``min(w / 4, (t + 2r) / n_t)`` at mid-width.

    Returns a dict: ``n_t``, ``n_arc``, ``n_w`` and the Bump coefficients ``arc_coef``,
    ``width_coef``; ``cells``, ``tetrahedra`` (6 per cell), ``vertices`` and ``p2_nodes``
    (vertices + edges of the 6-tetrahedron split: 7 edges per cell) of one hinge, and
    ``end_size`` [m], the size of an end face's cells (the bodies' mesh grows from it).
    """
    n_t = v.whole("n_t (elements across t)", n_t, 1, 64)
    t, r, w = (float(v.positive(name, val, "m")) for name, val in (("t", t), ("r", r), ("w", w)))
    depth = t + 2.0 * r
    s0 = t / n_t
    n_arc, arc_coef = _bump_count(math.pi * r, s0, max(s0, min(depth / n_t, math.pi * r / 8.0)))
    n_w, width_coef = _bump_count(w, max(s0, min(w / 4.0, depth / n_t)), s0)
    a, b, c = n_arc, n_t, n_w
    cells = a * b * c
    verts = (a + 1) * (b + 1) * (c + 1)
    edges = (a * (b + 1) * (c + 1) + (a + 1) * b * (c + 1) + (a + 1) * (b + 1) * c  # grid lines
             + a * b * (c + 1) + a * (b + 1) * c + (a + 1) * b * c  # one diagonal per quad face
             + cells)  # one interior diagonal per cell
    return {"n_t": n_t, "n_arc": n_arc, "n_w": n_w, "arc_coef": arc_coef, "width_coef": width_coef,
            "cells": cells, "tetrahedra": 6 * cells, "vertices": verts, "p2_nodes": verts + edges,
            "end_size": min(depth / n_t, w / 2.0)}


def _stage_sizes(geom, level: int) -> tuple[float, list[tuple[np.ndarray, np.ndarray, float, float]]]:
    """Body size [m] and the refinement boxes (lo, hi, size, grading distance) of the bodies' unstructured
    mesh: around each hinge (its blank grown by the body size on every side) the size of
    its end faces' cells (:func:`hinge_divisions`), grading linearly to the body size over
    that distance; the lever arms at w/2 (they bend, :mod:`cpm3prc.compliance.stage` models them as beams);
    a box of the hole diameter around each fixing hole at d/2; every other body at w."""
    p = geom.params
    s_body = p.w
    s_arm = p.w / 2.0
    div = hinge_divisions(p.t, p.r, p.w, STAGE_ACROSS_T[level])
    boxes = []
    for hg in geom.hinges:
        bl = hg.blank
        boxes.append((bl.lo, bl.hi, min(div["end_size"], s_arm), s_body))
    for b in geom.bodies:
        if _solid.is_lever_arm(b.name):
            for bx in b.boxes:
                boxes.append((bx.lo, bx.hi, s_arm, 2.0 * s_arm))
    for hole in geom.holes:  # the clamped walls: a few elements around each hole
        half = np.full(3, hole.diameter)
        size = min(hole.diameter / 2.0, s_arm)
        boxes.append((hole.centre - half, hole.centre + half, size, 2.0 * size))
    return s_body, boxes


def stage_size(params, level: int = 0, layout=None, *, geometry=None) -> dict[str, Any]:
    """Estimate the mesh of :func:`stage_mesh` (and the cost of
    :func:`cpm3prc.fem.stage3d.solve_stage3d`) at ``level`` without meshing.

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    level : int
        Mesh level [-], 0 .. :data:`STAGE_MAX_LEVEL` (``STAGE_ACROSS_T[level]`` elements across t).
    layout : Layout, optional
        The dimensions the paper does not give (:class:`cpm3prc.solid.Layout`; default its own).
    geometry : StageGeometry, optional
        The solid already built (:func:`cpm3prc.solid.build`), instead of ``params`` and ``layout``.

    Returns
    -------
    dict
        ``tetrahedra``, ``tetrahedra_in_hinges``, ``n_dofs`` (displacement unknowns),
        ``memory_bytes`` (peak memory of the direct solver [B]), ``across_t``,
        ``body_size_m`` [m] and ``hinge_divisions`` (:func:`hinge_divisions`).

    Notes
    -----
    The hinges' part is exact (:func:`hinge_divisions`: cells x 6 tetrahedra, vertices +
    edges); the bodies' unstructured part is estimated from their volume at the sizes of
    ``_stage_sizes`` and from the hinges' end-face triangles (``_TETS_PER_V_S3``,
    ``_TETS_PER_END_TRIANGLE``, ``_NODES_PER_BODY_TET``), the memory from the unknowns
    (``_LU_A``, ``_LU_P``), both calibrated on measured runs (benchmarks/fe3d.py).
    """
    level = v.whole("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)

    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    p = geom.params
    s_body, boxes = _stage_sizes(geom, level)
    div = hinge_divisions(p.t, p.r, p.w, STAGE_ACROSS_T[level])
    nh = len(geom.hinges)
    V = geom.volume
    Vh = sum(h.volume for h in geom.hinges)
    arms = [b for b in geom.bodies if _solid.is_lever_arm(b.name)]
    Va = sum(b.volume for b in arms)
    end_triangles = nh * 4 * div["n_t"] * div["n_w"]  # 2 end faces x n_t x n_w quads x 2
    tets_body = (_TETS_PER_V_S3 * (Va / (p.w / 2.0) ** 3 + max(V - Vh - Va, 0.0) / s_body**3)
                 + _TETS_PER_END_TRIANGLE * end_triangles)
    tets = nh * div["tetrahedra"] + tets_body
    shared = nh * 2 * (2 * div["n_t"] + 1) * (2 * div["n_w"] + 1)  # P2 nodes of the end faces
    n_dofs = int(3 * (nh * div["p2_nodes"] + _NODES_PER_BODY_TET * tets_body - shared))
    return {"tetrahedra": int(tets), "tetrahedra_in_hinges": int(nh * div["tetrahedra"]), "n_dofs": n_dofs,
            "memory_bytes": float(_LU_A * n_dofs**_LU_P), "across_t": STAGE_ACROSS_T[level],
            "body_size_m": s_body, "hinge_divisions": div}


def _structure_hinges(gmsh, occm, hinges, div: dict[str, Any]) -> dict[str, Any]:
    """Make every hinge volume a transfinite block (``div``: :func:`hinge_divisions`): its 4
    notch arcs, 4 depth lines and 4 width lines get their node distributions, its 6 faces and
    the volume are transfinite (not recombined: 6 tetrahedra per cell).  Raises FESolveError
    when a hinge volume is not a topological hexahedron (6 faces, 12 curves, 8 corners)."""
    for hg in hinges:
        for vol in occm.hinge_volumes[hg.name]:
            faces = [f for _d, f in gmsh.model.getBoundary([(3, vol)], oriented=False)]
            curves = sorted({abs(c) for f in faces for _d, c in gmsh.model.getBoundary([(2, f)], oriented=False)})
            corners = gmsh.model.getBoundary([(3, vol)], recursive=True)
            if len(faces) != 6 or len(curves) != 12 or len(corners) != 8:
                raise FESolveError(f"hinge {hg.name}'s volume has {len(faces)} faces, {len(curves)} curves and "
                                   f"{len(corners)} corners, not the 6, 12 and 8 of a structured block")
            for c in curves:
                if gmsh.model.getType(1, c) == "Circle":
                    gmsh.model.mesh.setTransfiniteCurve(c, div["n_arc"] + 1, "Bump", div["arc_coef"])
                    continue
                b = np.array(gmsh.model.getBoundingBox(1, c))
                ext = b[3:] - b[:3]
                if float(np.abs(hg.axis) @ ext) > 0.5 * hg.w:  # along the width
                    gmsh.model.mesh.setTransfiniteCurve(c, div["n_w"] + 1, "Bump", div["width_coef"])
                else:  # across the depth, at an end face
                    gmsh.model.mesh.setTransfiniteCurve(c, div["n_t"] + 1)
            for f in faces:
                gmsh.model.mesh.setTransfiniteSurface(f, "Left")
            gmsh.model.mesh.setTransfiniteVolume(vol)
    # gmsh splits each cell of a transfinite volume into 6 tetrahedra along fixed diagonals
    # and does not check that its faces' triangles follow them (meshGRegionTransfinite.cpp:
    # "there is no coherence check"); which of the "Left"/"Right" arrangements of a face
    # matches depends on how OCC parametrised it.  So mesh the hinges alone once, flip the
    # faces whose triangles are not faces of their volume's tetrahedra, and check again.
    vols = [v for tags_ in occm.hinge_volumes.values() for v in tags_]
    gmsh.model.setVisibility(gmsh.model.getEntities(3), 0)
    gmsh.model.setVisibility([(3, v) for v in vols], 1, recursive=True)
    gmsh.option.setNumber("Mesh.MeshOnlyVisible", 1)
    try:
        for attempt in range(2):
            gmsh.model.mesh.generate(3)
            bad = _mismatched_faces(gmsh, vols)
            gmsh.model.mesh.clear()
            if not bad:
                break
            if attempt == 1:
                raise FESolveError(f"{len(bad)} faces of the structured hinge blocks do not match their "
                                   "volumes' tetrahedra in either arrangement")
            for f in bad:
                gmsh.model.mesh.setTransfiniteSurface(f, "Right")
    finally:
        gmsh.option.setNumber("Mesh.MeshOnlyVisible", 0)
        gmsh.model.setVisibility(gmsh.model.getEntities(3), 1, recursive=True)
    return div


def _mismatched_faces(gmsh, volumes: list[int]) -> list[int]:
    """Faces of ``volumes`` (meshed) with a triangle that is not a face of the volume's
    tetrahedra."""
    bad = []
    for vol in volumes:
        _types, _e, enodes = gmsh.model.mesh.getElements(3, vol)
        tets = np.concatenate([n.reshape(-1, 4) for n in enodes])
        keys = np.sort(np.vstack([tets[:, list(c)] for c in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))]), axis=1)
        have = set(map(tuple, keys))
        for _d, f in gmsh.model.getBoundary([(3, vol)], oriented=False):
            _t, _e2, fn = gmsh.model.mesh.getElements(2, f)
            tri = np.sort(np.concatenate([n.reshape(-1, 3) for n in fn]), axis=1)
            if any(tuple(k) not in have for k in tri):
                bad.append(f)
    return bad


def _gmsh_solid(gmsh, occm, geom) -> Solid:
    """Read the current gmsh mesh (order 2) into a :class:`Solid`: regions ``platform``,
    ``hinge``, ``body`` (links and blocks), ``ground`` (the fixing blocks); faces
    ``hole:<name>`` and ``pzt:<limb>``."""
    groups = [("platform", occm.platform_volumes),
              ("hinge", [v for tags_ in occm.hinge_volumes.values() for v in tags_]),
              ("body", [v for name, tags_ in occm.body_volumes.items()
                        if name != geom.platform and geom.body(name).kind != "ground" for v in tags_]),
              ("ground", [v for name, tags_ in occm.body_volumes.items() if geom.body(name).kind == "ground"
                          for v in tags_])]
    surfaces = {f"hole:{name}": s for name, s in occm.hole_surfaces.items()}
    surfaces.update({f"pzt:{limb}": s for limb, s in occm.pzt_contact.items()})
    p = geom.params
    return _read_gmsh(gmsh, groups, surfaces, np.full(4, p.E), np.full(4, p.nu), np.full(4, p.rho))


def _read_gmsh(gmsh, groups, surfaces, E, nu, rho) -> Solid:
    """The current gmsh mesh (10-node tetrahedra) as a :class:`Solid`: ``groups`` (region
    name, volume tags), ``surfaces`` face name -> surface tags; checks the node order and
    that the mesh is conforming."""
    skfem = require_fe()
    tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3).T
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(tags.size)
    t_all, reg_all = [], []
    for k, (_name, vols) in enumerate(groups):
        for vol in vols:
            types, _etags, enodes = gmsh.model.mesh.getElements(3, vol)
            for typ, nodes in zip(types, enodes):
                if typ != 11:  # 10-node tetrahedron
                    raise FESolveError(f"gmsh produced element type {typ} in volume {vol}, not 10-node tetrahedra")
                t10 = index[nodes.astype(np.int64)].reshape(-1, 10).T
                t_all.append(t10)
                reg_all.append(np.full(t10.shape[1], k))
    t10 = np.hstack(t_all)
    region = np.concatenate(reg_all)
    # gmsh's edge order (01, 12, 20, 30, 32, 31) -> scikit-fem's (01, 12, 02, 03, 13, 23)
    t10 = t10[[0, 1, 2, 3, 4, 5, 6, 7, 9, 8]]
    used = np.unique(t10)
    remap = np.full(coords.shape[1], -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    t10 = remap[t10]
    pts = coords[:, used]
    # orientation: scikit-fem wants positive volumes
    d1, d2, d3 = (pts[:, t10[i]] - pts[:, t10[0]] for i in (1, 2, 3))
    neg = np.einsum("ij,ij->j", d1, np.cross(d2, d3, axis=0)) < 0
    if np.any(neg):  # swap vertices 1, 2: edges 01<->02, 13<->23, 12 stays
        t10[:, neg] = t10[[0, 2, 1, 3, 6, 5, 4, 7, 9, 8]][:, neg]
    # check the edge order: each mid-node near its edge's midpoint
    mid = 0.5 * (pts[:, t10[0]] + pts[:, t10[1]])
    L01 = np.linalg.norm(pts[:, t10[1]] - pts[:, t10[0]], axis=0)
    # (the median: curved, optimised elements move some mid-nodes off the chord; a wrong
    # order would put the typical one half an edge away)
    if np.median(np.linalg.norm(pts[:, t10[4]] - mid, axis=0) / L01) > 0.05:
        raise FESolveError("gmsh's 10-node tetrahedra do not have the expected node order")
    mesh = skfem.MeshTet2(pts, t10)
    # conformity: the mesh's boundary facets are exactly the triangles of the free surfaces
    # (those bounding one volume); a transfinite hinge block whose tetrahedra did not match
    # its faces' triangles, or a body mesh not matching a hinge's end face, leaves cracks
    n_free = 0
    for _d, s in gmsh.model.getEntities(2):
        up, _down = gmsh.model.getAdjacencies(2, s)
        if len(up) == 1:
            _types, etags_s, _n = gmsh.model.mesh.getElements(2, s)
            n_free += sum(len(e) for e in etags_s)
    n_bnd = int(mesh.boundary_facets().size)
    if n_bnd != n_free:
        raise FESolveError(f"the volume mesh is not conforming: {n_bnd} boundary facets against {n_free} "
                           "triangles on the free surfaces (a crack between volumes)")
    # faces: boundary triangles of the physical surfaces -> facet indices
    nv = mesh.p.shape[1] if hasattr(mesh, "p") else pts.shape[1]
    f = np.sort(mesh.facets, axis=0).astype(np.int64)
    key = (f[0] * (nv + 1) + f[1]) * (nv + 1) + f[2]
    order = np.argsort(key)
    skey = key[order]
    # vertex numbering of the mesh: MeshTet2 puts the vertices first, in the order of
    # np.unique(t[:4]) (its __post_init__); map our point numbers to it
    vert_of = np.full(pts.shape[1], -1, dtype=np.int64)
    uniq = np.unique(t10[:4])
    vert_of[uniq] = np.arange(uniq.size)

    def facets_of(surfaces):
        out = []
        for s in surfaces:
            types, _e, enodes = gmsh.model.mesh.getElements(2, s)
            for typ, nodes in zip(types, enodes):
                tri = index[nodes.astype(np.int64)].reshape(-1, 6 if typ == 9 else 3).T[:3]
                tri = vert_of[remap[tri]]
                if np.any(tri < 0):
                    raise FESolveError(f"surface {s} has nodes outside the volume mesh")
                tri = np.sort(tri, axis=0)
                k = (tri[0] * (nv + 1) + tri[1]) * (nv + 1) + tri[2]
                pos = np.searchsorted(skey, k)
                if np.any(pos >= skey.size) or np.any(skey[np.minimum(pos, skey.size - 1)] != k):
                    raise FESolveError(f"surface {s}'s triangles are not facets of the volume mesh")
                out.append(order[pos])
        return np.unique(np.concatenate(out)) if out else np.zeros(0, dtype=np.int64)

    faces = {name: facets_of(s) for name, s in surfaces.items()}
    return Solid(mesh, region, tuple(g[0] for g in groups), faces, np.asarray(E, float), np.asarray(nu, float),
                 np.asarray(rho, float), info={"gmsh_node_tags": tags[used], "t10": t10, "points": pts})


def stage_hinge_mesh(E, nu, t, r, w, *, level: int = 0, block_stiffness_factor: float = 1.0,
                     block_length: float | None = None, block_depth: float | None = None) -> Solid:
    """One notch hinge meshed exactly as in :func:`stage_mesh`, with two end blocks.

    The hinge is the structured transfinite block of :func:`hinge_divisions` at
    ``STAGE_ACROSS_T[level]`` elements across t (curved P2); the two end blocks, r/2 long,
    are meshed unstructured with the stage's graded size.  Frame of
    :mod:`cpm3prc.compliance.hinges` (x along the width, y across the notch, z along the
    hinge, thinnest section at z = 0).

    Parameters
    ----------
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson's ratio [-].
    t : float
        Neck thickness [m] (checked as :func:`cpm3prc.compliance.hinges.check_hinge`).
    r : float
        Notch radius [m].
    w : float
        Width [m].
    level : int
        0 .. :data:`STAGE_MAX_LEVEL`.
    block_stiffness_factor : float
        The end blocks' modulus over E [-], > 0 (default 1: the stage's bodies have modulus E).
    block_length : float, optional
        Each end block's length along the hinge [m], > 0 (default r/2).
    block_depth : float, optional
        Each end block's depth across the notch [m], >= t + 2r (default t + 2r, the blank's);
        a deeper block is centred on the blank (a hinge entering a wider body: its roots).

    Returns
    -------
    Solid
        Regions ``hinge`` and ``block``; faces ``clamp`` (z = -r - block_length) and ``tip``
        (z = r + block_length); ``info``: ``curved`` and ``divisions``.

    Raises
    ------
    ParameterError
        Invalid input.
    FESolveError
        gmsh failed or the mesh is not conforming.
    """
    from ..compliance.hinges import check_hinge
    from ..solid.occ import add_hinge, gmsh_session

    require_fe(gmsh=True)
    E, nu, t, r, w = (float(x) for x in check_hinge(E, nu, t, r, w))
    level = v.whole("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    factor = float(v.positive("block_stiffness_factor", block_stiffness_factor, ""))
    bl = 0.5 * r if block_length is None else float(v.positive("block_length", block_length, "m"))
    depth = t + 2.0 * r
    if block_depth is not None:
        depth = float(v.in_range("block_depth", block_depth, depth, 1e3 * depth, "m",
                                 why="the end blocks hold the whole blank's end face"))
    hg = _solid.Hinge("hinge", 0, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), t, r, w,
                      ("a", "b"), 1.0)
    div = hinge_divisions(t, r, w, STAGE_ACROSS_T[level])
    with gmsh_session("cpm3prc-fe3d-hinge") as gmsh:
        try:
            occ = gmsh.model.occ
            h = add_hinge(gmsh, hg)  # blank x in +-w/2, y in +-depth/2, z in +-r
            b1 = occ.addBox(-w / 2, -depth / 2, -r - bl, w, depth, bl)
            b2 = occ.addBox(-w / 2, -depth / 2, r, w, depth, bl)
            _, m = occ.fragment([(3, h)], [(3, b1), (3, b2)])
            h, b1, b2 = (mm[0][1] for mm in m)
            occ.synchronize()

            class _Occ:  # the two attributes _structure_hinges reads
                hinge_volumes = {"hinge": [h]}

            _structure_hinges(gmsh, _Occ, [hg], div)
            fb = _box_field(gmsh, hg.blank.lo, hg.blank.hi, div["end_size"], w, w)
            gmsh.model.mesh.field.setAsBackgroundMesh(fb)
            _mesh_options(gmsh, True)
            curved = _generate(gmsh, True)
            clamp = _faces_at(gmsh, [b1], 2, -r - bl)
            tip = _faces_at(gmsh, [b2], 2, r + bl)
            solid = _read_gmsh(gmsh, [("hinge", [h]), ("block", [b1, b2])], {"clamp": clamp, "tip": tip},
                               [E, factor * E], [nu, nu], [1.0, 1.0])
        except FESolveError:
            raise
        except Exception as exc:  # gmsh raises plain Exceptions
            raise FESolveError(f"meshing the hinge block at level {level} failed: {exc}") from exc
    solid.info.update({"curved": curved, "divisions": div})
    return solid


def _box_field(gmsh, lo, hi, size: float, outside: float, grading: float) -> int:
    """A gmsh "Box" size field: ``size`` [m] inside the box ``lo`` .. ``hi`` [m], ``outside`` [m]
    beyond, changing linearly over ``grading`` [m] around it.  Returns the field's tag."""
    fb = gmsh.model.mesh.field.add("Box")
    for name, val in zip(("XMin", "YMin", "ZMin", "XMax", "YMax", "ZMax"), (*lo, *hi)):
        gmsh.model.mesh.field.setNumber(fb, name, float(val))
    for name, val in (("VIn", size), ("VOut", outside), ("Thickness", grading)):
        gmsh.model.mesh.field.setNumber(fb, name, float(val))
    return fb


def _faces_at(gmsh, volumes, axis: int, value: float) -> list[int]:
    """Planar boundary surfaces of ``volumes`` lying on the plane x[axis] = value [m]."""
    out = []
    for vol in volumes:
        for _d, f in gmsh.model.getBoundary([(3, vol)], oriented=False):
            b = np.array(gmsh.model.getBoundingBox(2, f))
            if abs(b[axis] - value) < 1e-6 and abs(b[3 + axis] - value) < 1e-6:
                out.append(f)
    return out


def _mesh_options(gmsh, curved: bool) -> None:
    for opt, val in (("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.MeshSizeFromPoints", 0),
                     ("Mesh.MeshSizeFromCurvature", 0), ("Mesh.Algorithm", 6),
                     ("Mesh.Algorithm3D", 1), ("General.NumThreads", 1),
                     ("Mesh.SecondOrderLinear", 0 if curved else 1)):
        gmsh.option.setNumber(opt, val)


def _generate(gmsh, curved: bool) -> bool:
    """Generate the 3D mesh and make it second order; with ``curved``, mid-side nodes on the
    curved surfaces, untangled by gmsh's high-order optimiser where they fold an element,
    else straight edges.  Returns whether the mesh is curved.

    A curved mesh folds where a notch meets its hinge's end face: the notch circle is tangent
    to the end face there, so the corner cells of the structured block are cusps, and the
    mid-node of their arc edge turns ~36 tetrahedra per hinge inside out (level 0).  gmsh's
    ``HighOrder`` optimiser moves the mid-nodes of the elements below its quality threshold
    (scaled Jacobian 0.1) and of ``Mesh.HighOrderNumLayers`` layers of neighbours; one layer
    (gmsh's default is 6) untangles them all and keeps the notch surfaces exact (the mesh's
    volume within 1e-5 of the solid's), at a fifth of the cost; the elastic pre-pass, which
    untangled none of them, is skipped.  When an element stays invalid the mesh is remade with
    straight edges."""
    gmsh.model.mesh.generate(3)
    gmsh.model.mesh.setOrder(2)
    if curved:
        _types, etags, _n = gmsh.model.mesh.getElements(3)
        etags = np.concatenate(etags)
        if np.min(gmsh.model.mesh.getElementQualities(etags, "minSJ")) <= 0.0:
            gmsh.option.setNumber("Mesh.HighOrderNumLayers", 1)
            gmsh.model.mesh.optimize("HighOrder")
            if np.min(gmsh.model.mesh.getElementQualities(etags, "minSJ")) <= 0.0:
                gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
                gmsh.model.mesh.setOrder(1)
                gmsh.model.mesh.setOrder(2)
                curved = False
    return curved


def node_entities(gmsh, solid: Solid) -> dict[str, Any]:
    """Inside the gmsh session of :func:`stage_mesh`: each mesh point's
    geometric entity (dim, tag) and its parameters on it normalised to [0, 1], and the
    model's entities (dim, type) in tag order.  Stored in ``solid.info["nodes"]``."""
    tags = np.asarray(solid.info["gmsh_node_tags"], dtype=np.int64)
    where = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    where[tags] = np.arange(tags.size)
    dim = np.full(tags.size, 3, dtype=np.int8)
    tag = np.zeros(tags.size, dtype=np.int64)
    par = np.zeros((tags.size, 2))
    entities = []
    for d, t in gmsh.model.getEntities():
        entities.append((int(d), str(gmsh.model.getType(d, t))))
        if d == 3:
            continue
        ntags, _xyz, prm = gmsh.model.mesh.getNodes(d, t, includeBoundary=False, returnParametricCoord=True)
        ntags = np.asarray(ntags, dtype=np.int64)
        keep = ntags <= tags.max()
        idx = np.where(keep, where[np.minimum(ntags, tags.max())], -1)
        ok = idx >= 0
        dim[idx[ok]], tag[idx[ok]] = d, t
        if d in (1, 2) and len(prm):
            prm = np.asarray(prm, float).reshape(-1, d)
            lo, hi = (np.asarray(b, float) for b in gmsh.model.getParametrizationBounds(d, t))
            par[idx[ok], :d] = (prm[ok] - lo) / np.where(hi > lo, hi - lo, 1.0)
    return {"dim": dim, "tag": tag, "param": par, "entities": entities}


def stage_mesh(params, level: int = 0, layout=None, *, geometry=None, curved: bool = True,
               record_nodes: bool = False) -> Solid:
    """Mesh the stage's solid (the OpenCASCADE model of :mod:`cpm3prc.solid`) with gmsh in 10-node
    tetrahedra: every notch hinge a structured transfinite block with
    ``STAGE_ACROSS_T[level]`` elements across t (:func:`hinge_divisions`, 6 tetrahedra per
    cell), the bodies unstructured, graded from the hinges' end faces (``_stage_sizes``).

    Parameters
    ----------
    params, level, layout, geometry
        The design (SI), the mesh level [-] and the solid's layout, or the solid already
        built, as :func:`stage_size` takes them.
    curved : bool
        Mid-side nodes on the curved notch and hole surfaces (isoparametric); when gmsh
        leaves an element with a non-positive Jacobian the mesh is remade with straight edges.
    record_nodes : bool
        Also record each node's geometric entity and parameters (``info["nodes"]``,
        :func:`node_entities`): what a later morph of this mesh needs (:mod:`cpm3prc.fem.reuse`).

    Returns
    -------
    Solid
        Regions ``platform``, ``hinge``, ``body``, ``ground``; faces ``hole:<name>`` and
        ``pzt:<limb>``; ``info``: the level, the sizes, ``curved``, the meshing time [s].

    Raises
    ------
    FESolveError
        gmsh failed, a hinge volume is not a topological hexahedron, or the mesh is not
        conforming.
    """
    require_fe(gmsh=True)
    level = v.whole("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    from ..solid.occ import build_occ, gmsh_session

    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    s_body, boxes = _stage_sizes(geom, level)
    t0 = time.perf_counter()
    with gmsh_session("cpm3prc-fe3d") as gmsh:
        try:
            occm = build_occ(geom, hexahedral_hinges=True)
            p = geom.params
            div = _structure_hinges(gmsh, occm, geom.hinges, hinge_divisions(p.t, p.r, p.w, STAGE_ACROSS_T[level]))
            fields = [_box_field(gmsh, lo, hi, size, s_body, grading) for lo, hi, size, grading in boxes]
            fmin = gmsh.model.mesh.field.add("Min")
            gmsh.model.mesh.field.setNumbers(fmin, "FieldsList", fields)
            gmsh.model.mesh.field.setAsBackgroundMesh(fmin)
            _mesh_options(gmsh, curved)
            curved = _generate(gmsh, curved)
            solid = _gmsh_solid(gmsh, occm, geom)
            if record_nodes:
                solid.info["nodes"] = node_entities(gmsh, solid)
        except FESolveError:
            raise
        except Exception as exc:  # gmsh raises plain Exceptions
            raise FESolveError(f"meshing the stage at level {level} failed: {exc}") from exc
    solid.info.update({"level": level, "across_t": STAGE_ACROSS_T[level], "body_size_m": s_body,
                       "curved": curved, "mesh_seconds": time.perf_counter() - t0, "hinge_divisions": div})
    return solid
