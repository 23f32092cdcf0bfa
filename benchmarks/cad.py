"""Speed of the parametric geometry and of the CAD export (issue 9), one run.

    python benchmarks/cad.py

Targets: ``solid.build`` (with its check) + mass properties of every body
<= 50 ms per design, without gmsh; STEP export <= 10 s.  Each row prints the
measured seconds and the ratio measured / target (< 1 meets the target).  The
geometry row is the best of several builds (it is fast and the machine is
shared); the export rows are single runs, as a user would see them.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from cpm3prc import TABLE1, TABLE2_LEVER, solid

TARGET_BUILD = 0.050  # [s] per design, build + mass properties
TARGET_STEP = 10.0  # [s]


def build_and_mass(params) -> float:
    g = solid.build(params)
    total = g.mass + g.moving_mass
    for b in g.bodies:
        total += float(b.mass_matrix()[0, 0]) + float(b.inertia[0, 0])
    total += sum(g.lumped_masses().values())
    return total


def report(what: str, seconds: float, target: float) -> None:
    print(f"{what:<48s} {seconds:9.4f} s   target {target:g} s   ratio {seconds / target:6.3f}", flush=True)


def main() -> int:
    designs = {"TABLE1": TABLE1, "TABLE2_LEVER (l2 = l1/2)": TABLE2_LEVER}
    for name, p in designs.items():
        build_and_mass(p)  # warm-up (imports, caches)
        best = min(_timed(lambda: build_and_mass(p)) for _ in range(20))
        report(f"solid.build + mass properties, {name}", best, TARGET_BUILD)
    from cpm3prc.solid import cad

    with tempfile.TemporaryDirectory() as d:
        for name, p in designs.items():
            g = solid.build(p)
            for solids in ("fused", "fragmented"):
                t = _timed(lambda: cad.export_step(g, Path(d) / "stage.step", solids=solids))
                report(f"export_step ({solids}), {name}", t, TARGET_STEP)
            t = _timed(lambda: cad.export_dxf(g, Path(d) / "dxf"))
            print(f"{'export_dxf (6 plates), ' + name:<48s} {t:9.4f} s   (no target)")
    return 0


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    raise SystemExit(main())
