"""The linear solvers of the 3D FE, behind one interface and chosen by name.

:func:`make_solver` returns, for a name of :data:`SOLVERS`, an object of the
:class:`LinearSolver` protocol built on the reduced stiffness K: ``solve(F)`` for the
static load cases, ``lowest_modes(M, n)`` for the modal solve, ``name`` (the solver used)
and ``factor_bytes`` (its factor memory).  :class:`cpm3prc.fem.elasticity.Model` keeps one
of each kind and knows nothing of their inside.

* ``"direct"``: a sparse Cholesky factorisation by Intel MKL PARDISO through ``pypardiso``
  when it is installed (it is in the ``[fe]`` extra on x86-64), else SuperLU
  (``scipy.sparse.linalg.splu``); ``"pardiso"`` and ``"superlu"`` ask for one of them.  One
  factorisation serves every load case and the shift-invert of the modal solve
  (``scipy.sparse.linalg.eigsh`` about 0).
* ``"amg"``: conjugate gradients preconditioned by ``pyamg.smoothed_aggregation_solver``
  with the six rigid-body modes as near-null space (Vanek, Mandel & Brezina 1996); modes by
  LOBPCG preconditioned by the same hierarchy.

docs/fe3d.md gives the measurements behind the default.
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from .. import _validate as v
from .checks import FESolveError

__all__ = ["SOLVERS", "DIRECT", "LinearSolver", "SuperLUSolver", "PardisoSolver", "AMGSolver", "make_solver",
           "have_pardiso"]

#: Linear solvers offered: ``"direct"`` is PARDISO when ``pypardiso`` imports, else SuperLU.
SOLVERS = ("direct", "pardiso", "superlu", "amg")
#: The names of :data:`SOLVERS` that factorise (and need the free-model check first).
DIRECT = ("direct", "pardiso", "superlu")


class LinearSolver(Protocol):
    """What every solver of :data:`SOLVERS` offers (K: the reduced stiffness it was made on)."""

    #: the solver used: ``"pardiso"``, ``"superlu"`` or ``"amg"``
    name: str
    #: memory of its factors [B] (0 for AMG)
    factor_bytes: int

    def solve(self, F: np.ndarray, *, tol: float, maxiter: int) -> tuple[np.ndarray, list[int]]:
        """K Q = F for loads F (n_q, n_cases) [N, N m]: Q [m, rad] and the iterations per case
        (none if direct); ``tol`` [-] and ``maxiter`` [-] bound an iterative solve."""
        ...

    def lowest_modes(self, M, n: int, *, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """The ``n`` lowest eigenpairs of K phi = lam M phi (M: the reduced mass [kg]), unsorted:
        (lam (n,) [rad^2/s^2], phi (n_q, n)); ``tol`` [-] the eigen-solver's tolerance."""
        ...


def have_pardiso() -> bool:
    """Whether ``pypardiso`` (Intel MKL PARDISO) imports on this machine."""
    try:
        import pypardiso  # noqa: F401
    except (ImportError, OSError):  # OSError: the wheel's libmkl_rt did not load
        return False
    return True


class _Direct:
    """A factorisation of K: its ``_solve`` serves the load cases and the shift-invert."""

    def __init__(self, K) -> None:
        self.K = K

    def _solve(self, b: np.ndarray) -> np.ndarray:  # pragma: no cover - every subclass has one
        raise NotImplementedError

    def solve(self, F: np.ndarray, *, tol: float = 0.0, maxiter: int = 0) -> tuple[np.ndarray, list[int]]:
        return self._solve(F), []

    def lowest_modes(self, M, n: int, *, tol: float) -> tuple[np.ndarray, np.ndarray]:
        from scipy.sparse.linalg import LinearOperator, eigsh

        op = LinearOperator(self.K.shape, matvec=self._solve, dtype=float)
        return eigsh(self.K, k=n, M=M, sigma=0.0, which="LM", OPinv=op, tol=tol)


class SuperLUSolver(_Direct):
    """SuperLU (``scipy.sparse.linalg.splu``) of an SPD matrix: MMD ordering on A^T + A,
    symmetric mode, no pivoting (docs/fe3d.md: 2.4x faster than the COLAMD default)."""

    name = "superlu"

    def __init__(self, K) -> None:
        from scipy.sparse.linalg import splu

        super().__init__(K)
        try:
            self._lu = splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise FESolveError(f"the stiffness matrix could not be factorised ({exc}): the model "
                               "is not held against a rigid-body motion") from None
        self.factor_bytes = int(self._lu.L.nnz + self._lu.U.nnz) * 12

    def _solve(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(b, float))


