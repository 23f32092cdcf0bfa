"""The optima from every route, side by side: the table of docs/optimisation.md ("Optima from every route").

    python scripts/optima_table.py            # fills what is missing in the record, prints the table
    python scripts/optima_table.py --samples 100000

For each route's optimum: its dimensions and cost (by the model it was designed with), the 3D FE's
value of every FE-judged constraint at the default level (1) and the next finer level (2), from the
saved FE results in benchmarks/fe3d_results/, and P(any constraint violated) from the library's
Monte Carlo (cpm3prc.design.tolerance.study, >= 1e5 samples, t, r, w uniform within +-0.01 mm) under
the model the design was designed with.  The Monte Carlo results are kept in
benchmarks/fe3d_results/optima_table.json (the network's takes ~5 min per design on 2 cores), so that
a second run only prints.  tests/test_optima_table.py holds the docs table to this record.
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np

from cpm3prc import TABLE2
from cpm3prc.design import tolerance as T
from cpm3prc.design.correction import FE_JUDGED, fe_constraints
from cpm3prc.design.designfile import load_design_file
from cpm3prc.design.problem import VARIABLES, Problem
from cpm3prc.fem.stage3d import Stage3DResult
from cpm3prc.params import CPMParameters

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "fe3d_results"
RECORD = RESULTS / "optima_table.json"
#: The machining tolerance of the table: t, r, w uniform within +-0.01 mm (the paper's wire-EDM value).
TOLERANCE_M = 0.01e-3
TOLERATED = ("t", "r", "w")


def _design(fe_json: str) -> CPMParameters:
    dd = json.loads((RESULTS / fe_json).read_text())["design"]
    return TABLE2.replace(**{k: v for k, v in dd.items() if k in CPMParameters.model_fields and k != "l2"})


def routes() -> list[dict]:
    """Each route: its label, problem (the model it was designed with), design and FE result files."""
    out = [
        {"route": "paper model (Table 2)", "problem": Problem(), "design": TABLE2,
         "fe": {1: "stage_table2_level1.json", 2: "stage_table2_level2.json"}},
        {"route": "geometric", "problem": Problem(model="geometric"), "design": _design("stage_geo_opt_level1.json"),
         "fe": {1: "stage_geo_opt_level1.json", 2: "stage_geo_opt_level2.json"}},
        {"route": "network", "problem": Problem(model="network"), "design": _design("stage_net_opt_level1.json"),
         "fe": {1: "stage_net_opt_level1.json", 2: "stage_net_opt_level2.json"}},
    ]
    for label, name, l2 in (("network, FE-verified", "verified_network_level1.json", "stage_net_verified_level2.json"),
                            ("network, FE-verified and robust", "verified_robust_network_level1.json",
                             "stage_net_robust_level2.json")):
        path = RESULTS / name
        if not path.exists():
            continue
        f = load_design_file(path)
        run = f.run(None)
        own = [c for c in f.fe_checks if c.x == run.x and c.level == 1 and c.role == "candidate"]
        out.append({"route": label, "problem": f.problem, "design": run.design, "fe": {1: own[-1].fe if own else None,
                    2: l2}, "checks": sum(c.role == "candidate" for c in f.fe_checks),
                    "wall_s": f.evidence["fe_verification"]["wall_seconds"]})
    return out


def _fe(spec) -> Stage3DResult | None:
    if spec is None:
        return None
    if isinstance(spec, dict):
        return Stage3DResult.from_dict(spec)
    path = RESULTS / spec
    return Stage3DResult.load(path) if path.exists() else None


def mc_problem(p: Problem) -> Problem:
    """The problem a route's Monte Carlo judges by: its own, an FE correction without its margin (the
    margin is a design allowance; a violation is g > 0 for every row of the column)."""
    return p if p.fe_correction is None else p.replace(fe_correction=p.fe_correction.replace(margin=0.0))


def row(route: dict, record: dict, samples: int) -> dict:
    p: Problem = route["problem"]
    d: CPMParameters = route["design"]
    x = np.array([getattr(d, n) * 1e3 for n in VARIABLES])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f, g = p.evaluate(x)
    plain = p.replace(fe_correction=None)
    out = {"route": route["route"], "model": p.model, "corrected": p.fe_correction is not None,
           **dict(zip(VARIABLES, (float(v) for v in x))), "cost": float(f)}
    for level, spec in route["fe"].items():
        fe = _fe(spec)
        out[f"fe_level{level}"] = None if fe is None else fe_constraints(plain, fe)
    key = route["route"]
    mc = record.get(key)
    if mc is None or mc.get("samples", 0) < samples or mc.get("x") != list(x):
        print(f"Monte Carlo of {key!r} ({samples} samples, model {p.model}) ...", flush=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = T.study(d, {n: T.plus_minus(TOLERANCE_M) for n in TOLERATED}, samples=samples, seed=0,
                          problem=mc_problem(p))
        mc = {"x": list(x), "samples": res.n_samples, "valid": res.n_valid, "p_any": res.p_any_violation,
              "p_violation": {k: float(v) for k, v in res.p_violation.items()}}
        record[key] = mc
        RECORD.write_text(json.dumps(record, indent=1))
    out["p_any"], out["p_samples"] = mc["p_any"], mc["samples"]
    out["p_worst"] = max(mc["p_violation"], key=mc["p_violation"].get)
    for k in ("checks", "wall_s"):
        if k in route:
            out[k] = route[k]
    return out


def fe_cell(g: dict | None) -> str:
    """A route's FE margins in one cell: freq_low's (the binding one), then the least of the other
    three FE-judged constraints' (stiffness, freq_high, elastic)."""
    if not g:
        return "not run"
    others = min(-g[n] for n in FE_JUDGED if n != "freq_low")
    return f"{-g['freq_low']:+.4f} (others ≥ {others:+.4f})"


def markdown(rows: list[dict]) -> str:
    lines = ["| route | designed with | a = l1 / t / r / w [mm] | cost (Eq. 45) | 3D FE margin, level 1 "
             "| 3D FE margin, level 2 | P(any violation) | FE checks |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        model = r["model"] + (" + FE correction" if r["corrected"] else "")
        lines.append(f"| {r['route']} | {model} | {r['a']:.3f} / {r['t']:.4f} / {r['r']:.4f} / {r['w']:.3f} | "
                     f"{r['cost']:.6f} | {fe_cell(r.get('fe_level1'))} | {fe_cell(r.get('fe_level2'))} | "
                     f"{100 * r['p_any']:.2f} % ({r['p_worst']}) | {r.get('checks', '–')} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    args = ap.parse_args(argv)
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    rows = [row(r, record, args.samples) for r in routes()]
    record["rows"] = rows
    RECORD.write_text(json.dumps(record, indent=1))
    print(markdown(rows))
    print("\nmargins: -g by the 3D FE of freq_low, and the least of " + ", ".join(n for n in FE_JUDGED if n != "freq_low")
          + " (positive: met, with that fraction to spare)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
