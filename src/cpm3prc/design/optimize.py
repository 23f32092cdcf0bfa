r"""The paper's particle-swarm optimisation (Section 7.2) on the pyswarms backend.

Settings (:class:`PSOSettings`, defaults are the paper's): 40 particles; inertia
weight 0.9 -> 0.4 linearly over the first 1000 epochs, then held; c1 = c2 = 2.0;
velocity and position updates of Eqs. 46-47; stop at 3000 iterations, or once
the global best has changed by at most 1e-6 in each of 500 consecutive iterations.
The paper's "minimum global error gradient (1.0E-6)" and "maximum number of
iterations without error change (500)" are the ``ergrd``/``ergrdep`` pair of the
PSOt toolbox it used (its ref. [25]), whose loop counts consecutive epochs with
``abs(tr(i) - gbestval) <= ergrd`` and stops when the count reaches ``ergrdep``;
:class:`_StopRule` does the same.  The stop reason distinguishes a best that did
not move at all in that streak (``"stall"``) from one that moved by less than the
tolerance each time (``"tolerance"``).

pyswarms' own ``GlobalBestPSO.optimize`` cannot hold the inertia after 1000
epochs and handles bounds its own way, so this module drives the pyswarms
backend (``create_swarm``, ``Star.compute_gbest``, ``compute_velocity``,
``compute_position``, ``compute_pbest``) in its documented custom-loop pattern.

Choices the paper does not state (documented in docs/optimisation.md):

* **Search space scaled to the unit cube**: particle coordinates are
  u = (x - lower) / (upper - lower).  Eqs. 46-47 are invariant under this
  affine map; only the velocity clamp depends on it.
* **Velocity clamp** +-0.5 of each variable's range, **bounds** by clipping to
  the nearest bound (pyswarms' ``"nearest"`` strategy) with the velocity left as is.
* **Equality l1 = a** (constraint 3) by repair: each particle's l1 coordinate is
  set to its a coordinate before evaluation, so it holds exactly.
* **Constraints by Deb's feasibility rules**, encoded in one scalar fitness
  that pyswarms can compare: a feasible design scores its cost; an infeasible
  one scores ``INFEASIBLE_OFFSET + total violation``.  Any feasible design beats
  any infeasible one, and among infeasible ones the smaller violation wins.  No
  penalty weight has to be tuned.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .._io import write_json_atomic
from ..errors import ParameterError
from ..params import CPMParameters
from .. import _kernels
from .problem import CONSTRAINTS, VARIABLES, Problem

__all__ = [
    "PSOSettings",
    "OptimizationResult",
    "RunList",
    "DesignFile",
    "save_design_file",
    "load_design_file",
    "read_design",
    "optimize",
    "optimize_many",
    "fitness",
    "solve_slsqp",
    "INFEASIBLE_OFFSET",
    "ACTIVE_TOL",
    "FEASIBILITY_TOL",
]

#: Fitness offset of infeasible designs.  Eq. 45 is below 2 everywhere inside the
#: bounds (each term is at most ~0.2 there: tests/test_optimize.py samples it), so
#: 1e3 puts every infeasible design behind every feasible one.
INFEASIBLE_OFFSET = 1e3
#: Normalised constraint values up to this count as satisfied in a result: SLSQP
#: ends on active constraints with round-off of order 1e-15.
FEASIBILITY_TOL = 1e-9
#: A constraint counts as active where -ACTIVE_TOL <= g <= 0 (relative, as g is normalised).
ACTIVE_TOL = 1e-3

#: Why a run stopped: the PSO's "max_iter", "tolerance" (the best changed by <= tol in each
#: of `window` consecutive iterations), "stall" (it did not change at all in them),
#: "interrupted" (Ctrl-C); SLSQP's "converged" or
#: "not_converged" (scipy's success flag of the best start).
StopReason = Literal["max_iter", "tolerance", "stall", "interrupted", "converged", "not_converged"]


class PSOSettings(BaseModel):
    """PSO settings; the defaults are the paper's (Section 7.2)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    n_particles: int = Field(40, ge=2, description="swarm size")
    w_start: float = Field(0.9, ge=0, description="initial inertia weight")
    w_end: float = Field(0.4, ge=0, description="final inertia weight")
    w_epochs: int = Field(1000, ge=1, description="epochs over which the inertia falls linearly")
    c1: float = Field(2.0, ge=0, description="cognitive (local) acceleration constant")
    c2: float = Field(2.0, ge=0, description="social (global) acceleration constant")
    max_iter: int = Field(3000, ge=1, description="iteration limit")
    tol: float = Field(1e-6, ge=0, description="largest change of the global best counted as no change (PSOt ergrd)")
    window: int = Field(500, ge=1, description="consecutive iterations without change that stop a run (PSOt ergrdep)")
    velocity_clamp: float = Field(0.5, gt=0, description="velocity limit as a fraction of each range")

    def __init__(self, /, **data) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            msgs = []
            for err in exc.errors():
                name = str(err["loc"][0]) if err.get("loc") else ""
                if err["type"] == "extra_forbidden":
                    msgs.append(f"unknown field {name!r}; valid fields: {', '.join(type(self).model_fields)}")
                else:
                    info = type(self).model_fields.get(name)
                    what = f" ({info.description})" if info is not None and info.description else ""
                    msgs.append(f"{name}{what} = {err.get('input')!r}: {err['msg']}")
            raise ParameterError("invalid PSOSettings: " + "; ".join(msgs)) from None

    def inertia(self, iteration: int) -> float:
        """Inertia weight at 0-based ``iteration``: linear over ``w_epochs``, then held."""
        frac = min(iteration / self.w_epochs, 1.0)
        return self.w_start + (self.w_end - self.w_start) * frac


