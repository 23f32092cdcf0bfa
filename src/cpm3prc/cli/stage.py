"""``cpm3prc stage``: the compliance network of the whole stage, its modes and its mobility.

Builds the design's parametric solid (:func:`cpm3prc.solid.build`) and reports what
:mod:`cpm3prc.compliance.stage` and :mod:`cpm3prc.compliance.mobility` compute on it: the actuation
stiffness and amplification of each PZT, the parasitic motion at full stroke, the
lowest six natural frequencies with the solids' masses, the total and moving mass,
and the screw-theory DOF.  SI in ``--json`` (keys carry their units); mm, um, N/mm,
Hz in the text.

Examples::

    cpm3prc stage --design table1
    cpm3prc stage --design-file runs.json --run 0 --hinge-state plane_strain --json
    cpm3prc stage --design table2 --links frames

Exit codes: 0 ok; 2 bad input (an interfering geometry is a GeometryError);
130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ..compliance.hinges import PLANE_STATES
from ..units import TO_DISPLAY
from . import _common as C

__all__ = ["configure_parser", "run"]


def configure_parser(subparsers) -> argparse.ArgumentParser:
    p = C.add_command(
        subparsers, "stage", run,
        help="compliance network, modes and mobility of the whole stage (from its geometry)",
        description="Build the design's parametric solid and run the compliance network of the whole "
        "stage on it: actuation stiffness and amplification of each PZT, parasitic motion at full stroke, "
        "the lowest six natural frequencies with the solids' masses, and the screw-theory mobility.",
        json_help="print the results as JSON (SI; keys carry their units)",
    )
    C.add_design_arguments(p)
    from ..compliance.stage import DEFAULT_HINGE_MODEL, HINGE_MODELS

    p.add_argument("--hinge-model", choices=HINGE_MODELS, default=DEFAULT_HINGE_MODEL,
                   help="hinge compliance, a model of the hinge catalogue (cpm3prc hinge): the law calibrated on 3D "
                   "solids of one hinge with its roots (fe3d_calibrated, default), the full 6x6 exact "
                   "Euler-Bernoulli, or the simplified Paros-Weisbord's Eq. 27 alone, every other "
                   "direction rigid (the PRB hinge)")
    p.add_argument("--hinge-state", choices=PLANE_STATES, default=None,
                   help="E/(1 - nu^2) or E in the beam hinges (default: plane strain for the exact hinges, the 3D "
                   "FE's evidence; plane stress for paros_weisbord_simplified, Eq. 27 as printed; none for "
                   "fe3d_calibrated, a model of the 3D solid)")
    p.add_argument("--links", choices=("frames", "lever_beams", "rigid"), default="frames",  # stage.LINKS (a test)
                   help="every body but the platform a frame of beams, the fixing blocks clamped at their "
                   "holes (default; against the 3D FE of seven designs +4.5 .. +22.3 %% in stiffness, within "
                   "2.6 %% in amplification); only the lever arms as beams; or every link rigid")
    from .evolution import add_variant_arguments

    add_variant_arguments(p)  # Section 3's stages: --variant, --input-mm, --nonlinear
    return p


def run(args: argparse.Namespace) -> int:
    from .. import solid
    from ..compliance import mobility, stage

    if args.variant is not None or args.nonlinear or args.input_mm is not None:
        from .evolution import run_variant

        return run_variant(args)
    design, label = C.load_design(args, needs_solid=True)  # one verdict: unbuildable is refused now
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        geom = solid.build(design)
        opts = dict(hinge_state=args.hinge_state, links=args.links)
        res = stage.analyse(design, args.hinge_model, geometry=geom, **opts)
        modes = stage.modes(design, 6, hinge_model=args.hinge_model, geometry=geom, **opts)
        mob = mobility.platform_mobility(geom)
    C.require_positive(label, frequencies_Hz=modes.frequencies, actuation_stiffness_N_per_m=res.actuation_stiffness)
    problem = C.load_problem(args)  # a design file's own model; None: the paper's (a preset)
    from ..report import beside_designed_with, performance

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the PRB formulas' range warnings are the report's to show
        own_model = problem.model if problem is not None else "paper"
        own = performance(design, own_model, problem=problem)
    network = {"K_act": float(res.actuation_stiffness[1]), "amplification": float(res.amplification[1]),
               "workspace_edge": float(res.amplification[1] * design.stroke),
               "resolution": float(res.amplification[1] * design.pzt_resolution),
               "f1": float(modes.frequencies[0]), **{"parasitic_" + k.replace("_", ""): v for k, v in
                                                      res.parasitic_at_full_stroke(1).items() if k in ("u_x", "u_z")}}
    notes = sorted({str(w.message) for w in caught})
    for n in notes:
        print(f"cpm3prc stage: warning: {n}", file=sys.stderr)
    par = res.parasitic_at_full_stroke(1)
    out = {
        "design": label,
        "hinge_model": args.hinge_model, "hinge_state": res.hinge_state, "links": args.links,
        "actuation_stiffness_N_per_m": res.actuation_stiffness.tolist(),
        "amplification": res.amplification.tolist(),
        "workspace_edge_m": float(res.amplification[1] * design.stroke),
        "resolution_m": float(res.amplification[1] * design.pzt_resolution),
        "parasitic_at_full_stroke": {("%s_rad" if k.startswith("theta") else "%s_m") % k: v
                                     for k, v in par.items()},
        "frequencies_Hz": modes.frequencies.tolist(),
        "mode_kinds": list(modes.kinds),
        "mass_kg": geom.mass, "moving_mass_kg": geom.moving_mass,
        "effective_mass_kg": float(solid.stage_effective_mass(design)),
        "mobility_dof": mob.dof, "mobility_kinds": list(mob.kinds),
        "warnings": notes,
        "design_model": {"model": own_model, "from": "design file" if problem is not None else "paper (preset)",
                         "performance": own},
    }
    from . import _verify

    checks = _verify.evidence(args)  # the design file's FE checks, shown beside the network's numbers
    if args.json:
        C.emit_json({**out, "fe_evidence": _verify.evidence_json(checks)})
        return C.EXIT_OK
    k = res.actuation_stiffness * TO_DISPLAY["N/mm"]
    um, nm, deg = TO_DISPLAY["um"], TO_DISPLAY["nm"], TO_DISPLAY["deg"]
    print(f"{label}: compliance network of the whole stage ({args.hinge_model}, {res.hinge_state}, {args.links})")
    print(f"  actuation stiffness   {', '.join(f'{x:.2f}' for x in k)} N/mm (PZT 1, 2, 3)")
    print(f"  amplification         {', '.join(f'{x:.4f}' for x in res.amplification)}")
    print(f"  workspace edge        {out['workspace_edge_m'] * um:.2f} um; resolution "
          f"{out['resolution_m'] * nm:.3f} nm")
    print("  parasitic, PZT 2 at full stroke: "
          f"u_x {par['u_x'] * um:+.3f} um, u_z {par['u_z'] * um:+.3f} um, theta_x {par['theta_x'] * deg:+.5f} deg, "
          f"theta_y {par['theta_y'] * deg:+.5f} deg, theta_z {par['theta_z'] * deg:+.5f} deg")
    print(f"  modes                 {', '.join(f'{f:.2f}' for f in modes.frequencies)} Hz "
          f"({', '.join(modes.kinds)})")
    print(f"  mass                  {geom.mass:.4g} kg in all, {geom.moving_mass:.4g} kg moving; "
          f"effective {out['effective_mass_kg']:.4g} kg")
    print(f"  mobility              {mob.dof} DOF ({', '.join(mob.kinds)})")
    print(f"\n  beside the model the design was designed with ({own_model!r}; each model's own numbers):")
    for line in beside_designed_with({"network": network}, own_model, own, problem):
        print("    " + line)
    _verify.print_evidence(checks)
    return C.EXIT_OK
