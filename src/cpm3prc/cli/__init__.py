"""Command-line interface of cpm3prc: ``cpm3prc COMMAND ...``.

Every subcommand is a module of this package (``cpm3prc/cli/NAME.py``, found at start)
with ``configure_parser(subparsers)`` and ``run(args) -> int``; the rules they share
(numbers, seeds, designs, output paths, --json errors, repeated options, progress,
exit codes) live in :mod:`cpm3prc.cli._common` and are listed in ``docs/errors.md``,
which explains each exit code (``cpm3prc --help`` names them).
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

from ._common import _JSON_MODE, EXIT_INTERRUPTED, CLIParser, exit_codes_text, report_error

__all__ = ["main", "build_parser", "commands"]

#: Display order of the subcommands that exist today; any other module of the
#: package whose name does not start with "_" is added after them, alphabetically.
_ORDER = ("reproduce", "optimize", "hinge", "tolerance")


def commands() -> list[str]:
    """Names of the subcommands: the public modules of this package."""
    found = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return [n for n in _ORDER if n in found] + [n for n in found if n not in _ORDER]


def build_parser() -> CLIParser:
    """The ``cpm3prc`` parser with every subcommand of :func:`commands`."""
    from .. import __version__

    parser = CLIParser(
        prog="cpm3prc",
        description="Analytical models of the 3-PRC compliant parallel micromanipulator (Li & Xu 2009). "
        f"Exit codes: {exit_codes_text()}.",
    )
    parser.add_argument("--version", action="version", version=f"cpm3prc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=CLIParser)
    for name in commands():
        module = importlib.import_module(f".{name}", __name__)
        module.configure_parser(sub)
    return parser


def _json_requested(argv: list[str]) -> bool:
    head = argv[: argv.index("--")] if "--" in argv else argv
    return "--json" in head


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpm3prc`` console script (and ``python -m cpm3prc``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    token = _JSON_MODE.set(_json_requested(argv))
    try:
        args = build_parser().parse_args(argv)
        args.__dict__.pop("_given_once", None)
        return args.func(args)
    except KeyboardInterrupt:  # before a subcommand took over (parsing, imports)
        report_error("cpm3prc", "Interrupted", "interrupted (Ctrl-C)", None, json_mode=_JSON_MODE.get())
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    finally:
        _JSON_MODE.reset(token)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