def _num(x):
    """A float for strict JSON: finite as is, else "inf" / "-inf" / "nan" (read back by float())."""
    x = float(x)
    return x if np.isfinite(x) else str(x)


@dataclass(frozen=True)
class OptimizationResult:
    """Outcome of one optimisation run (frozen).  Lengths of ``x`` in mm."""

    x: tuple[float, ...]  #: best design [a, l1, t, r, w] [mm]
    cost: float  #: Eq. 45 at x
    g: tuple[float, ...]  #: inequality constraints G at x (columns of :data:`~cpm3prc.design.problem.INEQUALITIES`)
    feasible: bool
    max_violation: float  #: largest violation at x: max(G, 0), |l1 - a| / a, bounds (<= FEASIBILITY_TOL when feasible)
    active: tuple[str, ...]  #: names of active constraints and variables at a bound
    stop_reason: StopReason
    n_iter: int
    seed: int | None
    history: tuple[float, ...] = field(repr=False)  #: global-best fitness after each iteration
    problem: Problem = field(repr=False, compare=False)
    method: str = "pso"

    def __post_init__(self):
        if self.seed is not None:  # numpy integers (e.g. from np.arange) -> int, so that save() works
            object.__setattr__(self, "seed", _check_seed(self.seed))

    @property
    def design(self) -> CPMParameters:
        """The best design as a full :class:`CPMParameters`."""
        return self.problem.design(np.array(self.x))

    def as_dict(self) -> dict:
        """JSON-ready summary (lengths in mm; non-finite numbers as "inf" / "nan")."""
        out = {
            "method": self.method,
            "seed": self.seed,
            **{n: float(x) for n, x in zip(VARIABLES, self.x)},
            "cost": _num(self.cost),
            "feasible": bool(self.feasible),
            "max_violation": _num(self.max_violation),
            "g": {n: _num(v) for n, v in zip(CONSTRAINTS, self.g)},
            "active": list(self.active),
            "stop_reason": self.stop_reason,
            "n_iter": int(self.n_iter),
            "history": [_num(h) for h in self.history],
            "problem": self.problem.model_dump(mode="json"),
        }
        return out

    def to_pandas(self):
        """One-row ``pandas.DataFrame`` (lengths in mm): seed, method, a .. w, cost, feasible,
        max_violation, stop_reason, n_iter, active, and one column ``g_<name>`` per inequality."""
        return RunList([self]).to_pandas()

    def _row(self) -> dict:
        row = {"seed": self.seed, "method": self.method, **dict(zip(VARIABLES, self.x)), "cost": self.cost,
               "feasible": self.feasible, "max_violation": self.max_violation, "stop_reason": self.stop_reason,
               "n_iter": self.n_iter, "active": ", ".join(self.active)}
        row.update({f"g_{n}": v for n, v in zip(CONSTRAINTS, self.g)})
        return row

    def __repr__(self) -> str:
        x = ", ".join(f"{n}={v:.6g}" for n, v in zip(VARIABLES, self.x))
        status = "feasible" if self.feasible else f"INFEASIBLE max_violation={self.max_violation:.3g}"
        return f"<OptimizationResult {self.method} seed={self.seed} {status} cost={self.cost:.7g} [{x}] mm>"

    def __str__(self) -> str:
        a, l1, t, r, w = self.x
        status = "feasible" if self.feasible else f"INFEASIBLE (max violation {self.max_violation:.3g})"
        return (
            f"OptimizationResult ({self.method}, seed {self.seed}): {status}\n"
            f"  a = {a:.3f} mm, l1 = {l1:.3f} mm, t = {t:.4f} mm, r = {r:.4f} mm, w = {w:.3f} mm\n"
            f"  cost (Eq. 45) = {self.cost:.6f}; stop: {self.stop_reason} after {self.n_iter} iterations\n"
            f"  active: {', '.join(self.active) or '-'}"
        )

    def _repr_markdown_(self) -> str:
        head = "| " + " | ".join(f"{n} [mm]" for n in VARIABLES) + " | cost | feasible | stop | active |"
        sep = "|" + "---:|" * (len(VARIABLES) + 1) + "---|---|---|"
        vals = " | ".join(f"{x:.6g}" for x in self.x)
        row = f"| {vals} | {self.cost:.6f} | {self.feasible} | {self.stop_reason} | {', '.join(self.active)} |"
        return f"**OptimizationResult** ({self.method}, seed {self.seed})\n\n{head}\n{sep}\n{row}"

    def _repr_html_(self) -> str:
        import html

        head = "".join(f"<th>{n} [mm]</th>" for n in VARIABLES) + "<th>cost</th><th>feasible</th><th>stop</th><th>active</th>"
        vals = "".join(f"<td>{x:.6g}</td>" for x in self.x)
        row = (f"{vals}<td>{self.cost:.6f}</td><td>{self.feasible}</td><td>{html.escape(self.stop_reason)}</td>"
               f"<td>{html.escape(', '.join(self.active))}</td>")
        return (f"<p><b>OptimizationResult</b> ({html.escape(self.method)}, seed {self.seed})</p>"
                f"<table><tr>{head}</tr><tr>{row}</tr></table>")

    def save(self, path: str | os.PathLike) -> None:
        """Write the result as JSON, atomically (a temporary file renamed into place)."""
        write_json_atomic(path, self.as_dict())

    @classmethod
    def from_dict(cls, data: dict, problem: Problem | None = None) -> "OptimizationResult":
        """The result of :meth:`as_dict` (``problem``: use this one instead of the stored one)."""
        if problem is None:
            problem = _problem_from_dict(data["problem"])
        return cls(
            x=tuple(float(data[n]) for n in VARIABLES),
            cost=float(data["cost"]),
            g=tuple(float(data["g"][n]) for n in CONSTRAINTS),
            feasible=bool(data["feasible"]),
            max_violation=float(data["max_violation"]),
            active=tuple(data["active"]),
            stop_reason=data["stop_reason"],
            n_iter=int(data["n_iter"]),
            seed=data["seed"],
            history=tuple(float(h) for h in data["history"]),
            problem=problem,
            method=data.get("method", "pso"),
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> "OptimizationResult":
        """Read a result written by :meth:`save` (ParameterError for any other file)."""
        from .._io import read_json_result

        return read_json_result(path, "an OptimizationResult written by save()", cls.from_dict)


def _problem_from_dict(data: dict) -> Problem:
    return Problem(**{**data, "base": CPMParameters(**data["base"])})


class RunList(list):
    """A list of :class:`OptimizationResult` (what :func:`optimize_many` returns), with
    :meth:`to_pandas` and :meth:`best`."""

    def to_pandas(self):
        """One row per run (columns as :meth:`OptimizationResult.to_pandas`); needs pandas."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover
            raise ImportError("to_pandas() needs pandas: pip install pandas") from exc
        return pd.DataFrame([r._row() for r in self])

    def best(self) -> OptimizationResult:
        """The feasible run of least cost, else the least violated (NaN ranks last)."""
        return min(self, key=_rank)


def _rank(r: OptimizationResult):
    viol = r.max_violation if r.max_violation == r.max_violation else np.inf
    cost = r.cost if r.cost == r.cost else np.inf
    return (not r.feasible, viol if not r.feasible else 0.0, cost)


# --- the design file (optimize --out) ----------------------------------------------------------

#: Identifier and version of the design-file schema written by :func:`save_design_file`.
DESIGN_FILE_SCHEMA = "cpm3prc.design-file"
DESIGN_FILE_VERSION = 1
#: Units of the design file.
DESIGN_FILE_UNITS = {"x": "mm", "a": "mm", "l1": "mm", "t": "mm", "r": "mm", "w": "mm", "cost": "1 (Eq. 45)",
                     "g": "1 (normalised, feasible <= 0)", "problem": "SI", "design": "SI"}


@dataclass(frozen=True)
class DesignFile:
    """A design file read by :func:`load_design_file`: the problem and its runs."""

    path: str
    schema_version: int
    problem: Problem
    runs: tuple[OptimizationResult, ...]

    def run(self, run: int | None = None) -> OptimizationResult:
        """Run number ``run`` (0-based, in file order); None: the best (feasible, least cost)."""
        if run is None:
            return RunList(self.runs).best()
        if isinstance(run, bool) or not isinstance(run, (int, np.integer)) or not 0 <= run < len(self.runs):
            raise ParameterError(
                f"run = {run!r} is not in design file {self.path!r}: it holds runs 0..{len(self.runs) - 1} "
                f"({len(self.runs)} run{'s' if len(self.runs) != 1 else ''})"
            )
        return self.runs[int(run)]

    def design(self, run: int | None = None) -> CPMParameters:
        """The full :class:`CPMParameters` of run ``run`` (0-based; None: the best run)."""
        return self.run(run).design

    def to_pandas(self):
        """One row per run (see :meth:`RunList.to_pandas`)."""
        return RunList(self.runs).to_pandas()


def save_design_file(path: str | os.PathLike, results, problem: Problem | None = None) -> None:
    """Write the runs ``results`` of ``problem`` as a versioned design file (JSON, atomic).

    Layout: ``{"schema": "cpm3prc.design-file", "schema_version": 1, "cpm3prc_version",
    "units", "problem" (SI), "runs": [{"run": K, "design" (CPMParameters, SI), ...as_dict()}]}``.
    ``problem`` defaults to the first run's.
    """
    from .. import __version__

    results = list(results)
    if not results:
        raise ParameterError("results is empty: a design file holds at least one run")
    problem = results[0].problem if problem is None else problem
    runs = []
    for k, r in enumerate(results):
        d = r.as_dict()
        d.pop("problem")
        runs.append({"run": k, **d, "design": r.design.model_dump(mode="json")})
    write_json_atomic(path, {
        "schema": DESIGN_FILE_SCHEMA,
        "schema_version": DESIGN_FILE_VERSION,
        "cpm3prc_version": __version__,
        "units": DESIGN_FILE_UNITS,
        "problem": problem.model_dump(mode="json"),
        "runs": runs,
    })


def read_design(path: str | os.PathLike, run: int | None = None) -> CPMParameters:
    """The design of run ``run`` (0-based; None: the best) of a design file, as CPMParameters
    (what the CLI's ``--design-file FILE --run K`` reads)."""
    return load_design_file(path).design(run=run)


def load_design_file(path: str | os.PathLike) -> DesignFile:
    """Read a design file of :func:`save_design_file`; raises ParameterError for another file
    or a newer schema version.  The file of older ``optimize --out`` ({"runs": [...]}, each
    run with its problem) is read as schema version 0."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ParameterError(f"design file {str(path)!r} cannot be read: {exc}") from None
    if not isinstance(data, dict) or "runs" not in data:
        raise ParameterError(f"{str(path)!r} is not a cpm3prc design file (no 'runs')")
    version = data.get("schema_version", 0)
    if data.get("schema", DESIGN_FILE_SCHEMA) != DESIGN_FILE_SCHEMA or not isinstance(version, int):
        raise ParameterError(f"{str(path)!r} is not a cpm3prc design file (schema {data.get('schema')!r})")
    if version > DESIGN_FILE_VERSION:
        raise ParameterError(
            f"design file {str(path)!r} has schema version {version}; this cpm3prc reads up to "
            f"{DESIGN_FILE_VERSION}: upgrade cpm3prc"
        )
    try:
        if version == 0:
            runs = tuple(OptimizationResult.from_dict(r) for r in data["runs"])
            problem = runs[0].problem
        else:
            problem = _problem_from_dict(data["problem"])
            runs = tuple(OptimizationResult.from_dict(r, problem) for r in data["runs"])
    except (KeyError, TypeError, IndexError) as exc:
        raise ParameterError(f"design file {str(path)!r} is incomplete: missing {exc}") from None
    return DesignFile(path=str(path), schema_version=version, problem=problem, runs=runs)


@contextlib.contextmanager
def _quiet_pyswarms():
    """Point pyswarms' logging at a quiet configuration while its objects are made.

    pyswarms creates a Reporter at import time and in every topology and handler
    constructor; its default logging configuration writes ./report.log in the
    working directory and adds handlers to the root logger.  Its documented
    ``LOG_CFG`` hook points it at a quiet configuration instead (a user's own
    LOG_CFG wins).
    """
    from importlib.resources import files

    key = "LOG_CFG"
    previous = os.environ.get(key)
    if previous is None:
        os.environ[key] = str(files("cpm3prc") / "_pyswarms_logging.yaml")
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop(key, None)


def _import_pyswarms():
    """The pyswarms backend modules, imported quietly (see :func:`_quiet_pyswarms`)."""
    with _quiet_pyswarms():
        import pyswarms.backend as backend
        from pyswarms.backend.handlers import BoundaryHandler, VelocityHandler
        from pyswarms.backend.topology import Star
    return backend, BoundaryHandler, VelocityHandler, Star


def _repair(problem: Problem, X: np.ndarray) -> np.ndarray:
    """Enforce l1 = a (constraint 3) exactly, keeping l1 inside its own bounds
    (:func:`cpm3prc._kernels.repair`)."""
    return _kernels.repair(np.asarray(X, dtype=float), *problem.l1_bounds_mm)


def fitness(problem: Problem, X, evaluate=None) -> np.ndarray:
    """Deb-rule fitness of designs X (n, 5) [mm]: cost if feasible, else offset + violation.

    Every constraint counts: G, the equality l1 = a (as |l1 - a| / a) and the bounds
    (:meth:`Problem.ranking_columns`); a NaN anywhere ranks behind every design
    (:func:`cpm3prc._kernels.deb_fitness`).  ``evaluate`` maps X to ``(f, C)``
    (default ``problem.ranking_columns``).
    """
    f, C = (problem.ranking_columns if evaluate is None else evaluate)(X)
    f, C = np.atleast_1d(f), np.atleast_2d(C)
    return _kernels.deb_fitness(f, C, INFEASIBLE_OFFSET)


BACKENDS = ("numpy", "numba")


def _unit_cost(problem: Problem, backend: str):
    """The PSO's cost of particles U (n, 5) in the unit cube [0, 1]^5: Deb-rule fitness of the
    repaired designs, by numpy (default) or by the same kernels compiled with numba."""
    if backend not in BACKENDS:
        raise ParameterError(f"backend = {backend!r} is not known: use 'numpy' or 'numba' (pip install cpm3prc[fast])")
    if backend == "numba":
        from . import _fast

        return _fast.unit_fitness(problem, INFEASIBLE_OFFSET)
    return problem.unit_fitness(INFEASIBLE_OFFSET)


def _active(problem: Problem, x: np.ndarray, g: np.ndarray) -> tuple[str, ...]:
    names = [n for n, gi in zip(CONSTRAINTS, g) if -ACTIVE_TOL <= gi <= FEASIBILITY_TOL]
    if x[1] == x[0]:
        names.append("l1_equals_a")
    lo, hi = problem.bounds_mm
    span = hi - lo
    for name, xi, a, b, s in zip(VARIABLES, x, lo, hi, span):
        if abs(xi - a) <= ACTIVE_TOL * s:
            names.append(f"{name}_min")
        elif abs(xi - b) <= ACTIVE_TOL * s:
            names.append(f"{name}_max")
    return tuple(names)


def _result(problem, x, stop_reason, n_iter, seed, history, method) -> OptimizationResult:
    x = np.asarray(x, dtype=float)
    f, C = problem.ranking_columns(x[None, :])
    g = C[0, : len(CONSTRAINTS)]
    viol = np.where(np.isnan(C[0]), np.inf, np.maximum(C[0], 0.0))  # G, |l1 - a|/a, bounds
    return OptimizationResult(
        x=tuple(float(v) for v in x),
        cost=float(f[0]),
        g=tuple(float(v) for v in g),
        feasible=bool(np.all(viol <= FEASIBILITY_TOL)) and bool(np.isfinite(f[0])),
        max_violation=float(viol.max()),
        active=_active(problem, x, g),
        stop_reason=stop_reason,
        n_iter=n_iter,
        seed=None if seed is None else int(seed),
        history=tuple(float(h) for h in history),
        problem=problem,
        method=method,
    )


def _progress_bar(enabled: bool | None, total: int):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm.auto import tqdm  # a dependency of pyswarms

    return tqdm(total=total, desc="PSO", unit="it", leave=False)


def _check_seed(seed) -> int | None:
    """``seed`` as a non-negative int, or None; raise ParameterError otherwise."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed = {seed!r} is invalid: give a whole number >= 0, or None for fresh entropy")
    return int(seed)


def _global_seed(seed: int | None):
    """The value given to ``np.random.seed`` for a run with ``seed`` (None: fresh entropy)."""
    seed = _check_seed(seed)
    return np.random.SeedSequence(seed).generate_state(1)[0] if seed is not None else None


class _StopRule:
    """PSOt's stop rule: the run ends once the global best has changed by at most ``tol``
    in each of ``window`` consecutive iterations (the first iteration has no change)."""

    def __init__(self, settings: PSOSettings) -> None:
        self.tol, self.window = settings.tol, settings.window
        self.count, self.moved = 0, False
        self.last: float | None = None

    def update(self, best: float) -> StopReason | None:
        """Feed the global best after an iteration; the stop reason, or None to go on."""
        if self.last is not None:
            change = abs(self.last - best)
            if change > self.tol:
                self.count, self.moved = 0, False
            else:
                self.count += 1
                self.moved = self.moved or change > 0.0
        self.last = best
        if self.count >= self.window:
            return "tolerance" if self.moved else "stall"
        return None


def _end_of_iteration(it: int, best: float, history: list, callback, bar, rule):
    """The bookkeeping after one PSO iteration, the same in both loops: record the global best,
    report it (callback, progress bar) and return the stop rule's reason, or None to go on."""
    history.append(best)
    if callback is not None:
        callback(it, best)
    if bar is not None:
        bar.update(1)
        bar.set_postfix(best=f"{best:.6g}", refresh=False)
    return rule.update(best)


def _pso_loop(cost, ndim: int, settings: PSOSettings, seed: int | None, bar=None, callback=None):
    """The paper's PSO loop on the pyswarms backend, in the unit cube [0, 1]^ndim.

    ``cost`` maps positions (n_particles, ndim) to fitness (n_particles,).  numpy's
    global RNG (which pyswarms draws from) is seeded from ``seed`` and restored.
    Returns (best position (ndim,), global-best history, stop reason).  Used by
    :func:`optimize`, and by benchmarks/run.py with a trivial cost to time the loop itself.
    """
    P, BoundaryHandler, VelocityHandler, Star = _import_pyswarms()

    unit_bounds = (np.zeros(ndim), np.ones(ndim))
    clamp = (-settings.velocity_clamp, settings.velocity_clamp)
    saved_state = np.random.get_state()
    np.random.seed(_global_seed(seed))
    try:
        swarm = P.create_swarm(
            n_particles=settings.n_particles,
            dimensions=ndim,
            options={"c1": settings.c1, "c2": settings.c2, "w": settings.w_start},
            bounds=unit_bounds,
            clamp=clamp,
        )
        with _quiet_pyswarms():
            topology = Star()
            bh = BoundaryHandler(strategy="nearest")
            vh = VelocityHandler(strategy="unmodified")
        history: list[float] = []
        stop: StopReason = "max_iter"
        rule = _StopRule(settings)
        swarm.pbest_cost = np.full(settings.n_particles, np.inf)
        try:
            for it in range(settings.max_iter):
                swarm.options["w"] = settings.inertia(it)
                swarm.current_cost = cost(swarm.position)
                swarm.pbest_pos, swarm.pbest_cost = P.compute_pbest(swarm)
                swarm.best_pos, swarm.best_cost = topology.compute_gbest(swarm)
                reason = _end_of_iteration(it, float(swarm.best_cost), history, callback, bar, rule)
                if reason is not None:
                    stop = reason
                    break
                swarm.velocity = topology.compute_velocity(swarm, clamp, vh, unit_bounds)
                swarm.position = topology.compute_position(swarm, unit_bounds, bh)
        except KeyboardInterrupt:
            stop = "interrupted"
        if not history:  # interrupted before the first evaluation
            swarm.best_pos = swarm.position[0]
        return np.asarray(swarm.best_pos), history, stop
    finally:
        np.random.set_state(saved_state)


def _lean_loop(cost, ndim: int, settings: PSOSettings, seed: int | None, bar=None, callback=None):
    """:func:`_pso_loop` without the pyswarms objects in the loop: the same operators
    (``compute_pbest``, ``Star.compute_gbest``, ``compute_velocity`` with the
    ``"unmodified"`` clamp, ``compute_position`` with ``"nearest"``) written out on
    arrays, in the same floating-point order and with the same draws from numpy's global
    RNG, so that it returns bit for bit what :func:`_pso_loop` returns
    (tests/test_optimize.py checks it).  At 40 particles pyswarms' per-call overhead
    (attribute access, try/except, handler dispatch, mask copies) was half the loop's cost.
    """
    P = _import_pyswarms()[0]
    n = settings.n_particles
    lo_u, hi_u = np.zeros(ndim), np.ones(ndim)
    vmin, vmax = -settings.velocity_clamp, settings.velocity_clamp
    c1, c2 = settings.c1, settings.c2
    saved_state = np.random.get_state()
    np.random.seed(_global_seed(seed))
    try:
        swarm = P.create_swarm(n_particles=n, dimensions=ndim,
                               options={"c1": c1, "c2": c2, "w": settings.w_start},
                               bounds=(lo_u, hi_u), clamp=(vmin, vmax))
        pos, vel = swarm.position, swarm.velocity
        pbest_pos, pbest_cost = pos.copy(), np.full(n, np.inf)
        best_pos, best_cost = None, np.inf
        history: list[float] = []
        stop: StopReason = "max_iter"
        rule = _StopRule(settings)
        uniform, where, minimum, maximum = np.random.uniform, np.where, np.minimum, np.maximum
        shape = (n, ndim)
        inertia = [settings.inertia(it) for it in range(settings.max_iter)]
        try:
            for it in range(settings.max_iter):
                w = inertia[it]
                current = cost(pos)
                better = current < pbest_cost  # compute_pbest
                pbest_pos = where(better[:, None], pos, pbest_pos)
                pbest_cost = where(better, current, pbest_cost)
                k = int(pbest_cost.argmin())  # Star.compute_gbest
                if pbest_cost[k] < best_cost:
                    best_pos, best_cost = pbest_pos[k], pbest_cost[k]
                reason = _end_of_iteration(it, float(best_cost), history, callback, bar, rule)
                if reason is not None:
                    stop = reason
                    break
                cognitive = c1 * uniform(0, 1, shape) * (pbest_pos - pos)  # compute_velocity
                social = c2 * uniform(0, 1, shape) * (best_pos - pos)
                v = (w * vel) + cognitive + social
                vel = minimum(maximum(v, vmin), vmax)  # the "unmodified" clamp (vmin < 0 < vmax)
                x = pos + vel  # compute_position, "nearest"
                x = where(x < lo_u, lo_u, x)
                pos = where(x > hi_u, hi_u, x)
        except KeyboardInterrupt:
            stop = "interrupted"
        if best_pos is None:  # interrupted before the first evaluation
            best_pos = pos[0]
        return np.asarray(best_pos), history, stop
    finally:
        np.random.set_state(saved_state)


def optimize(
    problem: Problem | None = None,
    *,
    seed: int | None = 0,
    settings: PSOSettings | None = None,
    progress: bool | None = None,
    callback: Callable[[int, float], None] | None = None,
    polish: bool = False,
    backend: Literal["numpy", "numba"] = "numpy",
) -> OptimizationResult:
    """Run the paper's PSO on ``problem`` and return the best design found.

    Parameters
    ----------
    problem : the design problem (default: the paper's Section 7 problem).
    seed : seed of the random numbers (pyswarms draws from numpy's global RNG;
        its state is saved, seeded and restored).  Same seed, same result on the
        same machine.  ``None`` draws fresh entropy.
    settings : PSO settings (default: the paper's).
    progress : show a progress bar on stderr (default: only on a terminal).
    callback : called as ``callback(iteration, best_fitness)`` after each iteration.
    polish : after the PSO, run SLSQP from its best design (:func:`solve_slsqp`
        with that single start) and return the polished design when it is
        feasible and no worse (``method="pso+slsqp"``).  Not part of the paper's
        protocol: the cost valley along a = l1 is so flat (0.2 % in cost from
        a = 116 to 120 mm) that the PSO's stop rule ends runs anywhere in it.
    backend : ``"numpy"`` (default) evaluates the particles with
        :meth:`Problem.evaluate`; ``"numba"`` with the same kernels compiled
        (:mod:`cpm3prc.design._fast`, ``pip install cpm3prc[fast]``): ~25x faster per
        evaluation, equal to round-off, so a seeded run may follow another trajectory.

    Returns
    -------
    OptimizationResult
        Never raises for an infeasible problem: ``feasible`` is False and
        ``max_violation`` gives the smallest violation found.  Ctrl-C stops the
        run and returns the best design so far (``stop_reason="interrupted"``).
    """
    if problem is not None and not isinstance(problem, Problem):
        raise ParameterError(f"problem must be a cpm3prc.design.problem.Problem, got {type(problem).__name__} "
                             f"{problem!r}; e.g. Problem(model='paper')")
    problem = Problem() if problem is None else problem
    cost = _unit_cost(problem, backend)
    settings = PSOSettings() if settings is None else settings
    lo, hi = problem.bounds_mm
    span = hi - lo

    def to_x(u):
        return _repair(problem, lo + u * span)

    bar = _progress_bar(progress, settings.max_iter)
    try:
        best_u, history, stop = _lean_loop(cost, len(VARIABLES), settings, seed, bar, callback)
    finally:
        if bar is not None:
            bar.close()
    best_x = to_x(best_u[None, :])[0]
    result = _result(problem, best_x, stop, len(history), seed, history, "pso")
    if polish and stop != "interrupted":
        local = solve_slsqp(problem, best_x[None, :])
        if local.feasible and local.cost <= result.cost:
            result = replace(local, stop_reason=result.stop_reason, n_iter=result.n_iter, seed=seed,
                             history=result.history, method="pso+slsqp")
    return result


def optimize_many(
    problem: Problem | None = None,
    seeds=range(10),
    *,
    settings: PSOSettings | None = None,
    polish: bool = False,
    backend: Literal["numpy", "numba"] = "numpy",
) -> RunList:
    """Independent PSO runs, one per seed, advanced together: the same results as
    ``[optimize(problem, seed=s, settings=settings, polish=polish) for s in seeds]``.

    All swarms still running are moved in lockstep and their particles are
    evaluated in **one** :meth:`Problem.evaluate` call per iteration, a batch of
    (n_running_swarms * n_particles, 5) designs, which pays numpy's per-call cost once
    instead of once per swarm.  The update equations are pyswarms' backend
    operators (``compute_pbest``, ``Star.compute_gbest``, ``compute_velocity``
    with the ``"unmodified"`` clamp, ``compute_position`` with ``"nearest"``)
    written over a leading swarm axis, in the same floating-point order; each
    swarm draws its random numbers from its own ``RandomState`` seeded as
    :func:`optimize` seeds numpy's global RNG (which is not touched).  Every
    evaluation is elementwise in the design rows, so each seed gets bit-for-bit
    the result of its sequential run (tests/test_sweep.py checks it).

    Parameters
    ----------
    problem : the design problem (default: the paper's Section 7 problem).
    seeds : one run per seed (int; None draws fresh entropy).
    settings : PSO settings (default: the paper's).
    polish, backend : as in :func:`optimize`.

    Returns
    -------
    list of OptimizationResult, in the order of ``seeds``.
    """
    P = _import_pyswarms()[0]

    from ..errors import ParameterError

    problem = Problem() if problem is None else problem
    unit_cost = _unit_cost(problem, backend)
    settings = PSOSettings() if settings is None else settings
    seeds = list(seeds)
    if not seeds:
        raise ParameterError("seeds is empty: give at least one seed (e.g. range(10))")
    lo, hi = problem.bounds_mm
    span = hi - lo
    S, n, d = len(seeds), settings.n_particles, len(VARIABLES)
    c1, c2 = settings.c1, settings.c2
    vmin, vmax = -settings.velocity_clamp, settings.velocity_clamp
    ub_lo, ub_hi = np.zeros(d), np.ones(d)

    # initial swarms exactly as _pso_loop makes them, one RandomState per seed
    rngs, pos, vel = [], np.empty((S, n, d)), np.empty((S, n, d))
    saved_state = np.random.get_state()
    try:
        for i, seed in enumerate(seeds):
            np.random.seed(_global_seed(seed))
            sw = P.create_swarm(n_particles=n, dimensions=d, options={"c1": c1, "c2": c2, "w": settings.w_start},
                                bounds=(ub_lo, ub_hi), clamp=(vmin, vmax))
            pos[i], vel[i] = sw.position, sw.velocity
            rs = np.random.RandomState()
            rs.set_state(np.random.get_state())
            rngs.append(rs)
    finally:
        np.random.set_state(saved_state)
    pbest_pos, pbest_cost = pos.copy(), np.full((S, n), np.inf)
    best_pos, best_cost = np.zeros((S, d)), np.full(S, np.inf)
    histories: list[list[float]] = [[] for _ in range(S)]
    stops: list[StopReason] = ["max_iter"] * S
    rules = [_StopRule(settings) for _ in range(S)]
    running = np.ones(S, dtype=bool)
    try:
        for it in range(settings.max_iter):
            idx = np.flatnonzero(running)
            if idx.size == 0:
                break
            w = settings.inertia(it)
            P_ = pos[idx]
            cost = unit_cost(P_.reshape(-1, d)).reshape(idx.size, n)
            # compute_pbest
            better = cost < pbest_cost[idx]
            pbest_pos[idx] = np.where(~better[:, :, None], pbest_pos[idx], P_)
            pbest_cost[idx] = np.where(~better, pbest_cost[idx], cost)
            # Star.compute_gbest
            m = pbest_cost[idx].min(axis=1)
            arg = pbest_cost[idx].argmin(axis=1)
            improved = m < best_cost[idx]
            best_pos[idx[improved]] = pbest_pos[idx[improved], arg[improved]]
            best_cost[idx[improved]] = m[improved]
            moving = []
            for k, i in enumerate(idx.tolist()):
                h = histories[i]
                h.append(float(best_cost[i]))
                reason = rules[i].update(h[-1])
                if reason is not None:
                    stops[i] = reason
                    running[i] = False
                    continue
                moving.append(k)
            if not moving:
                continue
            mv = idx[moving]
            P_ = P_[moving]
            # compute_velocity (draws: cognitive then social, per swarm)
            r1 = np.empty((mv.size, n, d))
            r2 = np.empty((mv.size, n, d))
            for k, i in enumerate(mv):
                r1[k] = rngs[i].uniform(0, 1, (n, d))
                r2[k] = rngs[i].uniform(0, 1, (n, d))
            cognitive = c1 * r1 * (pbest_pos[mv] - P_)
            social = c2 * r2 * (best_pos[mv][:, None, :] - P_)
            v = (w * vel[mv]) + cognitive + social
            v = np.where(v <= vmin, vmin, v)
            v = np.where(v >= vmax, vmax, v)
            vel[mv] = v
            # compute_position with the "nearest" boundary strategy
            x = P_ + v
            x = np.where(x < ub_lo, ub_lo, x)
            x = np.where(x > ub_hi, ub_hi, x)
            pos[mv] = x
    except KeyboardInterrupt:
        for i in np.flatnonzero(running).tolist():
            stops[i] = "interrupted"
    results = RunList()
    for i, seed in enumerate(seeds):
        u = best_pos[i] if histories[i] else pos[i, 0]
        best_x = _repair(problem, (lo + u * span)[None, :])[0]
        result = _result(problem, best_x, stops[i], len(histories[i]), seed, histories[i], "pso")
        if polish and stops[i] != "interrupted":
            local = solve_slsqp(problem, best_x[None, :])
            if local.feasible and local.cost <= result.cost:
                result = replace(local, stop_reason=result.stop_reason, n_iter=result.n_iter, seed=seed,
                                 history=result.history, method="pso+slsqp")
        results.append(result)
    return results


def solve_slsqp(
    problem: Problem | None = None,
    starts: int | np.ndarray = 20,
    *,
    seed: int = 0,
) -> OptimizationResult:
    """Deterministic constrained solve of the same :class:`Problem` with SciPy's SLSQP.

    Used to check the PSO: multi-start SLSQP on the cost of Eq. 45 with the
    inequality constraints G <= 0, the equality l1 - a = 0 and the bounds.

    Parameters
    ----------
    starts : number of random starts (uniform in the bounds, from ``seed``), or
        an array (n, 5) of starting points [mm].

    Returns
    -------
    The best feasible local solution (or the least infeasible one), as an
    :class:`OptimizationResult` with ``method="slsqp"``.
    """
    from scipy.optimize import minimize

    problem = Problem() if problem is None else problem
    lo, hi = problem.bounds_mm
    span = hi - lo
    if np.isscalar(starts):
        if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
            raise ParameterError(f"starts = {starts!r} is invalid: give a whole number >= 1 or an (n, 5) array [mm]")
        rng = np.random.default_rng(_check_seed(seed))
        X0 = lo + rng.random((int(starts), len(VARIABLES))) * span
    else:
        X0 = np.atleast_2d(np.asarray(starts, dtype=float))
        if X0.ndim != 2 or X0.shape[1] != len(VARIABLES) or X0.shape[0] == 0:
            raise ParameterError(f"starts has shape {np.shape(starts)}; expected (n, 5) points [a, l1, t, r, w] in mm")
        problem.evaluate(X0)  # the same checks as every evaluation (finite, > 0, beta domain)
    # Work in unit-cube coordinates for good scaling.
    def x_of(u):
        return lo + u * span

    def cost(u):
        return float(problem.evaluate(x_of(u)[None, :])[0][0])

    def cons(u):
        return -problem.evaluate(x_of(u)[None, :])[1][0]

    best = None
    for x0 in X0:
        x0 = _repair(problem, x0[None, :])[0]
        sol = minimize(
            cost,
            (x0 - lo) / span,
            method="SLSQP",
            bounds=[(0.0, 1.0)] * len(VARIABLES),
            constraints=[
                {"type": "ineq", "fun": cons},
                {"type": "eq", "fun": lambda u: np.array([x_of(u)[1] - x_of(u)[0]]) / span[0]},
            ],
            options={"maxiter": 500, "ftol": 1e-12},
        )
        x = _repair(problem, np.clip(x_of(sol.x), lo, hi)[None, :])[0]
        f, C = problem.ranking_columns(x[None, :])
        viol = float(problem.violation(C)[0])
        cost_ = float(f[0]) if np.isfinite(f[0]) else np.inf
        key = (not viol <= FEASIBILITY_TOL, viol, cost_)
        if best is None or key < best[0]:
            best = (key, x, "converged" if sol.success else "not_converged")
    assert best is not None  # X0 has at least one row
    return _result(problem, best[1], best[2], 0, seed, (), "slsqp")
