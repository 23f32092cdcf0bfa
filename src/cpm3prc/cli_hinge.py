"""``cpm3prc hinge``: stiffness of one right-circular notch hinge by every catalogue model.

Wire it into :mod:`cpm3prc.cli` with ``cli_hinge.register(sub)`` on the sub-parsers
object.  Input is in display units (mm, GPa); output is SI (N m/rad, N/m, Pa/rad).
Exit codes: 0 success, 2 bad input (argparse's convention).

JSON output: ``{"models": {NAME: {KEY: value}}, "notes": [...]}`` with the keys of
:data:`OUTPUT_KEYS` for every model, never NaN: a value a model cannot compute is
null -- the FE entries (``fe_plane_stress``, ``fe_plane_strain``) give
``k_rot_out_of_plane`` as null (bending about ``y`` is out of the 2D model's plane) --
and the simplified model is omitted (with a note) where it is undefined, t/(2r) >= 0.7467.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings

__all__ = ["register", "run", "OUTPUT_KEYS"]

#: Keys of each model's entry and their SI units.
OUTPUT_KEYS = {
    "k_rot": "N m/rad",
    "k_axial": "N/m",
    "k_rot_out_of_plane": "N m/rad",
    "sigma_per_rad": "Pa/rad",
}


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``hinge`` sub-command to an ``argparse`` sub-parsers object; return its parser."""
    p = subparsers.add_parser(
        "hinge",
        help="stiffness of one right-circular notch hinge by every model (SI output)",
        description="Stiffness of one right-circular notch hinge by every model of "
        "cpm3prc.hinges (and the 2D FE model with --fe). Input in mm and GPa, output in SI.",
    )
    p.add_argument("--t", type=float, required=True, metavar="MM", help="thinnest thickness t [mm], 0 < t < 2r")
    p.add_argument("--r", type=float, required=True, metavar="MM", help="notch radius r [mm], > 0")
    p.add_argument("--w", type=float, required=True, metavar="MM", help="hinge width w [mm], > 0")
    p.add_argument("--E", type=float, required=True, metavar="GPA", help="Young's modulus E [GPa], > 0")
    p.add_argument("--nu", type=float, required=True, metavar="NU", help="Poisson's ratio [-], -1 < nu < 0.5")
    p.add_argument("--fe", action="store_true",
                   help="add the 2D plane-stress and plane-strain FE results (needs scikit-fem)")
    p.add_argument("--fe-level", type=int, default=4, metavar="L",
                   help="FE refinement level (ny = 2 * 2**L elements across the neck; default 4)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=lambda args: run(args, p), parser=p)
    return p


def _check_inputs(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    checks = [
        ("t (thinnest thickness)", args.t, "mm", "0 < t < 2r", lambda x: 0 < x),
        ("r (notch radius)", args.r, "mm", "> 0", lambda x: 0 < x),
        ("w (hinge width)", args.w, "mm", "> 0", lambda x: 0 < x),
        ("E (Young's modulus)", args.E, "GPa", "> 0", lambda x: 0 < x),
        ("nu (Poisson's ratio)", args.nu, "", "-1 < nu < 0.5", lambda x: -1 < x < 0.5),
    ]
    for name, value, unit, allowed, ok in checks:
        if not (math.isfinite(value) and ok(value)):
            parser.error(f"--{name.split()[0]}: {name} = {value!r} {unit} is invalid; "
                         f"allowed range is finite and {allowed} {unit}".replace("  ", " "))
    if not args.t < 2 * args.r:
        parser.error(f"--t: t (thinnest thickness) = {args.t!r} mm is invalid for r = {args.r!r} mm; "
                     f"allowed range is 0 < t < 2r = {2 * args.r!r} mm")
    if args.fe and args.fe_level < 0:
        parser.error(f"--fe-level: {args.fe_level} is invalid; allowed range is an integer >= 0")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Execute ``cpm3prc hinge`` for parsed ``args``; errors go through ``parser.error`` (exit 2)."""
    from . import hinges
    from .errors import CPMValueError, FormulaValidityWarning

    _check_inputs(parser, args)
    si = dict(E=args.E * 1e9, nu=args.nu, t=args.t * 1e-3, r=args.r * 1e-3, w=args.w * 1e-3)
    models: dict[str, dict[str, float]] = {}
    notes: list[str] = []
    for name in hinges.MODELS:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", FormulaValidityWarning)
                summary = hinges.stiffness_summary(name, **si)
        except CPMValueError as exc:
            notes.append(f"{name}: omitted ({exc})")
            continue
        notes.extend(f"{name}: {w.message}" for w in caught)
        models[name] = {k: float(summary[k]) for k in OUTPUT_KEYS}
    if args.fe:
        try:
            from . import fe

            fe.require_skfem()
        except ImportError as exc:
            parser.error(f"--fe: {exc}")
        for plane in fe.PLANES:
            res = fe.solve_hinge(**si, plane=plane, level=args.fe_level)
            models[f"fe_plane_{plane}"] = {
                "k_rot": res.k_rot,
                "k_axial": res.k_axial,
                # bending about y is out of the FE plane: a 2D model cannot compute it, so
                # the key is there (the schema is the same for every model) and null.
                "k_rot_out_of_plane": None,
                "sigma_per_rad": res.sigma_bending_per_rad,
            }
            notes.append(f"fe_plane_{plane}: level {res.level}, {res.n_dofs} dofs; "
                         "k_rot_out_of_plane is null (a 2D model cannot compute it)")
    if args.json:
        print(json.dumps({"models": models, "notes": notes}, indent=2, allow_nan=False))
        return 0
    print(f"cpm3prc hinge: t = {args.t:g} mm, r = {args.r:g} mm, w = {args.w:g} mm, "
          f"E = {args.E:g} GPa, nu = {args.nu:g}, t/(2r) = {args.t / (2 * args.r):.4g}\n")
    head = f"{'model':<28}" + "".join(f"{k + ' [' + u + ']':>30}" for k, u in OUTPUT_KEYS.items())
    print(head)
    for name, vals in models.items():
        row = "".join(f"{vals[k]:>30.6g}" if vals.get(k) is not None else f"{'-':>30}" for k in OUTPUT_KEYS)
        print(f"{name:<28}{row}")
    for n in notes:
        print(f"note: {n}")
    return 0
