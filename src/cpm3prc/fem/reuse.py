"""Reuse between the 3D FE checks of nearby designs (:func:`cpm3prc.fem.stage3d.solve_stage3d`
with ``reuse=``), SI throughout.

An optimisation loop checks design after design, each a few per cent from the last.  Their
meshes have the same topology (the same hinge divisions, the same solid's entities), so
instead of meshing again, :class:`StageReuse` *morphs* the first design's mesh onto the new
dimensions, and the assembly and the factorisation reuse what depends on the topology only:

* the mesh: every node classified on a geometric point or curve of the gmsh model goes to the
  same point, or the same normalised parameter of the same curve, of the new design's
  OpenCASCADE solid (:func:`cpm3prc.solid.occ.build_occ`; entity tags match when the
  topology matches, which is checked: their number and type in each dimension); the others
  follow by a harmonic extension of the displacement (a graph Laplacian over each element's
  10 nodes), the surface nodes are projected onto their new surface, and the volume nodes are
  extended again from the whole moved boundary;
* the element quality: the Jacobian determinant at each element's vertices and quadrature
  points (det J, a cubic, at its 20 lattice points and the quadrature points), before and
  after; the morph is refused (and a fresh mesh made, the reason kept in
  ``result.mesh["reuse_reason"]``) when an element turns inside out, when an element's
  distortion (min/max of det J over its points) drops below :attr:`StageReuse.min_quality_ratio`
  of its value in the fresh mesh, or when its volume changes by more than a factor
  :attr:`StageReuse.max_volume_ratio`;
* the assembly pattern (:class:`cpm3prc.fem.elasticity._Pattern`) and PARDISO's ordering and
  symbolic factorisation (:class:`cpm3prc.fem.solvers.PardisoSolver` ``reuse=``);
* optionally (``modes_from_previous``), the modes: the last design's Ritz vectors start a
  block subspace iteration (:func:`cpm3prc.fem.solvers.subspace_modes`, to the same tolerance
  as the fresh ARPACK solve).

The mesh stays the first design's, moved: a design far from it (a node moved by more than
``max_move`` of the stage's size, or hinge divisions more than ``max_division_change`` cells
from the base's) gets a fresh mesh, which becomes the new base.
tests/test_fem_reuse.py and benchmarks/fe3d_speed.py compare a morphed answer with a fresh
mesh's at the same level against that level's discretisation error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _validate as v
from .checks import FESolveError
from .elasticity import Solid, _p2_gradients
from .mesh import STAGE_ACROSS_T, hinge_divisions
from .resources import require_fe

__all__ = ["StageReuse", "morph_solid"]

#: Reference points of the quality check: the 20 points of the cubic lattice (det J of a P2
#: tetrahedron is a cubic polynomial) and the order-3 quadrature points.
_LATTICE = np.array([[i / 3, j / 3, k / 3] for i in range(4) for j in range(4) for k in range(4)
                     if i + j + k <= 3]).T


@dataclass
class _Base:
    """The fresh mesh a morph starts from: its design's geometry and level, the gmsh entities
    (dim, type) of its solid, each mesh point's entity (dim, tag) and normalised parameters,
    the element quality, the assembly pattern and the factorisation's analysis."""

    level: int
    divisions: tuple[int, int, int]
    entities: list[tuple[int, str]]
    solid: Solid
    points: np.ndarray  # (3, n) the mesh points (gmsh's order after reading: info["t10"] numbering)
    t10: np.ndarray  # (10, nel) in that numbering
    node_dim: np.ndarray
    node_tag: np.ndarray
    node_param: np.ndarray  # (n, 2) normalised to [0, 1] over the entity's parametrisation
    size: float  # the stage's size [m] (bounding-box diagonal)
    quality: np.ndarray  # (nel,) min/max det J over each element's points
    volume: np.ndarray  # (nel,) mean det J
    pattern: Any = None
    solver: Any = None
    laplacian: Any = None
    subspace: Any = None  # (n_q, p) the last model's reduced Ritz vectors: the next modal start

    def modal_start(self, n_q: int, n_modes: int) -> np.ndarray | None:
        """The start block of the next morphed model's modal solve: the last Ritz vectors,
        padded with seeded random columns to 2 n_modes (None when there are none of size n_q)."""
        S = self.subspace
        if S is None or S.shape[0] != n_q or S.shape[1] < n_modes:
            return None
        p = max(2 * n_modes, S.shape[1])
        extra = np.random.default_rng(0).standard_normal((n_q, p - S.shape[1]))
        return np.column_stack([S, extra]) if extra.size else np.array(S)


