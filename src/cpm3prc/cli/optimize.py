"""``cpm3prc optimize``: the paper's PSO on the Section 7 design problem."""

from __future__ import annotations

import argparse
import sys
import time

from . import _common as C
from . import _verify

__all__ = ["configure_parser", "run", "estimate_runtime"]


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(subparsers, "optimize", run, progress=True,
                      help="run the paper's PSO on the Section 7 design problem",
                      json_help="print the runs as JSON (errors too)")
    C.add_seed_argument(p, help="seed of the first run, a whole number 0 .. 2**32-1 (default 0)")
    p.add_argument("--runs", type=C.whole(1, 10_000), default=1, help="independent runs, seeds S, S+1, ... (1 .. 10000)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="change a problem field, in mm / Hz / N/um (e.g. f_ctrl=25, w_min=12), or the "
                   "material=NAME / actuator=NAME of the design (cpm3prc.materials, cpm3prc.actuators); "
                   "each NAME once")
    p.add_argument("--model", choices=("paper", "geometric", "network"), default="paper",
                   help="paper: the paper's reading (Table 2 is its optimum; default); geometric: l2 = l1/A_p, "
                        "exact hinges, masses of the parametric geometry, no identified constant; network: "
                        "stiffness, first frequency and workspace from the batched compliance network of the solid")
    p.add_argument("--polish", action="store_true", help="refine each PSO result with SLSQP")
    p.add_argument("--backend", choices=("numpy", "numba"), default="numpy",
                   help="evaluate the particles with numpy (default) or compiled by numba (cpm3prc[fast])")
    C.add_output_argument(p, help="write a design file (JSON, schema 'cpm3prc.design-file' v2: the problem, "
                                  "every run with its history and full design; read by --design-file FILE --run K)")
    _add_robust_arguments(p)
    _verify.add_arguments(p)
    return p


# --- robust design (--tol, --reliability): cpm3prc.design.robust from the best run -------------------


def _add_robust_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("robust design under tolerances (cpm3prc.design.robust; docs/robust.md)")
    g.add_argument("--tol", action="append", metavar="FIELD=VALUE[:KIND]",
                   help="tolerance of a design variable (a, l1, t, r, w) in mm, the syntax of `cpm3prc tolerance "
                        "--tol` (KIND uniform, 3sigma or sigma; bare: uniform). Repeatable. With --tol or "
                        "--reliability, the best run is made robust and saved as an extra run (method 'robust'); "
                        "default t=0.01")
    g.add_argument("--reliability", type=C.real(0.0, 1.0), metavar="R",
                   help="target probability that every constraint holds together, 0 < R < 1 (default 0.95 "
                        "with --tol)")
    g.add_argument("--tol-samples", type=C.whole(1, 100_000_000), default=100_000, metavar="N",
                   help="samples of the Monte Carlo check of the robust design (default 100000)")


def _robust_tolerances(args):
    """The --tol tolerances (SI), checked before any work (exit 2 for a bad one), or None without
    --tol / --reliability."""
    if not args.tol and args.reliability is None:
        return None
    from ..design.robust import check_tolerances
    from .tolerance import _parse_tolerances

    return check_tolerances(_parse_tolerances(args.tol, "uniform"))


def _robust(args, problem, results, tolerances):
    """With --tol / --reliability: the robust design from the best run -> (RobustResult | None, the
    reason the target is out of reach | None, interrupted)."""
    if tolerances is None:
        return None, None, False
    from ..design.results import RunList
    from ..design.robust import robust
    from ..errors import ReliabilityInfeasible

    reliability = 0.95 if args.reliability is None else args.reliability
    best = RunList(results).best()
    if not best.feasible:
        return None, "no feasible run to make robust (the deterministic problem has no feasible design found)", False
    C.announce(args, f"robust design from the best run (seed {best.seed}): R = {reliability:g}, "
                     f"Monte Carlo check of {args.tol_samples} samples")
    try:
        return robust(problem, tolerances, reliability, x0=best, samples=args.tol_samples, seed=args.seed), None, False
    except ReliabilityInfeasible as exc:
        return None, f"reliability target out of reach: {exc}", False
    except KeyboardInterrupt:
        return None, None, True


def _print_robust(rob) -> None:
    from ..design.problem import VARIABLES

    print(f"\nrobust design (method 'robust', SORA + PMA, Bonferroni allotment; docs/robust.md), "
          f"R = {rob.reliability:g} under {', '.join(rob.tolerances)}:")
    for label, r in (("deterministic", rob.deterministic), ("robust", rob.result)):
        print(f"  {label:<13} " + "  ".join(f"{n} = {x:.4f}" for n, x in zip(VARIABLES, r.x)) + f"  cost {r.cost:.6f}")
    print("  allotted: " + ", ".join(f"{n} (beta {b:.3g})" for n, b in rob.beta.items()) + f"; {rob.cycles} cycle(s), "
          f"{rob.tightenings} tightening(s)")
    c = rob.check
    worst = sorted(c.p_violation.items(), key=lambda kv: -kv[1])[:3]
    print(f"  Monte Carlo check ({c.samples} samples, seed {c.seed}): P(any violation) = {c.p_any:.4g} "
          f"(95 % upper bound {c.p_any_upper95:.4g}) <= {1 - rob.reliability:.4g}; "
          + ", ".join(f"P({n}) = {p:.4g}" for n, p in worst)
          + f"; cost of robustness {100 * rob.cost_increase_relative:+.3g} %")


