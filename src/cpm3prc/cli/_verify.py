"""``cpm3prc optimize --verify fe3d``: the FE-verified loop (:func:`cpm3prc.design.verified.verified`)
from the best run, or from a design file's best run (``--start FILE``, no PSO)."""

from __future__ import annotations

import argparse
import sys

from . import _common as C

__all__ = ["add_arguments", "start_runs", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("FE-verified optimisation (cpm3prc.design.verified; docs/optimisation.md)")
    g.add_argument("--verify", choices=("fe3d",),
                   help="check the best design with the 3D FE of the whole stage and re-optimise the model "
                        "corrected by it (output space mapping) until the FE confirms it; needs --model network "
                        "or geometric and the [fe] extra. The design file then holds [start, verified] under "
                        "the corrected problem and every FE check as evidence, written after each check")
    g.add_argument("--fe-level", type=C.whole(0, 4), default=None, metavar="N",
                   help="mesh level of the FE checks (default the FE's default, 1)")
    g.add_argument("--margin", type=C.real(0.0, 0.5), default=0.01, metavar="M",
                   help="margin on every FE-judged constraint, normalised (default 0.01: f1 1 %% above its bound)")
    g.add_argument("--fe-budget", type=C.whole(1, 50), default=6, metavar="N",
                   help="most FE checks (default 6); past it, exit 3 with the best FE-checked design saved")
    g.add_argument("--finer", action="store_true",
                   help="also check the verified design at the next finer mesh level (the discretisation error)")
    g.add_argument("--start", metavar="FILE",
                   help="start from the best run of this design file instead of running the PSO")


def start_runs(args, problem):
    """The runs of ``--start FILE`` (its best run first), or None without ``--start``; UsageError now,
    before any PSO, for ``--verify`` of a model without a solid or a file of another model."""
    from ..design.problem import SOLID_MODELS

    if args.verify and problem.model not in SOLID_MODELS:
        raise C.UsageError(f"--verify fe3d needs --model network or geometric (a model with a solid), not "
                           f"{problem.model!r}", "verify")
    if not getattr(args, "start", None):
        return None
    from ..design.designfile import load_design_file
    from ..errors import CPMValueError

    if not args.verify:
        raise C.UsageError("--start FILE needs --verify fe3d (without it there is nothing to do)", "start")
    if args.runs != 1 or args.polish:  # no PSO runs: what would shape them is refused, not ignored
        raise C.UsageError("--start FILE skips the PSO: --runs and --polish do not apply", "start")
    try:
        f = load_design_file(args.start)
    except CPMValueError as exc:
        raise C.UsageError(f"--start: {exc}", "start") from None
    if f.problem.model != problem.model:
        raise C.UsageError(f"--start {args.start!r} holds a design of model {f.problem.model!r}, not --model "
                           f"{problem.model!r}: give --model {f.problem.model}", "start")
    theirs, ours = f.problem.replace(fe_correction=None).model_dump(), problem.model_dump()
    differ = [k for k in ours if theirs.get(k) != ours[k]]
    if differ:  # one problem per design file: the start's, or refuse
        raise C.UsageError(f"--start {args.start!r} was designed under other problem fields ({', '.join(differ)}) "
                           "than this command's: give the same --set as its optimisation", "start")
    return [f.run(None)]


def run(args, problem, start, out, summary: dict | None = None) -> int:
    """The loop from ``start`` (an OptimizationResult); writes ``out`` after every FE check; under
    ``--json`` one document, ``summary`` (the runs') with the loop's ``"verified"``."""
    import numpy as np

    from ..design.correction import FE_JUDGED
    from ..design.verified import verified
    from ..fem.resources import require_fe

    require_fe(gmsh=True)
    C.announce(args, f"FE-verified loop from a = {start.x[0]:.3f}, t = {start.x[2]:.4f}, r = {start.x[3]:.4f}, "
                     f"w = {start.x[4]:.3f} mm: at most {args.fe_budget} 3D FE checks, margin {args.margin:g}"
                     + (f"; the design file {str(out)!r} is written after each check" if out else ""))
    state = {"written": True}

    def on_check(check, partial):
        g = "  ".join(f"{n} {check.g_fe[n]:+.4f}" for n in FE_JUDGED)
        C.announce(args, f"  FE check {check.index} (level {check.level}, {check.wall_seconds:.0f} s): "
                         f"a = {check.x[0]:.3f}, t = {check.x[2]:.4f}, r = {check.x[3]:.4f}, w = {check.x[4]:.3f} mm; "
                         f"g by the FE: {g}; {'meets' if check.meets else 'fails'} the margin")
        if out is not None:
            state["written"] = C.write_output(out, partial.save, what="FE checks")

    solve = None
    if getattr(args, "tol", None) or getattr(args, "reliability", None) is not None:  # the robust optimum, verified
        from ..design.verified import robust_solver
        from .tolerance import _parse_tolerances

        solve = robust_solver(_parse_tolerances(args.tol, "uniform"), 0.95 if args.reliability is None
                              else args.reliability, samples=args.tol_samples, seed=args.seed)
        C.announce(args, "each candidate is the robust design of the corrected model (SORA; --tol, --reliability)")
    from ..errors import ReliabilityInfeasible

    try:
        res = verified(problem, np.asarray(start.x), fe_level=args.fe_level, margin=args.margin,
                       max_checks=args.fe_budget, finer=args.finer, on_check=on_check, solve=solve)
    except ReliabilityInfeasible as exc:  # the corrected model has no robust design: exit 3, checks kept
        raise C.InvalidAnswer(f"reliability target out of reach under the FE-corrected model: {exc}"
                              + ("; the finished FE checks are saved" if out else ""), "reliability") from None
    if out is not None:
        state["written"] = C.write_output(out, res.save, what="FE checks")
    failure = None
    if res.stop_reason == "budget":
        own = [c for c in res.checks if c.role == "candidate" and c.x == res.result.x]
        worst = f"{own[-1].worst:+.4g}" if own else "?"
        failure = (f"FE verification did not converge in {res.n_checks} FE check(s) (--fe-budget {args.fe_budget}): "
                   f"the best FE-checked design (the one returned) has its worst FE constraint at {worst} "
                   f"(the margin needs <= -{args.margin:g}, and a fixed point)" + ("; it is saved" if out else ""))
    _print(args, res, summary, failure)
    if res.stop_reason == "interrupted":
        print(f"interrupted (Ctrl-C): {res.n_checks} finished FE check(s) kept" + (f" in {str(out)!r}" if out else ""),
              file=sys.stderr)
        return C.EXIT_INTERRUPTED
    if not state["written"]:
        return C.EXIT_WRITE
    if failure is not None:
        if args.json:  # the error is inside the one JSON document already printed
            print(f"cpm3prc optimize: error: {failure}", file=sys.stderr)
            return C.EXIT_INVALID
        raise C.InvalidAnswer(failure, "verify")
    return C.EXIT_OK


def _print(args, res, summary=None, failure: str | None = None) -> None:
    if args.json:
        ev = {**res.evidence(), "checks": evidence_json(res.checks)}
        error = {"error": {"type": "InvalidAnswer", "message": failure, "field": "verify"}} if failure else {}
        C.emit_json({**(summary or {}), **error, "verified": {"x_mm": list(res.result.x), "cost": res.result.cost,
                                  "feasible": res.result.feasible, "n_checks": res.n_checks, **ev}})
        return
    a, l1, t, r, w = res.result.x
    print(f"\nFE-verified design ({res.stop_reason}, {res.n_checks} FE check(s) at level {res.fe_level}, "
          f"{res.wall_seconds / 60:.1f} min): a = l1 = {a:.3f}, t = {t:.4f}, r = {r:.4f}, w = {w:.3f} mm, cost "
          f"{res.result.cost:.6f} (the model corrected by the FE at it)")
    _print_checks(res.checks, "  ")


def evidence(args) -> tuple:
    """The FE checks recorded in ``--design-file`` (:attr:`cpm3prc.design.designfile.DesignFile.fe_checks`);
    () for a preset or a file without evidence."""
    if getattr(args, "design_file", None) is None:
        return ()
    return C.design_file(args).fe_checks


def evidence_json(checks) -> list[dict]:
    """The checks for a command's JSON (without each FE result's full record)."""
    return [{k: v for k, v in c.as_dict().items() if k != "fe"} for c in checks]


def print_evidence(checks) -> None:
    """The design file's FE evidence as a table (nothing when there is none)."""
    if not checks:
        return
    print(f"\n  FE evidence in the design file ({len(checks)} check(s) of the FE-verified loop; g by the 3D FE, "
          "normalised, feasible <= 0; `cpm3prc report` shows it too):")
    _print_checks(checks, "    ")


def _print_checks(checks, indent: str) -> None:
    """One line per FE check: its role, level, design [mm], each FE-judged g and whether it meets the margin."""
    from ..design.correction import FE_JUDGED

    print(f"{indent}{'check':>5} {'role':<9} {'level':>5} {'a':>9} {'t':>7} {'r':>7} {'w':>7} "
          + " ".join(f"{n:>10}" for n in FE_JUDGED) + "  meets margin")
    for c in checks:
        print(f"{indent}{c.index:>5} {c.role:<9} {c.level:>5} {c.x[0]:9.3f} {c.x[2]:7.4f} {c.x[3]:7.4f} {c.x[4]:7.3f} "
              + " ".join(f"{c.g_fe[n]:+10.4f}" for n in FE_JUDGED) + f"  {'yes' if c.meets else 'NO'}")
