"""Regenerate the numbers of docs/theory/hinges.md (FE vs exact vs simplified).

Run:  python scripts/hinge_study.py  > /tmp/hinge_study.md   (needs scikit-fem; ~3 min on 2 cores)
No benchmark, no timing: it prints markdown tables.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import quad

from cpm3prc.fem import hinge2d
from cpm3prc.compliance import hinges
from cpm3prc.errors import FormulaValidityWarning

HINGES = {
    "Table 1 (Ti, r = 5, w = 16 mm)": dict(E=113.8e9, nu=0.342, t=0.5e-3, r=5e-3, w=16e-3),
    "Table 2 (Al 7075, r = 2.97, w = 10 mm)": dict(E=71.7e9, nu=0.33, t=1.19e-3, r=2.97e-3, w=10e-3),
}
BETAS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
LEVELS = (2, 3, 4, 5)
TABLE_LEVEL = 5


def quad_errors():
    print("## closed form vs quad (max |rel. error| over t/(2r) in [1e-3, 0.99])\n")
    worst = dict.fromkeys(hinges.NotchIntegrals._fields, 0.0)
    for beta in np.geomspace(1e-3, 0.99, 25):
        r = 1.0
        t = 2 * r * beta
        n = hinges.notch_integrals(t, r)
        h = lambda z: t + 2 * r - 2 * np.sqrt(r * r - z * z)  # noqa: E731
        fs = (lambda z: 1 / h(z), lambda z: h(z) ** -3, lambda z: z * z / h(z), lambda z: z * z / h(z) ** 3)
        for name, f in zip(n._fields, fs):
            q = quad(f, -r, r, points=[0.0], limit=500, epsabs=0, epsrel=1e-13)[0]
            worst[name] = max(worst[name], abs(float(getattr(n, name)) / q - 1))
    for k, e in worst.items():
        print(f"* {k}: {e:.2e}")
    print()


def convergence():
    print("## FE mesh convergence (paper hinges)\n")
    for label, p in HINGES.items():
        for plane in hinges.PLANE_STATES:
            res = hinge2d.convergence_study(**p, plane=plane, levels=LEVELS)
            print(f"### {label}, plane {plane.removeprefix('plane_')}\n")
            print("| level | ny | dofs | k_rot [N m/rad] | k_axial [N/um] | sigma_bend/rad [GPa/rad] | sigma_vm/rad [GPa/rad] |")
            print("|---|---|---|---|---|---|---|")
            for x in res:
                print(f"| {x.level} | {x.ny} | {x.n_dofs} | {x.k_rot:.5f} | {x.k_axial/1e6:.4f} | "
                      f"{x.sigma_bending_per_rad/1e9:.5f} | {x.sigma_vm_per_rad/1e9:.5f} |")
            a, b = res[-2], res[-1]
            print(f"\nchange between the two finest: k_rot {abs(b.k_rot/a.k_rot-1):.3%}, "
                  f"k_axial {abs(b.k_axial/a.k_axial-1):.3%}, sigma_bend {abs(b.sigma_bending_per_rad/a.sigma_bending_per_rad-1):.3%}, "
                  f"sigma_vm {abs(b.sigma_vm_per_rad/a.sigma_vm_per_rad-1):.3%}\n")


def comparison():
    print(f"## FE (level {TABLE_LEVEL}) vs exact vs simplified, t varied at fixed r, w\n")
    for label, p in HINGES.items():
        print(f"### {label}\n")
        print("| t/(2r) | t [mm] | k_rot PW-simpl. | k_rot exact EB | k_rot FE p-stress | k_rot FE p-strain "
              "| k_ax PW-simpl. | k_ax exact | k_ax FE p-stress | k_ax FE p-strain [N/um] "
              "| sigma/rad Eq. 22 | EB nominal | FE p-stress | FE p-strain [GPa/rad, bending] |")
        print("|" + "---|" * 14)
        for beta in BETAS:
            q = dict(p, t=2 * p["r"] * beta)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", FormulaValidityWarning)
                s = hinges.stiffness_summary("paros_weisbord_simplified", **q)
            x = hinges.stiffness_summary("exact_euler_bernoulli", **q)
            fs = hinge2d.solve_hinge2d(**q, plane="plane_stress", level=TABLE_LEVEL)
            fn = hinge2d.solve_hinge2d(**q, plane="plane_strain", level=TABLE_LEVEL)
            print(f"| {beta:g} | {q['t']*1e3:.3f} | {float(s['k_rot']):.4g} | {float(x['k_rot']):.4g} | "
                  f"{fs.k_rot:.4g} | {fn.k_rot:.4g} | {float(s['k_axial'])/1e6:.4g} | {float(x['k_axial'])/1e6:.4g} | "
                  f"{fs.k_axial/1e6:.4g} | {fn.k_axial/1e6:.4g} | {float(s['sigma_per_rad'])/1e9:.4g} | "
                  f"{float(x['sigma_per_rad'])/1e9:.4g} | {fs.sigma_bending_per_rad/1e9:.4g} | {fn.sigma_bending_per_rad/1e9:.4g} |")
        print()


if __name__ == "__main__":
    quad_errors()
    convergence()
    comparison()
