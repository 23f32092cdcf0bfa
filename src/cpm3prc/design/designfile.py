"""The design file: the runs of one design problem, saved by ``cpm3prc optimize --out``.

A versioned JSON file (:data:`SCHEMA`, :data:`VERSION`) holding the problem and every run
(an :class:`~cpm3prc.design.results.OptimizationResult` with its history and its full design):
:func:`save_design_file` writes it, :func:`load_design_file` reads it back as a
:class:`DesignFile`, :func:`read_design` gives the design of one run (what the CLI's
``--design-file FILE --run K`` reads).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import write_json_atomic
from ..errors import ParameterError
from ..params import CPMParameters
from .problem import Problem
from .results import OptimizationResult, RunList

__all__ = ["DesignFile", "save_design_file", "load_design_file", "read_design", "SCHEMA", "VERSION", "UNITS"]

#: Identifier and version of the design-file schema written by :func:`save_design_file`.
SCHEMA = "cpm3prc.design-file"
VERSION = 1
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

    Layout: ``{"schema": SCHEMA, "schema_version": VERSION, "cpm3prc_version",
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
        "schema": SCHEMA,
        "schema_version": VERSION,
        "cpm3prc_version": __version__,
        "units": UNITS,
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
    if data.get("schema", SCHEMA) != SCHEMA or not isinstance(version, int):
        raise ParameterError(f"{str(path)!r} is not a cpm3prc design file (schema {data.get('schema')!r})")
    if version > VERSION:
        raise ParameterError(
            f"design file {str(path)!r} has schema version {version}; this cpm3prc reads up to "
            f"{VERSION}: upgrade cpm3prc"
        )
    try:
        if version == 0:
            runs = tuple(OptimizationResult.from_dict(r) for r in data["runs"])
            problem = runs[0].problem
        else:
            problem = Problem.from_dict(data["problem"])
            runs = tuple(OptimizationResult.from_dict(r, problem) for r in data["runs"])
    except (KeyError, TypeError, IndexError) as exc:
        raise ParameterError(f"design file {str(path)!r} is incomplete: missing {exc}") from None
    return DesignFile(path=str(path), schema_version=version, problem=problem, runs=runs)
