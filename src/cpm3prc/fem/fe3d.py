r"""Three-dimensional finite-element model of notch hinges and of the whole stage.

Optional extra ``[fe]`` (scikit-fem, gmsh, pyamg); every import of those happens
inside the functions, so ``import cpm3prc.fem.fe3d`` works without them.

The counterpart of the paper's ANSYS check (Li & Xu 2009, Secs. 3.2, 5.2, 7.3:
SOLID186/187 elements, the six fixing holes clamped) built from free libraries:

* **elements**: quadratic tetrahedra (``skfem.ElementTetP2``, 10 nodes, the analogue of
  SOLID187), isoparametric on gmsh's second-order meshes (``skfem.MeshTet2``), 3D linear
  isotropic elasticity :math:`\sigma = \lambda\,\mathrm{tr}(\varepsilon) I + 2\mu\varepsilon`
  (``skfem.models.elasticity.linear_elasticity``), consistent mass
  :math:`M = \int \rho\, u \cdot v`;
* **constraints**: clamps (DOFs removed) and *rigid couplings* of a face to a master
  node of 6 DOFs, :math:`u_i = U + \Theta \times (x_i - x_0)` (the kinematic coupling of
  ANSYS' CERIG / Abaqus' \*KINEMATIC COUPLING), applied by exact elimination
  :math:`u = P q` -- symmetric positive definite, no penalty number to choose, no
  Lagrange multipliers (the system stays SPD, so CG and AMG apply);
* **springs**: a master DOF may carry a spring to ground (each PZT: ``k_pzt`` along its
  axis, see :func:`stage`), be held (rigid guide) or free;
* **rigid fit**: the platform's motion is the least-squares rigid motion
  :math:`\min_{U,\Theta} \sum_i |u_i - U - \Theta \times (x_i - c)|^2` over its nodes;
* **solvers**: ``"direct"`` (a sparse Cholesky factorisation by Intel MKL PARDISO through
  ``pypardiso`` when it is installed -- it is in the ``[fe]`` extra -- else SuperLU,
  ``scipy.sparse.linalg.splu``; one factorisation serves every load case and the
  shift-invert of the modal solve; ``"pardiso"`` and ``"superlu"`` ask for one of them) and ``"amg"``
  (conjugate gradient preconditioned by ``pyamg.smoothed_aggregation_solver`` with the
  six rigid-body modes as near-null space, Vanek, Mandel & Brezina 1996); modes by
  ``scipy.sparse.linalg.eigsh`` in shift-invert mode about 0 (direct), or LOBPCG
  preconditioned by the AMG hierarchy (amg).  docs/fe3d.md gives the measurements
  behind the default.

Units: SI throughout (m, N, Pa, kg/m^3); results in SI.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from .. import _validate as v
from ..errors import ParameterError
from ..paper import SAFETY_FACTOR
from .. import solid as _solid

if TYPE_CHECKING:
    from ..compliance.stage import HingeState

__all__ = [
    "require_fe",
    "Solid",
    "Coupling",
    "StaticSolution",
    "ModalSolution",
    "Model",
    "rigid_fit",
    "von_mises",
    "box_mesh",
    "hinge_mesh",
    "HingeResult",
    "hinge",
    "hinge_compliance",
    "HINGE_MODELS",
    "HINGE_MAX_LEVEL",
    "SOLVERS",
    "FESolveError",
    "available_memory",
    "stage",
    "stage_size",
    "stage_mesh",
    "FE3DResult",
    "check_many",
    "compare_network",
    "reduced",
    "reproduce_rows",
    "hinge_size",
    "hinge_divisions",
    "hinge_block",
    "plot_modes",
    "STAGE_STEPS",
]

#: Linear solvers offered (see the module docstring and docs/fe3d.md): ``"direct"`` is PARDISO
#: when ``pypardiso`` imports, else SuperLU.
SOLVERS = ("direct", "pardiso", "superlu", "amg")
_DIRECT = ("direct", "pardiso", "superlu")
#: Largest refinement level of :func:`hinge` (``ny = 2 + level`` elements across t).
HINGE_MAX_LEVEL = 4


class FESolveError(RuntimeError):
    """A mesh or a solve failed (gmsh error, singular stiffness, CG not converged)."""


def require_fe(gmsh: bool = False):
    """Import and return scikit-fem (and check gmsh when ``gmsh``), or raise an ImportError
    that says how to install the ``[fe]`` extra."""
    try:
        import skfem  # noqa: F401
        if gmsh:
            import gmsh as _g  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "cpm3prc.fem.fe3d needs scikit-fem, gmsh and pyamg, an optional extra: "
            f"pip install 'cpm3prc[fe]' (import failed: {exc})"
        ) from exc
    return skfem


def available_memory() -> int | None:
    """Bytes available to a new allocation (Linux MemAvailable), or None if unknown."""
    from .hinge2d import available_memory as _avail

    return _avail()


# --------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------


@dataclass
class Solid:
    """A tetrahedral mesh with named regions and faces (SI).

    ``mesh`` is a scikit-fem ``MeshTet`` or ``MeshTet2``; ``region`` (n_elements,) the
    region index of each element, named by ``region_names``; ``faces`` face name ->
    facet indices of ``mesh`` (boundary facets); ``E``, ``nu``, ``rho`` per region
    [Pa, -, kg/m^3].
    """

    mesh: Any
    region: np.ndarray
    region_names: tuple[str, ...]
    faces: dict[str, np.ndarray]
    E: np.ndarray
    nu: np.ndarray
    rho: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_elements(self) -> int:
        return int(self.mesh.t.shape[1])

    def elements_of(self, names: Sequence[str] | str) -> np.ndarray:
        """Element indices of the regions ``names`` (a name or a sequence of names)."""
        names = [names] if isinstance(names, str) else list(names)
        idx = [self.region_names.index(n) for n in names]
        return np.nonzero(np.isin(self.region, idx))[0]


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
    """Structured tetrahedral mesh of the beam box x in [0, L], y in [-b/2, b/2],
    z in [-h/2, h/2] [m] with ``n`` = (nx, ny, nz) cells; returns a scikit-fem MeshTet."""
    for name, val in (("L", L), ("b", b), ("h", h)):
        v.positive(name, val, "m")
    if len(n) != 3 or any(isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= 10_000
                          for k in n):
        raise ParameterError(f"n = {n!r} is invalid: give three whole numbers of cells, 1 .. 10000 each")
    skfem = require_fe()
    nx, ny, nz = (int(k) for k in n)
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

    The (z, y) section is :func:`cpm3prc.fem.hinge2d._mesh` (``ny`` elements across the thickness at
    every section, element length along z ~ h(z)/ny); it is extruded along x in layers
    graded from t/ny at the two free faces (where the anticlastic boundary layer of a wide
    hinge sits) to at most 2 t inside, each prism split into three tetrahedra.

    Returns ``(MeshTet, is_block)``: ``is_block`` marks the elements of the end blocks.
    """
    from ..compliance.hinges import check_hinge

    _, _, t, r, w = (float(x) for x in check_hinge(1.0, 0.3, t, r, w))  # geometry only: E, nu nominal
    if isinstance(ny, bool) or not isinstance(ny, (int, np.integer)) or not 1 <= ny <= 64:
        raise ParameterError(f"ny = {ny!r} is invalid: allowed range is a whole number 1 .. 64")
    if block_length is not None:
        block_length = float(v.positive("block_length", block_length, "m"))
    skfem = require_fe()
    from .hinge2d import _mesh

    block_length = 0.5 * r if block_length is None else float(block_length)
    p2, tri = _mesh(t, r, int(ny), block_length)
    xs = _layers(w, min(t / ny, w / 2.0), max(2.0 * t, t / ny))
    P, tets = _extrude(p2, tri, xs)
    tets = _orient(P, tets)
    mesh = skfem.MeshTet(P, tets)
    zc = P[2, tets].mean(axis=0)
    return mesh, np.abs(zc) > r


# --------------------------------------------------------------------------------------
# The linear model: K, M, clamps, couplings, springs
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Coupling:
    """A rigid coupling of a set of DOF locations to a 6-DOF master at ``point`` [m].

    ``dofs``: the global DOF numbers tied to the master (all three components of each
    node); ``point``: the master's reference point; ``stiffness`` (6,) per master DOF
    [ux, uy, uz, thx, thy, thz]: ``0`` free, ``np.inf`` held (rigid), a positive number a
    spring to ground [N/m or N m/rad] -- in the frame ``axes`` (3x3, columns: the master's
    local x, y, z; default global).
    """

    name: str
    dofs: np.ndarray
    point: np.ndarray
    stiffness: np.ndarray = field(default_factory=lambda: np.zeros(6))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))


@dataclass(frozen=True)
class StaticSolution:
    """Displacements of the load cases (SI): ``u`` (n_dofs, n_cases) full field [m];
    ``master`` name -> (6, n_cases) master motion [U (m); Theta (rad)] in global axes."""

    u: np.ndarray
    master: dict[str, np.ndarray]
    solver: str
    seconds: float
    iterations: list[int]


@dataclass(frozen=True)
class ModalSolution:
    """Lowest natural frequencies [Hz] and mass-normalised mode shapes (n_dofs, n)."""

    frequencies: np.ndarray
    shapes: np.ndarray
    solver: str
    seconds: float


def _rigid_block(d: np.ndarray) -> np.ndarray:
    """(3, 6) map of [U; Theta] to the displacement of a point at offset d (3,):
    u = U + Theta x d."""
    dx, dy, dz = d
    return np.array([[1, 0, 0, 0, dz, -dy], [0, 1, 0, -dz, 0, dx], [0, 0, 1, dy, -dx, 0]], dtype=float)


