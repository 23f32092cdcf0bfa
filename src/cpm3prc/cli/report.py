"""``cpm3prc report``: a self-contained HTML design report, designs and models side by side.

Each ``--design`` (a preset) and each ``--design-file FILE`` (written by
``cpm3prc optimize --out``; ``--run K`` after it picks its run, default the best feasible
one) adds a design; each design gets one column per model (paper PRB, geometric,
compliance network, and 3D FE when ``--fe FE.json`` -- a file of ``cpm3prc fe --out`` --
follows it), each labelled with its model.  A design file's design is judged by the
file's own problem (its model is marked "designed with").  ``--set material=NAME`` /
``--set actuator=NAME`` make every design of catalogue material / actuator NAME
(:mod:`cpm3prc.materials`, :mod:`cpm3prc.actuators`).

Examples::

    cpm3prc report --design table2 --html report.html
    cpm3prc report --design table1 --design table2 --design-file runs.json --run 3 --html r.html
    cpm3prc report --design table2 --fe fe_table2.json --html r.html
    cpm3prc report --design table2 --set material=ti6al4v --html ti.html
"""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from . import _common as C

__all__ = ["configure_parser", "run"]

class _DesignFile(argparse.Action):
    """``--design-file FILE``: appends [FILE, None] to ``args.sources`` (in order)."""

    def __call__(self, parser, namespace, values, option_string=None):
        sources = list(getattr(namespace, "sources", None) or [])
        sources.append(["file", values, None, None])
        namespace.sources = sources


