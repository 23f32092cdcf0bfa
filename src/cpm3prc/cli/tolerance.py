"""``cpm3prc tolerance``: Monte-Carlo tolerance study from the command line.

Tolerances are typed in display units (mm for lengths, GPa for E, MPa for sigma_y,
...; see ``CPMParameters.display_unit``).

Examples::

    cpm3prc tolerance --tol t=0.01 --samples 1000000 --seed 0
    cpm3prc tolerance --tol t=0.01:3sigma --tol r=0.005:sigma --json
"""

from __future__ import annotations

import argparse

from . import _common as C

__all__ = ["configure_parser", "run"]

_KINDS = ("uniform", "3sigma", "sigma")


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(
        subparsers, "tolerance", run, progress=True,
        help="Monte-Carlo tolerance study of a design (default: Table 2, t +- 0.01 mm)",
        description="Monte-Carlo tolerance study: spread of stiffness, frequency, parasitic motion and "
        "stress margin, probability of violating each Section 7 constraint, local sensitivities.",
    )
    p.add_argument("--tol", action="append", metavar="FIELD=VALUE[:KIND]",
                   help="tolerance of a field in display units (mm for lengths). KIND: 'uniform' "
                   "(+-VALUE flat, the default unless --pm says otherwise), '3sigma' (+-VALUE is 3 sigma "
                   "of a normal), 'sigma' (VALUE is the normal's sigma). Repeatable, each FIELD once. "
                   "Default: t=0.01")
    p.add_argument("--pm", choices=("uniform", "3sigma"), default="uniform",
                   help="how a bare FIELD=VALUE is read (default: uniform)")
    C.add_design_arguments(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="material=NAME or actuator=NAME: the nominal design made of a catalogue material "
                   "or driven by a catalogue actuator (cpm3prc.materials, cpm3prc.actuators)")
    p.add_argument("--samples", type=C.whole(1), default=100_000,
                   help="number of samples, a whole number >= 1 (default 100000; 1e6 is accepted)")
    C.add_seed_argument(p)
    p.add_argument("--chunk-size", type=C.whole(1, 10_000_000), default=65536,
                   help="samples per block (memory bound; default 65536)")
    p.add_argument("--max-seconds", type=C.real(0), default=3600.0, metavar="S",
                   help="refuse a study whose estimated time exceeds S seconds (default 3600)")
    return p


def _parse_tolerances(items, pm):
    from ..design import tolerance as T
    from ..errors import CPMValueError
    from ..params import CPMParameters

    fields = CPMParameters.model_fields
    valid = ", ".join(f"{n} [{CPMParameters.display_unit(n)[0] or '-'}]" for n in fields)
    out = {}
    for item, name, rest in C.parse_assignments(items or ["t=0.01"], "--tol", fields, valid):
        text, _, kind = rest.partition(":")
        kind = kind.strip() or pm
        if kind not in _KINDS:
            raise C.UsageError(f"--tol {item!r}: kind {kind!r} is not one of {', '.join(_KINDS)}", "tol")
        unit, factor = CPMParameters.display_unit(name)
        try:
            value = float(text)
        except ValueError:
            raise C.UsageError(f"--tol {item!r}: {text!r} is not a number (unit of {name}: {unit or '-'})",
                               "tol") from None
        if not value >= 0 or value == float("inf"):
            raise C.UsageError(f"--tol {item!r}: the spread {value:g} {unit} must be finite and >= 0", "tol")
        try:
            si = value * factor
            out[name] = T.Normal(si) if kind == "sigma" else T.plus_minus(si, kind)
        except CPMValueError as exc:
            raise C.UsageError(f"--tol {item!r}: {exc}", "tol") from None
    return out


def run(args: argparse.Namespace) -> int:
    """0 ok; 2 bad input or a study too large; 3 no sample valid; 130 interrupted."""
    from ..design import tolerance as T

    tolerances = _parse_tolerances(args.tol, args.pm)
    design, label = C.load_design(args)
    problem = C.load_problem(args)  # a design file's own model and targets; None: the paper's problem
    from . import _catalogues

    rest, suffix, apply = _catalogues.split(args.set)
    if rest:
        raise C.UsageError(f"--set {rest[0]!r}: tolerance takes --set material=NAME or actuator=NAME only "
                           "(tolerances go in --tol)", "set")
    design, label = apply(design), label + suffix
    plan = T.estimate(design, tolerances, samples=args.samples, chunk_size=args.chunk_size, problem=problem)
    if plan.seconds > args.max_seconds:
        raise C.UsageError(
            f"--samples {args.samples}: the study would take about {C.human_seconds(plan.seconds)} "
            f"({plan.seconds:.3g} s, measured at {plan.rate:.3g} samples/s), more than --max-seconds "
            f"{args.max_seconds:g}; give fewer samples or a larger --max-seconds", "samples")
    from ..fem.resources import available_memory

    avail = available_memory()
    if avail is not None and plan.memory_bytes > 0.8 * avail:
        raise C.UsageError(
            f"--chunk-size {args.chunk_size}: a block needs about {plan.memory_bytes / 2**30:.3g} GiB, "
            f"{avail / 2**30:.3g} GiB available (allowed: <= 80 % of it); give a smaller --chunk-size", "chunk_size")
    if plan.seconds > 5 or args.samples > 1_000_000:
        C.announce(args, f"{args.samples} samples in {plan.n_blocks} block(s) of <= {args.chunk_size}; "
                         f"about {C.human_seconds(plan.seconds)}, {plan.memory_bytes / 2**20:.0f} MiB")
    with C.progress(args, 2 * args.samples, "tolerance", unit="sample") as bar:
        res = T.study(design, tolerances, samples=args.samples, seed=args.seed, chunk_size=args.chunk_size,
                      problem=problem, progress=bar.update)
    if args.json:
        import json

        data = json.loads(res.to_json())  # non-finite numbers are null there
        data["model"] = res.problem.model  # the model the constraints were judged by
        data["problem_from"] = "design file" if problem is not None else "paper (preset design)"
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        part = "" if not res.interrupted else f" (INTERRUPTED: {res.n_samples} samples done)"
        origin = "the design file's problem" if problem is not None else "the paper's problem (a preset design)"
        print(f"cpm3prc tolerance: {label} under manufacturing tolerances (display units; --json gives SI){part}")
        c = res.problem.fe_correction
        model = repr(res.problem.model) + (f" corrected by the 3D FE (level {c.level}), its FE-judged constraints "
                                           f"held to the margin {c.margin:g} (g + margin <= 0)" if c is not None else "")
        print(f"judged by model {model}, {origin}\n")
        print(res.format_table())
    if res.interrupted:
        import sys

        print(f"interrupted (Ctrl-C): the statistics above are of the first {res.n_samples} of "
              f"{args.samples} samples", file=sys.stderr)
        return C.EXIT_INTERRUPTED
    if res.n_valid == 0:
        import sys

        print(f"no sample is inside the model's domain: invalid {res.invalid_reasons} (exit 3)", file=sys.stderr)
        return C.EXIT_INVALID
    return C.EXIT_OK