def _have_pardiso() -> bool:
    try:
        import pypardiso  # noqa: F401
    except (ImportError, OSError):  # OSError: the wheel's libmkl_rt did not load
        return False
    return True


class _SuperLUFactor:
    """SuperLU (``scipy.sparse.linalg.splu``) of an SPD matrix: MMD ordering on A^T + A,
    symmetric mode, no pivoting (docs/fe3d.md: 2.4x faster than the COLAMD default)."""

    name = "superlu"

    def __init__(self, A) -> None:
        from scipy.sparse.linalg import splu

        try:
            self._lu = splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise FESolveError(f"the stiffness matrix could not be factorised ({exc}): the model "
                               "is not held against a rigid-body motion") from None
        self.factor_bytes = int(self._lu.L.nnz + self._lu.U.nnz) * 12

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(b, float))


class _PardisoFactor:
    """Sparse Cholesky (LL^T, real symmetric positive definite: PARDISO matrix type 2) by
    Intel MKL PARDISO through ``pypardiso``, METIS nested-dissection ordering (PARDISO's
    default).  Only the upper triangle is passed, as PARDISO's symmetric types require."""

    name = "pardiso"

    def __init__(self, A) -> None:
        import pypardiso
        from scipy import sparse

        self._A = sparse.triu(A, format="csr")
        self._A.sort_indices()
        self._s = pypardiso.PyPardisoSolver(mtype=2)
        try:
            self._s.factorize(self._A)
        except pypardiso.pardiso_wrapper.PyPardisoError as exc:  # -4: zero pivot (not positive definite)
            raise FESolveError(f"the stiffness matrix could not be factorised (PARDISO: {exc}): the model "
                               "is not held against a rigid-body motion") from None
        # pypardiso keeps a copy of the matrix to recognise it in solve(); phase 33 below
        # does not need it
        self._s.remove_stored_factorization()
        # iparm(15..17), 1-based: peak memory of the analysis, permanent and factor memory [KB]
        ip = self._s.iparm
        self.factor_bytes = int(max(ip[14], ip[15] + ip[16])) * 1024

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asfortranarray(np.asarray(b, float))
        # phase 33 (solve with the stored factors) directly: pypardiso's solve() would hash
        # the whole matrix on every call to check it is the factorised one
        self._s.set_phase(33)
        return self._s._call_pardiso(self._A, b)

    def __del__(self) -> None:  # release MKL's memory: the factors and the analysis (phase -1)
        try:
            self._s.free_memory(everything=True)
        except Exception:
            pass


def _factorise(A, solver: str):
    """A direct factorisation of the SPD matrix A for ``solver`` in :data:`_DIRECT`."""
    if solver == "superlu" or (solver == "direct" and not _have_pardiso()):
        return _SuperLUFactor(A)
    if not _have_pardiso():
        raise ImportError("solver='pardiso' needs pypardiso, which the [fe] extra installs on x86-64 only "
                          "(Intel MKL): pip install 'cpm3prc[fe]'; elsewhere use solver='superlu'")
    return _PardisoFactor(A)


