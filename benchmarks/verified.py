"""The FE-verified loop on the 3D FE: number of FE checks and wall time (issue 22's targets:
<= 6 FE checks and <= 20 minutes at the default level on 2 cores).

    python benchmarks/verified.py                  # the network model, level 1 (~5-20 min, ~8 GB)
    python benchmarks/verified.py --model geometric
    python benchmarks/verified.py --level 0        # a coarse smoke run

Starts from the model's PSO optimum recorded in docs/optimisation.md (the network's: a = l1 =
106.79, t = 0.9378, r = 2.3446, w = 10 mm; the geometric: 133.6, 0.917, 2.293, 10), runs
cpm3prc.design.verified.verified with its defaults (margin 0.01, Broyden update), and writes the
design file with every FE check to benchmarks/fe3d_results/benchmark_verified_<model>_level<N>.json
(the table of docs/optimisation.md reads the runs of the CLI, verified_network_level1.json).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cpm3prc.design.correction import FE_JUDGED
from cpm3prc.design.problem import Problem
from cpm3prc.design.verified import verified

#: The PSO optima the loop starts from [a, l1, t, r, w] [mm] (docs/optimisation.md).
STARTS = {"network": [106.78777716281121, 106.78777716281121, 0.9378323162668885, 2.344580915149248, 10.0],
          "geometric": [133.6, 133.6, 0.917, 2.293, 10.0]}
TARGET_CHECKS, TARGET_MINUTES = 6, 20.0
RESULTS = Path(__file__).parent / "fe3d_results"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=tuple(STARTS), default="network")
    ap.add_argument("--level", type=int, default=1)
    ap.add_argument("--margin", type=float, default=0.01)
    ap.add_argument("--budget", type=int, default=6)
    args = ap.parse_args(argv)
    out = RESULTS / f"benchmark_verified_{args.model}_level{args.level}.json"
    t0 = time.perf_counter()

    def progress(check, partial):
        partial.save(out)
        g = " ".join(f"{n} {check.g_fe[n]:+.4f}" for n in FE_JUDGED)
        print(f"[{time.perf_counter() - t0:7.1f} s] check {check.index}: a = {check.x[0]:.3f} t = {check.x[2]:.4f} "
              f"r = {check.x[3]:.4f} w = {check.x[4]:.3f} mm; FE g: {g}; meets {check.meets}; "
              f"{check.wall_seconds:.0f} s", flush=True)

    res = verified(Problem(model=args.model), np.array(STARTS[args.model]), fe_level=args.level, margin=args.margin,
                   max_checks=args.budget, on_check=progress)
    res.save(out)
    minutes = res.wall_seconds / 60
    fe_s = sum(c.wall_seconds for c in res.checks)
    summary = {"model": args.model, "level": args.level, "stop_reason": res.stop_reason, "n_checks": res.n_checks,
               "wall_minutes": minutes, "fe_seconds": fe_s, "x_mm": list(res.result.x), "cost": res.result.cost,
               "checks_per_target": res.n_checks / TARGET_CHECKS, "minutes_per_target": minutes / TARGET_MINUTES}
    print(json.dumps(summary, indent=2))
    print(f"{res.n_checks} FE checks (target <= {TARGET_CHECKS}: ratio {res.n_checks / TARGET_CHECKS:.2f}), "
          f"{minutes:.1f} min (target <= {TARGET_MINUTES:g}: ratio {minutes / TARGET_MINUTES:.2f}); "
          f"{fe_s:.0f} s of it in the FE; {res.stop_reason}")
    return 0 if res.converged else 3


if __name__ == "__main__":
    raise SystemExit(main())
