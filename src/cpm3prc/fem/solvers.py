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

from typing import Any, Callable, Protocol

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

    def lowest_modes(self, M, n: int, *, tol: float, start: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
        """ARPACK's shift-invert Lanczos about 0 (``eigsh``); with ``start`` (n_q, p >= n), the
        modes of a nearby model (a morphed mesh), block subspace iteration from them instead
        (:func:`subspace_modes`): one solve of p right-hand sides per step."""
        from scipy.sparse.linalg import LinearOperator, eigsh

        if start is not None:
            lam, phi = subspace_modes(self._solve, self.K, M, n, start, tol=tol)
            return lam[:n], phi[:, :n]
        op = LinearOperator(self.K.shape, matvec=self._solve, dtype=float)
        return eigsh(self.K, k=n, M=M, sigma=0.0, which="LM", OPinv=op, tol=tol)


def subspace_modes(solve: Callable[[np.ndarray], np.ndarray], K, M, n: int, start: np.ndarray, *, tol: float,
                   maxiter: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """The ``n`` lowest eigenpairs of K phi = lam M phi by subspace iteration with shift-invert
    about 0 and Rayleigh-Ritz (Bathe & Wilson 1972; Bathe, *Finite Element Procedures*, 2014,
    Sec. 11.6): X <- K^-1 M X, then the Ritz pairs of (X^T K X, X^T M X), from the ``start``
    block (n_q, p), p >= n.  The Ritz values of mode i converge by the factor (lam_i /
    lam_{p+1})^2 per step (~0.01 for the stage's six modes with p = 12); stops when the n
    lowest change by less than ``tol`` (relative) from one step to the next, the error left
    being about that factor times ``tol`` (the Ritz values' rounding noise is ~2e-9 relative,
    so a ``tol`` below ~1e-8 may not be reached).  ``solve`` solves K Y = B for a block B.  Returns all p Ritz pairs, ascending
    (lam (p,), phi (n_q, p)), phi M-orthonormal: the n lowest converged, the block the start of
    a next, nearby model.  FESolveError after ``maxiter`` steps."""
    import scipy.linalg

    X = np.array(start, dtype=float, order="F")
    if X.ndim != 2 or X.shape[1] < n:
        raise FESolveError(f"the start block of the subspace iteration has {X.shape} columns, need >= {n}")
    prev = None
    for _ in range(maxiter):
        MX = M @ X
        Y = solve(MX)
        Kr = Y.T @ MX  # = Y^T K Y, as K Y = M X
        MY = M @ Y
        Mr = Y.T @ MY
        lam, c = scipy.linalg.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
        X = Y @ c
        if prev is not None and np.all(np.abs(lam[:n] - prev) <= tol * np.abs(lam[:n])):
            return lam, X
        prev = lam[:n]
    raise FESolveError(f"the subspace iteration for {n} modes did not converge in {maxiter} steps")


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
    default).  Only the upper triangle is passed, as PARDISO's symmetric types require.

    ``reuse``: a solver made earlier on a matrix of the same sparsity pattern (a morphed mesh,
    :mod:`cpm3prc.fem.reuse`): its ordering and symbolic factorisation (PARDISO's phase 11)
    are kept and only the numerical factorisation (phase 22) is redone; ``reuse`` is consumed
    (its factors are replaced by this matrix's)."""

    name = "pardiso"

    def __init__(self, K, reuse: "PardisoSolver | None" = None) -> None:
        import pypardiso
        from scipy import sparse

        super().__init__(K)
        self._A = sparse.triu(K, format="csr")
        self._A.sort_indices()
        # 1-based index arrays, made once (pypardiso's own call converts them on every solve)
        self._ia = self._A.indptr.astype(np.int32) + 1
        self._ja = self._A.indices.astype(np.int32) + 1
        same = (reuse is not None and reuse._A.shape == self._A.shape and np.array_equal(reuse._ia, self._ia)
                and np.array_equal(reuse._ja, self._ja))
        self.reused_analysis = bool(same)
        self._s: Any
        if same:
            assert reuse is not None
            self._s = reuse._s
            reuse._s = None  # the handle moves here: the old solver must not free it
        else:
            _remember_mkl(pypardiso)
            self._s = pypardiso.PyPardisoSolver(mtype=2)
        try:
            if same:
                self._call(22, np.zeros((self._A.shape[0], 1)))
            else:
                self._call(12, np.zeros((self._A.shape[0], 1)))
        except pypardiso.pardiso_wrapper.PyPardisoError as exc:  # -4: zero pivot (not positive definite)
            raise FESolveError(f"the stiffness matrix could not be factorised (PARDISO: {exc}): the model "
                               "is not held against a rigid-body motion") from None
        # iparm(15..17), 1-based: peak memory of the analysis, permanent and factor memory [KB]
        ip = self._s.iparm
        self.factor_bytes = int(max(ip[14], ip[15] + ip[16])) * 1024

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        """One call of PARDISO on the stored upper triangle: ``phase`` 12 (analysis and
        factorisation), 22 (factorisation, analysis kept) or 33 (solve b (n,) or (n, k))."""
        import ctypes

        import pypardiso

        s = self._s
        b = np.asfortranarray(np.asarray(b, float))
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32, f64 = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_double)
        s._mkl_pardiso(s.pt.ctypes.data_as(ctypes.POINTER(s._pt_type[0])), ctypes.byref(ctypes.c_int32(1)),
                       ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(s.mtype)),
                       ctypes.byref(ctypes.c_int32(phase)), ctypes.byref(ctypes.c_int32(self._A.shape[0])),
                       self._A.data.ctypes.data_as(f64), self._ia.ctypes.data_as(i32), self._ja.ctypes.data_as(i32),
                       s.perm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
                       s.iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(s.msglvl)),
                       b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err))
        if err.value != 0:
            raise pypardiso.pardiso_wrapper.PyPardisoError(err.value)
        return np.ascontiguousarray(x)

    def _solve(self, b: np.ndarray) -> np.ndarray:
        return self._call(33, b)

    def __del__(self) -> None:  # release MKL's memory: the factors and the analysis (phase -1)
        try:
            if self._s is not None:
                self._s.free_memory(everything=True)
        except Exception:
            pass


def _remember_mkl(pypardiso) -> None:
    """Point pypardiso at the MKL library it loaded first (``PYPARDISO_MKL_RT``): each new
    ``PyPardisoSolver`` otherwise searches the whole environment for it again (~1 s)."""
    import os

    if os.environ.get("PYPARDISO_MKL_RT"):
        return
    lib = getattr(getattr(pypardiso, "ps", None), "libmkl", None)
    name = getattr(lib, "_name", None)
    if name and os.path.exists(name):
        os.environ["PYPARDISO_MKL_RT"] = name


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


def make_solver(name: str, K, near_null_space: Callable[[], np.ndarray], *,
                reuse: LinearSolver | None = None) -> LinearSolver:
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
    reuse : LinearSolver, optional
        A PARDISO solver made on a matrix of K's sparsity pattern: its symbolic factorisation
        is kept (:class:`PardisoSolver`); ignored by the other solvers.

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
    return PardisoSolver(K, reuse=reuse if isinstance(reuse, PardisoSolver) else None)
