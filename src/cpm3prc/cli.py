"""Command-line interface: ``cpm3prc reproduce`` and ``cpm3prc optimize``.

Exit codes: 0 success, 2 bad command-line input (argparse's convention).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

__all__ = ["main", "build_parser"]


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from . import reproduce

    if args.figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            args.parser.error('--figures needs matplotlib: pip install "cpm3prc[plot]"')
    print(f"running the paper's protocol ({reproduce.PROTOCOL_RUNS} PSO runs) ...", file=sys.stderr)
    table = reproduce.rows()
    if args.json:
        print(reproduce.to_json(table))
    else:
        print("cpm3prc reproduce: Li & Xu, J Intell Robot Syst 55:377-402 (2009), paper vs library\n")
        print(reproduce.format_table(table))
    if args.figures:
        from . import plot

        for path in plot.write_figures(args.figures, table=table):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def _parse_sets(parser: argparse.ArgumentParser, items: list[str]):
    """``NAME=VALUE`` pairs (display units) -> a Problem; exits 2 on a bad name or value."""
    from .errors import CPMValueError
    from .problem import Problem

    fields = Problem.settable_fields()
    valid = ", ".join(f"{n} [{u}]" if u and u != "choice" else n for n, (u, _) in fields.items())
    changes = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or name not in fields:
            parser.error(f"--set {item!r}: unknown field {name!r}; valid fields: {valid}")
        unit, factor = fields[name]
        if unit == "choice":
            changes[name] = text.strip()
            continue
        try:
            changes[name] = float(text) * factor
        except ValueError:
            parser.error(
                f"--set {item!r}: {text!r} is not a number (unit of {name}: {unit or '-'}); "
                f"valid fields: {valid}"
            )
    try:
        return Problem(**changes)
    except CPMValueError as exc:
        parser.error(f"--set: {exc}; valid fields: {valid}")


def _cmd_optimize(args: argparse.Namespace) -> int:
    from .optimize import optimize, write_json_atomic
    from .problem import VARIABLES

    problem = _parse_sets(args.parser, args.set or [])
    if args.out:  # fail now, not after the runs
        parent = Path(args.out).resolve().parent
        if not parent.is_dir() or not os.access(parent, os.W_OK):
            args.parser.error(f"--out {args.out!r}: directory {str(parent)!r} does not exist or is not writable")
    results = []
    for i in range(args.runs):
        seed = args.seed + i
        res = optimize(problem, seed=seed, polish=args.polish, progress=None if not args.json else False,
                       backend=args.backend)
        results.append(res)
        if res.stop_reason == "interrupted":
            print("interrupted: returning the best design so far", file=sys.stderr)
            break
    summary = {
        "runs": [
            {
                "seed": r.seed,
                **{n: x for n, x in zip(VARIABLES, r.x)},
                "cost": r.cost,
                "stop_reason": r.stop_reason,
                "active": list(r.active),
                "feasible": r.feasible,
                "max_violation": r.max_violation,
                "n_iter": r.n_iter,
                "method": r.method,
            }
            for r in results
        ]
    }
    if args.out:
        write_json_atomic(args.out, {"runs": [r.as_dict() for r in results]})
    if args.json:
        print(json.dumps(summary, indent=2, allow_nan=False))
    else:
        head = f"{'seed':>5} {'a':>9} {'l1':>9} {'t':>7} {'r':>7} {'w':>7} {'cost':>10}  {'feasible':<8} {'stop':<11} active"
        print("cpm3prc optimize: Section 7 problem, lengths in mm\n" + head)
        for r in results:
            a, l1, t, rr, w = r.x
            print(f"{r.seed:>5} {a:9.3f} {l1:9.3f} {t:7.4f} {rr:7.4f} {w:7.3f} {r.cost:10.6f}  "
                  f"{str(r.feasible):<8} {r.stop_reason:<11} {', '.join(r.active)}")
            if not r.feasible:
                print(f"      infeasible: smallest violation found {r.max_violation:.4g}")
        print("\nTable 2 (paper): a = l1 = 120.00, t = 1.19, r = 2.97, w = 10.00; Fig. 15 cost 0.061652")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="cpm3prc",
        description="Analytical models of the 3-PRC compliant parallel micromanipulator "
        "(Li & Xu 2009).",
    )
    parser.add_argument("--version", action="version", version=f"cpm3prc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    rep = sub.add_parser(
        "reproduce", help="print the paper's numbers side by side with the library's"
    )
    rep.add_argument("--json", action="store_true", help="print the table as JSON")
    rep.add_argument("--figures", metavar="DIR",
                     help="also write the figures of cpm3prc.plot into DIR as PNG (needs matplotlib)")
    rep.set_defaults(func=_cmd_reproduce, parser=rep)

    opt = sub.add_parser("optimize", help="run the paper's PSO on the Section 7 design problem")
    opt.add_argument("--seed", type=_nonnegative_int, default=0, help="seed of the first run (default 0)")
    opt.add_argument("--runs", type=_positive_int, default=1, help="independent runs, seeds S, S+1, ...")
    opt.add_argument("--set", action="append", metavar="NAME=VALUE",
                     help="change a problem field, in mm / Hz / N/um (e.g. f_ctrl=25, w_min=12)")
    opt.add_argument("--polish", action="store_true", help="refine each PSO result with SLSQP")
    opt.add_argument("--backend", choices=("numpy", "numba"), default="numpy",
                     help="evaluate the particles with numpy (default) or compiled by numba (cpm3prc[fast])")
    opt.add_argument("--json", action="store_true", help="print the runs as JSON")
    opt.add_argument("--out", metavar="FILE", help="write the full results (with histories) as JSON, atomically")
    opt.set_defaults(func=_cmd_optimize, parser=opt)

    from . import cli_hinge, cli_tolerance

    cli_hinge.register(sub)
    cli_tolerance.register(sub)
    return parser


def _int_at_least(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} must be >= {minimum}")
        return value

    return parse


_nonnegative_int = _int_at_least(0)
_positive_int = _int_at_least(1)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpm3prc`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
