"""The design file: the runs of one design problem, saved by ``cpm3prc optimize --out``.

A versioned JSON file (:data:`SCHEMA`, :data:`VERSION`) holding the problem and every run
(an :class:`~cpm3prc.design.results.OptimizationResult` with its history and its full design):
:func:`save_design_file` writes it, :func:`load_design_file` reads it back as a
:class:`DesignFile`, :func:`read_design` gives the design of one run (what the CLI's
``--design-file FILE --run K`` reads).

Version 2 adds an optional ``"evidence"``: what checked the design beyond its model, e.g.
``"fe_verification"``, the record of the FE-verified loop (:meth:`cpm3prc.design.verified.VerifiedResult.evidence`:
every 3D FE check with its design, outputs, correction and mesh level), read back as
:attr:`DesignFile.fe_checks`.
"""

from __future__ import annotations

import json
import os
import re
import stat
from dataclasses import dataclass, field
from typing import Any, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .._io import write_json_atomic
from ..errors import CPMValueError, ParameterError
from ..params import CPMParameters
from .problem import Problem
from .results import OptimizationResult, RunList, StopReason
from .evidence import FECheck
from .verdict import best

__all__ = ["DesignFile", "save_design_file", "load_design_file", "read_design", "SCHEMA", "VERSION", "UNITS",
           "PREFERRED_METHODS",
           "MAX_BYTES", "MAX_DEPTH"]

#: The methods of the runs a design file's default run (``run=None``) prefers, in order: the FE-verified
#: design (:mod:`cpm3prc.design.verified`), then the robust one (:mod:`cpm3prc.design.robust`): the
#: design the file was made for, not its cheaper deterministic start.
PREFERRED_METHODS = ("fe-verified", "robust")
#: Identifier and version of the design-file schema written by :func:`save_design_file`.
SCHEMA = "cpm3prc.design-file"
VERSION = 2
#: Units of the design file.
UNITS = {"x": "mm", "a": "mm", "l1": "mm", "t": "mm", "r": "mm", "w": "mm", "cost": "1 (Eq. 45)",
                     "g": "1 (normalised, feasible <= 0)", "problem": "SI", "design": "SI"}


@dataclass(frozen=True)
class DesignFile:
    """A design file read by :func:`load_design_file`: the problem and its runs."""

    path: str
    schema_version: int
    problem: Problem
    runs: tuple[OptimizationResult, ...]
    #: the file's evidence (version 2; {} when none): ``"fe_verification"`` etc.
    evidence: dict = field(default_factory=dict)

    @property
    def fe_checks(self) -> tuple:
        """The 3D FE checks of the FE-verified loop recorded in the file
        (:class:`cpm3prc.design.evidence.FECheck`, in the order run; () when none)."""
        return tuple(FECheck.from_dict(c) for c in self.evidence.get("fe_verification", {}).get("checks", ()))

    def run(self, run: int | None = None) -> OptimizationResult:
        """Run number ``run`` (0-based, in file order); None: the file's FE-verified run, else its
        robust run (:data:`PREFERRED_METHODS`; each when feasible by the file's problem), else the best
        by the verdict (:func:`cpm3prc.design.verdict.best`: feasible by the file's problem,
        recomputed, of least cost, and buildable; else feasible; else the least violated)."""
        if run is None:
            for method in PREFERRED_METHODS:  # the design the file was made for: verified, else robust
                chosen = [r for r in self.runs if r.method == method and r.feasible]
                if chosen:
                    return best(chosen)
            return best(self.runs)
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


