"""``cpm3prc report``: a self-contained HTML design report, designs side by side.

Each ``--design`` (a preset) and each ``--design-file FILE`` (written by
``cpm3prc optimize --out``; ``--run K`` after it picks its run, default the best feasible
one) adds a column.  ``--set material=NAME`` / ``--set actuator=NAME`` make every design
of catalogue material / actuator NAME (:mod:`cpm3prc.materials`, :mod:`cpm3prc.actuators`).

Examples::

    cpm3prc report --design table2 --html report.html
    cpm3prc report --design table1 --design table2 --design-file runs.json --run 3 --html r.html
    cpm3prc report --design table2 --set material=ti6al4v --html ti.html
"""

from __future__ import annotations

import argparse

from . import _common as C

__all__ = ["configure_parser", "run"]

class _DesignFile(argparse.Action):
    """``--design-file FILE``: appends [FILE, None] to ``args.sources`` (in order)."""

    def __call__(self, parser, namespace, values, option_string=None):
        sources = list(getattr(namespace, "sources", None) or [])
        sources.append(["file", values, None])
        namespace.sources = sources


class _Preset(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        sources = list(getattr(namespace, "sources", None) or [])
        sources.append(["preset", values, None])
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


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(
        subparsers, "report", run,
        help="write a self-contained HTML design report (designs side by side)",
        description="Design report: parameters, performance (frequency, actuation stiffness, workspace, "
        "resolution, stress, buckling and elastic margins, parasitic motion), each Section 7 "
        "constraint's margin and the figures, one column per design, in one HTML file that needs "
        "no network to view.",
        json_help="also print the numbers of the report as JSON (SI units)",
    )
    p.add_argument("--design", action=_Preset, choices=("table1", "table2"), metavar="table1|table2",
                   help="add a preset design of the paper (repeatable)")
    p.add_argument("--design-file", action=_DesignFile, metavar="FILE",
                   help="add a design from a file of `cpm3prc optimize --out` (repeatable)")
    p.add_argument("--run", action=_Run, type=C.whole(0), metavar="K",
                   help="the run of the --design-file just before it (0-based; default: the best feasible)")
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


def _designs(args) -> tuple[dict, dict]:
    from pathlib import Path

    from ..presets import TABLE1, TABLE2

    sources = args.sources or [["preset", "table2", None]]
    designs = {}
    problems = {}
    for kind, value, run_k in sources:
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
    return designs, problems


def run(args: argparse.Namespace) -> int:
    """0 ok; 1 the page could not be written where asked (saved elsewhere); 2 bad input."""
    from .._io import write_atomic
    from ..report import constraint_margins, html_page, performance

    out = C.check_output_path(args.html, "--html")
    suffix, apply = _catalogue_changes(args.set)
    found, found_problems = _designs(args)
    designs = {label + suffix: apply(d) for label, d in found.items()}
    # a design file's problem holds its model and targets; with --set the material changes, so its
    # base follows the changed design
    problems = {label + suffix: (p if not suffix else p.replace(base=designs[label + suffix]))
                for label, p in found_problems.items()}
    page = html_page(designs, figures=not args.no_figures, problem=problems).encode("utf-8")
    assert out is not None  # --html is required

    def write(path) -> None:
        def dump(fh) -> None:
            fh.write(page)
        write_atomic(path, dump)

    written = C.write_output(out, write, what="report")
    if args.json:
        C.emit_json({"html": str(out), "written": written,
                     "designs": {n: {"parameters": d.model_dump(),
                                     "model": problems[n].model if n in problems else "paper",
                                     "performance": performance(d, problems.get(n)),
                                     "constraint_margins": constraint_margins(d, problems.get(n))}
                                 for n, d in designs.items()}})
    else:
        print(f"cpm3prc report: {len(designs)} design(s) ({', '.join(designs)}) -> {out}")
    return C.EXIT_OK if written else C.EXIT_WRITE