class Model:
    """3D linear elasticity of a :class:`Solid` with clamps, rigid couplings and springs.

    Parameters
    ----------
    solid : Solid
        Mesh, regions, per-region E [Pa], nu [-], rho [kg/m^3].
    clamped_faces : sequence of str
        Face names of ``solid.faces`` whose DOFs are all held at zero.
    couplings : Sequence[tuple]
        sequence of (face name, point [m], stiffness (6,), axes (3, 3))
        Each face tied rigidly to a master at ``point``; stiffness per master DOF in the
        master's axes (0 free, inf held, > 0 a spring to ground).
    mass : bool
        Assemble the consistent mass matrix too (for :meth:`modes`).
    """

    def __init__(self, solid: Solid, clamped_faces: Sequence[str] = (), couplings: Sequence[tuple] = (),
                 *, mass: bool = False, intorder: int | None = None):
        skfem = require_fe()
        from scipy import sparse

        t0 = time.perf_counter()
        self.solid = solid
        mesh = solid.mesh
        elem = skfem.ElementVector(skfem.ElementTetP2())
        order = intorder if intorder is not None else (2 if isinstance(mesh, skfem.MeshTet1) and
                                                       not isinstance(mesh, skfem.MeshTet2) else 3)
        self.basis = skfem.Basis(mesh, elem, intorder=order)
        N = self.basis.N
        K, M = _assemble_p2(skfem, mesh, solid, order, mass)
        self.K = K.tocsr()
        self.M = M
        self.assembly_seconds = time.perf_counter() - t0

        # DOF bookkeeping: component and location of every DOF
        self.doflocs = self.basis.doflocs  # (3, N)
        comp = np.empty(N, dtype=int)
        for c in range(3):
            comp[self.basis.nodal_dofs[c]] = c
            comp[self.basis.edge_dofs[c]] = c
        self.comp = comp
        held = np.zeros(N, dtype=bool)
        for name in clamped_faces:
            held[self.face_dofs(name)] = True
        coupled = np.zeros(N, dtype=bool)
        self.couplings: list[Coupling] = []
        for face, point, stiff, axes in couplings:
            dofs = self.face_dofs(face)
            dofs = dofs[~held[dofs]]
            if np.any(coupled[dofs]):
                raise ParameterError(f"face {face!r} shares nodes with another coupled face")
            coupled[dofs] = True
            self.couplings.append(Coupling(face, dofs, np.asarray(point, float),
                                           np.asarray(stiff, float), np.asarray(axes, float)))
        free = np.nonzero(~held & ~coupled)[0]
        self.n_free = free.size
        # u = P q; q = [u_free; masters' kept DOFs]
        rows, cols, vals = [free], [np.arange(free.size)], [np.ones(free.size)]
        col = free.size
        self.master_cols: dict[str, np.ndarray] = {}
        self.master_T: dict[str, np.ndarray] = {}  # global [U; Theta] = T @ local
        springs = []
        for cp in self.couplings:
            R = cp.axes
            T = np.zeros((6, 6))
            T[:3, :3], T[3:, 3:] = R, R
            keep = np.nonzero(~np.isinf(cp.stiffness))[0]
            d = self.doflocs[:, cp.dofs] - cp.point[:, None]  # (3, n)
            # u_i(component c) = sum_j G[c, j](d_i) * (T @ local)_j
            G = np.stack([_rigid_block(d[:, i]) for i in range(d.shape[1])])  # (n, 3, 6)
            Gc = G[np.arange(cp.dofs.size), self.comp[cp.dofs]] @ T  # (n, 6) in the master's axes
            cols_k = col + np.arange(keep.size)
            for j, kk in enumerate(keep):
                nz = np.abs(Gc[:, kk]) > 0
                rows.append(cp.dofs[nz])
                cols.append(np.full(int(nz.sum()), cols_k[j]))
                vals.append(Gc[nz, kk])
                if cp.stiffness[kk] > 0:
                    springs.append((cols_k[j], float(cp.stiffness[kk])))
            self.master_cols[cp.name] = np.full(6, -1)
            self.master_cols[cp.name][keep] = cols_k
            self.master_T[cp.name] = T
            col += keep.size
        self.n_q = col
        self.P = sparse.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(N, col)).tocsr()
        Kq = (self.P.T @ self.K @ self.P).tocsr()
        if springs:
            idx = np.array([s[0] for s in springs])
            Kq = Kq + sparse.csr_matrix((np.array([s[1] for s in springs]), (idx, idx)), shape=Kq.shape)
        self.Kq = Kq.tocsc()
        self.Mq = (self.P.T @ self.M @ self.P).tocsc() if mass else None
        self._lu: Any = None  # the direct factorisation, made on first use
        self._amg = None
        self.setup_seconds = time.perf_counter() - t0

    # --- look-ups ---------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """Displacement unknowns of the mesh (3 per P2 node)."""
        return int(self.basis.N)

    def face_dofs(self, name: str) -> np.ndarray:
        if name not in self.solid.faces:
            raise ParameterError(f"no face named {name!r}; faces: {', '.join(self.solid.faces)}")
        return np.unique(self.basis.get_dofs(facets=self.solid.faces[name]).flatten())

    def region_dofs(self, names) -> np.ndarray:
        """DOF numbers of the elements of regions ``names``."""
        els = self.solid.elements_of(names)
        return np.unique(self.basis.element_dofs[:, els])

    # --- loads ----------------------------------------------------------------------
    def master_load(self, name: str, load: np.ndarray) -> np.ndarray:
        """Reduced load vector of a load [F (N); M (N m)] in global axes on master ``name``."""
        f = np.zeros(self.n_q)
        local = self.master_T[name].T @ np.asarray(load, float)  # work-conjugate to local DOFs
        cols = self.master_cols[name]
        for j in range(6):
            if cols[j] >= 0:
                f[cols[j]] += local[j]
        return f

    def master_motion(self, name: str, q: np.ndarray) -> np.ndarray:
        """Master motion [U (m); Theta (rad)] in global axes from reduced solution(s) q."""
        q = np.atleast_2d(q.T).T
        local = np.zeros((6, q.shape[1]))
        cols = self.master_cols[name]
        for j in range(6):
            if cols[j] >= 0:
                local[j] = q[cols[j]]
        return self.master_T[name] @ local

    # --- solvers --------------------------------------------------------------------
    def near_null_space(self) -> np.ndarray:
        """The six rigid-body modes in the reduced unknowns q, (n_q, 6) (for pyamg)."""
        B = np.zeros((self.n_q, 6))
        free = self.P[:, : self.n_free].tocoo()
        dofs = np.empty(self.n_free, dtype=int)
        dofs[free.col] = free.row
        B[: self.n_free] = _rigid_columns(self.doflocs[:, dofs], self.comp[dofs])
        for cp in self.couplings:
            T = self.master_T[cp.name]
            G0 = np.zeros((6, 6))
            G0[:3] = _rigid_block(cp.point)
            G0[3:, 3:] = np.eye(3)
            loc = T.T @ G0  # local master DOFs of each rigid mode
            cols = self.master_cols[cp.name]
            for j in range(6):
                if cols[j] >= 0:
                    B[cols[j]] = loc[j]
        return B

    def solve(self, F: np.ndarray, *, solver: str = "direct", tol: float = 1e-10,
              maxiter: int = 2000) -> StaticSolution:
        """Solve K q = F for reduced load vectors F (n_q,) or (n_q, n_cases)."""
        if solver not in SOLVERS:
            raise ParameterError(f"solver = {solver!r} is invalid: allowed values are {', '.join(SOLVERS)}")
        F = np.asarray(F, float)
        F2 = F.reshape(self.n_q, -1)
        t0 = time.perf_counter()
        iters: list[int] = []
        if solver in _DIRECT:
            self._check_held()
            Q = self._direct(solver).solve(F2)
        else:
            from scipy.sparse.linalg import cg

            ml = self._amg_solver()
            Mprec = ml.aspreconditioner(cycle="V")
            Q = np.empty_like(F2)
            for k in range(F2.shape[1]):
                count = [0]

                def cb(_x, count=count):
                    count[0] += 1

                norm = float(np.linalg.norm(F2[:, k]))
                if norm == 0.0:
                    Q[:, k] = 0.0
                    iters.append(0)
                    continue
                x, info = cg(self.Kq, F2[:, k], rtol=tol, maxiter=maxiter, M=Mprec, callback=cb)
                if info != 0:
                    raise FESolveError(f"AMG-preconditioned CG did not converge to rtol = {tol:g} in "
                                       f"{maxiter} iterations (info = {info}); use solver='direct'")
                Q[:, k] = x
                iters.append(count[0])
        if not np.all(np.isfinite(Q)):
            raise FESolveError("the solve produced non-finite displacements: the model is not held "
                               "(a rigid-body motion is free) or the mesh is degenerate")
        if solver in _DIRECT:
            # normwise backward error |K q - F| / (|K| |q| + |F|) (Rigal & Gaches 1967): a
            # stable factorisation leaves ~1e-15 even for an ill-conditioned K, whose plain
            # relative residual can be large; 1e-8 flags a factorisation gone wrong
            from scipy.sparse.linalg import norm as spnorm

            kn = spnorm(self.Kq, 1)
            berr = np.linalg.norm(self.Kq @ Q - F2, 1, axis=0) / (
                kn * np.linalg.norm(Q, 1, axis=0) + np.linalg.norm(F2, 1, axis=0) + 1e-300)
            if np.any(berr > 1e-8):
                raise FESolveError(f"the direct solve's backward error is {float(berr.max()):.3g} "
                                   "(allowed <= 1e-8): the stiffness is singular to rounding or the "
                                   "factorisation failed")
        u = self.P @ Q
        masters = {cp.name: self.master_motion(cp.name, Q) for cp in self.couplings}
        used = self._lu.name if solver in _DIRECT else solver
        return StaticSolution(u=u, master=masters, solver=used, seconds=time.perf_counter() - t0,
                              iterations=iters)

    def _check_held(self) -> None:
        """Refuse a model free to move rigidly: a rigid-body motion b of the reduced unknowns
        (any combination of the six) with ||K b|| <= sqrt(eps) ||K||_1 ||b|| is in K's null space to half the working
        precision (a held model is far from it: clamps, held master DOFs and springs make
        K b of order 1e-6 .. 1e-4 of ||K|| ||b|| even for the thinnest hinges of the tests,
        a free one leaves 1e-17).  Checked directly, not through the residual: tiny pivots can
        hide a free motion from the factorisation, and the residual of a regular but
        ill-conditioned model (a 0.04 mm neck between 1000 E blocks: relative residual 0.3
        with SuperLU and PARDISO alike, both solvers agreeing to 4e-5) says nothing about
        it."""
        if getattr(self, "_held", False):
            return
        import scipy.linalg
        from scipy.sparse.linalg import norm as spnorm

        B = self.near_null_space()
        KB = self.Kq @ B
        # over every combination b = B c of the six motions (a rotation about any point, not
        # only the basis's translations and rotations about the origin): the smallest
        # |K B c| / |B c| is the square root of the smallest eigenvalue of
        # (KB)^T KB c = lam B^T B c
        lam, vec = scipy.linalg.eigh(KB.T @ KB, B.T @ B)
        ratio = float(np.sqrt(max(lam[0], 0.0))) / (spnorm(self.Kq, 1) + 1e-300)
        if ratio <= np.sqrt(np.finfo(float).eps):
            names = ("u_x", "u_y", "u_z", "theta_x", "theta_y", "theta_z")
            c = vec[:, 0] / np.abs(vec[:, 0]).max()
            free = " + ".join(f"{v:+.2g} {n}" for n, v in zip(names, c) if abs(v) > 1e-3)
            raise FESolveError(f"the model is not held against a rigid-body motion (free: {free}, about "
                               f"the origin: |K b| / (|K| |b|) = {ratio:.3g}, allowed > sqrt(eps))")
        self._held = True

    def _direct(self, solver: str = "direct"):
        """The factorisation of Kq (made once, kept for the later solves and the modes)."""
        if self._lu is None or (solver != "direct" and self._lu.name != solver):
            self._lu = _factorise(self.Kq, solver)
        return self._lu

    def _amg_solver(self):
        if self._amg is None:
            import pyamg

            self._amg = pyamg.smoothed_aggregation_solver(self.Kq.tocsr(), B=self.near_null_space(),
                                                          max_coarse=500)
        return self._amg

    def modes(self, n: int = 6, *, solver: str = "direct", tol: float = 1e-8) -> ModalSolution:
        """Lowest ``n`` natural frequencies [Hz]: K phi = omega^2 M phi."""
        if self.Mq is None:
            raise ParameterError("this Model was built without mass=True; cannot compute modes")
        if solver not in SOLVERS:
            raise ParameterError(f"solver = {solver!r} is invalid: allowed values are {', '.join(SOLVERS)}")
        from scipy.sparse.linalg import LinearOperator, eigsh, lobpcg

        t0 = time.perf_counter()
        n = int(n)
        if solver in _DIRECT:
            self._check_held()
            lu = self._direct(solver)
            op = LinearOperator(self.Kq.shape, matvec=lu.solve, dtype=float)
            lam, phi = eigsh(self.Kq, k=n, M=self.Mq, sigma=0.0, which="LM", OPinv=op, tol=tol)
        else:
            ml = self._amg_solver()
            rng = np.random.default_rng(0)
            X = rng.standard_normal((self.n_q, max(2 * n, n + 4)))
            lam, phi = lobpcg(self.Kq, X, B=self.Mq, M=ml.aspreconditioner(), largest=False,
                              tol=tol ** 0.5, maxiter=400)
            lam, phi = lam[:n], phi[:, :n]
        order = np.argsort(lam)
        lam, phi = lam[order], phi[:, order]
        if np.any(~np.isfinite(lam)):
            raise FESolveError("the eigen-solve produced non-finite eigenvalues")
        # mass-normalise
        phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, self.Mq @ phi))
        freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
        used = self._lu.name if solver in _DIRECT else solver
        return ModalSolution(frequencies=freqs, shapes=self.P @ phi, solver=used,
                             seconds=time.perf_counter() - t0)

    # --- post-processing ------------------------------------------------------------
    def von_mises_max(self, u: np.ndarray, elements: np.ndarray | None = None) -> float:
        """Largest von Mises stress [Pa] of the field u, read at the element vertices
        (the P2 stress is linear in each element, extreme at a vertex) of ``elements``."""
        return float(np.max(von_mises(self, u, elements)))


def _assemble_p2(skfem, mesh, solid: Solid, intorder: int, mass: bool, chunk: int = 4000):
    """Stiffness (and consistent mass) of 3D linear elasticity on P2 tetrahedra, by blocks.

    The same bilinear forms as ``skfem.models.elasticity.linear_elasticity`` and
    ``rho u . v``, assembled from the scalar P2 gradients: for shape functions i, j and
    components a, b, K[(i,a),(j,b)] = int lam d_a phi_i d_b phi_j + mu (delta_ab grad phi_i .
    grad phi_j + d_b phi_i d_a phi_j) (a test checks it against ``skfem.asm``).  Vector DOF
    numbering of ``ElementVector``: 3 * scalar DOF + component."""
    from scipy import sparse
    from skfem.models.elasticity import lame_parameters

    from skfem.assembly import Dofs

    elem = skfem.ElementTetP2()
    dofs_all = Dofs(mesh, elem)  # numbered once (a Basis per chunk would renumber the whole mesh)
    mapping = mesh._mapping()
    N = 3 * int(dofs_all.N)
    lam_e = np.empty(solid.n_elements)
    mu_e = np.empty(solid.n_elements)
    rho_e = np.empty(solid.n_elements)
    for k in range(len(solid.region_names)):
        lam, mu = lame_parameters(float(solid.E[k]), float(solid.nu[k]))
        sel = solid.region == k
        lam_e[sel], mu_e[sel], rho_e[sel] = lam, mu, float(solid.rho[k])
    eye3 = np.eye(3)
    Ks, Ms = [], []  # per-chunk CSR matrices: the triplets of one chunk at a time (peak memory)
    for start in range(0, solid.n_elements, chunk):
        els = np.arange(start, min(start + chunk, solid.n_elements))
        sb = skfem.CellBasis(mesh, elem, mapping=mapping, elements=els, intorder=intorder, dofs=dofs_all,
                             disable_doflocs=True)
        dx = sb.dx  # (nel, nqp), quadrature weights times |det J|
        grad = np.stack([sb.basis[i][0].grad for i in range(10)])  # (10, 3, nel, nqp)
        # G[i, j, a, b, e] = int d_a phi_i d_b phi_j
        G = np.einsum("iaeq,jbeq,eq->ijabe", grad, grad, dx, optimize=True)
        lap = np.einsum("ijaae->ije", G)
        Ke = (lam_e[els] * G + mu_e[els] * np.swapaxes(G, 2, 3)
              + mu_e[els] * lap[:, :, None, None, :] * eye3[None, None, :, :, None])  # (i, j, a, b, e)
        dofs = sb.element_dofs  # (10, nel) scalar DOFs
        vd = 3 * dofs[:, None, :] + np.arange(3)[None, :, None]  # (i, a, e)
        R = np.broadcast_to(vd[:, None, :, None, :], Ke.shape)
        C = np.broadcast_to(vd[None, :, None, :, :], Ke.shape)
        r, c = R.ravel().astype(np.int32 if N < 2**31 else np.int64), C.ravel().astype(np.int32 if N < 2**31 else np.int64)
        Ks.append(sparse.coo_matrix((Ke.ravel(), (r, c)), shape=(N, N)).tocsr())
        if mass:
            phi = np.stack([sb.basis[i][0].value for i in range(10)])  # (10, nel, nqp)
            Me = np.einsum("ieq,jeq,eq->ije", phi, phi, dx * rho_e[els][:, None], optimize=True)
            Ms.append(sparse.coo_matrix(((Me[:, :, None, None, :] * eye3[None, None, :, :, None]).ravel(), (r, c)),
                                        shape=(N, N)).tocsr())
    return _tree_sum(Ks), (_tree_sum(Ms) if mass else None)


