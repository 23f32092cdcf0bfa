"""``cpm3prc fe``: the 3D finite-element check of the whole stage (the paper's ANSYS run).

Meshes the design's solid with gmsh (quadratic tetrahedra, refined at every notch) and
solves it with scikit-fem (:func:`cpm3prc.fem.stage3d.solve_stage3d`): the six fixing holes clamped,
each PZT a spring of k_pzt.  Reports the actuation stiffness and amplification of each
PZT, the workspace edge and resolution, the platform's parasitic motion at full stroke
(least-squares rigid fit), the lowest six natural frequencies, the peak von Mises stress
against sigma_y / n_a, and the mesh size, wall time and peak memory.  SI in ``--json``
(keys carry their units); N/mm, um, Hz in the text.  Needs the ``[fe]`` extra.

Examples::

    cpm3prc fe --design table2
    cpm3prc fe --design-file runs.json --run 0 --level 1 --json --out fe.json
    cpm3prc fe --design table2 --level 0 --vtu fields/     # fields/stage3d.vtu, for ParaView

Exit codes: 0 ok; 1 the result could not be written where asked (saved elsewhere);
2 bad input (a level beyond the range, a model larger than the memory -- refused before
meshing, with the numbers); 3 the mesh or the solve failed: no valid answer (no output
file is left).
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from . import _common as C
from ..units import TO_DISPLAY

__all__ = ["configure_parser", "run"]

EXIT_SOLVE = C.EXIT_INVALID  # a failed mesh or solve is an invalid answer (docs/errors.md: exit 3)
#: The file ``--vtu DIR`` writes in DIR.
VTU_NAME = "stage3d.vtu"


def configure_parser(subparsers) -> argparse.ArgumentParser:
    from ..fem.mesh import STAGE_ACROSS_T, STAGE_DEFAULT_LEVEL, STAGE_MAX_LEVEL

    p = C.add_command(
        subparsers, "fe", run,
        help="3D finite-element check of the whole stage (gmsh + scikit-fem)",
        description="Mesh the design's solid in quadratic tetrahedra and solve 3D linear elasticity: "
        "actuation stiffness, amplification, parasitic motion at full stroke, the lowest six natural "
        "frequencies and the peak stress, as the paper's ANSYS check (Sec. 7.3).",
        json_help="print the results as JSON (SI; keys carry their units)", progress=True,
    )
    C.add_design_arguments(p)
    levels = ", ".join(f"{k}: {n:g}" for k, n in enumerate(STAGE_ACROSS_T))
    p.add_argument("--level", type=C.whole(0, STAGE_MAX_LEVEL), default=STAGE_DEFAULT_LEVEL,
                   help=f"mesh level (elements across t at each neck -- {levels}; default {STAGE_DEFAULT_LEVEL})")
    p.add_argument("--solver", choices=("direct", "amg"), default="direct",
                   help="sparse direct factorisation (default) or AMG-preconditioned CG")
    C.add_output_argument(p, "--out", help="write the result as JSON to FILE")
    p.add_argument("--vtu", metavar="DIR", help="write the mesh and fields (each PZT's displacement and von Mises "
                   f"stress at full stroke, the mode shapes) as DIR/{VTU_NAME} for ParaView (created if missing; "
                   "its parent must exist; checked before the work)")
    return p


def run(args: argparse.Namespace) -> int:
    from ..fem import checks, mesh, stage3d
    from .._io import write_json_atomic

    design, label = C.load_design(args, needs_solid=True)  # one verdict: unbuildable is refused now
    out = C.check_output_path(args.out, "--out")
    vtu = C.check_output_path(args.vtu, "--vtu", directory=True)
    problem = C.load_problem(args)  # a design file's own problem (its n_a); None: the paper's
    with warnings.catch_warnings(record=True) as early:  # said once, with the solve's (below)
        warnings.simplefilter("always")
        est = mesh.stage_size(design, args.level)
    C.announce(args, f"{label}: about {est['n_dofs']} unknowns ({est['tetrahedra']} tetrahedra) at level "
               f"{args.level}, ~{est['memory_bytes'] / 2**30:.2g} GiB")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with C.progress(args, len(stage3d.STAGE_STEPS), "fe", unit="step") as bar:
                def step(name: str) -> None:
                    bar.set_postfix_str(name)
                    bar.update(1)

                res = stage3d.solve_stage3d(design, args.level, solver=args.solver, progress=step,
                                            keep_fields=vtu is not None,
                                            **({"n_a": problem.n_a} if problem is not None else {}))
        except checks.FESolveError as exc:
            print(f"cpm3prc fe: error: {exc}", file=sys.stderr)
            if args.json:
                C.emit_json({"error": {"type": "FESolveError", "message": str(exc), "field": None}})
            return EXIT_SOLVE
    C.require_positive(label, frequencies_Hz=res.frequencies, actuation_stiffness_N_per_m=res.actuation_stiffness)
    notes = sorted({str(w.message) for w in [*early, *caught]})
    for n in notes:
        print(f"cpm3prc fe: warning: {n}", file=sys.stderr)
    from ..report import beside_designed_with, performance

    own_model = problem.model if problem is not None else "paper"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the PRB formulas' range warnings are the report's to show
        own = performance(design, own_model, problem=problem)
        fe_numbers = performance(design, "fe3d", problem=problem, fe=res)  # refuses another design's FE
    data = {"design_label": label, **res.to_dict(), "warnings": notes,
            "design_model": {"model": own_model, "performance": own}}
    from . import _verify

    fe_checks = _verify.evidence(args)  # the design file's FE checks (the FE-verified loop's evidence)
    if args.json:
        C.emit_json({**data, "fe_evidence": _verify.evidence_json(fe_checks)})
    else:
        k = res.actuation_stiffness * TO_DISPLAY["N/mm"]
        par = {name: x * TO_DISPLAY["um" if name.startswith("u") else "deg"]
               for name, x in res.parasitic_at_full_stroke(1).items()}
        um, nm, mpa = TO_DISPLAY["um"], TO_DISPLAY["nm"], TO_DISPLAY["MPa"]
        print(f"{label}: 3D FE of the whole stage, level {res.level} ({res.across_t:g} elements across t), "
              f"{res.n_dofs} unknowns, {res.mesh['tetrahedra']} tetrahedra")
        print(f"  actuation stiffness   {', '.join(f'{x:.2f}' for x in k)} N/mm (PZT 1, 2, 3)")
        print(f"  amplification         {', '.join(f'{x:.4f}' for x in res.amplification)}")
        print(f"  workspace edge        {res.workspace_edge * um:.2f} um; resolution {res.resolution * nm:.3f} nm")
        print("  parasitic, PZT 2 at full stroke: "
              f"u_x {par['u_x']:+.3f} um, u_z {par['u_z']:+.3f} um, theta_x {par['theta_x']:+.5f} "
              f"deg, theta_y {par['theta_y']:+.5f} deg, theta_z {par['theta_z']:+.5f} deg")
        print(f"  modes                 {', '.join(f'{f:.2f}' for f in res.frequencies)} Hz (PZTs {res.pzt_modes})")
        print(f"  peak von Mises        {np.max(res.von_mises_max) * mpa:.1f} MPa at full stroke; allowed "
              f"sigma_y/n_a = {res.sigma_allowed * mpa:.1f} MPa ({'ok' if res.stress_ok else 'EXCEEDED'})")
        print(f"  cost                  {res.wall_seconds:.1f} s wall, {res.peak_memory_bytes / 2**30:.2f} GiB peak")
        print(f"\n  beside the model the design was designed with ({own_model!r}; each model's own numbers):")
        for line in beside_designed_with({"fe3d": fe_numbers}, own_model, own, problem):
            print("    " + line)
        _verify.print_evidence(fe_checks)
    code = C.EXIT_OK
    if vtu is not None:
        def write_vtu(path):
            path.parent.mkdir(exist_ok=True)
            res.write_vtu(path)

        target = vtu / VTU_NAME
        if C.write_output(target, write_vtu, what="VTU fields"):
            C.announce(args, f"cpm3prc fe: fields written to {str(target)!r}")
        else:
            code = C.EXIT_WRITE
    if out is not None and not C.write_output(out, lambda p: write_json_atomic(p, data)):
        return C.EXIT_WRITE
    return code
