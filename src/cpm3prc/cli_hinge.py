"""Former home of ``cpm3prc hinge``; kept so that ``cli_hinge.register(subparsers)`` works.

The subcommand lives in :mod:`cpm3prc.cli.hinge`.
"""

from .cli.hinge import OUTPUT_KEYS, configure_parser, run

register = configure_parser

__all__ = ["register", "run", "OUTPUT_KEYS"]
