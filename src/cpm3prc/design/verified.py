r"""FE-verified optimisation: the fast model corrected by the 3D FE, re-optimised until the FE agrees.

The paper's design flowchart (Fig. 2) sends every optimised design to the FEA and back to the
design when it fails.  :func:`verified` closes that loop with **output space mapping** (Bandler et
al. 2004, "Space mapping: the state of the art", IEEE Trans. Microw. Theory Tech. 52(1):337-361,
Sec. IV-B; Koziel, Bandler & Madsen 2006, IEEE Trans. MTT 54(10):3721-3730, Eq. 6):

1. x_0: the fast model's optimum with the margin m (the identity correction), found by a local
   SLSQP from the start design (:func:`cpm3prc.design._local.local_solve`);
2. check x_k with the truth (the 3D FE at ``fe_level``): stiffness, first frequency, stroke and the
   notch stress at full stroke;
3. identify the correction c_k at x_k (:func:`cpm3prc.design.correction.identify`: the model's
   outputs scaled onto the FE's, zeroth-order consistent) and re-optimise the corrected model,
   its FE-judged constraints held to g + m + g_tol <= 0 (designed to the margin plus ``g_tol``,
   accepted at the margin, so that the correction's drift between two checks need not cost a
   check), from x_k: x_{k+1};
4. stop when the FE-checked x_k meets every constraint with the margin (each FE-judged
   g_FE <= -m, the geometric ones <= 0) **and** the re-optimised x_{k+1} lies within
   ``x_tol`` [mm] of it in every variable, or lowers the corrected cost by less than ``f_tol``
   (relative): x_k is then a fixed point of the mapping (to x_tol, or in cost: the cost valley
   along a = l1 is so flat that a small change of the correction moves a by tenths of a mm for
   a change of cost of 1e-5), and it is returned; else go to 2 with x_{k+1}, until ``max_checks``
   FE checks.

A zeroth-order correction matches the FE's values at the anchor, not its gradients: the fixed
point is FE-feasible and lies on the FE's active constraints, and it equals the FE's optimum
when the correction's gradient vanishes there (a correction constant in x, tests/test_verified.py)
or the active constraints fix the design; Alexandrov et al. (1998, Struct. Optim. 15:16-23)'s
first-order consistent corrections would need the FE's gradients (five FE solves per step).

Every FE check is kept as evidence (:class:`FECheck`): the design, the FE's outputs and
constraints, the correction identified there and the mesh level; :class:`VerifiedResult` saves
them in the design file (:func:`cpm3prc.design.designfile.save_design_file`), and ``report``,
``stage`` and ``fe`` show them.  With a Dask ``client`` each check runs on the cluster, and the
next finer level's check of each candidate (``finer=True``) runs in parallel with it.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Literal

import numpy as np

from .._optional import require
from .. import _validate as v
from ..errors import ParameterError
from ..params import CPMParameters
from ..units import MM
from ._local import local_solve
from .correction import FE_JUDGED, FECorrection, fe_constraints, identify
from .evidence import FECheck
from .optimize import FEASIBILITY_TOL, _result
from .problem import SOLID_MODELS, VARIABLES, Problem, as_problem
from .results import OptimizationResult

__all__ = ["verified", "VerifiedResult", "FECheck", "StandIn", "problem_truth", "fe3d_truth", "robust_solver",
           "StopReason"]

#: Why the loop stopped: "converged" (the FE-checked design meets every constraint with the margin
#: and is a fixed point to x_tol), "budget" (``max_checks`` FE checks without that), "interrupted" (Ctrl-C).
StopReason = Literal["converged", "budget", "interrupted"]


@dataclass(frozen=True)
class StandIn:
    """What a truth returns for one design, when it is not the 3D FE (a stand-in, for tests and
    studies): the attributes :func:`cpm3prc.design.correction.fe_constraints` and
    :func:`~cpm3prc.design.correction.identify` read.  SI: [N/m], [Hz], [Pa], [m]."""

    actuation_stiffness: np.ndarray
    frequencies: np.ndarray
    von_mises_max: np.ndarray
    sigma_allowed: float
    workspace_edge: float
    source: str = "stand-in"
    level: int = 0
    wall_seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict, keys with units."""
        return {"source": self.source, "actuation_stiffness_N_per_m": [float(x) for x in self.actuation_stiffness],
                "frequencies_Hz": [float(x) for x in self.frequencies],
                "von_mises_max_Pa": [float(x) for x in self.von_mises_max], "sigma_allowed_Pa": self.sigma_allowed,
                "workspace_edge_m": self.workspace_edge, "level": self.level, "wall_seconds": self.wall_seconds}