def _quality(skfem, points: np.ndarray, t10: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each element's min/max of det J over its vertices and quadrature points, and its mean det J."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    X = np.hstack([_LATTICE, get_quadrature(RefTet, 3)[0]])
    # t10 is in gmsh-read numbering with scikit-fem's edge order (mesh._read_gmsh), as
    # ElementTetP2 wants its 10 nodes
    _g, det = _p2_gradients(skfem, points, t10, X)
    return det.min(axis=1) / det.max(axis=1), det.mean(axis=1)


def _signature(geom, level: int) -> tuple[int, int, int]:
    p = geom.params
    d = hinge_divisions(p.t, p.r, p.w, STAGE_ACROSS_T[level])
    return int(d["n_arc"]), int(d["n_t"]), int(d["n_w"])


def _graph_laplacian(t10: np.ndarray, n: int):
    """The graph Laplacian D - A of the nodes, two nodes adjacent when they share an element."""
    from scipy import sparse

    i, j = np.triu_indices(10, 1)
    r = t10[i].ravel()
    c = t10[j].ravel()
    A = sparse.coo_matrix((np.ones(r.size), (r, c)), shape=(n, n)).tocsr()
    A = A + A.T
    A.data[:] = 1.0
    return (sparse.diags(np.asarray(A.sum(axis=1)).ravel()) - A).tocsr()


def _harmonic(L, X: np.ndarray, fixed: np.ndarray, D_fixed: np.ndarray) -> np.ndarray:
    """Positions X (n, 3) moved by the harmonic extension of the displacements D_fixed of the
    ``fixed`` nodes (graph Laplacian L, SPD once the fixed nodes are removed; one direct
    factorisation, :func:`cpm3prc.fem.solvers.make_solver`, for the three components)."""
    from .solvers import make_solver

    free = np.nonzero(~fixed)[0]
    fix = np.nonzero(fixed)[0]
    Lr = L[free]
    Lff = Lr[:, free].tocsr()
    rhs = -(Lr[:, fix] @ D_fixed)
    solver = make_solver("direct", Lff, lambda: np.zeros((free.size, 6)))
    out = X.copy()
    out[fix] += D_fixed
    out[free] += solver.solve(np.ascontiguousarray(rhs), tol=0.0, maxiter=0)[0]
    return out


def morph_solid(base: _Base, geom, max_division_change: int = 0) -> tuple[Solid | None, str, dict[str, Any]]:
    """The base's mesh moved onto the solid ``geom`` (same topology), or ``(None, reason, {})``.

    A fresh mesh of ``geom`` may have other hinge divisions (:func:`cpm3prc.fem.mesh.hinge_divisions`
    rounds t, r, w to whole numbers of cells: a few per cent of t or r moves ``n_arc`` by one);
    the morph keeps the base's when they differ by at most ``max_division_change`` cells.

    Returns the new :class:`Solid` (regions and faces of the base, E, nu, rho of ``geom``'s
    design), ``"morphed"`` and statistics: the largest node move [m], the worst element
    quality ratio and volume ratio against the base."""
    from ..solid.occ import build_occ, gmsh_session

    skfem = require_fe()
    sig = _signature(geom, base.level)
    if max(abs(a - b) for a, b in zip(sig, base.divisions)) > max_division_change:
        return None, (f"hinge divisions (n_arc, n_t, n_w) {sig} differ from the base mesh's {base.divisions} "
                      f"by more than {max_division_change}"), {}
    X = base.points.T.copy()  # (n, 3)
    new = X.copy()
    with gmsh_session("cpm3prc-fe3d-morph") as gmsh:
        try:
            build_occ(geom, hexahedral_hinges=True)
            ents = [(int(d), str(gmsh.model.getType(d, t))) for d, t in gmsh.model.getEntities()]
            if ents != base.entities:
                return None, (f"the solid's entities differ from the base mesh's ({len(ents)} against "
                              f"{len(base.entities)})"), {}
            bounds: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
            on = base.node_dim <= 1
            for d, t in {(int(a), int(b)) for a, b in zip(base.node_dim[on], base.node_tag[on])}:
                idx = np.nonzero((base.node_dim == d) & (base.node_tag == t))[0]
                if d == 0:
                    new[idx] = np.asarray(gmsh.model.getValue(0, t, []), float)[:3]
                    continue
                lo, hi = (np.asarray(b, float) for b in gmsh.model.getParametrizationBounds(1, t))
                bounds[(d, t)] = (lo, hi)
                u = lo[0] + base.node_param[idx, 0] * (hi[0] - lo[0])
                new[idx] = np.asarray(gmsh.model.getValue(1, t, u.tolist()), float).reshape(-1, 3)
            if base.laplacian is None:
                base.laplacian = _graph_laplacian(base.t10, X.shape[0])
            L = base.laplacian
            step = _harmonic(L, X, on, new[on] - X[on])
            surf = base.node_dim == 2
            for t in np.unique(base.node_tag[surf]):
                idx = np.nonzero(surf & (base.node_tag == t))[0]
                pts, _prm = gmsh.model.getClosestPoint(2, int(t), step[idx].ravel().tolist())
                step[idx] = np.asarray(pts, float).reshape(-1, 3)
            bnd = base.node_dim <= 2
            moved = _harmonic(L, X, bnd, step[bnd] - X[bnd])
        except FESolveError:
            raise
        except Exception as exc:  # gmsh raises plain Exceptions
            return None, f"the morph failed in gmsh: {exc}", {}
    q, vol = _quality(skfem, moved.T, base.t10)
    move = float(np.linalg.norm(moved - X, axis=1).max())
    stats = {"max_node_move_m": move, "worst_quality_ratio": float(np.min(q / base.quality)),
             "worst_volume_ratio": float(np.max(np.maximum(vol / base.volume, base.volume / np.maximum(vol, 1e-300))))
             if np.all(vol > 0) else float("inf"), "min_quality": float(np.min(q))}
    return Solid(skfem.MeshTet2(moved.T, base.t10), base.solid.region.copy(), base.solid.region_names,
                 {k: f.copy() for k, f in base.solid.faces.items()}, *_materials(geom),
                 info={**{k: val for k, val in base.solid.info.items() if k not in ("nodes", "mesh_seconds")},
                       "t10": base.t10}), "morphed", stats


def _materials(geom) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = geom.params
    return np.full(4, p.E), np.full(4, p.nu), np.full(4, p.rho)


@dataclass
class StageReuse:
    """What :func:`cpm3prc.fem.stage3d.solve_stage3d` keeps between the checks of nearby
    designs: pass one object to every call (``solve_stage3d(p, level, reuse=cache)``).

    The first call (and any call whose design cannot be morphed) meshes afresh and becomes the
    base; later calls at the same level morph the base's mesh onto their design when its
    topology is the same and the morphed elements pass the quality check, and reuse the
    assembly pattern and PARDISO's symbolic factorisation.  ``result.mesh["reuse"]`` is
    ``"fresh"`` or ``"morphed"``; ``result.mesh["reuse_reason"]`` says why a morph was not
    made.  The cache holds one mesh and PARDISO's analysis (its numerical factors are
    released after each call).

    Parameters
    ----------
    min_quality_ratio : float
        Refuse a morph in which an element's distortion (min/max of det J over its points)
        falls below this fraction of its value in the base mesh [-], 0 < . <= 1 (default 0.25:
        the cusp elements where a notch meets its hinge's end face, the worst of a fresh mesh,
        lose about half of theirs for a 3 % change of t and r).
    max_volume_ratio : float
        Refuse a morph that changes an element's volume by more than this factor [-], > 1
        (default 2).
    max_move : float
        Refuse a morph that moves a node by more than this fraction of the stage's size [-],
        > 0 (default 0.1).
    max_division_change : int
        Morph onto a design whose fresh mesh would have up to this many cells more or fewer
        along a hinge's arc, depth or width (:func:`cpm3prc.fem.mesh.hinge_divisions`) [-],
        0 .. 2 (default 0: only designs whose fresh mesh has the base's divisions; with 1,
        t + 3 % and r - 3 % on Table 2 at level 1 (16 arc cells kept, 15 fresh) give the neck
        stress 0.72 % off a fresh mesh, more than the level's discretisation error of 0.46 %).
    modes_from_previous : bool
        Start the modal solve of a morphed design from the last design's modes (a block subspace
        iteration, :func:`cpm3prc.fem.solvers.subspace_modes`, to ARPACK's tolerance) instead of
        ARPACK's Lanczos (default False: on Table 2 at level 1 on the shared 2 cores it took 42 s
        against ARPACK's 38 s, the modes of a design 3 % away being too far a start).
    """

    min_quality_ratio: float = 0.25
    max_volume_ratio: float = 2.0
    max_move: float = 0.1
    max_division_change: int = 0
    modes_from_previous: bool = False
    base: _Base | None = field(default=None, repr=False)
    history: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.min_quality_ratio = float(v.in_range("min_quality_ratio", self.min_quality_ratio, 1e-6, 1.0, ""))
        self.max_volume_ratio = float(v.in_range("max_volume_ratio", self.max_volume_ratio, 1.0 + 1e-9, 1e3, ""))
        self.max_move = float(v.in_range("max_move", self.max_move, 1e-9, 1.0, ""))
        self.max_division_change = v.whole("max_division_change", self.max_division_change, 0, 2)

    def clear(self) -> None:
        """Forget the base mesh (the next call meshes afresh)."""
        self.base = None

    def solid_for(self, geom, level: int) -> tuple[Solid | None, dict[str, Any]]:
        """The morphed solid of ``geom`` at ``level``, or ``None`` with the reason (a fresh mesh
        is then needed: :meth:`remember` it).  The second item is the ``result.mesh`` entries."""
        if self.base is None:
            return None, {"reuse": "fresh", "reuse_reason": "first design: no base mesh"}
        if self.base.level != level:
            return None, {"reuse": "fresh", "reuse_reason": f"level {level}, the base mesh is level {self.base.level}"}
        solid, how, stats = morph_solid(self.base, geom, self.max_division_change)
        if solid is None:
            return None, {"reuse": "fresh", "reuse_reason": how}
        why = []
        if stats["max_node_move_m"] > self.max_move * self.base.size:
            why.append(f"a node moves {stats['max_node_move_m']:.3g} m, more than {self.max_move:g} of the "
                       f"stage's size {self.base.size:.3g} m")
        if not stats["min_quality"] > 0.0:
            why.append(f"an element turns inside out (min/max of det J {stats['min_quality']:.3g})")
        if not stats["worst_quality_ratio"] >= self.min_quality_ratio:
            why.append(f"an element's quality falls to {stats['worst_quality_ratio']:.3g} of the base's "
                       f"(allowed >= {self.min_quality_ratio:g})")
        if not stats["worst_volume_ratio"] <= self.max_volume_ratio:
            why.append(f"an element's volume changes by a factor {stats['worst_volume_ratio']:.3g} "
                       f"(allowed <= {self.max_volume_ratio:g})")
        if why:
            return None, {"reuse": "fresh", "reuse_reason": "morph refused: " + "; ".join(why),
                          "morph_" + "stats": stats}
        return solid, {"reuse": "morphed", "morph_stats": stats}

    def remember(self, solid: Solid, level: int, geom, model) -> None:
        """Make the fresh ``solid`` (meshed with ``record_nodes=True``) of ``geom`` the base, with
        the assembly pattern and the factorisation of its ``model``."""
        skfem = require_fe()
        nodes = solid.info["nodes"]
        pts = np.asarray(solid.info["points"], float)
        t10 = np.asarray(solid.info["t10"])
        q, vol = _quality(skfem, pts, t10)
        lo, hi = pts.min(axis=1), pts.max(axis=1)
        self.base = _Base(level=level, divisions=_signature(geom, level), entities=list(nodes["entities"]),
                          solid=solid, points=pts, t10=t10, node_dim=nodes["dim"], node_tag=nodes["tag"],
                          node_param=nodes["param"], size=float(np.linalg.norm(hi - lo)), quality=q, volume=vol)
        self.keep(model)

    def keep(self, model) -> None:
        """Keep ``model``'s assembly pattern and PARDISO analysis for the next morphed design
        (the numerical factors are released)."""
        if self.base is None:
            return
        self.base.pattern = model._pattern
        self.base.subspace = getattr(model, "last_subspace", None)
        s = model._solvers.get("direct")
        if s is not None and getattr(s, "name", "") == "pardiso" and getattr(s, "_s", None) is not None:
            s._call(0, np.zeros((s._A.shape[0], 1)))  # phase 0: free the factors, keep the analysis
            self.base.solver = s
        else:
            self.base.solver = None