def _robust_summary(rob) -> dict:
    if rob is None:
        return {}
    d = rob.as_dict()
    return {"robust": {k: v for k, v in d.items() if k not in ("result", "deterministic")}}


def _problem(items, model: str = "paper"):
    """``NAME=VALUE`` pairs (display units) -> a Problem of ``model``; UsageError on a bad name or value."""
    from ..errors import CPMValueError
    from ..design.problem import Problem

    from . import _catalogues

    rest, suffix, apply = _catalogues.split(items)
    fields = Problem.settable_fields()
    valid = ", ".join(f"{n} [{u}]" if u and u != "choice" else n for n, (u, _) in fields.items())
    valid += ", " + ", ".join(f"{n} (catalogue name)" for n in _catalogues.FIELDS)
    changes = {}
    if suffix:
        changes["base"] = apply(Problem().base)
    for item, name, text in C.parse_assignments(rest, "--set", fields, valid):
        unit, factor = fields[name]
        if unit == "choice":
            changes[name] = text
            continue
        try:
            value = C.real(limit=1e300)(text)
        except argparse.ArgumentTypeError as exc:
            raise C.UsageError(f"--set {item!r}: {text!r} is not a number (unit of {name}: {unit or '-'}) "
                               f"[{exc}]; valid fields: {valid}", "set") from None
        changes[name] = value * factor
    try:
        return Problem(model=model, **changes)
    except CPMValueError as exc:
        raise C.UsageError(f"--set: {exc}; valid fields: {valid}", "set") from None


def estimate_runtime(problem, backend: str) -> tuple[int, float]:
    """(iteration limit, upper estimate of seconds per run): one timed evaluation of a swarm."""
    import numpy as np

    from ..design.optimize import PSOSettings, fitness

    s = PSOSettings()
    lo, hi = problem.bounds_mm
    X = lo + np.random.default_rng(0).random((s.n_particles, len(lo))) * (hi - lo)
    fitness(problem, X)  # the first call imports and warms up (the geometric model: ~1 s)
    t0 = time.perf_counter()
    fitness(problem, X)
    per_iter = time.perf_counter() - t0 + 50e-6  # + the loop's own cost per iteration
    if backend == "numba":
        per_iter /= 10
    return s.max_iter, s.max_iter * per_iter * 1.3


def _summary(results, verdicts):
    from ..design.problem import VARIABLES

    keys = ("seed", *VARIABLES, "cost", "stop_reason", "active", "feasible", "max_violation", "n_iter", "method")
    return {"model": results[0].problem.model,
            "runs": [{**{k: d[k] for k in keys}, "buildable": v.buildable, "verdict": v.as_dict()}
                     for d, v in zip((r.as_dict() for r in results), verdicts)]}


def _verdicts(results):
    """The one verdict (:func:`cpm3prc.design.verdict.judge`) on each run's design, by its problem."""
    from ..design.verdict import judge

    return [judge(r.design, r.problem, label=f"run {k} (seed {r.seed})") for k, r in enumerate(results)]


def _figures(result) -> tuple[float, float]:
    """The run's performance under its own model: first natural frequency [Hz] (Eq. 44, or the
    network's first mode) and actuation stiffness [N/mm] (Eq. 39, or the network's)."""
    import numpy as np

    from ..units import TO_DISPLAY

    out = result.problem.outputs(result.design.model_dump(), ("f_mech", "K_act"))
    return float(np.ravel(out["f_mech"])[0]), float(np.ravel(out["K_act"])[0]) * TO_DISPLAY["N/mm"]


def _print(args, results, verdicts, rob=None) -> None:
    if args.json:
        C.emit_json({**_summary(results, verdicts), **_robust_summary(rob)})
        return
    from ..design.results import RunList

    best = RunList(results).best()
    head = (f"  {'seed':>5} {'a':>9} {'l1':>9} {'t':>7} {'r':>7} {'w':>7} {'cost':>10} {'f1 Hz':>7} {'K N/mm':>7}  "
            f"{'feasible':<8} {'buildable':<9} {'stop':<11} active")
    model = results[0].problem.model
    print(f"cpm3prc optimize: Section 7 problem (model {model!r}), lengths in mm; f1 and K (Eqs. 44, 39) "
          f"under that model; * the best run\n" + head)
    for r, v in zip(results, verdicts):
        a, l1, t, rr, w = r.x
        f1, K = _figures(r)
        seed = "-" if r.seed is None else r.seed  # a run read from a design file (--start) may have none
        print(f"{'*' if r is best else ' '} {seed:>5} {a:9.3f} {l1:9.3f} {t:7.4f} {rr:7.4f} {w:7.3f} {r.cost:10.6f} "
              f"{f1:7.2f} {K:7.1f}  {str(r.feasible):<8} {str(v.buildable):<9} {r.stop_reason:<11} "
              f"{', '.join(r.active)}")
        if not r.feasible:
            print(f"      infeasible: smallest violation found {r.max_violation:.4g}")
        if not v.buildable:
            print("      cannot be built: " + "; ".join(x.removeprefix("unbuildable: ") for x in v.reasons
                                                       if x.startswith("unbuildable")))
    if not best.feasible:
        a, l1, t, rr, w = best.x
        print(f"\nno feasible design: the least violated is seed {best.seed}: a = {a:.3f}, l1 = {l1:.3f}, "
              f"t = {t:.4f}, r = {rr:.4f}, w = {w:.3f} mm, max violation {best.max_violation:.4g}")
    from ..paper import FIG15_COST, TABLE2_OPTIMUM as T2

    print(f"\nTable 2 (paper): a = l1 = {T2['a']:.2f}, t = {T2['t']:.2f}, r = {T2['r']:.2f}, w = {T2['w']:.2f}; "
          f"Fig. 15 cost {FIG15_COST:g}")
    if rob is not None:
        _print_robust(rob)