def problem_truth(truth: Problem, name: str = "stand-in") -> Callable[[CPMParameters, int], StandIn]:
    """A truth made of another problem's model (a stand-in for the 3D FE with a known answer): its
    K_q, f_mech and stroke, and a stress whose g equals that model's elastic constraint."""
    truth = as_problem(truth)

    def check(design: CPMParameters, level: int) -> StandIn:
        y = truth.model_outputs([getattr(design, n) / MM for n in VARIABLES])
        return StandIn(np.full(3, y["K_q"]), np.array([y["f_mech"]]), np.array([1.0 + y["g_elastic"]]), 1.0,
                       y["stroke"], name, level)

    return check


def fe3d_truth(design: CPMParameters, level: int, reuse: Any = None):
    """The 3D FE of the whole stage (:func:`cpm3prc.fem.stage3d.solve_stage3d`) at ``level``, the
    lever warnings of l1/l2 != A_p silenced (the solid builds l2 = l1 / A_p)."""
    from ..fem.stage3d import solve_stage3d

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_stage3d(design, level, reuse=reuse)


@dataclass(frozen=True)
class VerifiedResult:
    """What :func:`verified` returns: the verified design and the evidence (frozen).

    ``result`` is the returned design as an :class:`~cpm3prc.design.results.OptimizationResult` of
    the **corrected** problem (``result.problem.fe_correction``: the correction identified at it),
    ``start`` the fast model's own optimum the loop began from, ``checks`` every FE check in order.
    """

    result: OptimizationResult
    start: OptimizationResult
    checks: tuple[FECheck, ...]
    stop_reason: StopReason
    margin: float  #: [-]
    fe_level: int
    x_tol: float  #: [mm]
    f_tol: float  #: [-]
    g_tol: float  #: [-]
    wall_seconds: float  #: [s]

    @property
    def converged(self) -> bool:
        """True when the loop met its stopping rule (:func:`verified`, step 4)."""
        return self.stop_reason == "converged"

    @property
    def n_checks(self) -> int:
        """Number of FE checks at the default level (the finer checks not counted)."""
        return sum(c.role == "candidate" for c in self.checks)

    @property
    def problem(self) -> Problem:
        """The corrected problem the design is judged by."""
        return self.result.problem

    def runs(self) -> list[OptimizationResult]:
        """[start, result], both judged by the corrected problem: the design file's runs."""
        return [_result(self.problem, self.start.x, self.start.stop_reason, self.start.n_iter, self.start.seed,
                        self.start.history, self.start.method), self.result]

    def evidence(self) -> dict[str, Any]:
        """The loop's record for the design file: settings, stop reason and every check."""
        return {"method": "output space mapping (Bandler et al. 2004)", "stop_reason": self.stop_reason,
                "margin": self.margin, "fe_level": self.fe_level, "x_tol_mm": self.x_tol, "f_tol": self.f_tol, "g_tol": self.g_tol,
                "wall_seconds": self.wall_seconds, "checks": [c.as_dict() for c in self.checks]}

    def save(self, path) -> None:
        """Write a design file (:func:`cpm3prc.design.designfile.save_design_file`) with the runs
        [start, verified] under the corrected problem, and the evidence."""
        from .designfile import save_design_file

        save_design_file(path, self.runs(), self.problem, evidence={"fe_verification": self.evidence()})

    def to_pandas(self):
        """One row per FE check (:meth:`FECheck.row`); needs pandas."""
        pd = require("pandas", "pandas", "VerifiedResult.to_pandas()")
        return pd.DataFrame([c.row() for c in self.checks])

    def __repr__(self) -> str:
        a, l1, t, r, w = self.result.x
        return (f"VerifiedResult({self.stop_reason}, {self.n_checks} FE check(s) at level {self.fe_level}, "
                f"margin {self.margin:g}: a = l1 = {a:.3f}, t = {t:.4f}, r = {r:.4f}, w = {w:.3f} mm, "
                f"cost {self.result.cost:.6g})")

    def _repr_html_(self) -> str:
        cols = ("check", "role", "level", *VARIABLES, *(f"g_fe_{k}" for k in FE_JUDGED), "meets")
        body = "".join("<tr>" + "".join(f"<td>{_cell(c.row()[k])}</td>" for k in cols) + "</tr>" for c in self.checks)
        head = "".join(f"<th>{k}</th>" for k in cols)
        return f"<b>{self!r}</b><table><tr>{head}</tr>{body}</table>"