def _tree_sum(mats: list) -> Any:
    """Sum of sparse matrices pairwise (a balanced tree: each entry is copied ~log2(n) times,
    not n times as a running sum would)."""
    while len(mats) > 1:
        mats = [mats[i] + mats[i + 1] if i + 1 < len(mats) else mats[i] for i in range(0, len(mats), 2)]
    return mats[0].tocsr()


def _rigid_columns(x: np.ndarray, comp: np.ndarray) -> np.ndarray:
    """(n, 6) rigid-body modes [U; Theta about the origin] at DOFs of component ``comp``
    located at x (3, n)."""
    n = comp.size
    B = np.zeros((n, 6))
    B[np.arange(n), comp] = 1.0
    dx, dy, dz = x
    # u = Theta x p: ux = thy z - thz y; uy = thz x - thx z; uz = thx y - thy x
    B[:, 3] = np.where(comp == 1, -dz, np.where(comp == 2, dy, 0.0))
    B[:, 4] = np.where(comp == 0, dz, np.where(comp == 2, -dx, 0.0))
    B[:, 5] = np.where(comp == 0, -dy, np.where(comp == 1, dx, 0.0))
    return B


def von_mises(model: Model, u: np.ndarray, elements: np.ndarray | None = None) -> np.ndarray:
    """von Mises stress [Pa] at the 4 vertices of each element of ``elements`` (default
    all), shape (n_elements, 4), for the displacement field u [m] (n_dofs,)."""
    skfem = require_fe()
    from skfem.models.elasticity import lame_parameters

    solid = model.solid
    els = np.arange(solid.n_elements) if elements is None else np.asarray(elements)
    X = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    out = np.empty((els.size, 4))
    for k in range(len(solid.region_names)):
        mask = solid.region[els] == k
        sel = els[mask]
        if sel.size == 0:
            continue
        b = skfem.Basis(solid.mesh, model.basis.elem, elements=sel, quadrature=(X, np.ones(4) / 24))
        g = b.interpolate(u).grad  # (3, 3, nel, 4)
        lam, mu = lame_parameters(float(solid.E[k]), float(solid.nu[k]))
        eps = 0.5 * (g + np.swapaxes(g, 0, 1))
        tr = eps[0, 0] + eps[1, 1] + eps[2, 2]
        s = 2 * mu * eps
        for i in range(3):
            s[i, i] += lam * tr
        vm = np.sqrt(0.5 * ((s[0, 0] - s[1, 1]) ** 2 + (s[1, 1] - s[2, 2]) ** 2 + (s[2, 2] - s[0, 0]) ** 2)
                     + 3.0 * (s[0, 1] ** 2 + s[1, 2] ** 2 + s[0, 2] ** 2))
        out[mask] = vm
    return out