def run(args: argparse.Namespace) -> int:
    if args.seed + args.runs - 1 > 2**32 - 1:
        raise C.UsageError(f"--seed {args.seed} --runs {args.runs}: the runs' seeds S .. S+runs-1 must stay within "
                           f"0 .. 2**32-1 = {2**32 - 1}; give --seed <= {2**32 - args.runs}", "seed")
    problem = _problem(args.set, args.model)
    out = C.check_output_path(args.out, "--out")  # now, not after the runs
    tolerances = _robust_tolerances(args)
    given = _verify.start_runs(args, problem)  # --start FILE: its best run, no PSO
    results = list(given or [])
    interrupted = False
    try:
        from ..design.optimize import optimize  # imports pyswarms: Ctrl-C here is handled too

        max_iter, per_run = estimate_runtime(problem, args.backend)
        if not given and (args.runs > 1 or per_run > 10):
            C.announce(args, f"{args.runs} PSO run(s) of at most {max_iter} iterations each; "
                             f"at most ~{C.human_seconds(per_run * args.runs)} (most runs stop earlier)")
        with C.progress(args, args.runs * max_iter, "optimize", unit="it") as bar:
            for i in range(0 if given else args.runs):
                bar.set_description(f"run {i + 1}/{args.runs}")
                start = bar.n

                def tick(it, best, _bar=bar):
                    _bar.update(1)
                    _bar.set_postfix_str(f"best {best:.6g}", refresh=False)

                res = optimize(problem, seed=args.seed + i, polish=args.polish, progress=False,
                               backend=args.backend, callback=tick)
                results.append(res)
                bar.update(start + max_iter - bar.n)  # a run that stopped early
                if res.stop_reason == "interrupted":
                    interrupted = True
                    break
    except KeyboardInterrupt:
        interrupted = True
    if not results:
        print("interrupted (Ctrl-C) before the first run finished: no result", file=sys.stderr)
        return C.EXIT_INTERRUPTED
    # with --verify the loop makes each candidate robust itself (cli/_verify.py): no robust step before it
    rob, failure, stopped = (_robust(args, problem, results, tolerances) if not interrupted and not args.verify
                             else (None, None, False))
    interrupted = interrupted or stopped
    if rob is not None:
        results.append(rob.result)
    verdicts = _verdicts(results)
    verify_json = bool(args.verify and args.json)  # one JSON document: the loop's, with the runs in it
    if (failure is None or not args.json) and not verify_json:  # under --json an unreachable target prints its JSON error only
        _print(args, results, verdicts, rob)
    if args.verify and not interrupted and failure is None:  # the loop writes the design file itself
        from ..design.results import RunList

        return _verify.run(args, problem, rob.result if rob is not None else RunList(results).best(), out,
                           {**_summary(results, verdicts), **_robust_summary(rob)} if verify_json else None)
    code = C.EXIT_OK
    if out is not None:
        from ..design.designfile import save_design_file

        if not C.write_output(out, lambda p: save_design_file(p, results, problem), what="runs"):
            code = C.EXIT_WRITE
    if interrupted:
        print(f"interrupted (Ctrl-C): {len(results)} of {args.runs} run(s) shown, the last one partial "
              "(best design so far)" + ("; the robust design was not finished" if stopped else ""), file=sys.stderr)
        return C.EXIT_INTERRUPTED
    if failure is not None and code == C.EXIT_OK:
        raise C.InvalidAnswer(failure + " (the deterministic runs are saved)" * (out is not None), "reliability")
    if code == C.EXIT_OK and not any(r.feasible for r in results):
        print("no run found a feasible design (exit 3)", file=sys.stderr)
        return C.EXIT_INVALID
    if code == C.EXIT_OK and not any(r.feasible and v.buildable for r, v in zip(results, verdicts)):
        print("no feasible run can be built: StageGeometry.check() refuses each (exit 3); "
              "`cpm3prc stage` and `cpm3prc cad` refuse them too", file=sys.stderr)
        return C.EXIT_INVALID
    return code