def _cell(x) -> str:
    return f"{x:.5g}" if isinstance(x, float) else str(x)


def _judge(problem: Problem, x: np.ndarray, g_fe: dict[str, float], margin: float) -> bool:
    """True when the FE's constraints hold with the margin and the geometry's (validity, fits) hold
    (``problem``: the model alone, without a correction)."""
    _, C = problem.ranking_columns(np.asarray(x)[None, :])
    names = (*problem.inequalities, "l1_equals_a", "bounds")
    geometric = all(c <= FEASIBILITY_TOL for n, c in zip(names, C[0]) if n not in FE_JUDGED)
    return geometric and all(g <= -margin for g in g_fe.values())


def verified(
    problem: Problem,
    x0=None,
    *,
    fe_level: int | None = None,
    margin: float = 0.01,
    max_checks: int = 6,
    x_tol: float = 0.01,
    g_tol: float = 2e-3,
    f_tol: float = 1e-3,
    update: Literal["broyden", "zeroth"] = "broyden",
    finer: bool = False,
    client=None,
    truth: Callable[..., Any] | None = None,
    reuse: Any = "auto",
    solve: Callable[[Problem, np.ndarray], np.ndarray] | None = None,
    on_check: Callable[[FECheck, "VerifiedResult"], None] | None = None,
) -> VerifiedResult:
    """Optimise ``problem``'s fast model corrected by the 3D FE until the FE confirms the design.

    Parameters
    ----------
    problem : Problem
        Its model must have a solid (``"network"`` or ``"geometric"``); a correction it carries is
        replaced by the loop's.
    x0 : array (5,) [mm], optional
        Start design [a, l1, t, r, w] (e.g. the PSO's optimum of ``problem``); default the middle
        of the bounds, from which the local solve finds the fast model's optimum.
    fe_level : int, optional
        The FE mesh level of the checks (default :data:`cpm3prc.fem.mesh.STAGE_DEFAULT_LEVEL`).
    margin : float
        Margin [-] on every FE-judged constraint (:data:`cpm3prc.design.correction.FE_JUDGED`), normalised:
        0.01 holds the first frequency 1 % above its bound; 0 <= margin < 0.5.  Choose it no smaller
        than the level's discretisation error (level 1 -> 2: f1 -0.5 % at Table 2, docs/fe3d.md).
    max_checks : int
        FE budget: checks at ``fe_level`` (1 .. 50).
    x_tol : float
        Fixed-point tolerance [mm] on every variable (default 0.01 mm, the paper's machining tolerance).
    g_tol : float
        The candidates are designed to the margin plus g_tol [-] and accepted at the margin (each
        FE g <= -margin), so that the correction's small drift from one check to the next does
        not cost a check.
    f_tol : float
        Fixed-point tolerance on the cost [-]: the re-optimised design lowers the corrected cost
        (Eq. 45) by less than this fraction (default 1e-3).
    update : str
        ``"broyden"`` (default): from the second check on, the correction's gradient is estimated
        from the successive checks by Broyden's secant update
        (:meth:`cpm3prc.design.correction.FECorrection.secant`); ``"zeroth"``: constant terms only.
    finer : bool
        Also check each candidate at ``fe_level + 1`` (with a client, in parallel; without, only the
        returned design, after the loop): the evidence of the discretisation error.
    client : distributed.Client, optional
        Run the FE checks on a Dask cluster (``client.submit``).
    truth : callable, optional
        ``truth(design: CPMParameters, level: int)`` -> an object with ``actuation_stiffness`` [N/m],
        ``frequencies`` [Hz], ``von_mises_max``, ``sigma_allowed`` [Pa], ``workspace_edge`` [m]
        (default :func:`fe3d_truth`, the 3D FE; :func:`problem_truth` makes a stand-in).
    reuse : StageReuse, "auto" or None
        The 3D FE's reuse of a nearby design's mesh and factorisation
        (:class:`cpm3prc.fem.reuse.StageReuse`, passed as ``solve_stage3d(..., reuse=)``): "auto"
        (default) makes one for the loop when the truth is the 3D FE in this process (not on a
        cluster, whose workers do not share it); None: every check meshes afresh.
    solve : callable, optional
        ``solve(corrected_problem, x_start)`` -> the design [mm] the loop checks next: the
        optimiser of the corrected model (default :func:`cpm3prc.design._local.local_solve`, SLSQP
        from x_start); :func:`robust_solver` makes it the robust design under tolerances, so that
        the robust optimum is FE-verified too.
    on_check : callable, optional
        Called as ``on_check(check, partial_result)`` after each FE check (the CLI saves the design
        file there, so that Ctrl-C keeps every finished check).

    Returns
    -------
    VerifiedResult
        Never raises when the budget runs out: ``stop_reason="budget"`` and ``result`` is the best
        FE-checked design (meeting the constraints with the margin and of least cost, else the
        least violated by the FE).  Ctrl-C returns the same with ``stop_reason="interrupted"``
        (after at least one check; before it, KeyboardInterrupt propagates).
    """
    from ..fem.mesh import STAGE_DEFAULT_LEVEL, STAGE_MAX_LEVEL

    problem = as_problem(problem)
    if problem.model not in SOLID_MODELS:
        raise ParameterError(f"problem.model = {problem.model!r}: FE verification corrects a model with a solid, "
                             f"one of {', '.join(SOLID_MODELS)} (the 3D FE meshes that solid)")
    level = v.whole("fe_level (stage mesh level)", STAGE_DEFAULT_LEVEL if fe_level is None else fe_level, 0,
                    STAGE_MAX_LEVEL - (1 if finer else 0))
    margin = float(v.finite("margin", margin, "1"))
    if not 0.0 <= margin < 0.5:
        raise ParameterError(f"margin = {margin!r} (normalised constraint margin, -) must be in [0, 0.5)")
    max_checks = v.whole("max_checks (FE budget)", max_checks, 1, 50)
    x_tol = float(v.positive("x_tol", x_tol, "mm"))
    f_tol = float(v.positive("f_tol", f_tol, "1"))
    v.choice("update", update, ("broyden", "zeroth"))
    g_tol = float(v.finite("g_tol", g_tol, "1"))
    if not 0.0 <= g_tol < 0.1:
        raise ParameterError(f"g_tol = {g_tol!r} (normalised, -) must be in [0, 0.1)")
    design_margin = margin + g_tol
    plain = problem.replace(fe_correction=None)
    lo, hi = plain.bounds_mm
    x_start = (lo + hi) / 2 if x0 is None else v.finite("x0 (start design)", x0, "mm", shape_last=5)
    if np.shape(x_start) != (5,):
        raise ParameterError(f"x0 has shape {np.shape(x_start)}; expected (5,) [a, l1, t, r, w] in mm")
    truth = truth or fe3d_truth
    import inspect

    takes_reuse = "reuse" in inspect.signature(truth).parameters  # the 3D FE's truth does; a stand-in need not
    if isinstance(reuse, str):
        v.choice("reuse", reuse, ("auto",))
        if takes_reuse and client is None:
            from ..fem.reuse import StageReuse

            reuse = StageReuse()
        else:
            reuse = None
    t_start = time.perf_counter()

    def run_truth(x: np.ndarray, lev: int):
        design = plain.design(x)
        kwargs = {"reuse": reuse} if reuse is not None and takes_reuse else {}
        if client is not None:
            return client.submit(truth, design, lev, pure=False, **kwargs)
        return truth(design, lev, **kwargs)

    def gather(job):
        return job.result() if client is not None else job

    correction = FECorrection(margin=design_margin)
    start = _result(plain, np.asarray(x_start, dtype=float), "converged", 0, None, (), "start")
    solve = solve or local_solve
    corrected = problem.replace(fe_correction=correction)  # the model each candidate is designed with
    x = np.asarray(solve(corrected, x_start), dtype=float)
    checks: list[FECheck] = []
    stop: StopReason = "budget"
    accepted: np.ndarray | None = None
    final_correction = correction

    def partial(reason: StopReason) -> VerifiedResult:
        best = _best(checks, plain)
        bx = np.asarray(best.x) if best is not None else x
        corr = FECorrection(**best.correction_found) if best is not None else correction
        if accepted is not None:
            bx, corr = accepted, final_correction
        corr = corr.replace(margin=margin)  # judged at the margin (designed to margin + g_tol)
        res = _result(problem.replace(fe_correction=corr), bx, "converged" if reason == "converged" else
                      ("interrupted" if reason == "interrupted" else "not_converged"), len(checks), None, (), "fe-verified")
        return VerifiedResult(res, start, tuple(checks), reason, margin, level, x_tol, f_tol, g_tol,
                              time.perf_counter() - t_start)

    try:
        for k in range(max_checks):
            predicted = corrected.model_outputs(x)
            t0 = time.perf_counter()
            jobs = [run_truth(x, level)] + ([run_truth(x, level + 1)] if finer and client is not None else [])
            fe = gather(jobs[0])
            wall = time.perf_counter() - t0
            g_fe = fe_constraints(plain, fe)
            found = identify(plain, x, fe, margin=design_margin, level=level)
            previous = [c for c in checks if c.role == "candidate"]
            if update == "broyden" and previous:
                found = found.secant(FECorrection(**previous[-1].correction_found), scale=hi - lo)
            check = _fe_check(plain, x, fe, g_fe, level, margin, len(checks), "candidate", correction, found,
                              {n: predicted[f"g_{n}"] - design_margin for n in FE_JUDGED}, wall)
            checks.append(check)
            if len(jobs) > 1:
                checks.append(_finer_check(plain, x, gather(jobs[1]), level + 1, margin, len(checks), found))
            correction = found
            if on_check is not None:  # saved before the next solve, which may fail or be interrupted
                on_check(check, partial("budget"))
            corrected = problem.replace(fe_correction=correction)
            x_next = np.asarray(solve(corrected, x), dtype=float)
            f_here, f_next = (float(corrected.evaluate(xi)[0]) for xi in (x, x_next))
            # a fixed point: the next design is feasible by the corrected model (a failed solve is not)
            # and within x_tol, or no cheaper than x_k by more than f_tol
            fixed = bool(corrected.is_feasible(x_next, FEASIBILITY_TOL)) and (
                np.max(np.abs(x_next - x)) <= x_tol or f_here - f_next <= f_tol * abs(f_here))
            if check.meets and fixed:
                stop, accepted, final_correction = "converged", x.copy(), found
                break
            x = x_next
    except KeyboardInterrupt:
        if not checks:
            raise
        return partial("interrupted")
    out = partial(stop)
    if finer and client is None:  # the finer level's check of the returned design, after the loop
        xf = np.asarray(out.result.x)
        fe = truth(plain.design(xf), level + 1)
        checks.append(_finer_check(plain, xf, fe, level + 1, margin, len(checks),
                                   out.problem.fe_correction or correction))
        out = VerifiedResult(out.result, start, tuple(checks), out.stop_reason, margin, level, x_tol, f_tol, g_tol,
                             time.perf_counter() - t_start)
        if on_check is not None:
            on_check(checks[-1], out)
    return out


