r"""3D linear elasticity on quadratic tetrahedra: the FE model of a solid with clamps, rigid
couplings and springs (SI throughout: m, N, Pa, kg/m^3).

The counterpart of the paper's ANSYS elements (Li & Xu 2009, Secs. 3.2, 5.2, 7.3:
SOLID186/187) built from free libraries:

* **elements**: quadratic tetrahedra (``skfem.ElementTetP2``, 10 nodes, the analogue of
  SOLID187), isoparametric on gmsh's second-order meshes (``skfem.MeshTet2``), 3D linear
  isotropic elasticity :math:`\sigma = \lambda\,\mathrm{tr}(\varepsilon) I + 2\mu\varepsilon`
  (the forms of ``skfem.models.elasticity.linear_elasticity``, assembled by blocks),
  consistent mass :math:`M = \int \rho\, u \cdot v`;
* **constraints**: clamps (DOFs removed) and *rigid couplings* of a face to a master
  node of 6 DOFs, :math:`u_i = U + \Theta \times (x_i - x_0)` (the kinematic coupling of
  ANSYS' CERIG / Abaqus' \*KINEMATIC COUPLING), applied by exact elimination
  :math:`u = P q` -- symmetric positive definite, no penalty number to choose, no
  Lagrange multipliers (the system stays SPD, so CG and AMG apply);
* **springs**: a master DOF may carry a spring to ground, be held (rigid guide) or free;
  :meth:`Model.add_springs` adds springs to a model already built;
* **solvers**: by name, behind one interface (:mod:`cpm3prc.fem.solvers`); a direct solve
  is refused when the model is free to move rigidly or its backward error is too large
  (:mod:`cpm3prc.fem.checks`);
* **post-processing**: the von Mises stress at the element vertices (:func:`von_mises`)
  and the least-squares rigid motion of a set of nodes (:func:`rigid_fit`).

Optional extra ``[fe]``: scikit-fem is imported inside the functions, so importing this
module works without it.  A master's motion and load are ordered [u (m); theta (rad)] and
[F (N); M (N m)].
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .. import _validate as v
from ..errors import ParameterError
from .checks import FESolveError, check_backward_error, check_held
from .resources import require_fe
from .solvers import DIRECT, SOLVERS, LinearSolver, make_solver

__all__ = ["Solid", "Coupling", "StaticSolution", "ModalSolution", "Model", "von_mises", "rigid_fit"]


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


class Model:
    """3D linear elasticity of a :class:`Solid` with clamps, rigid couplings and springs.

    Parameters
    ----------
    solid : Solid
        Mesh, regions, per-region E [Pa], nu [-], rho [kg/m^3].
    clamped_faces : sequence of str
        Face names of ``solid.faces`` whose DOFs are all held at zero.
    couplings : sequence of tuple
        Each a tuple (face name, point [m], stiffness (6,), axes (3, 3)): the face tied
        rigidly to a master at ``point``; stiffness per master DOF in the master's axes
        (0 free, inf held, > 0 a spring to ground [N/m, N m/rad]).
    mass : bool
        Assemble the consistent mass matrix too (for :meth:`modes`).
    intorder : int, optional
        Quadrature order (default 2 on straight MeshTet, 3 on curved MeshTet2).
    pattern : optional
        The assembly pattern of a mesh of the same topology (``model._pattern`` of an earlier
        model: a morphed mesh, :mod:`cpm3prc.fem.reuse`); made here when not given.
    analysis : LinearSolver, optional
        A direct solver made on a model of the same topology: PARDISO keeps its symbolic
        factorisation (:class:`cpm3prc.fem.solvers.PardisoSolver`).

    Notes
    -----
    The reduced unknowns are q = [u of the free DOFs; the masters' kept DOFs], u = P q;
    ``Kq`` = P^T K P plus the springs, ``Mq`` = P^T M P.  Change ``Kq`` only through
    :meth:`add_springs`, which drops the solvers made on the old one.
    """

    def __init__(self, solid: Solid, clamped_faces: Sequence[str] = (), couplings: Sequence[tuple] = (),
                 *, mass: bool = False, intorder: int | None = None, pattern: Any = None, analysis: Any = None):
        skfem = require_fe()
        from scipy import sparse

        t0 = time.perf_counter()
        self.solid = solid
        mesh = solid.mesh
        elem = skfem.ElementVector(skfem.ElementTetP2())
        order = intorder if intorder is not None else (2 if isinstance(mesh, skfem.MeshTet1) and
                                                       not isinstance(mesh, skfem.MeshTet2) else 3)
        self._elem, self._intorder = elem, order
        self._dofs = _P2Dofs(skfem, mesh)
        N = self._dofs.N
        if pattern is None:
            pattern = _Pattern(np.asarray(self._dofs.scalar.element_dofs), int(self._dofs.scalar.N))
        self._pattern = pattern
        self._analysis = analysis
        K, M = _assemble_p2(skfem, mesh, solid, order, mass, dofs=self._dofs, pattern=pattern)
        self.K = K
        self.M = M
        self.assembly_seconds = time.perf_counter() - t0

        # DOF bookkeeping: component and location of every DOF
        self.doflocs = self._dofs.doflocs  # (3, N)
        self.comp = self._dofs.comp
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
            self.master_cols[cp.name] = np.full(6, -1)
            self.master_cols[cp.name][keep] = cols_k
            self.master_T[cp.name] = T
            col += keep.size
        self.n_q = col
        self.P = sparse.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(N, col)).tocsr()
        self.Kq = _reduce(self.K, free, self.P[:, free.size:])
        self._solvers: dict[str, LinearSolver] = {}  # one direct, one AMG: made on first use
        self._held = False
        self._add_to_diagonal(*self._spring_columns({cp.name: cp.stiffness for cp in self.couplings}))
        self.Mq = _reduce(self.M, free, self.P[:, free.size:]) if mass else None
        self.setup_seconds = time.perf_counter() - t0

    # --- look-ups ---------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """Displacement unknowns of the mesh (3 per P2 node)."""
        return int(self._dofs.N)

    @functools.cached_property
    def basis(self) -> Any:
        """The scikit-fem ``Basis`` of the vector P2 field (built on first use: the model's own
        assembly and post-processing do not need it)."""
        return require_fe().Basis(self.solid.mesh, self._elem, intorder=self._intorder)

    @property
    def factor_bytes(self) -> int:
        """Memory of the direct factorisation last made [B] (0 when there is none)."""
        s = self._solvers.get("direct")
        return int(s.factor_bytes) if s is not None else 0

    def face_dofs(self, name: str) -> np.ndarray:
        """DOF numbers of the face ``name`` of ``solid.faces``."""
        if name not in self.solid.faces:
            raise ParameterError(f"no face named {name!r}; faces: {', '.join(self.solid.faces)}")
        return np.unique(self._dofs.vector.get_facet_dofs(self.solid.faces[name]).flatten())

    def region_dofs(self, names) -> np.ndarray:
        """DOF numbers of the elements of regions ``names``."""
        els = self.solid.elements_of(names)
        return np.unique(self._dofs.vector.element_dofs[:, els])

    # --- springs --------------------------------------------------------------------
    def add_springs(self, springs: Mapping[str, Sequence[float]]) -> None:
        """Add springs to ground on masters' DOFs; the solvers made on the old stiffness are
        dropped (the next solve makes new ones).

        Parameters
        ----------
        springs : mapping of str to sequence of 6 floats
            Master name -> stiffness (6,) per master DOF in the master's axes
            [N/m, N m/rad], each finite and >= 0 (0: no spring); a held DOF takes none.
        """
        for name, stiff in springs.items():
            if name not in self.master_cols:
                raise ParameterError(f"no master named {name!r}; masters: {', '.join(self.master_cols)}")
            k = v.nonnegative(f"springs[{name!r}]", stiff, "N/m, N m/rad")
            v.shape(f"springs[{name!r}]", k, 6, "N/m, N m/rad")
            if np.any((k > 0) & (self.master_cols[name] < 0)):
                raise ParameterError(f"springs[{name!r}] = {k.tolist()} puts a spring on a held DOF of {name!r}")
        self._add_to_diagonal(*self._spring_columns(springs))
        self._solvers.clear()

    def _spring_columns(self, springs: Mapping[str, Any]) -> tuple[list[int], list[float]]:
        """Reduced columns and stiffnesses of the positive springs of ``springs`` (name ->
        stiffness (6,) in the master's axes; held DOFs, with no column, skipped)."""
        idx, vals = [], []
        for name, stiff in springs.items():
            cols = self.master_cols[name]
            for j in range(6):
                if cols[j] >= 0 and float(stiff[j]) > 0:
                    idx.append(int(cols[j]))
                    vals.append(float(stiff[j]))
        return idx, vals

    def _add_to_diagonal(self, idx: list[int], vals: list[float]) -> None:
        """Add vals to the diagonal entries idx of Kq in place (they are in its pattern: the
        masters' block is stored whole, :func:`_reduce`), so the pattern never changes."""
        Kq = self.Kq.copy()
        for i, val in zip(idx, vals):
            lo, hi = Kq.indptr[i], Kq.indptr[i + 1]
            pos = lo + np.nonzero(Kq.indices[lo:hi] == i)[0]
            if pos.size != 1:  # pragma: no cover - _reduce stores the whole masters' block
                raise FESolveError(f"reduced stiffness has no diagonal entry at {i}")
            Kq.data[pos[0]] += val
        self.Kq = Kq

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
        """Motion [U (m); Theta (rad)] in global axes of master ``name`` from reduced solution(s)
        q (n_q,) or (n_q, n_cases) [m, rad]."""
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

    def _solver(self, solver: str) -> LinearSolver:
        """The solver ``solver`` of Kq, made once and kept for the later solves and the modes
        (a direct one after the free-model check; ``"direct"`` takes the factorisation there is)."""
        kind = "direct" if solver in DIRECT else "amg"
        if kind == "direct" and not self._held:
            check_held(self.Kq, self.near_null_space())
            self._held = True
        s = self._solvers.get(kind)
        if s is None or (solver not in ("direct", "amg") and s.name != solver):
            s = self._solvers[kind] = make_solver(solver, self.Kq, self.near_null_space, reuse=self._analysis)
            self._analysis = None
        return s

    def solve(self, F: np.ndarray, *, solver: str = "direct", tol: float = 1e-10,
              maxiter: int = 2000) -> StaticSolution:
        """Solve K q = F for reduced load vectors F (n_q,) or (n_q, n_cases) [N, N m].

        ``solver``: one of :data:`cpm3prc.fem.solvers.SOLVERS`; ``tol`` [-] and ``maxiter``
        [-]: the relative residual and the iteration limit of CG (``"amg"`` only)."""
        v.choice("solver", solver, SOLVERS)
        F = np.asarray(F, float)
        F2 = F.reshape(self.n_q, -1)
        t0 = time.perf_counter()
        s = self._solver(solver)
        Q, iters = s.solve(F2, tol=tol, maxiter=maxiter)
        if not np.all(np.isfinite(Q)):
            raise FESolveError("the solve produced non-finite displacements: the model is not held "
                               "(a rigid-body motion is free) or the mesh is degenerate")
        if solver in DIRECT:
            check_backward_error(self.Kq, Q, F2)
        u = self.P @ Q
        masters = {cp.name: self.master_motion(cp.name, Q) for cp in self.couplings}
        return StaticSolution(u=u, master=masters, solver=s.name, seconds=time.perf_counter() - t0,
                              iterations=iters)

    def modes(self, n: int = 6, *, solver: str = "direct", tol: float = 1e-8,
              start: np.ndarray | None = None) -> ModalSolution:
        """Lowest ``n`` natural frequencies [Hz]: K phi = omega^2 M phi (``solver`` as
        :meth:`solve`; ``tol`` [-] the eigen-solver's tolerance).  ``start`` (n_q, p >= n): the
        reduced modes of a model of the same topology (a morphed mesh), from which a direct
        solver iterates a block (:func:`cpm3prc.fem.solvers.subspace_modes`).  ``last_subspace``
        then holds the reduced Ritz vectors (n_q, p) (else the n modes): the next start."""
        if self.Mq is None:
            raise ParameterError("this Model was built without mass=True; cannot compute modes")
        v.choice("solver", solver, SOLVERS)
        t0 = time.perf_counter()
        s = self._solver(solver)
        n = int(n)
        if start is not None and solver in DIRECT:
            from .solvers import subspace_modes

            lam, phi = subspace_modes(s._solve, self.Kq, self.Mq, n, start, tol=tol)  # type: ignore[attr-defined]
        else:
            lam, phi = s.lowest_modes(self.Mq, n, tol=tol)
        self.last_subspace = phi
        order = np.argsort(lam)[:n]
        lam, phi = lam[order], phi[:, order]
        if np.any(~np.isfinite(lam)):
            raise FESolveError("the eigen-solve produced non-finite eigenvalues")
        # mass-normalise
        phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, self.Mq @ phi))
        freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
        return ModalSolution(frequencies=freqs, shapes=self.P @ phi, solver=s.name,
                             seconds=time.perf_counter() - t0)

    # --- post-processing ------------------------------------------------------------
    def von_mises_max(self, u: np.ndarray, elements: np.ndarray | None = None) -> float:
        """Largest von Mises stress [Pa] of the field u [m], read at the element vertices
        (the P2 stress is linear in each element, extreme at a vertex) of ``elements``."""
        return float(np.max(von_mises(self, u, elements)))


class _P2Dofs:
    """The P2 DOFs of a tetrahedral mesh without a scikit-fem ``Basis`` (which builds the
    isoparametric mapping of every element): the scalar numbering ``scalar`` (skfem ``Dofs`` of
    ``ElementTetP2``), the vector one ``vector`` (``ElementVector``: 3 * scalar + component),
    ``N`` vector DOFs, ``comp`` (N,) the component of each, ``doflocs`` (3, N) [m] and
    ``nodes`` (3, N / 3) the scalar nodes' locations, ``nodal_dofs`` (3, n_vertices)."""

    def __init__(self, skfem, mesh) -> None:
        from skfem.assembly import Dofs

        self.scalar = Dofs(mesh, skfem.ElementTetP2())
        self.vector = Dofs(mesh, skfem.ElementVector(skfem.ElementTetP2()))
        ns = int(self.scalar.N)
        self.N = 3 * ns
        if isinstance(mesh, skfem.MeshTet2):
            nodes = np.asarray(mesh.doflocs, float)
        else:  # straight mesh: the vertices and the edge midpoints
            nodes = np.empty((3, ns))
            nodes[:, self.scalar.nodal_dofs[0]] = mesh.p
            nodes[:, self.scalar.edge_dofs[0]] = 0.5 * (mesh.p[:, mesh.edges[0]] + mesh.p[:, mesh.edges[1]])
        self.nodes = nodes
        self.doflocs = np.repeat(nodes, 3, axis=1)
        self.comp = np.tile(np.arange(3), ns)
        self.nodal_dofs = self.vector.nodal_dofs


def _p2_gradients(skfem, nodes: np.ndarray, element_dofs: np.ndarray, X: np.ndarray):
    """Physical gradients of the 10 P2 shape functions of isoparametric tetrahedra at the
    reference points X (3, nq): ``(grad (10, 3, nel, nq) [1/m], det J (nel, nq) [m^3])``;
    ``nodes`` (3, n) the scalar nodes [m], ``element_dofs`` (10, nel) each element's nodes in
    scikit-fem's ``ElementTetP2`` order (the same map as skfem's ``MappingIsoparametric``)."""
    elem = skfem.ElementTetP2()
    dref = np.stack([elem.lbasis(X, i)[1] for i in range(10)])  # (10, 3, nq) d phi_i / d xi_b
    xe = nodes[:, element_dofs]  # (3, 10, nel)
    J = np.einsum("aie,ibq->eqab", xe, dref, optimize=True)  # (nel, nq, 3, 3) d x_a / d xi_b
    det = np.linalg.det(J)
    invJ = np.linalg.inv(J)  # (nel, nq, 3, 3): d xi_b / d x_a = invJ[b, a]
    grad = np.einsum("ibq,eqba->iaeq", dref, invJ, optimize=True)
    return grad, det


class _Pattern:
    """Where each entry of the element matrices of a P2 mesh lands in the global matrix: the
    scalar node pairs of all elements (``element_dofs`` (10, nel)) give one CSR pattern
    (``indptr``, ``indices``, ``n`` nodes) and each pair's slot in it; the vector matrices are
    block CSR with 3x3 blocks on that pattern (vector DOF = 3 * node + component).  Made once
    per mesh topology: a morphed mesh reuses it (:mod:`cpm3prc.fem.reuse`)."""

    def __init__(self, element_dofs: np.ndarray, n: int) -> None:
        ed = np.asarray(element_dofs, dtype=np.int64)
        nel = ed.shape[1]
        rows = np.broadcast_to(ed.T[:, :, None], (nel, 10, 10)).ravel()  # element-major: (e, i, j)
        cols = np.broadcast_to(ed.T[:, None, :], (nel, 10, 10)).ravel()
        keys = rows * n + cols
        uniq, self.slot = np.unique(keys, return_inverse=True)
        self.n = n
        self.indices = (uniq % n).astype(np.int32)
        self.indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)
        self.nnz = int(uniq.size)

    def scatter(self, Ae: np.ndarray, start: int = 0) -> np.ndarray:
        """Sum the element matrices Ae (10, 10, nel) of the elements start, start + 1, ... into
        the pattern's data (nnz,)."""
        sel = slice(100 * start, 100 * (start + Ae.shape[2]))
        return np.bincount(self.slot[sel], weights=Ae.transpose(2, 0, 1).ravel(), minlength=self.nnz)

    def matrix(self, blocks: np.ndarray) -> Any:
        """The (3n, 3n) CSR matrix of the 3x3 blocks (nnz, 3, 3) on this pattern."""
        from scipy import sparse

        return sparse.bsr_matrix((blocks, self.indices, self.indptr), shape=(3 * self.n, 3 * self.n)).tocsr()


def _element_constants(solid: Solid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """lambda, mu [Pa] and rho [kg/m^3] of every element from its region's E, nu, rho."""
    from skfem.models.elasticity import lame_parameters

    lam_e = np.empty(solid.n_elements)
    mu_e = np.empty(solid.n_elements)
    rho_e = np.empty(solid.n_elements)
    for k in range(len(solid.region_names)):
        lam, mu = lame_parameters(float(solid.E[k]), float(solid.nu[k]))
        sel = solid.region == k
        lam_e[sel], mu_e[sel], rho_e[sel] = lam, mu, float(solid.rho[k])
    return lam_e, mu_e, rho_e


def _assemble_p2(skfem, mesh, solid: Solid, intorder: int, mass: bool, chunk: int = 20000, *,
                 dofs: _P2Dofs | None = None, pattern: _Pattern | None = None):
    """Stiffness (and consistent mass) of 3D linear elasticity on P2 tetrahedra, vectorised.

    The same bilinear forms as ``skfem.models.elasticity.linear_elasticity`` and
    ``rho u . v``, assembled from the scalar P2 gradients (:func:`_p2_gradients`, scikit-fem's
    quadrature of order ``intorder``): for shape functions i, j and components a, b,
    K[(i,a),(j,b)] = int lam d_a phi_i d_b phi_j + mu (delta_ab grad phi_i . grad phi_j +
    d_b phi_i d_a phi_j) (a test checks it against ``skfem.asm``).  Vector DOF numbering of
    ``ElementVector``: 3 * scalar DOF + component.  The element matrices are summed into the
    3x3-block pattern of the scalar node pairs (``pattern``, made here when not given)."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    dofs = _P2Dofs(skfem, mesh) if dofs is None else dofs
    ed = np.asarray(dofs.scalar.element_dofs)
    pattern = _Pattern(ed, int(dofs.scalar.N)) if pattern is None else pattern
    X, W = get_quadrature(RefTet, intorder)
    lam_e, mu_e, rho_e = _element_constants(solid)
    nel = solid.n_elements
    Kb = np.zeros((pattern.nnz, 3, 3))
    Mb = np.zeros(pattern.nnz) if mass else None
    for start in range(0, nel, chunk):
        els = np.arange(start, min(start + chunk, nel))
        grad, det = _p2_gradients(skfem, dofs.nodes, ed[:, els], X)
        dx = np.abs(det) * W[None, :]  # (nel, nq)
        # G[i, j, a, b, e] = int d_a phi_i d_b phi_j
        G = np.einsum("iaeq,jbeq,eq->ijabe", grad, grad, dx, optimize=True)
        lap = G[:, :, 0, 0] + G[:, :, 1, 1] + G[:, :, 2, 2]
        for a in range(3):
            for b in range(3):
                Ke = lam_e[els] * G[:, :, a, b] + mu_e[els] * G[:, :, b, a] + (mu_e[els] * lap if a == b else 0.0)
                Kb[:, a, b] += pattern.scatter(Ke, start)
        if Mb is not None:
            phi = np.stack([skfem.ElementTetP2().lbasis(X, i)[0] for i in range(10)])  # (10, nq)
            Me = np.einsum("iq,jq,eq->ije", phi, phi, dx * rho_e[els][:, None], optimize=True)
            Mb += pattern.scatter(Me, start)
    K = pattern.matrix(Kb)
    M = pattern.matrix(Mb[:, None, None] * np.eye(3)[None]) if Mb is not None else None
    return K, M


def _reduce(A, free: np.ndarray, Pm) -> Any:
    """P^T A P (CSC) for u = P q, q = [u of the ``free`` DOFs; the masters' DOFs], Pm (n, n_m)
    the masters' columns of P, stored on a pattern that depends on the mesh topology only:
    the free block is A's, the masters' columns hold every row that touches a coupled DOF
    (explicit zeros kept), so a morphed mesh gives the same pattern and PARDISO can keep its
    symbolic factorisation (a sparse triple product would drop the entries that cancel)."""
    from scipy import sparse

    A = A.tocsr()
    Pm = Pm.tocsc()
    nf, nm = free.size, Pm.shape[1]
    Aff = A[free][:, free].tocoo()
    coupled = np.unique(Pm.tocoo().row)
    APm = (A @ Pm).toarray() if nm else np.zeros((A.shape[0], 0))  # (n, n_m): few columns
    # the rows of the free DOFs that share an element with a coupled DOF: the support of A[:, coupled]
    touch = np.zeros(A.shape[0], dtype=bool)
    touch[np.unique(A[:, coupled].tocoo().row)] = True
    rows_f = np.nonzero(touch[free])[0]  # reduced row numbers
    Afm = APm[free[rows_f]]  # (n_rows, n_m)
    Amm = (Pm.T @ APm) if nm else np.zeros((0, 0))
    r = [Aff.row, np.repeat(rows_f, nm), nf + np.tile(np.arange(nm), rows_f.size), np.repeat(nf + np.arange(nm), nm)]
    c = [Aff.col, nf + np.tile(np.arange(nm), rows_f.size), np.repeat(rows_f, nm), nf + np.tile(np.arange(nm), nm)]
    d = [Aff.data, Afm.ravel(), Afm.ravel(), np.asarray(Amm).ravel()]
    out = sparse.coo_matrix((np.concatenate(d), (np.concatenate(r), np.concatenate(c))), shape=(nf + nm, nf + nm))
    return out.tocsc()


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


def von_mises(model: Model, u: np.ndarray, elements: np.ndarray | None = None, chunk: int = 20000) -> np.ndarray:
    """von Mises stress [Pa] at the 4 vertices of each element of ``elements`` (default
    all), shape (n_elements, 4), for the displacement field u [m] (n_dofs,) of ``model``
    (its solid's regions give E and nu); for fields u (n_dofs, n_cases), (n_elements, 4, n_cases)."""
    skfem = require_fe()

    solid = model.solid
    els = np.arange(solid.n_elements) if elements is None else np.asarray(elements)
    u = np.asarray(u, float)
    U = u.reshape(u.shape[0], -1)
    X = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    lam_e, mu_e, _rho = _element_constants(solid)
    dofs = model._dofs
    ed = np.asarray(dofs.scalar.element_dofs)
    out = np.empty((els.size, 4, U.shape[1]))
    for start in range(0, els.size, chunk):
        sel = els[start:start + chunk]
        grad, _det = _p2_gradients(skfem, dofs.nodes, ed[:, sel], X)  # (10, 3, nel, 4)
        ue = U[3 * ed[:, sel][:, None, :] + np.arange(3)[None, :, None]]  # (10, 3 comp, nel, n_cases)
        g = np.einsum("icek,iaeq->caeqk", ue, grad, optimize=True)  # du_c / dx_a
        eps = 0.5 * (g + np.swapaxes(g, 0, 1))
        tr = eps[0, 0] + eps[1, 1] + eps[2, 2]
        lam, mu = lam_e[sel][:, None, None], mu_e[sel][:, None, None]
        s = 2 * mu * eps
        for i in range(3):
            s[i, i] += lam * tr
        out[start:start + sel.size] = np.sqrt(
            0.5 * ((s[0, 0] - s[1, 1]) ** 2 + (s[1, 1] - s[2, 2]) ** 2 + (s[2, 2] - s[0, 0]) ** 2)
            + 3.0 * (s[0, 1] ** 2 + s[1, 2] ** 2 + s[0, 2] ** 2))
    return out if u.ndim > 1 else out[:, :, 0]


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