def save_design_file(path: str | os.PathLike, results, problem: Problem | None = None, *,
                     evidence: dict[str, Any] | None = None) -> None:
    """Write the runs ``results`` of ``problem`` as a versioned design file (JSON, atomic).

    Layout: ``{"schema": SCHEMA, "schema_version": VERSION, "cpm3prc_version",
    "units", "problem" (SI), "runs": [{"run": K, "design" (CPMParameters, SI), ...as_dict()}],
    "evidence": {...}}``.  ``problem`` defaults to the first run's; ``evidence`` is the FE-verified
    loop's record (``{"fe_verification": VerifiedResult.evidence()}``) or None.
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
        "schema": SCHEMA,
        "schema_version": VERSION,
        "cpm3prc_version": __version__,
        "units": UNITS,
        "problem": problem.model_dump(mode="json"),
        "runs": runs,
        **({"evidence": evidence} if evidence else {}),
    })


def read_design(path: str | os.PathLike, run: int | None = None) -> CPMParameters:
    """The design of run ``run`` (0-based; None: the best) of a design file, as CPMParameters
    (what the CLI's ``--design-file FILE --run K`` reads)."""
    return load_design_file(path).design(run=run)


# --- reading: a schema, checked before anything is trusted ---------------------------------

#: Largest design file read [bytes], checked before the file is read: ``optimize --runs 10000``
#: (its largest) writes ~0.9 GB (3000 iterations of history per run, ~90 kB).
MAX_BYTES = 2**30
#: Deepest nesting of brackets read, checked before the file is parsed (a design file nests 4 deep).
MAX_DEPTH = 32
#: Relative difference up to which a run's stored ``"design"`` agrees with its vector and problem
#: (the round trip mm -> m of a length is exact to a few ulp; 1e-9 is far above that).
DESIGN_RTOL = 1e-9

_Num = Union[float, Literal["inf", "-inf", "nan"]]  # what results._num writes for a non-finite float


class _Run(BaseModel):
    """One run of a design file as stored (strict: no bool for a number, no string for a number)."""

    model_config = ConfigDict(strict=True, extra="forbid")

    run: Optional[int] = Field(None, ge=0)
    method: str = "pso"
    seed: Optional[int] = Field(None, ge=0, le=2**32 - 1)
    a: float
    l1: float
    t: float
    r: float
    w: float
    cost: _Num  # stored for the reader's eyes; recomputed on reading
    feasible: bool  # idem
    max_violation: _Num  # idem
    g: dict[str, _Num]  # idem
    active: list[str]
    stop_reason: StopReason
    n_iter: int = Field(ge=0)
    history: list[_Num]
    design: Optional[dict[str, float]] = None  # version 1: the run's full design (SI)
    problem: Optional[dict[str, Any]] = None  # version 0: each run had its problem


class _File(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid")

    schema_: Literal["cpm3prc.design-file"] = Field("cpm3prc.design-file", alias="schema")  # = SCHEMA
    schema_version: int = Field(0, ge=0, le=VERSION)
    cpm3prc_version: Optional[str] = None
    units: Optional[dict[str, str]] = None
    problem: Optional[dict[str, Any]] = None
    runs: list[_Run] = Field(min_length=1)
    evidence: Optional[dict[str, Any]] = None  # version 2


def _refuse(path, why: str) -> ParameterError:
    return ParameterError(f"design file {str(path)!r} {why}")


def _depth(raw: bytes) -> int:
    """Deepest nesting of ``[``/``{`` in the JSON text ``raw`` (strings and escapes skipped), in
    blocks so that a large file needs no array of its size."""
    text = re.sub(rb'"[^"]*"', b"", re.sub(rb"\\.", b"", raw))
    depth = deepest = 0
    step = 1 << 24
    for start in range(0, len(text), step):
        a = np.frombuffer(text, np.uint8, count=min(step, len(text) - start), offset=start)
        d = depth + np.cumsum((a == 91) | (a == 123), dtype=np.int64) - np.cumsum((a == 93) | (a == 125),
                                                                                  dtype=np.int64)
        if d.size:
            deepest, depth = max(deepest, int(d.max())), int(d[-1])
    return deepest


def _read_json(path) -> Any:
    """The JSON of ``path``: refused (ParameterError) before reading when it is not a regular
    file or is larger than :data:`MAX_BYTES`, and before parsing when it nests deeper than
    :data:`MAX_DEPTH`."""
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise _refuse(path, "is not a regular file")
        if st.st_size > MAX_BYTES:
            raise _refuse(path, f"is {st.st_size / 2**20:.0f} MiB: larger than any design file "
                                f"(at most {MAX_BYTES // 2**20} MiB); not read")
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise _refuse(path, f"cannot be read: {exc.strerror or exc}") from None
    if len(raw) > MAX_BYTES:
        raise _refuse(path, f"is larger than any design file (at most {MAX_BYTES // 2**20} MiB); not read")
    deepest = _depth(raw)
    if deepest > MAX_DEPTH:
        raise _refuse(path, f"nests {deepest} deep: a design file nests at most {MAX_DEPTH} deep; not parsed")
    try:
        return json.loads(raw)
    except (ValueError, RecursionError) as exc:
        raise _refuse(path, f"is not JSON: {exc}") from None


def _schema_error(path, exc: ValidationError) -> ParameterError:
    parts = []
    for err in exc.errors()[:5]:
        loc = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in err["loc"]).lstrip(".")
        got = err.get("input")
        parts.append(f"{loc or '(file)'}: {err['msg']} (got {got!r:.60})")
    more = len(exc.errors()) - 5
    return _refuse(path, "does not follow the design-file schema: " + "; ".join(parts)
                   + (f"; and {more} more" if more > 0 else ""))


def _version(path, data: dict) -> int:
    version = data.get("schema_version", 0)
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise _refuse(path, f"has schema_version {version!r}: a version is a whole number 0 .. {VERSION}")
    if version > VERSION:
        raise _refuse(path, f"has schema version {version}; this cpm3prc reads up to {VERSION}: upgrade cpm3prc")
    return version


def _difference(stored: dict, design: CPMParameters) -> list[str]:
    """The fields where a run's stored ``"design"`` differs from the design of its vector."""
    want = design.model_dump()
    out = [f"{k} is missing" for k in want if k not in stored]
    out += [f"{k} is not a field of a design" for k in stored if k not in want]
    for k, value in want.items():
        if k in stored and not abs(stored[k] - value) <= DESIGN_RTOL * abs(value):
            unit = CPMParameters.field_unit(k)
            out.append(f"{k} = {stored[k]!r} {unit} stored, {value!r} {unit} from the run's vector and problem")
    return out


def _result(path, k: int, run: _Run, problem: Problem) -> OptimizationResult:
    """Run ``k`` as an OptimizationResult whose cost, G, feasibility and active set are
    recomputed from its vector by ``problem`` (the stored ones are not trusted)."""
    from .optimize import _result as recompute

    x = [run.a, run.l1, run.t, run.r, run.w]
    try:
        design = problem.design(np.array(x))
    except CPMValueError as exc:
        raise _refuse(path, f"run {k}: its vector [a, l1, t, r, w] = {x} mm is not a design: {exc}") from None
    if run.design is not None:
        diff = _difference(run.design, design)
        if diff:
            raise _refuse(path, f"run {k}: its stored \"design\" does not match its vector and the file's "
                                "problem: " + "; ".join(diff) + " (edit the vector or the problem, not the copy)")
    history = [float(h) for h in run.history]
    return recompute(problem, np.array(x), run.stop_reason, run.n_iter, run.seed, history, run.method)


def load_design_file(path: str | os.PathLike) -> DesignFile:
    """Read a design file of :func:`save_design_file` as a schema (ParameterError for anything else).

    Refused, each with a message naming the file and what is wrong: a file that is not regular,
    larger than :data:`MAX_BYTES` (before it is read) or nested deeper than :data:`MAX_DEPTH`
    (before it is parsed); another schema; a ``schema_version`` that is not a whole number
    0 .. :data:`VERSION` (bools, strings and negative numbers included); a bool or a string where
    a number is stored (``"t": true``); no run; a run whose stored ``"design"`` differs from the
    design of its vector and the file's problem (the fields named).  Each run's cost, G and
    feasibility are recomputed by the file's problem, never read from the stored flags.  The file
    of older ``optimize --out`` ({"runs": [...]}, each run with its problem) is read as version 0.
    """
    data = _read_json(path)
    if not isinstance(data, dict) or "runs" not in data:
        raise ParameterError(f"{str(path)!r} is not a cpm3prc design file (no 'runs')")
    if data.get("schema", SCHEMA) != SCHEMA:
        raise ParameterError(f"{str(path)!r} is not a cpm3prc design file (schema {data.get('schema')!r})")
    version = _version(path, data)
    if not data["runs"]:
        raise _refuse(path, "holds no run (\"runs\": []): nothing to read")
    try:
        file = _File.model_validate(data)
    except ValidationError as exc:
        raise _schema_error(path, exc) from None
    if version >= 1 and (file.problem is None or any(r.design is None for r in file.runs)):
        raise _refuse(path, f"is incomplete: schema version {version} stores the problem and every run's design")
    if version == 0 and any(r.problem is None for r in file.runs):
        raise _refuse(path, "is incomplete: a file of schema version 0 stores each run's problem")
    try:
        problem = Problem.from_dict(file.problem if version >= 1 else file.runs[0].problem)  # type: ignore[arg-type]
    except (CPMValueError, KeyError, TypeError) as exc:
        raise _refuse(path, f"holds a problem that is not valid: {exc}") from None
    for k, r in enumerate(file.runs):
        if r.run is not None and r.run != k:
            raise _refuse(path, f"run {k} is numbered {r.run}: the runs are numbered 0, 1, ... in file order")
    runs = tuple(_result(path, k, r, problem) for k, r in enumerate(file.runs))
    out = DesignFile(path=str(path), schema_version=version, problem=problem, runs=runs, evidence=file.evidence or {})
    try:
        _ = out.fe_checks  # the evidence is read once here, so that a damaged record is refused now
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise _refuse(path, f"holds FE evidence that is not valid: {type(exc).__name__}: {exc}") from None
    return out