class PardisoSolver(_Direct):
    """Sparse Cholesky (LL^T, real symmetric positive definite: PARDISO matrix type 2) by
    Intel MKL PARDISO through ``pypardiso``, METIS nested-dissection ordering (PARDISO's
    default).  Only the upper triangle is passed, as PARDISO's symmetric types require."""

    name = "pardiso"

    def __init__(self, K) -> None:
        import pypardiso
        from scipy import sparse

        super().__init__(K)
        self._A = sparse.triu(K, format="csr")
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

    def _solve(self, b: np.ndarray) -> np.ndarray:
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


class AMGSolver:
    """Conjugate gradients preconditioned by a smoothed-aggregation AMG hierarchy (pyamg),
    the six rigid-body modes ``B`` (n_q, 6) as its near-null space; LOBPCG for the modes."""

    name = "amg"
    factor_bytes = 0

    def __init__(self, K, B: np.ndarray) -> None:
        import pyamg

        self.K = K
        self._ml = pyamg.smoothed_aggregation_solver(K.tocsr(), B=B, max_coarse=500)

    def solve(self, F: np.ndarray, *, tol: float, maxiter: int) -> tuple[np.ndarray, list[int]]:
        """As :meth:`LinearSolver.solve`: CG to the relative residual ``tol`` [-] in at most
        ``maxiter`` [-] iterations per load case F [N, N m]."""
        from scipy.sparse.linalg import cg

        Mprec = self._ml.aspreconditioner(cycle="V")
        Q = np.empty_like(F)
        iters: list[int] = []
        for k in range(F.shape[1]):
            count = [0]

            def cb(_x, count=count):
                count[0] += 1

            norm = float(np.linalg.norm(F[:, k]))
            if norm == 0.0:
                Q[:, k] = 0.0
                iters.append(0)
                continue
            x, info = cg(self.K, F[:, k], rtol=tol, maxiter=maxiter, M=Mprec, callback=cb)
            if info != 0:
                raise FESolveError(f"AMG-preconditioned CG did not converge to rtol = {tol:g} in "
                                   f"{maxiter} iterations (info = {info}); use solver='direct'")
            Q[:, k] = x
            iters.append(count[0])
        return Q, iters

    def lowest_modes(self, M, n: int, *, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`LinearSolver.lowest_modes`: LOBPCG (2n or n + 4 vectors, seeded) to the
        residual sqrt(``tol``) [-], M the reduced mass [kg], n modes."""
        from scipy.sparse.linalg import lobpcg

        rng = np.random.default_rng(0)
        X = rng.standard_normal((self.K.shape[0], max(2 * n, n + 4)))
        lam, phi = lobpcg(self.K, X, B=M, M=self._ml.aspreconditioner(), largest=False,
                          tol=tol ** 0.5, maxiter=400)
        return lam[:n], phi[:, :n]


def make_solver(name: str, K, near_null_space: Callable[[], np.ndarray]) -> LinearSolver:
    """The solver ``name`` (one of :data:`SOLVERS`) of the SPD matrix K.

    Parameters
    ----------
    name : str
        ``"direct"`` (PARDISO when ``pypardiso`` imports, else SuperLU), ``"pardiso"``,
        ``"superlu"`` or ``"amg"``.
    K : scipy.sparse matrix
        The reduced stiffness (n_q, n_q) [N/m, N m/rad].
    near_null_space : callable
        Returns the six rigid-body motions (n_q, 6) [m, rad] (called for ``"amg"`` only).

    Raises
    ------
    ParameterError
        ``name`` is not one of :data:`SOLVERS`.
    ImportError
        ``"pardiso"`` without ``pypardiso``.
    FESolveError
        The factorisation failed.
    """
    v.choice("solver", name, SOLVERS)
    if name == "amg":
        return AMGSolver(K, near_null_space())
    if name == "superlu" or (name == "direct" and not have_pardiso()):
        return SuperLUSolver(K)
    if not have_pardiso():
        raise ImportError("solver='pardiso' needs pypardiso, which the [fe] extra installs on x86-64 only "
                          "(Intel MKL): pip install 'cpm3prc[fe]'; elsewhere use solver='superlu'")
    return PardisoSolver(K)
