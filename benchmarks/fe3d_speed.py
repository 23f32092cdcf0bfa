"""Speed of the 3D FE of the whole stage (cpm3prc.fem.stage3d.solve_stage3d) against the targets
of issue 22, measured in one run (one process, one solve at a time):

1. Table 2 (``presets.TABLE2_LEVER``, the design of benchmarks/fe3d_results/stage_table2_level*.json)
   at the default level, a fresh mesh: wall <= 60 s on 2 cores (137 s before), with the
   breakdown mesh / assembly / static / post / modes, and overheads (mesh + assembly + post)
   no longer than static + modes; its answer against the saved one of the code before
   (stage_table2_level1.json) next to the level-1 discretisation error (level 1 vs level 2,
   the saved stage_table2_level1/2.json);
2. a nearby design (t + 2 %, r - 2 %, a + 1 mm) checked second with a ``StageReuse``: wall
   <= 30 s; its answer against a fresh mesh of the same design, next to the same
   discretisation error;
3. with ``--before REV``, Table 2 solved first by the code at git revision REV (its ``src``
   exported to a temporary folder, run in a subprocess), so that the speed-up is a ratio
   measured in the same run, under the same load, as the 137 s baseline was not.

    nice -n 5 python benchmarks/fe3d_speed.py [--level 1] [--before 40dfd7e]

Writes benchmarks/fe3d_results/speed_level<L>.json.  The machine is shared: the load average
at the start and the end is recorded with the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

OUT = Path(__file__).with_name("fe3d_results")
BASELINE_WALL_S = 137.0  # Table 2, level 1, before issue 22 (stage_table2_level1.json)
FRESH_TARGET_S, NEARBY_TARGET_S = 60.0, 30.0
QUANTITIES = {"frequencies_Hz": "frequencies", "actuation_stiffness_N_per_m": "actuation_stiffness",
              "amplification": "amplification", "von_mises_max_at_full_stroke_Pa": "von_mises_max"}


def _rel(a, b) -> float:
    """Largest relative difference |a / b - 1| over the entries [-]."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a / b - 1.0)))


def _saved(level: int) -> dict:
    return json.loads((OUT / f"stage_table2_level{level}.json").read_text())


def _gaps(res, ref: dict) -> dict[str, float]:
    d = res.to_dict()
    return {k: _rel(d[k][:6] if k == "frequencies_Hz" else d[k], ref[k][:6] if k == "frequencies_Hz" else ref[k])
            for k in QUANTITIES}


def _row(res) -> dict:
    t = res.timings
    over, solve = t["mesh"] + t["assembly"] + t["post"], t["static"] + t["modes"]
    return {"wall_s": res.wall_seconds, "timings_s": t, "overheads_s": over, "solver_s": solve,
            "overheads_over_solver": over / solve, "n_dofs": res.n_dofs, "reuse": res.mesh.get("reuse"),
            "reuse_reason": res.mesh.get("reuse_reason"), "morph_stats": res.mesh.get("morph_stats"),
            "symbolic_factorisation_reused": res.mesh.get("symbolic_factorisation_reused"),
            "modes_from_previous_design": res.mesh.get("modes_from_previous_design"),
            "f1_Hz": float(res.frequencies[0]), "stiffness_N_per_m": float(np.mean(res.actuation_stiffness)),
            "peak_memory_bytes": res.peak_memory_bytes}


_BEFORE = """
import json, warnings
warnings.simplefilter("ignore")
from cpm3prc.presets import TABLE2_LEVER
from cpm3prc.fem.stage3d import solve_stage3d
r = solve_stage3d(TABLE2_LEVER, {level})
print(json.dumps(r.to_dict()))
"""


