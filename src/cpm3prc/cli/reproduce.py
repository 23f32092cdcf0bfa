"""``cpm3prc reproduce``: the paper's numbers side by side with the library's."""

from __future__ import annotations

import argparse
import sys

from . import _common as C

__all__ = ["configure_parser", "run"]


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(subparsers, "reproduce", run, progress=True,
                      help="print the paper's numbers side by side with the library's",
                      json_help="print the table as JSON (errors too)")
    p.add_argument("--figures", metavar="DIR",
                   help="also write the figures of cpm3prc.plot into DIR as PNG (needs matplotlib; "
                   "DIR is created if missing and checked before the work starts)")
    return p


def run(args: argparse.Namespace) -> int:
    from .. import reproduce

    if args.figures is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise C.UsageError('--figures needs matplotlib: pip install "cpm3prc[plot]"', "figures") from None
        C.check_output_path(args.figures, "--figures", directory=True)
    from .optimize import _estimate
    from ..problem import Problem

    _, per_run = _estimate(Problem(), "numpy")
    C.announce(args, f"running the paper's protocol ({reproduce.PROTOCOL_RUNS} PSO runs, at most "
                     f"~{C.human_seconds(per_run * reproduce.PROTOCOL_RUNS)}) and {len(reproduce.BUILDERS)} "
                     "groups of rows ...")
    table = []
    try:
        if C.progress_enabled(args):  # group by group, to move the bar (the same rows as rows())
            with C.progress(args, len(reproduce.BUILDERS), "reproduce", unit="group") as bar:
                for build in reproduce.BUILDERS:
                    table.extend(reproduce.rows((build,)))
                    bar.update(1)
        else:
            table = reproduce.rows()
    except KeyboardInterrupt:
        if table:
            _print(args, reproduce, table)
        print(f"interrupted (Ctrl-C): {len(table)} rows computed" + (", printed above" if table else ""),
              file=sys.stderr)
        return C.EXIT_INTERRUPTED
    _print(args, reproduce, table)
    if args.figures is not None:
        from .. import plot

        for path in plot.write_figures(args.figures, table=table):
            print(f"wrote {path}", file=sys.stderr)
    return C.EXIT_OK


def _print(args, reproduce, table) -> None:
    if args.json:
        print(reproduce.to_json(table))
    else:
        print("cpm3prc reproduce: Li & Xu, J Intell Robot Syst 55:377-402 (2009), paper vs library\n")
        print(reproduce.format_table(table))
