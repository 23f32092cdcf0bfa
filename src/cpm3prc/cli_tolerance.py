"""``cpm3prc tolerance``: Monte-Carlo tolerance study from the command line.

Wired into :mod:`cpm3prc.cli` by ``register(subparsers)``.  Tolerances are typed
in display units (mm for lengths, GPa for E, MPa for sigma_y, ...; see
``CPMParameters.display_unit``).  Exit codes: 0 success, 2 bad input.

Examples::

    cpm3prc tolerance --tol t=0.01 --samples 1000000 --seed 0
    cpm3prc tolerance --tol t=0.01:3sigma --tol r=0.005:sigma --json
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["register"]

_KINDS = ("uniform", "3sigma", "sigma")


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``tolerance`` command to an ``argparse`` subparsers object; return its parser."""
    p = subparsers.add_parser(
        "tolerance",
        help="Monte-Carlo tolerance study of a design (default: Table 2, t +- 0.01 mm)",
        description="Monte-Carlo tolerance study: spread of stiffness, frequency, parasitic motion and "
        "stress margin, probability of violating each Section 7 constraint, local sensitivities.",
    )
    p.add_argument("--tol", action="append", metavar="FIELD=VALUE[:KIND]",
                   help="tolerance of a field in display units (mm for lengths). KIND: 'uniform' "
                   "(+-VALUE flat, the default unless --pm says otherwise), '3sigma' (+-VALUE is 3 sigma "
                   "of a normal), 'sigma' (VALUE is the normal's sigma). Repeatable. Default: t=0.01")
    p.add_argument("--pm", choices=("uniform", "3sigma"), default="uniform",
                   help="how a bare FIELD=VALUE is read (default: uniform)")
    p.add_argument("--design", choices=("table2", "table1"), default="table2", help="nominal design")
    p.add_argument("--samples", default="100000", help="number of samples, an integer >= 1 (default 100000)")
    p.add_argument("--seed", default="0", help="seed, an integer (default 0)")
    p.add_argument("--chunk-size", default="65536", help="samples per block (memory bound; default 65536)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_run, parser=p)
    return p


def _int(parser, name, text, minimum):
    try:
        value = int(text)
    except ValueError:
        parser.error(f"--{name} {text!r} is not a whole number (allowed: an integer >= {minimum})")
    if value < minimum:
        parser.error(f"--{name} {value} is invalid: allowed range is >= {minimum}")
    return value


def _parse_tolerances(parser, items, pm):
    from . import tolerance as T
    from .errors import CPMValueError
    from .params import CPMParameters

    fields = CPMParameters.model_fields
    valid = ", ".join(f"{n} [{CPMParameters.display_unit(n)[0] or '-'}]" for n in fields)
    out = {}
    for item in items or ["t=0.01"]:
        name, sep, rest = item.partition("=")
        name = name.strip()
        if not sep or name not in fields:
            parser.error(f"--tol {item!r}: unknown field {name!r}; valid fields: {valid}")
        text, _, kind = rest.partition(":")
        kind = kind.strip() or pm
        if kind not in _KINDS:
            parser.error(f"--tol {item!r}: kind {kind!r} is not one of {', '.join(_KINDS)}")
        unit, factor = CPMParameters.display_unit(name)
        try:
            value = float(text)
        except ValueError:
            parser.error(f"--tol {item!r}: {text!r} is not a number (unit of {name}: {unit or '-'})")
        if not value >= 0 or value == float("inf"):
            parser.error(f"--tol {item!r}: the spread {value:g} {unit} must be finite and >= 0")
        try:
            si = value * factor
            out[name] = T.Normal(si) if kind == "sigma" else T.plus_minus(si, kind)
        except CPMValueError as exc:
            parser.error(f"--tol {item!r}: {exc}")
    return out


def _run(args: argparse.Namespace) -> int:
    from . import tolerance as T
    from .errors import CPMValueError
    from .presets import TABLE1, TABLE2

    parser = args.parser
    tolerances = _parse_tolerances(parser, args.tol, args.pm)
    samples = _int(parser, "samples", args.samples, 1)
    seed = _int(parser, "seed", args.seed, 0)
    chunk = _int(parser, "chunk-size", args.chunk_size, 1)
    design = TABLE1 if args.design == "table1" else TABLE2
    try:
        res = T.study(design, tolerances, samples=samples, seed=seed, chunk_size=chunk)
    except CPMValueError as exc:
        parser.error(str(exc))
    if args.json:
        print(res.to_json())
    else:
        print(f"cpm3prc tolerance: {args.design.upper()} under manufacturing tolerances (display units; --json gives SI)\n")
        print(res.format_table())
    return 0


if __name__ == "__main__":  # pragma: no cover
    parser = argparse.ArgumentParser(prog="cpm3prc")
    register(parser.add_subparsers(dest="command", required=True))
    ns = parser.parse_args()
    sys.exit(ns.func(ns))