def _solve_before(rev: str, level: int) -> dict:
    """Table 2 at ``level`` by the code at git revision ``rev``: its result dict."""
    repo = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(f"git archive {rev} src | tar -x -C {tmp}", shell=True, cwd=repo, check=True)
        out = subprocess.run([sys.executable, "-c", _BEFORE.format(level=level)], cwd=tmp, check=True,
                             capture_output=True, text=True, env={**os.environ, "PYTHONPATH": f"{tmp}/src"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--level", type=int, default=1)
    ap.add_argument("--before", default=None, help="git revision of the code to compare with, in this run")
    args = ap.parse_args()
    from cpm3prc.fem.reuse import StageReuse
    from cpm3prc.fem.stage3d import solve_stage3d
    from cpm3prc.presets import TABLE2_LEVER

    warnings.simplefilter("ignore")  # the lever warning of l1/l2 != A_p designs
    load0 = os.getloadavg()
    p = TABLE2_LEVER
    near = p.model_copy(update={"t": p.t * 1.02, "r": p.r * 0.98, "a": p.a + 1e-3})
    cache = StageReuse()
    before = _solve_before(args.before, args.level) if args.before else None
    t0 = time.perf_counter()
    fresh = solve_stage3d(p, args.level, reuse=cache)
    morphed = solve_stage3d(near, args.level, reuse=cache)
    near_fresh = solve_stage3d(near, args.level)
    total = time.perf_counter() - t0
    load1 = os.getloadavg()
    l1, l2 = _saved(1), _saved(2)
    disc = {k: _rel(l1[k][:6] if k == "frequencies_Hz" else l1[k], l2[k][:6] if k == "frequencies_Hz" else l2[k])
            for k in QUANTITIES}
    out = {"level": args.level, "load_average_start_end": [load0, load1], "total_wall_s": total,
           "baseline_wall_s": BASELINE_WALL_S,
           "table2_fresh": {**_row(fresh), "wall_over_baseline": fresh.wall_seconds / BASELINE_WALL_S,
                            "wall_over_target": fresh.wall_seconds / FRESH_TARGET_S,
                            "gap_to_code_before": (_gaps(fresh, before) if before is not None
                                                   else _gaps(fresh, l1) if args.level == 1 else None),
                            "wall_over_code_before_same_run": (fresh.wall_seconds / before["wall_seconds"]
                                                               if before is not None else None)},
           "code_before": None if before is None else {
               "revision": args.before, "wall_s": before["wall_seconds"], "timings_s": before["timings_s"],
               "peak_memory_bytes": before["peak_memory_bytes"]},
           "nearby_design": {k: near.__getattribute__(k) for k in ("a", "t", "r", "w")},
           "nearby_morphed": {**_row(morphed), "wall_over_target": morphed.wall_seconds / NEARBY_TARGET_S,
                              "gap_to_fresh_mesh": _gaps(morphed, near_fresh.to_dict())},
           "nearby_fresh": _row(near_fresh),
           "discretisation_error_level1_vs_level2": disc}
    OUT.mkdir(exist_ok=True)
    path = OUT / f"speed_level{args.level}.json"
    path.write_text(json.dumps(out, indent=1, default=float))

    def line(name, r):
        t = r["timings_s"]
        return (f"{name:<22} wall {r['wall_s']:6.1f} s  mesh {t['mesh']:5.1f}  assembly {t['assembly']:5.1f}  "
                f"static {t['static']:5.1f}  post {t['post']:5.1f}  modes {t['modes']:5.1f}  "
                f"overheads/solver {r['overheads_over_solver']:.2f}  [{r['reuse']}]")

    print(f"level {args.level}, load average {load0[0]:.2f} at the start, {load1[0]:.2f} at the end")
    if before is not None:
        print(line(f"Table 2, code {args.before}", {"wall_s": before["wall_seconds"], "timings_s": before["timings_s"],
                                                     "reuse": "before", "overheads_over_solver": (
            sum(before["timings_s"][k] for k in ("mesh", "assembly", "post"))
            / (before["timings_s"]["static"] + before["timings_s"]["modes"]))}))
    print(line("Table 2, fresh", out["table2_fresh"]))
    print(f"  wall / baseline {BASELINE_WALL_S:.0f} s = {out['table2_fresh']['wall_over_baseline']:.3f}; "
          f"/ target {FRESH_TARGET_S:.0f} s = {out['table2_fresh']['wall_over_target']:.3f}"
          + (f"; / code before, same run = {out['table2_fresh']['wall_over_code_before_same_run']:.3f}"
             if before is not None else ""))
    print(line("nearby, morphed", out["nearby_morphed"]))
    print(f"  wall / target {NEARBY_TARGET_S:.0f} s = {out['nearby_morphed']['wall_over_target']:.3f}; "
          f"reason if fresh: {out['nearby_morphed']['reuse_reason']}")
    print(line("nearby, fresh", out["nearby_fresh"]))
    print(f"{'relative difference':<34} {'disc. error L1 vs L2':>22} {'Table 2 vs code before':>24} "
          f"{'morphed vs fresh':>18}")
    for k in QUANTITIES:
        before = out["table2_fresh"]["gap_to_code_before"]
        print(f"{k:<34} {disc[k]:22.2e} {before[k] if before else float('nan'):24.2e} "
              f"{out['nearby_morphed']['gap_to_fresh_mesh'][k]:18.2e}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