class _Preset(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        sources = list(getattr(namespace, "sources", None) or [])
        sources.append(["preset", values, None, None])
        namespace.sources = sources


class _Run(argparse.Action):
    """``--run K``: the run of the ``--design-file`` just before it."""

    def __call__(self, parser, namespace, values, option_string=None):
        sources = getattr(namespace, "sources", None) or []
        if not sources or sources[-1][0] != "file":
            parser.error(f"--run {values}: give it right after the --design-file it selects from")
        if sources[-1][2] is not None:
            parser.error(f"--run is given twice for --design-file {sources[-1][1]!r}")
        sources[-1][2] = values


class _FE(argparse.Action):
    """``--fe FILE``: a saved 3D FE result of the design just before it."""

    def __call__(self, parser, namespace, values, option_string=None):
        sources = getattr(namespace, "sources", None) or []
        if not sources:
            parser.error(f"--fe {values}: give it right after the --design or --design-file it belongs to")
        if sources[-1][3] is not None:
            parser.error(f"--fe is given twice for {sources[-1][1]!r}")
        sources[-1][3] = values


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(
        subparsers, "report", run,
        help="write a self-contained HTML design report (designs side by side)",
        description="Design report: parameters, performance (frequency, actuation stiffness, workspace, "
        "resolution, stress, buckling and elastic margins, parasitic motion), each Section 7 "
        "constraint's margin, a tolerance study, the warnings, the drawing and the figures, one column "
        "per design and model (paper PRB, geometric, compliance network, 3D FE where saved), in one HTML "
        "file that needs no network to view.",
        json_help="also print the numbers of the report as JSON (SI units)",
    )
    p.add_argument("--design", action=_Preset, choices=("table1", "table2"), metavar="table1|table2",
                   help="add a preset design of the paper (repeatable)")
    p.add_argument("--design-file", action=_DesignFile, metavar="FILE",
                   help="add a design from a file of `cpm3prc optimize --out` (repeatable)")
    p.add_argument("--run", action=_Run, type=C.whole(0), metavar="K",
                   help="the run of the --design-file just before it (0-based; default: the best feasible)")
    p.add_argument("--fe", action=_FE, metavar="FE.json",
                   help="a 3D FE result of the design just before it (a file of `cpm3prc fe --out`): adds its "
                   "3D FE column")
    p.add_argument("--tolerance-samples", type=C.whole(0, 10_000_000), default=10_000, metavar="N",
                   help="samples of the tolerance study (t +- 0.01 mm, the paper's wire-EDM case) under each "
                   "model of the problem (default 10000; 0: none)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="material=NAME or actuator=NAME from the catalogues, for every design")
    p.add_argument("--html", metavar="FILE", required=True,
                   help="the HTML file to write (atomically; checked before the work starts)")
    p.add_argument("--no-figures", action="store_true", help="leave the figures out (no matplotlib needed)")
    p.set_defaults(sources=None)
    return p


def _catalogue_changes(items):
    """``--set material=NAME`` / ``actuator=NAME`` -> (label suffix, function on a design)."""
    from . import _catalogues

    rest, suffix, apply = _catalogues.split(items)
    C.parse_assignments(rest, "--set", _catalogues.FIELDS)  # anything else: unknown field
    return suffix, apply


def _load_fe(path: str):
    from pathlib import Path

    if not Path(path).is_file():
        raise C.UsageError(f"--fe {path!r}: no such file", "fe")
    try:
        from ..fem.stage3d import Stage3DResult
    except ImportError as exc:
        raise C.UsageError(f'--fe needs the [fe] extra: pip install "cpm3prc[fe]" ({exc})', "fe") from None
    try:
        return Stage3DResult.load(path)  # checked: finite positive results, shapes, the design's stroke
    except ParameterError as exc:
        raise C.UsageError(f"--fe {path!r}: not a result of `cpm3prc fe --out` ({exc})", "fe") from None


def _designs(args) -> tuple[dict, dict, dict, dict]:
    from pathlib import Path

    from ..presets import TABLE1, TABLE2

    sources = args.sources or [["preset", "table2", None, None]]
    designs = {}
    problems = {}
    fes = {}
    evidence = {}
    for kind, value, run_k, fe_path in sources:
        if kind == "preset":
            label, design = ("Table 1", TABLE1) if value == "table1" else ("Table 2", TABLE2)
        else:
            if not Path(value).is_file():
                raise C.UsageError(f"--design-file {value!r}: no such file", "design_file")
            from ..design.designfile import load_design_file

            file = load_design_file(value)
            design = file.design(run=run_k)
            label = f"{Path(value).name}, run {run_k}" if run_k is not None else f"{Path(value).name}, best run"
        while label in designs:  # the same design twice keeps two columns
            label += "'"
        designs[label] = design
        if kind != "preset" and file.problem is not None:  # judged by the file's own problem (its model)
            problems[label] = file.problem
        if kind != "preset" and file.fe_checks:  # the FE-verified loop's evidence
            import numpy as np

            from ..design.problem import VARIABLES
            from ..fem.stage3d import Stage3DResult
            from ..units import MM
            from ._verify import evidence_json

            evidence[label] = evidence_json(file.fe_checks)
            same = [c for c in file.fe_checks if np.allclose(c.x, [getattr(design, n) / MM for n in VARIABLES],
                                                             rtol=1e-12, atol=0.0) and c.fe and c.source == "fe3d"]
            if fe_path is None and same:  # its own FE check is the report's 3D FE column
                fes[label] = Stage3DResult.from_dict(min(same, key=lambda c: c.level).fe)
        if fe_path is not None:
            fes[label] = _load_fe(fe_path)
    return designs, problems, fes, evidence


def run(args: argparse.Namespace) -> int:
    """0 ok; 1 the page could not be written where asked (saved elsewhere); 2 bad input."""
    from .._io import write_atomic
    from ..report import assess, html_page

    out = C.check_output_path(args.html, "--html")
    suffix, apply = _catalogue_changes(args.set)
    found, found_problems, found_fe, found_evidence = _designs(args)
    designs = {label + suffix: apply(d) for label, d in found.items()}
    # a design file's problem holds its model and targets; with --set the material changes, so its
    # base follows the changed design
    problems = {label + suffix: (p if not suffix else p.replace(base=designs[label + suffix]))
                for label, p in found_problems.items()}
    fes = {label + suffix: r for label, r in found_fe.items()}
    from ..design.verdict import judge

    verdicts = {n: judge(d, problems.get(n), label=n) for n, d in designs.items()}  # the one verdict
    for n, verdict in verdicts.items():
        if not verdict.buildable or (n in problems and not verdict.feasible):
            print(f"cpm3prc report: warning: {C.text(str(verdict))}", file=sys.stderr)
    try:
        assessed = {n: assess(d, problems.get(n), fe=fes.get(n), tolerance_samples=args.tolerance_samples)
                    for n, d in designs.items()}
    except ParameterError as exc:  # e.g. an FE result of another design
        raise C.UsageError(str(exc), "fe") from None
    for n, verdict in verdicts.items():
        assessed[n]["verdict"] = verdict.as_dict()
    for label, checks in found_evidence.items():
        assessed[label + suffix]["fe_evidence"] = checks
    page = html_page(designs, figures=not args.no_figures, assessed=assessed).encode("utf-8")
    assert out is not None  # --html is required

    def write(path) -> None:
        def dump(fh) -> None:
            fh.write(page)
        write_atomic(path, dump)

    written = C.write_output(out, write, what="report")
    if args.json:
        C.emit_json({"html": str(out), "written": written,
                     "designs": {n: {"parameters": d.model_dump(), **assessed[n]} for n, d in designs.items()}})
    else:
        print(f"cpm3prc report: {len(designs)} design(s) ({C.text(', '.join(designs))}) -> {C.text(out)}")
    return C.EXIT_OK if written else C.EXIT_WRITE