def rigid_fit(x: np.ndarray, u: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Least-squares rigid motion of points x (3, n) [m] displaced by u (3, n) [m]:
    ``[U (m); Theta (rad)]`` (6,) minimising sum |u_i - U - Theta x (x_i - centre)|^2,
    U the translation of ``centre`` [m] (small rotations)."""
    x, u = np.asarray(x, float), np.asarray(u, float)
    d = x - np.asarray(centre, float)[:, None]
    n = x.shape[1]
    A = np.zeros((3 * n, 6))
    A[0::3, 0] = A[1::3, 1] = A[2::3, 2] = 1.0
    # u = U + Theta x d
    A[0::3, 4], A[0::3, 5] = d[2], -d[1]
    A[1::3, 3], A[1::3, 5] = -d[2], d[0]
    A[2::3, 3], A[2::3, 4] = d[1], -d[0]
    sol, *_ = np.linalg.lstsq(A, u.T.reshape(-1), rcond=None)
    return sol


# --------------------------------------------------------------------------------------
# One notch hinge in 3D
# --------------------------------------------------------------------------------------

#: Catalogue names of the 3D FE hinge model (Sec. "fe3d" of cpm3prc.compliance.hinges): the level
#: is the suffix; "fe3d" is the default level.
HINGE_MODELS = ("fe3d",) + tuple(f"fe3d_level{k}" for k in range(HINGE_MAX_LEVEL + 1))
#: Default level of :func:`hinge` (docs/fe3d.md: within 0.5 % of level 3 on k_rot).
HINGE_DEFAULT_LEVEL = 1
#: Peak memory per displacement unknown of :func:`hinge` with the direct solver [B]
#: (SuperLU factors of the thin, plate-like hinge meshes; measured in benchmarks/fe3d.py).
HINGE_BYTES_PER_DOF = 6000


@dataclass(frozen=True)
class HingeResult:
    """The 3D FE compliance of one notch hinge (SI).

    ``compliance`` (6, 6): rows [ux, uy, uz, thx, thy, thz] [m, rad], columns
    [Fx, Fy, Fz, Mx, My, Mz] [N, N m] of a rigid master at the hinge centre (z = 0)
    tied to the free end block, the other block clamped -- the frame and the
    ``at="centre"`` convention of :func:`cpm3prc.compliance.hinges.compliance_matrix`.
    """

    E: float
    nu: float
    t: float
    r: float
    w: float
    level: int
    ny: int
    n_elements: int
    n_dofs: int
    compliance: np.ndarray
    seconds: float

    @property
    def k_rot(self) -> float:
        """Working-axis rotational stiffness 1/C_thx-Mx [N m/rad]."""
        return float(1.0 / self.compliance[3, 3])

    def entries(self) -> dict[str, float]:
        """Compliance entries by the names of :data:`cpm3prc.compliance.hinges.ENTRIES` (SI)."""
        from ..compliance.hinges import ENTRIES

        return {k: float(self.compliance[i, j]) for k, (i, j, _u) in ENTRIES.items()}


def _check_int(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= int(value) <= hi:
        raise ParameterError(f"{name} = {value!r} is invalid: allowed range is an integer {lo} .. {hi}")
    return int(value)


def hinge(E, nu, t, r, w, *, level: int = HINGE_DEFAULT_LEVEL, block_length: float | None = None,
          block_stiffness_factor: float = 1000.0, solver: str = "direct") -> HingeResult:
    """Full 6x6 compliance of one right-circular notch hinge from a 3D solid.

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa]
    nu : float or array_like
        Poisson's ratio [-], -1 < nu < 0.5
    t : float or array_like
        thinnest thickness [m], 0 < t < 2r
    r : float or array_like
        notch radius [m]
    w : float or array_like
        width along the working axis [m]
    level : int
        0 .. :data:`HINGE_MAX_LEVEL`; ``ny = 2 + level`` quadratic elements across
        the thickness at every section (default :data:`HINGE_DEFAULT_LEVEL`)
    block_length : float | None
        end blocks' length [m] (default r/2), modulus ``block_stiffness_factor``
        x E (default 1000: the rigid links of the beam models, as :mod:`cpm3prc.fem.hinge2d`)
    solver : str
        one of :data:`SOLVERS` (``"direct"``: PARDISO if installed, else SuperLU)

    Raises
    ------
    ParameterError
        Invalid input, a level outside 0 .. HINGE_MAX_LEVEL, or a model estimated larger
        than 80 % of the available memory (before any meshing).

    Notes
    -----
    Model: the block face at z = -r - block_length clamped, the face at z = +r +
    block_length tied to a rigid master at the centre (0, 0, 0); six unit loads on the
    master give the compliance column by column (symmetrised).  Includes what a 2D model
    cannot: out-of-plane bending (thy-My), the lateral shear ux-Fx and torsion (thz-Mz),
    and the anticlastic plate effect across w.
    """
    from ..compliance.hinges import check_hinge

    require_fe()
    E, nu, t, r, w = (float(x) for x in check_hinge(E, nu, t, r, w))
    level = _check_int("level (3D hinge mesh level)", level, 0, HINGE_MAX_LEVEL)
    factor = float(v.positive("block_stiffness_factor", block_stiffness_factor, ""))
    bl = 0.5 * r if block_length is None else float(v.positive("block_length", block_length, "m"))
    ny = 2 + level
    n_dofs, need = hinge_size(t, r, w, level=level, block_length=bl)
    avail = available_memory()
    if avail is not None and need > 0.8 * avail:
        raise ParameterError(
            f"level (3D hinge mesh level) = {level} is too large for this machine: about {n_dofs} unknowns, "
            f"~{need / 2**30:.3g} GiB estimated, {avail / 2**30:.3g} GiB available (allowed: <= 80 % of it)")
    t0 = time.perf_counter()
    mesh, is_block = hinge_mesh(t, r, w, ny=ny, block_length=bl)
    zf = mesh.facets_satisfying(lambda x: np.isclose(x[2], -r - bl, atol=1e-9 * r), boundaries_only=True)
    zt = mesh.facets_satisfying(lambda x: np.isclose(x[2], r + bl, atol=1e-9 * r), boundaries_only=True)
    solid = Solid(mesh, is_block.astype(int), ("hinge", "block"), {"clamp": zf, "tip": zt},
                  np.array([E, factor * E]), np.array([nu, nu]), np.array([1.0, 1.0]))
    model = Model(solid, ["clamp"], [("tip", np.zeros(3), np.zeros(6), np.eye(3))])
    F = np.column_stack([model.master_load("tip", e) for e in np.eye(6)])
    sol = model.solve(F, solver=solver)
    C = sol.master["tip"]
    C = 0.5 * (C + C.T)
    return HingeResult(E=E, nu=nu, t=t, r=r, w=w, level=level, ny=ny, n_elements=solid.n_elements,
                       n_dofs=model.n_dofs, compliance=C, seconds=time.perf_counter() - t0)


def hinge_size(t: float, r: float, w: float, *, level: int = HINGE_DEFAULT_LEVEL,
               block_length: float | None = None) -> tuple[int, int]:
    """(displacement unknowns, estimated peak memory [B]) of :func:`hinge`, without meshing."""
    from .hinge2d import _mesh
    from ..compliance.hinges import check_hinge

    _, _, t, r, w = (float(x) for x in check_hinge(1.0, 0.3, t, r, w))  # geometry only: E, nu nominal
    level = _check_int("level (3D hinge mesh level)", level, 0, HINGE_MAX_LEVEL)
    bl = 0.5 * r if block_length is None else float(v.positive("block_length", block_length, "m"))
    ny = 2 + level
    p2, tri = _mesh(float(t), float(r), ny, bl)  # 2D section only: cheap
    nl = _layers(float(w), min(t / ny, w / 2.0), max(2.0 * t, t / ny)).size
    n_v2, n_e2 = p2.shape[1], p2.shape[1] + tri.shape[1] - 1  # Euler: E = V + F - 1 (2D)
    # P2 nodes: vertices and edges of the extruded mesh: each layer's vertices and edges,
    # each prism's vertical edges and the diagonals of its quad faces and interior
    nodes = nl * (n_v2 + n_e2) + (nl - 1) * (n_v2 + n_e2)
    n_dofs = 3 * nodes
    return n_dofs, n_dofs * HINGE_BYTES_PER_DOF


def hinge_compliance(name: str, E, nu, t, r, w, *, at: str = "centre") -> np.ndarray:
    """6x6 compliance of the catalogue model ``name`` (one of :data:`HINGE_MODELS`) at the
    hinge centre, for :mod:`cpm3prc.compliance.hinges` (SI; scalar inputs only)."""
    if name not in HINGE_MODELS:
        raise ParameterError(f"hinge model {name!r} is unknown: allowed values are {', '.join(HINGE_MODELS)}")
    if at != "centre":
        raise ParameterError(f"at = {at!r}: the 3D FE hinge gives the compliance at the centre only")
    level = HINGE_DEFAULT_LEVEL if name == "fe3d" else int(name.rsplit("level", 1)[1])
    return hinge(E, nu, t, r, w, level=level).compliance


# --------------------------------------------------------------------------------------
# The whole stage
# --------------------------------------------------------------------------------------

#: Mesh levels of :func:`stage`: level L puts ``STAGE_ACROSS_T[L]`` quadratic elements
#: across t at every section of every notch hinge, whose volume is a structured
#: (transfinite) block of tetrahedra (:func:`hinge_divisions`); the bodies are meshed
#: unstructured, graded from the hinges' end faces to w/2 in the lever arms and w elsewhere.
STAGE_MAX_LEVEL = 3
#: Elements across t at each level (whole numbers: the structured hinge block has n_t cells
#: across every section, from the neck to the end faces).
STAGE_ACROSS_T = (2, 3, 4, 6)
#: Default level of :func:`stage`: the coarsest within 2 % of the finest that runs on this
#: machine on stiffness and first frequency -- level 1 (docs/fe3d.md, "mesh convergence":
#: Table 2, level 1 is 0.98 % stiffer than level 2 with a 0.51 % higher f1; level 0 is 3.7 %
#: stiffer; level 3, about 2.5 M unknowns and ~32 GiB estimated, does not fit 24 GB).
STAGE_DEFAULT_LEVEL = 1
#: The steps of :func:`stage`, in order, as reported to its ``progress`` callback.
STAGE_STEPS = ("mesh", "assembly", "static", "modes")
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
#: Peak memory model of :func:`stage` [B] = _LU_A * n_dofs ** _LU_P (the process's peak RSS:
#: assembly, reduced matrices, PARDISO's Cholesky factors, the modal solve), least-squares fit
#: on Table 2's structured-hinge meshes at levels 0, 1, 2 (301728 unknowns: 3.01 GiB;
#: 543468: 5.88 GiB; 945435: 10.94 GiB; the fit is within 0.3 % of each; benchmarks/fe3d.py).
_LU_A, _LU_P = 2106.0, 1.129
#: Default safety factor n_a of Eq. 24 (cpm3prc.design.problem.Problem.n_a).
N_A = SAFETY_FACTOR  # the safety factor of Sec. 7 (Eq. 24), cpm3prc.paper.SAFETY_FACTOR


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
    """Divisions of the structured mesh of one notch hinge of :func:`stage`: neck thickness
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
    n_t = _check_int("n_t (elements across t)", n_t, 1, 64)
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
    that distance; the lever arms at w/2 (they bend, :mod:`stage` models them as beams);
    a box of the hole diameter around each fixing hole at d/2; every other body at w."""
    from ..solid import is_lever_arm

    p = geom.params
    s_body = p.w
    s_arm = p.w / 2.0
    div = hinge_divisions(p.t, p.r, p.w, STAGE_ACROSS_T[level])
    boxes = []
    for hg in geom.hinges:
        bl = hg.blank
        boxes.append((bl.lo, bl.hi, min(div["end_size"], s_arm), s_body))
    for b in geom.bodies:
        if is_lever_arm(b.name):
            for bx in b.boxes:
                boxes.append((bx.lo, bx.hi, s_arm, 2.0 * s_arm))
    for hole in geom.holes:  # the clamped walls: a few elements around each hole
        half = np.full(3, hole.diameter)
        size = min(hole.diameter / 2.0, s_arm)
        boxes.append((hole.centre - half, hole.centre + half, size, 2.0 * size))
    return s_body, boxes


def stage_size(params, level: int = 0, layout=None, *, geometry=None) -> dict[str, Any]:
    """Estimate the mesh of :func:`stage` at ``level`` without meshing: tetrahedra,
    displacement unknowns, peak memory [B] of the direct solver.  ``level`` 0 ..
    :data:`STAGE_MAX_LEVEL`.

    The hinges' part is exact (:func:`hinge_divisions`: cells x 6 tetrahedra, vertices +
    edges); the bodies' unstructured part is estimated from their volume at the sizes of
    :func:`_stage_sizes` and from the hinges' end-face triangles (``_TETS_PER_V_S3``,
    ``_TETS_PER_END_TRIANGLE``, ``_NODES_PER_BODY_TET``), the memory from the unknowns
    (``_LU_A``, ``_LU_P``), both calibrated on measured runs (benchmarks/fe3d.py).
    """
    level = _check_int("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    from ..compliance import stage as _stage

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
                 np.asarray(rho, float))


def hinge_block(E, nu, t, r, w, *, level: int = 0, block_stiffness_factor: float = 1.0,
                solver: str = "direct") -> HingeResult:
    """One notch hinge meshed exactly as in :func:`stage` (the structured transfinite block of
    :func:`hinge_divisions` at ``STAGE_ACROSS_T[level]`` elements across t, curved P2), with
    two end blocks r/2 long of modulus ``block_stiffness_factor`` x E, meshed unstructured with
    the stage's graded size: the check of the stage's hinge mesh against :func:`hinge` with
    the same ``block_stiffness_factor`` (same frame, loads and boundary conditions).

    Parameters: ``E`` [Pa], ``nu`` [-], neck thickness ``t`` [m], notch radius ``r`` [m],
    width ``w`` [m] (checked as :func:`cpm3prc.compliance.hinges.check_hinge`); ``level`` 0 ..
    :data:`STAGE_MAX_LEVEL`; ``block_stiffness_factor`` [-] > 0 (default 1: the stage's
    bodies have modulus E); ``solver`` one of :data:`SOLVERS`.
    Returns a :class:`HingeResult` (``ny`` = n_t)."""
    from ..solid import Hinge
    from ..compliance.hinges import check_hinge
    from ..solid._occ import add_hinge, gmsh_session

    require_fe(gmsh=True)
    E, nu, t, r, w = (float(x) for x in check_hinge(E, nu, t, r, w))
    level = _check_int("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    factor = float(v.positive("block_stiffness_factor", block_stiffness_factor, ""))
    bl = 0.5 * r
    hg = Hinge("hinge", 0, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), t, r, w,
               ("a", "b"), 1.0)
    div = hinge_divisions(t, r, w, STAGE_ACROSS_T[level])
    depth = t + 2.0 * r
    t0 = time.perf_counter()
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
    model = Model(solid, ["clamp"], [("tip", np.zeros(3), np.zeros(6), np.eye(3))])
    F = np.column_stack([model.master_load("tip", e) for e in np.eye(6)])
    C = model.solve(F, solver=solver).master["tip"]
    C = 0.5 * (C + C.T)
    return HingeResult(E=E, nu=nu, t=t, r=r, w=w, level=level, ny=div["n_t"], n_elements=solid.n_elements,
                       n_dofs=model.n_dofs, compliance=C, seconds=time.perf_counter() - t0)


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
    curved surfaces, untangled by gmsh's high-order optimisers where they fold an element,
    else straight edges.  Returns whether the mesh is curved."""
    gmsh.model.mesh.generate(3)
    gmsh.model.mesh.setOrder(2)
    if curved:
        _types, etags, _n = gmsh.model.mesh.getElements(3)
        etags = np.concatenate(etags)
        for method in ("", "HighOrderElastic", "HighOrder"):
            if method:
                gmsh.model.mesh.optimize(method)
            q = gmsh.model.mesh.getElementQualities(etags, "minSJ")
            if np.min(q) > 0.0:
                break
        else:
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
            gmsh.model.mesh.setOrder(1)
            gmsh.model.mesh.setOrder(2)
            curved = False
    return curved


