"""Former home of ``cpm3prc tolerance``; kept so that ``cli_tolerance.register(subparsers)`` works.

The subcommand lives in :mod:`cpm3prc.cli.tolerance`.
"""

from .cli.tolerance import configure_parser, run

register = configure_parser

__all__ = ["register", "run"]