def robust_solver(tolerances, reliability: float = 0.95, *, samples: int = 20_000, seed: int | None = 0):
    """A ``solve`` for :func:`verified`: the robust design (:func:`cpm3prc.design.robust.robust`, SORA
    with the PMA inverse MPP, its Monte Carlo check of ``samples`` samples) of the corrected problem,
    from the corrected model's deterministic optimum near x_start (:func:`cpm3prc.design._local.local_solve`).
    ``tolerances`` as :func:`~cpm3prc.design.robust.robust`'s ([m]); ``reliability`` R [-].  The
    last :class:`~cpm3prc.design.robust.RobustResult` is kept in ``solver.last``."""
    from .robust import robust

    def solve(problem: Problem, x_start) -> np.ndarray:
        det = _result(problem, local_solve(problem, x_start), "converged", 0, None, (), "slsqp")
        res = robust(problem, tolerances, reliability, x0=det, samples=samples, seed=seed)
        solve.last = res  # type: ignore[attr-defined]
        return np.asarray(res.x, dtype=float)

    solve.last = None  # type: ignore[attr-defined]
    return solve


def _fe_dict(fe) -> dict[str, Any]:
    d = fe.to_dict() if hasattr(fe, "to_dict") else {}
    return {k: x for k, x in d.items() if k != "fields"}