def stage_mesh(params, level: int = 0, layout=None, *, geometry=None, curved: bool = True) -> Solid:
    """Mesh the stage's solid (:func:`cpm3prc.solid._occ.build_occ`) with gmsh in 10-node
    tetrahedra: every notch hinge a structured transfinite block with
    ``STAGE_ACROSS_T[level]`` elements across t (:func:`hinge_divisions`, 6 tetrahedra per
    cell), the bodies unstructured, graded from the hinges' end faces (:func:`_stage_sizes`).

    ``curved``: mid-side nodes on the curved notch and hole surfaces (isoparametric);
    when gmsh leaves an element with a non-positive Jacobian the mesh is remade with
    straight edges.  Raises :class:`FESolveError` when gmsh fails, when a hinge volume is
    not a topological hexahedron, or when the mesh is not conforming."""
    require_fe(gmsh=True)
    level = _check_int("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    from ..compliance import stage as _stage
    from ..solid._occ import build_occ, gmsh_session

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
        except FESolveError:
            raise
        except Exception as exc:  # gmsh raises plain Exceptions
            raise FESolveError(f"meshing the stage at level {level} failed: {exc}") from exc
    solid.info.update({"level": level, "across_t": STAGE_ACROSS_T[level], "body_size_m": s_body,
                       "curved": curved, "mesh_seconds": time.perf_counter() - t0, "hinge_divisions": div})
    return solid


@dataclass(frozen=True)
class FE3DResult:
    """3D FE results of the whole stage (SI; frozen).  Build with :func:`stage`.

    ``actuation_stiffness`` (3,) [N/m]: force over input displacement of each PZT, the
    other two PZTs springs of k_pzt; ``transmission`` (6, 3): the platform's rigid-fit
    [u (m); theta (rad)] per unit input of each PZT; ``frequencies`` (n,) [Hz] and
    ``mode_platform`` (6, n): the platform's rigid-fit motion in each mass-normalised mode;
    ``von_mises_max`` (3,) [Pa] at full stroke of each PZT, in the notch necks (hinge
    elements within r/2 of the thinnest section; the peak anywhere, at re-entrant corners
    and coupled-face edges, is in ``mesh["von_mises_max_anywhere_Pa"]``); ``mesh``: statistics.
    """

    design: dict[str, float]
    level: int
    across_t: float
    solver: str
    pzt_modes: str
    actuation_stiffness: np.ndarray
    transmission: np.ndarray
    frequencies: np.ndarray
    mode_platform: np.ndarray
    von_mises_max: np.ndarray
    sigma_allowed: float
    stroke: float
    pzt_resolution: float
    mesh: dict[str, Any]
    n_dofs: int
    wall_seconds: float
    peak_memory_bytes: int
    timings: dict[str, float]
    #: with ``stage(..., keep_fields=True)``: the solid, the DOF locations and the mode shapes
    #: (not saved to JSON)
    fields: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    @property
    def amplification(self) -> np.ndarray:
        """Output translation along each limb's axis per unit input [-], (3,)."""
        return np.array([self.transmission[k, k] for k in range(3)])

    @property
    def workspace_edge(self) -> float:
        """Edge of the workspace cube at full stroke [m]: A Q (mean over the limbs)."""
        return float(np.mean(self.amplification) * self.stroke)

    @property
    def resolution(self) -> float:
        """Platform resolution [m]: A times the PZT resolution."""
        return float(np.mean(self.amplification) * self.pzt_resolution)

    def parasitic_at_full_stroke(self, limb: int = 1) -> dict[str, float]:
        """Platform motion when PZT ``limb`` (0, 1, 2; default 1, the y axis) moves by its
        full stroke: translations u_x, u_y, u_z [m], rotations theta_x.. [rad]."""
        limb = _check_int("limb", limb, 0, 2)
        q = self.transmission[:, limb] * self.stroke
        names = ("u_x", "u_y", "u_z", "theta_x", "theta_y", "theta_z")
        return dict(zip(names, (float(x) for x in q)))

    @property
    def stress_ok(self) -> bool:
        """True when the largest von Mises stress at full stroke is below sigma_y / n_a."""
        return bool(np.max(self.von_mises_max) <= self.sigma_allowed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; keys carry their units."""
        return {
            "design": self.design, "level": self.level, "elements_across_t": self.across_t,
            "solver": self.solver, "pzt_in_modes": self.pzt_modes,
            "actuation_stiffness_N_per_m": self.actuation_stiffness.tolist(),
            "amplification": self.amplification.tolist(),
            "transmission_platform_u_m_theta_rad_per_m_input": self.transmission.tolist(),
            "workspace_edge_m": self.workspace_edge, "resolution_m": self.resolution,
            "parasitic_at_full_stroke": {f"limb{k}": {(n + ("_m" if n.startswith("u") else "_rad")): val
                                                      for n, val in self.parasitic_at_full_stroke(k).items()}
                                         for k in range(3)},
            "frequencies_Hz": self.frequencies.tolist(),
            "mode_platform_u_m_theta_rad": self.mode_platform.tolist(),
            "von_mises_max_at_full_stroke_Pa": self.von_mises_max.tolist(),
            "sigma_allowed_Pa": self.sigma_allowed, "stroke_m": self.stroke,
            "pzt_resolution_m": self.pzt_resolution, "mesh": self.mesh, "n_dofs": self.n_dofs,
            "wall_seconds": self.wall_seconds, "peak_memory_bytes": self.peak_memory_bytes,
            "timings_s": self.timings,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "FE3DResult":
        return cls(design=dict(d["design"]), level=int(d["level"]), across_t=float(d["elements_across_t"]),
                   solver=d["solver"], pzt_modes=d["pzt_in_modes"],
                   actuation_stiffness=np.array(d["actuation_stiffness_N_per_m"]),
                   transmission=np.array(d["transmission_platform_u_m_theta_rad_per_m_input"]),
                   frequencies=np.array(d["frequencies_Hz"]),
                   mode_platform=np.array(d["mode_platform_u_m_theta_rad"]),
                   von_mises_max=np.array(d["von_mises_max_at_full_stroke_Pa"]),
                   sigma_allowed=float(d["sigma_allowed_Pa"]), stroke=float(d["stroke_m"]),
                   pzt_resolution=float(d["pzt_resolution_m"]), mesh=dict(d["mesh"]),
                   n_dofs=int(d["n_dofs"]), wall_seconds=float(d["wall_seconds"]),
                   peak_memory_bytes=int(d["peak_memory_bytes"]), timings=dict(d["timings_s"]))

    def save(self, path) -> None:
        """Write :meth:`to_dict` as JSON atomically (no partial file on failure)."""
        from .._io import write_json_atomic

        write_json_atomic(path, self.to_dict())

    @classmethod
    def load(cls, path) -> "FE3DResult":
        """Read a result written by :meth:`save` (ParameterError for any other file)."""
        from .._io import read_json_result

        return read_json_result(path, "an FE3DResult written by save()", cls.from_dict)

    def to_pandas(self):
        """One row per limb (stiffness, amplification, parasitic motion at full stroke,
        peak stress) as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        rows = []
        for k in range(3):
            row = {"limb": k, "actuation_stiffness_N_per_m": self.actuation_stiffness[k],
                   "amplification": self.amplification[k], "von_mises_max_Pa": self.von_mises_max[k]}
            row.update({(n + ("_m" if n.startswith("u") else "_rad")): val
                        for n, val in self.parasitic_at_full_stroke(k).items()})
            rows.append(row)
        return pd.DataFrame(rows).set_index("limb")


def _peak_rss() -> int:
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _design_dict(p) -> dict[str, float]:
    return {k: float(getattr(p, k)) for k in ("a", "b", "l", "l1", "l2", "l3", "t", "r", "w", "E", "nu", "rho",
                                               "k_pzt", "stroke", "amplification")}


def _stage_model(geom, solid: Solid, *, mass: bool = True) -> Model:
    """The stage's boundary conditions on its mesh (:func:`stage`, Notes): the six fixing holes'
    walls clamped; each PZT's contact face tied to a master at the contact point, its axes x
    along the PZT (free: the spring k_pzt is added by the caller), y out of the lever's plane
    and the rotations held, z across the axis in the plane free."""
    from ..solid import CYCLE

    clamps = [f"hole:{h.name}" for h in geom.holes]
    couplings = [(f"pzt:{seat.limb}", seat.contact, np.array([0.0, np.inf, 0.0, np.inf, np.inf, np.inf]),
                  np.linalg.matrix_power(CYCLE, seat.limb)) for seat in geom.pzt]
    return Model(solid, clamps, couplings, mass=mass)


def stage(params, level: int | None = None, layout=None, *, geometry=None, solver: str = "direct", n_modes: int = 6,
          pzt_modes: str = "free", n_a: float = N_A, memory_fraction: float = 0.8,
          keep_fields: bool = False, body_stiffness_factor: float | dict[str, float] = 1.0,
          progress: Callable[[str], None] | None = None) -> FE3DResult:
    """3D FE analysis of the whole stage (the paper's ANSYS check, Secs. 3.2, 5.2, 7.3).

    ``progress``, if given, is called with the name of each of the :data:`STAGE_STEPS` as it
    finishes (``"mesh"``, ``"assembly"``, ``"static"``, ``"modes"``): the CLI's progress bar.

    Parameters
    ----------
    params : CPMParameters
        The design (SI); its solid is :func:`cpm3prc.solid.build` ``(params, layout)``.
    level : int
        Mesh level 0 .. :data:`STAGE_MAX_LEVEL` (``STAGE_ACROSS_T[level]`` elements across t);
        default :data:`STAGE_DEFAULT_LEVEL`.
    solver : str
        ``"direct"`` (default: PARDISO when ``pypardiso`` is installed, else SuperLU),
        ``"pardiso"``, ``"superlu"`` or ``"amg"``; the result records the one used.
    n_modes : int
        number of natural frequencies [-], 1 .. 20.
    pzt_modes : str
        ``"free"`` (the mechanism alone, as :func:`cpm3prc.compliance.stage.modes` and the
        paper's modal results) or ``"spring"`` (each PZT a spring of k_pzt).
    n_a : float
        safety factor of Eq. 24 [-] for the allowed stress sigma_y / n_a.
    memory_fraction : float
        refuse (before meshing) a model whose estimated memory exceeds this
        fraction of the available memory.
    keep_fields : bool
        keep the mesh and the full mode shapes in ``result.fields`` (for pictures).
    body_stiffness_factor : float or dict
        multiply E of every body but the hinges (a diagnostic: 100 makes the links nearly
        rigid, as the compliance network assumes), or of the regions named in a dict
        (``"platform"``, ``"body"``: links and blocks, ``"ground"``: the fixing blocks); default 1.

    Returns
    -------
    FE3DResult

    Notes
    -----
    Boundary conditions: the walls of the six fixing holes clamped; each PZT's contact
    face on its input block tied to a rigid master at the contact point: along the PZT
    axis a spring of k_pzt to ground (free for the PZT that is driven), held out of the
    lever's plane and in rotation, free across the axis in the lever's plane -- the
    stack's guide as in :mod:`cpm3prc.compliance.stage` (ASSUMPTIONS["PZT"]); the platform free.

    One factorisation serves everything: with K0 the stiffness with all PZTs free
    axially and B the three axial master DOFs, the response with springs k on the others
    is Phi (I + k C)^-1 e_i, Phi = K0^-1 B, C = B^T Phi (Woodbury identity).
    """
    t_start = time.perf_counter()
    require_fe(gmsh=True)
    level = STAGE_DEFAULT_LEVEL if level is None else level
    level = _check_int("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    if solver not in SOLVERS:
        raise ParameterError(f"solver = {solver!r} is invalid: allowed values are {', '.join(SOLVERS)}")
    if pzt_modes not in ("free", "spring"):
        raise ParameterError(f"pzt_modes = {pzt_modes!r} is invalid: allowed values are 'free', 'spring'")
    n_modes = _check_int("n_modes", n_modes, 1, 20)
    n_a = float(v.positive("n_a (safety factor)", n_a, ""))
    from ..compliance import stage as _stage

    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    p = geom.params
    est = stage_size(p, level, geometry=geom)
    avail = available_memory()
    if avail is not None and est["memory_bytes"] > memory_fraction * avail:
        raise ParameterError(
            f"level (stage mesh level) = {level} is too large for this machine: about {est['n_dofs']} unknowns "
            f"({est['tetrahedra']} tetrahedra), ~{est['memory_bytes'] / 2**30:.3g} GiB estimated, "
            f"{avail / 2**30:.3g} GiB available (allowed: <= {memory_fraction:.0%} of it); use a lower level")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    factors = (dict(body_stiffness_factor) if isinstance(body_stiffness_factor, dict)
               else {k: body_stiffness_factor for k in ("platform", "body", "ground")})
    for k, f in factors.items():
        if k not in ("platform", "body", "ground"):
            raise ParameterError(f"body_stiffness_factor key {k!r} is invalid: allowed keys are platform, body, ground")
        v.positive(f"body_stiffness_factor[{k}]", f, "")
    solid = stage_mesh(p, level, geometry=geom)
    for k, f in factors.items():
        solid.E[solid.region_names.index(k)] *= float(f)
    timings["mesh"] = time.perf_counter() - t0
    if progress is not None:
        progress("mesh")
    t0 = time.perf_counter()
    model = _stage_model(geom, solid, mass=True)
    timings["assembly"] = time.perf_counter() - t0
    if progress is not None:
        progress("assembly")
    t0 = time.perf_counter()
    B = np.column_stack([model.master_load(f"pzt:{k}", np.r_[geom.pzt[k].axis, 0, 0, 0]) for k in range(3)])
    sol = model.solve(B, solver=solver)
    Phi = sol.u  # full fields for a unit force along each PZT axis, all PZTs free
    C = np.array([[float(geom.pzt[i].axis @ sol.master[f"pzt:{i}"][:3, j]) for j in range(3)] for i in range(3)])
    timings["static"] = time.perf_counter() - t0
    if progress is not None:
        progress("static")
    # platform nodes
    pdofs = model.region_dofs("platform")
    loc = model.doflocs
    comp_dofs = [pdofs[model.comp[pdofs] == c] for c in range(3)]
    order = [np.lexsort(np.round(loc[:, cd] * 1e9)) for cd in comp_dofs]
    cd = [c[o] for c, o in zip(comp_dofs, order)]
    xp = loc[:, cd[0]]

    def platform_motion(u):
        U = np.vstack([u[cd[0]], u[cd[1]], u[cd[2]]])
        return rigid_fit(xp, U, geom.reference_point)

    # the necks: hinge elements within r/2 of their hinge's centre along its link (the notch
    # root stress of Eq. 24); the peak over the whole mesh also sits at re-entrant corners
    # (blank meets block) and at the coupled PZT faces' edges, where it is mesh-dependent
    hinge_els = solid.elements_of("hinge")
    cent = solid.mesh.p[:, solid.mesh.t[:, hinge_els]].mean(axis=1)
    hc = np.array([h.centre for h in geom.hinges])
    near = np.argmin(((cent.T[:, None, :] - hc[None]) ** 2).sum(axis=2), axis=1)
    along = np.array([h.along for h in geom.hinges])[near]
    neck_els = hinge_els[np.abs(np.einsum("ij,ij->i", cent.T - hc[near], along)) < 0.5 * p.r]
    stiffness = np.empty(3)
    transmission = np.empty((6, 3))
    vm = np.empty(3)
    vm_all = np.empty(3)
    for i in range(3):
        k_springs = np.full(3, p.k_pzt)
        k_springs[i] = 0.0
        coef = np.linalg.solve(np.eye(3) + np.diag(k_springs) @ C, np.eye(3)[:, i])
        u = Phi @ coef
        delta = float(C[i] @ coef)
        stiffness[i] = 1.0 / delta
        transmission[:, i] = platform_motion(u) / delta
        vm[i] = model.von_mises_max(u * (p.stroke / delta), neck_els)
        vm_all[i] = model.von_mises_max(u * (p.stroke / delta))
    timings["post"] = time.perf_counter() - t0 - timings["static"]
    t0 = time.perf_counter()
    if pzt_modes == "spring":
        from scipy import sparse

        idx = [model.master_cols[f"pzt:{k}"][0] for k in range(3)]
        model.Kq = (model.Kq + sparse.csc_matrix((np.full(3, p.k_pzt), (idx, idx)), shape=model.Kq.shape)).tocsc()
        model._lu = None
        model._amg = None
    modal = model.modes(n_modes, solver=solver)
    mode_platform = np.column_stack([platform_motion(modal.shapes[:, j]) for j in range(n_modes)])
    timings["modes"] = time.perf_counter() - t0
    if progress is not None:
        progress("modes")
    mesh_stats = {"tetrahedra": solid.n_elements, "vertices": int(solid.mesh.nvertices),
                  "tetrahedra_in_hinges": int(np.sum(solid.region == 1)),
                  "tetrahedra_in_platform": int(np.sum(solid.region == 0)),
                  "elements_across_t": STAGE_ACROSS_T[level], "body_size_m": solid.info["body_size_m"],
                  "curved": bool(solid.info["curved"]), "estimated_n_dofs": est["n_dofs"],
                  "estimated_memory_bytes": est["memory_bytes"],
                  "factor_bytes": int(getattr(model._lu, "factor_bytes", 0)),
                  "von_mises_max_anywhere_Pa": vm_all.tolist()}
    return FE3DResult(design=_design_dict(p), level=level, across_t=STAGE_ACROSS_T[level], solver=modal.solver,
                      pzt_modes=pzt_modes, actuation_stiffness=stiffness, transmission=transmission,
                      frequencies=modal.frequencies, mode_platform=mode_platform, von_mises_max=vm,
                      sigma_allowed=p.sigma_y / n_a, stroke=p.stroke, pzt_resolution=p.pzt_resolution,
                      mesh=mesh_stats, n_dofs=model.n_dofs, wall_seconds=time.perf_counter() - t_start,
                      peak_memory_bytes=_peak_rss(), timings=timings,
                      fields=({"solid": solid, "doflocs": model.doflocs, "comp": model.comp,
                               "mode_shapes": modal.shapes, "vertex_dofs": model.basis.nodal_dofs}
                              if keep_fields else None))


# --------------------------------------------------------------------------------------
# Many designs, the network comparison, the paper's FEA rows
# --------------------------------------------------------------------------------------



def _stage_summary(params, level: int, solver: str = "direct") -> dict[str, Any]:
    """One design's FE result as a plain dict (what check_many returns per design)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the lever warning of designs with l1/l2 != A_p
        res = stage(params, level, solver=solver)
    return res.to_dict()


def check_many(designs: Sequence[Any], client=None, level: int = STAGE_DEFAULT_LEVEL,
               solver: str = "direct") -> list[dict[str, Any]]:
    """3D FE check of many designs (e.g. an optimiser's output or a Pareto front).

    Parameters
    ----------
    designs : sequence of CPMParameters
    client : distributed.Client, optional
        When given, each design runs as one task on the cluster (``client.map``; results
        gathered in order); otherwise one after the other in this process.
    level : int
        mesh level of :func:`stage` (checked before anything runs).
    solver : str
        one of :data:`SOLVERS` (as :func:`stage`).

    Returns
    -------
    list of dict
        :meth:`FE3DResult.to_dict` of each design, in the order given.
    """
    from ..params import CPMParameters

    level = _check_int("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    designs = list(designs)
    for k, d in enumerate(designs):
        if not isinstance(d, CPMParameters):
            raise ParameterError(f"designs[{k}] must be a CPMParameters, got {type(d).__name__}")
    if client is None:
        return [_stage_summary(d, level, solver) for d in designs]
    futures = client.map(_stage_summary, designs, level=level, solver=solver, pure=False)
    return client.gather(futures)


def compare_network(params, level: int | None = None, *, hinge_state: HingeState | None = None,
                    fe: FE3DResult | None = None) -> dict[str, Any]:
    """Network (:func:`cpm3prc.compliance.stage.analyse`) against the 3D FE on the same geometry:
    actuation stiffness [N/m] and amplification [-] (means over the three limbs), and
    their relative gaps network/FE - 1.  ``hinge_state``: the network's (default: its own
    default, plane strain for the exact hinges)."""
    import warnings

    from ..compliance import stage as _stage

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = _stage.analyse(params, hinge_state=hinge_state)
        fe = stage(params, level) if fe is None else fe
    k_n, k_f = float(np.mean(net.actuation_stiffness)), float(np.mean(fe.actuation_stiffness))
    a_n, a_f = float(np.mean(net.amplification)), float(np.mean(fe.amplification))
    return {"design": _design_dict(params), "level": fe.level, "hinge_state": net.hinge_state,
            "stiffness_network_N_per_m": k_n, "stiffness_fe3d_N_per_m": k_f, "stiffness_gap": k_n / k_f - 1.0,
            "amplification_network": a_n, "amplification_fe3d": a_f, "amplification_gap": a_n / a_f - 1.0}


def reproduce_rows(level: int | None = None) -> list[dict[str, Any]]:
    """The 3D FE counterparts of the paper's ANSYS results (Sec. 7.3, Tables 1 and 2), for
    ``cpm3prc reproduce --fe3d``.

    Table 1 as given; Table 2 with l2 = l1/2 (the lever the paper's FEA evidently had,
    :mod:`cpm3prc.compliance.stage`).  Each row: ``id``, ``quantity``, ``value`` (display units),
    ``unit``, ``paper`` (the published value, :mod:`cpm3prc.paper`), ``kind`` "fe3d".
    Table 1 runs only when its estimated memory fits (its hinges are 32 t wide: see
    docs/fe3d.md); otherwise its rows carry ``value`` None and the refusal in ``note``.
    """
    from .. import TABLE1, TABLE2
    from ..paper import PUBLISHED

    level = STAGE_DEFAULT_LEVEL if level is None else _check_int("level (stage mesh level)", level, 0,
                                                                  STAGE_MAX_LEVEL)
    import warnings

    rows = []

    def row(id_, quantity, value, unit, paper_id, note=""):
        rows.append({"id": id_, "quantity": quantity, "value": value, "unit": unit,
                     "paper": PUBLISHED[paper_id].value, "kind": "fe3d", "level": level, "note": note})

    for name, P in (("table1", TABLE1), ("table2", TABLE2.replace(l2=TABLE2.l1 / 2))):
        title = f"Table {name[-1]}"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = stage(P, level)
            note = ""
        except ParameterError as exc:
            res, note = None, str(exc)
        k = None if res is None else float(np.mean(res.actuation_stiffness)) / 1e3
        f1 = None if res is None else float(res.frequencies[0])
        row(f"fe3d_{name}_actuation_stiffness", f"Actuation stiffness, {title} (3D FE)", k, "N/mm",
            f"fea_{name}_actuation_stiffness", note)
        row(f"fe3d_{name}_natural_frequency", f"First natural frequency, {title} (3D FE)", f1, "Hz",
            f"fea_{name}_natural_frequency", note)
        if name == "table2":
            par = None if res is None else res.parasitic_at_full_stroke(1)
            row("fe3d_table2_workspace_edge", "Workspace edge A Q, Table 2 (3D FE)",
                None if res is None else res.workspace_edge * 1e6, "um", "fea_table2_workspace_edge", note)
            # the paper's u_x, u_z: cross-axis motion when the y-axis PZT drives (Sec. 7.3, Fig. 17)
            row("fe3d_table2_parasitic_ux", "Parasitic u_x at full stroke of PZT 2, Table 2 (3D FE)",
                None if par is None else abs(par["u_x"]) * 1e6, "um", "fea_table2_parasitic_ux", note)
            row("fe3d_table2_parasitic_uz", "Parasitic u_z at full stroke of PZT 2, Table 2 (3D FE)",
                None if par is None else abs(par["u_z"]) * 1e6, "um", "fea_table2_parasitic_uz", note)
    return rows


def reduced(params, hinge_level: int = 1, layout=None, *, geometry=None, links: str | None = None):
    """Reduced model: the compliance network of :mod:`cpm3prc.compliance.stage` with every notch hinge's
    6x6 stiffness taken from the 3D solid (:func:`hinge`) instead of beam theory.

    All the stage's hinges share t, r, w, so one 3D hinge solve (<= 30 s) serves all 39; the
    bodies are the network's (``links``, one of :data:`cpm3prc.compliance.stage.LINKS`; default
    :data:`cpm3prc.compliance.stage.DEFAULT_LINKS`, as :func:`cpm3prc.compliance.stage.analyse`).  This is the superelement reduction of
    the 3D model at the hinges (each hinge condensed to its two faces, the bodies to beam
    frames); docs/fe3d.md compares it with the full 3D model.  ``hinge_level`` as
    :func:`hinge`.  Returns a :class:`cpm3prc.compliance.stage.StageResult` (hinge_model "fe3d_level<k>").
    """
    from ..compliance import stage as _stage

    links = _stage.DEFAULT_LINKS if links is None else links
    v.choice("links", links, _stage.LINKS)
    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    p = geom.params
    h = hinge(p.E, p.nu, p.t, p.r, p.w, level=hinge_level)
    order = [3, 4, 5, 0, 1, 2]  # hinges' [u; theta] -> the network's [theta; u]
    Kh = np.linalg.inv(h.compliance)[np.ix_(order, order)]
    Kh = 0.5 * (Kh + Kh.T)
    stiffness, transmission, compliance = _stage.solve(geom, Kh, links)
    return _stage.StageResult(hinge_model=f"fe3d_level{hinge_level}", hinge_state="3d", links=links,
                              actuation_stiffness=stiffness, transmission=transmission,
                              platform_compliance=compliance, stroke=p.stroke)


def plot_modes(result: FE3DResult, n: int = 3, path=None):
    """Picture the lowest ``n`` mode shapes of a :func:`stage` result made with
    ``keep_fields=True``: the mesh's vertices displaced by the (scaled) mode, coloured by
    the displacement magnitude, in an isometric view.  Saves to ``path`` when given;
    returns the matplotlib Figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if result.fields is None:
        raise ParameterError("result has no fields: run fe3d.stage(..., keep_fields=True)")
    f = result.fields
    mesh = f["solid"].mesh
    nd = f["vertex_dofs"]  # (3, n_vertices)
    x = mesh.doflocs[:, : nd.shape[1]]  # the vertices come first (MeshTet2 also holds mid-nodes)
    bnd = np.unique(mesh.facets[:, mesh.boundary_facets()])
    n = int(min(n, result.frequencies.size))
    fig = plt.figure(figsize=(4.2 * n, 4.6))
    span = float(np.max(np.ptp(x, axis=1)))
    for j in range(n):
        ax = fig.add_subplot(1, n, j + 1, projection="3d")
        u = f["mode_shapes"][:, j][nd]  # (3, n_vertices)
        mag = np.linalg.norm(u, axis=0)
        u = u * (0.08 * span / max(float(mag.max()), 1e-300))
        y = (x + u)[:, bnd] * 1e3
        sc = ax.scatter(y[0], y[1], y[2], c=mag[bnd] / mag.max(), s=0.4, cmap="viridis", vmin=0, vmax=1)
        ax.set_title(f"mode {j + 1}: {result.frequencies[j]:.1f} Hz", fontsize=10)
        ax.set_xlabel("x [mm]", fontsize=8)
        ax.set_ylabel("y [mm]", fontsize=8)
        ax.set_zlabel("z [mm]", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=25, azim=45)
        ax.set_box_aspect((1, 1, 1))
    fig.colorbar(sc, ax=fig.axes, shrink=0.6, label="|mode| / max [-]")
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig
