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

    Notes
    -----
    The reduced unknowns are q = [u of the free DOFs; the masters' kept DOFs], u = P q;
    ``Kq`` = P^T K P plus the springs, ``Mq`` = P^T M P.  Change ``Kq`` only through
    :meth:`add_springs`, which drops the solvers made on the old one.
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
        self.Kq = (self.P.T @ self.K @ self.P).tocsc()
        self._solvers: dict[str, LinearSolver] = {}  # one direct, one AMG: made on first use
        self._held = False
        self._add_to_diagonal(*self._spring_columns({cp.name: cp.stiffness for cp in self.couplings}))
        self.Mq = (self.P.T @ self.M @ self.P).tocsc() if mass else None
        self.setup_seconds = time.perf_counter() - t0

    # --- look-ups ---------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """Displacement unknowns of the mesh (3 per P2 node)."""
        return int(self.basis.N)

    @property
    def factor_bytes(self) -> int:
        """Memory of the direct factorisation last made [B] (0 when there is none)."""
        s = self._solvers.get("direct")
        return int(s.factor_bytes) if s is not None else 0

    def face_dofs(self, name: str) -> np.ndarray:
        """DOF numbers of the face ``name`` of ``solid.faces``."""
        if name not in self.solid.faces:
            raise ParameterError(f"no face named {name!r}; faces: {', '.join(self.solid.faces)}")
        return np.unique(self.basis.get_dofs(facets=self.solid.faces[name]).flatten())

    def region_dofs(self, names) -> np.ndarray:
        """DOF numbers of the elements of regions ``names``."""
        els = self.solid.elements_of(names)
        return np.unique(self.basis.element_dofs[:, els])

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
        if idx:
            from scipy import sparse

            i = np.array(idx)
            self.Kq = (self.Kq + sparse.csc_matrix((np.array(vals), (i, i)), shape=self.Kq.shape)).tocsc()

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
            s = self._solvers[kind] = make_solver(solver, self.Kq, self.near_null_space)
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

    def modes(self, n: int = 6, *, solver: str = "direct", tol: float = 1e-8) -> ModalSolution:
        """Lowest ``n`` natural frequencies [Hz]: K phi = omega^2 M phi (``solver`` as
        :meth:`solve`; ``tol`` [-] the eigen-solver's tolerance)."""
        if self.Mq is None:
            raise ParameterError("this Model was built without mass=True; cannot compute modes")
        v.choice("solver", solver, SOLVERS)
        t0 = time.perf_counter()
        s = self._solver(solver)
        n = int(n)
        lam, phi = s.lowest_modes(self.Mq, n, tol=tol)
        order = np.argsort(lam)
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
            phi = np.stack([np.asarray(sb.basis[i][0]) for i in range(10)])  # (10, nel, nqp); skfem >= 12 fields are arrays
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
    all), shape (n_elements, 4), for the displacement field u [m] (n_dofs,) of ``model``
    (its solid's regions give E and nu)."""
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
