"""Command-line interface: ``cpm3prc reproduce``.

Exit codes: 0 success, 2 bad command-line input (argparse's convention).
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main", "build_parser"]


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from . import reproduce

    table = reproduce.rows()
    if args.json:
        print(reproduce.to_json(table))
    else:
        print("cpm3prc reproduce: Li & Xu, J Intell Robot Syst 55:377-402 (2009), paper vs library\n")
        print(reproduce.format_table(table))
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
    rep.set_defaults(func=_cmd_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpm3prc`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