def _fe_check(plain, x, fe, g_fe, level, margin, index, role, used, found, predicted, wall) -> FECheck:
    """The evidence of one check of design ``x`` [mm] by the truth's result ``fe``: its FE-judged
    constraints ``g_fe``, judged against the margin (:func:`_judge`), the corrections ``used`` (designed
    with) and ``found`` (identified there), the model's ``predicted`` g and the wall time [s]."""
    return FECheck(index, tuple(float(xi) for xi in x), level, getattr(fe, "source", "fe3d"), g_fe, predicted,
                   used.model_dump(mode="json"), found.model_dump(mode="json"), _judge(plain, x, g_fe, margin), wall,
                   role, _fe_dict(fe))


def _finer_check(plain, x, fe, level, margin, index, correction) -> FECheck:
    """The evidence of a design's check at the next finer level (its g against the margin's rule; no
    prediction)."""
    return _fe_check(plain, x, fe, fe_constraints(plain, fe), level, margin, index, "finer", correction,
                     identify(plain, x, fe, margin=margin, level=level), {}, float(getattr(fe, "wall_seconds", 0.0)))


def _best(checks, plain) -> FECheck | None:
    """The best candidate checked so far: meeting the constraints with the margin and of least cost
    (by the model corrected at it), else the least violated by the FE."""
    cands = [c for c in checks if c.role == "candidate"]
    if not cands:
        return None

    def key(c: FECheck):
        f = float(plain.replace(fe_correction=FECorrection(**c.correction_found)).evaluate(np.asarray(c.x))[0])
        return (not c.meets, 0.0 if c.meets else c.worst, f)

    return min(cands, key=key)
