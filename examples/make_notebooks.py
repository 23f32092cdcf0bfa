"""Write the example notebooks of this directory from the cell sources below.

The notebooks are committed with their outputs cleared; ``tests/test_examples.py``
executes each one (every notebook checks paper numbers with ``assert``).  Edit the
notebooks directly in Jupyter, or edit this script and run it::

    python examples/make_notebooks.py
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = """\
%matplotlib inline
import numpy as np
from IPython.display import display

import cpm3prc
from cpm3prc import TABLE1, TABLE2, plot"""


NOTEBOOKS: dict[str, list[tuple[str, str]]] = {
    "01_reproduce_the_paper.ipynb": [
        ("md", """\
# Reproduce the paper

Li & Xu, "Design and Optimization of an XYZ Parallel Micromanipulator with Flexure
Hinges", *J Intell Robot Syst* **55**:377–402 (2009).

This notebook recomputes three of the paper's analytic numbers from its Table 1
prototype, then prints the whole `cpm3prc reproduce` table (which also runs the
paper's ten-run PSO protocol, about 10 s) and plots its relative errors."""),
        ("code", SETUP + "\nfrom cpm3prc import dynamics, flexure, reproduce, statics"),
        ("md", """\
## Buckling load of a notch hinge (Eq. 1, Sec. 3.2)

$P_{cr} = \\pi^2 E I_{min} / l_{cr}^2$ with $I_{min} = w t^3/12$ and $l_{cr} = 4r$.
The paper prints **468 N**; dividing by its FEA actuation stiffness 136.0 N/mm gives
**3.44 mm**."""),
        ("code", """\
p_cr = flexure.buckling_load(TABLE1)  # [N]
stroke = flexure.buckling_stroke(TABLE1, 136.0e3)  # [m], 136.0 N/mm from the paper's FEA
print(f"P_cr = {p_cr:.2f} N, stroke at buckling = {stroke * 1e3:.3f} mm")
assert abs(p_cr - 468) <= 0.5  # paper: 468 N
assert abs(stroke * 1e3 - 3.44) <= 0.005  # paper: 3.44 mm"""),
        ("md", """\
## Actuation force (Eq. 35, Sec. 5.2)

A force F = [0 8.1 0] N on the platform and actuator displacements q = [0 0.2 0] mm:
the paper computes **27.55 N** with the stiffness $K_q$ of Eq. 33 (its ANSYS model gives
30.74 N)."""),
        ("code", """\
f = statics.actuation_force(TABLE1, [0.0, 8.1, 0.0], [0.0, 0.2e-3, 0.0], stiffness="eq33")
print("f =", np.round(f, 3), "N")
assert abs(f[1] - 27.55) <= 0.005  # paper: 27.55 N"""),
        ("md", """\
## First natural frequency (Eq. 44, Sec. 6.2)

The paper prints **12.6 Hz** (FEA 12.4 Hz). It gives no masses: the mass model's constant
`platform_ratio` of Table 1 is identified from this number (`cpm3prc.identify`), so this
row matches by construction."""),
        ("code", """\
f1 = dynamics.natural_frequencies(TABLE1)[0]
print(f"f1 = {f1:.3f} Hz, actuation stiffness K = {statics.actuation_stiffness(TABLE1) * 1e-3:.1f} N/mm")
assert abs(f1 - 12.6) <= 0.05  # paper: 12.6 Hz"""),
        ("md", """\
## The whole table

`analytic` rows are the paper's own formula results and must match to the printed digits;
`fea` rows compare the analytic model with the paper's ANSYS results (a model gap, not a bug;
see the Validation page of the documentation)."""),
        ("code", """\
table = reproduce.rows()  # runs the ten-run PSO protocol first
print(reproduce.format_table(table))"""),
        ("code", """\
analytic = [r for r in table if r.kind == "analytic" and r.paper is not None]
misses = [r.id for r in analytic if abs(r.model - r.paper) > r.acceptance]
print(f"{len(analytic) - len(misses)} of {len(analytic)} analytic rows match the paper")
assert not misses, misses
cost = next(r for r in table if r.id == "fig15_cost")
assert abs(cost.model - 0.061652) <= 0.03 * 0.061652  # Fig. 15: 0.061652"""),
        ("code", "display(plot.paper_vs_model(table))"),
    ],
    "02_design_space.ipynb": [
        ("md", """\
# The design space of Section 7

The optimisation problem has five variables `[a, l1, t, r, w]` (mm). At the paper's optimum
(Table 2) three things hold: l1 = a (constraint 3), w is at its lower bound of 10 mm, and
the validity limit t/(2r) = 0.2 of Eq. 20 is active, i.e. r = 2.5 t. On that slice the problem
has two free variables, a and t, and can be drawn as a map."""),
        ("code", SETUP + "\nfrom cpm3prc.problem import CONSTRAINTS, PUBLISHED_COST, PUBLISHED_OPTIMUM, Problem"),
        ("md", """\
## Table 2 in the problem

`Problem().evaluate(X)` takes designs as rows of `X` (shape (n, 5), mm) and returns the
Eq. 45 cost and the normalised constraints (feasible where every g ≤ 0)."""),
        ("code", """\
problem = Problem()
x_table2 = np.array([[PUBLISHED_OPTIMUM[k] for k in ("a", "l1", "t", "r", "w")]])
f, g = problem.evaluate(x_table2)
print(f"cost at Table 2: {f[0]:.6f} (Fig. 15: {PUBLISHED_COST})")
for name, gi in zip(CONSTRAINTS, g[0]):
    print(f"  g[{name:<12}] = {gi:+.4f}")
assert abs(f[0] - 0.061652) <= 0.01 * 0.061652  # Fig. 15's final cost, within 1 %"""),
        ("md", """\
The lower frequency bound (η f_mech ≥ 2 f_ctrl = 36 Hz) is active at Table 2, and Table 2's
printed t/(2r) = 1.19/5.94 = 0.2003 sits 0.2 % above the validity limit (round-off of the
printed digits).

## The map

Cost contours, the feasible region (green), each constraint boundary, the optimum of the
grid and Table 2. The feasible region lies above the frequency bound (thicker hinges are
stiffer); the cost falls towards large a and thin hinges, so the optimum sits on the
frequency bound where the two trends balance."""),
        ("code", """\
fig = plot.design_space(problem)
display(fig)"""),
        ("md", """\
Check the map numerically: the best feasible point of a grid on this slice must sit next to
Table 2."""),
        ("code", """\
from cpm3prc.optimize import FEASIBILITY_TOL

a = np.linspace(100, 140, 201)
t = np.linspace(1.0, 1.4, 201)
A, T = np.meshgrid(a, t)
X = np.stack([A, A, T, 2.5 * T, np.full_like(A, 10.0)], axis=-1).reshape(-1, 5)
f, g = problem.evaluate(X)
feasible = np.all(g <= FEASIBILITY_TOL, axis=1)
k = np.argmin(np.where(feasible, f, np.inf))
print(f"grid optimum: a = l1 = {X[k, 0]:.1f} mm, t = {X[k, 2]:.3f} mm, r = {X[k, 3]:.3f} mm, cost {f[k]:.6f}")
assert abs(X[k, 0] - 120.0) <= 5.0  # Table 2: a = 120.00 mm (the valley is flat along a)
assert abs(X[k, 2] - 1.19) <= 0.02  # Table 2: t = 1.19 mm
assert abs(f[k] - 0.061652) <= 0.03 * 0.061652  # Fig. 15: 0.061652"""),
        ("md", """\
## With r held at Table 2's 2.97 mm

Now the validity limit t/(2r) ≤ 0.2 is a line t = 1.19 mm: Table 2 sits at the corner of the
frequency bound and the validity limit."""),
        ("code", "display(plot.design_space(problem, r=2.97))"),
        ("md", """\
## The other reading of l2

The paper does not say how the amplifier's input arm l2 changes in the optimised design.
With `l2_rule="lever"` (l2 = l1/2, the lever ratio kept at 2, physically consistent) the
frequency bound moves and the optimum of the slice is far from Table 2, at a small a
(see the Optimisation page of the documentation)."""),
        ("code", """\
lever = Problem(l2_rule="lever")
display(plot.design_space(lever))
f_lever, g_lever = lever.evaluate(x_table2)
print(f"Table 2 under the lever reading: max g = {g_lever[0].max():+.3f} (feasible only if <= 0)")"""),
    ],
    "03_optimisation.ipynb": [
        ("md", """\
# The PSO of Section 7.2

The paper's settings (`PSOSettings()` defaults): 40 particles, inertia 0.9 → 0.4 over 1000
epochs, c1 = c2 = 2, stop after 3000 iterations or when the global best improves by less than
1e-6 over 500 iterations. The paper ran ten independent starts and plotted one convergence
history in Fig. 15 (final cost **0.061652**); all reached Table 2, **a = l1 = 120.00,
t = 1.19, r = 2.97, w = 10.00 mm**.

Here five runs with the paper's settings (about one second each)."""),
        ("code", SETUP + "\nfrom cpm3prc.optimize import PSOSettings, optimize\nfrom cpm3prc.problem import PUBLISHED_COST, PUBLISHED_OPTIMUM, Problem"),
        ("code", """\
problem = Problem()
settings = PSOSettings()  # the paper's; e.g. PSOSettings(max_iter=600) for a quicker look
results = [optimize(problem, seed=seed, settings=settings, progress=False) for seed in range(5)]
for r in results:
    a, l1, t, rr, w = r.x
    print(f"seed {r.seed}: a = l1 = {a:7.3f}, t = {t:.4f}, r = {rr:.4f}, w = {w:.3f} mm, "
          f"cost {r.cost:.6f}, {r.n_iter} it ({r.stop_reason}), active: {', '.join(r.active)}")"""),
        ("code", """\
best = min(results, key=lambda r: r.cost)
assert all(r.feasible for r in results)
assert abs(best.cost - 0.061652) <= 0.03 * 0.061652  # Fig. 15: 0.061652, within 3 %
assert all(abs(r.cost - 0.061652) <= 0.03 * 0.061652 for r in results)
assert abs(best.x[2] - 1.19) <= 0.02 and abs(best.x[4] - 10.00) <= 0.05  # Table 2: t, w"""),
        ("md", """\
## Convergence (Fig. 15)

Global-best cost against the epoch, the five runs overlaid; the dashed line is Fig. 15's
final value."""),
        ("code", "display(plot.convergence(results))"),
        ("code", "display(plot.convergence(results, logy=True))"),
        ("md", """\
## Spread of the final designs

The runs end at slightly different places along a flat valley (0.2 % in cost between
a = 116 and 120 mm) on the frequency bound: t and a move together, r = 2.5 t, w = 10 mm."""),
        ("code", "display(plot.swarm_spread(results))"),
        ("md", """\
`optimize(..., polish=True)` ends each run with an SLSQP step from its best design (not part of
the paper's protocol)."""),
        ("code", """\
polished = optimize(problem, seed=0, progress=False, polish=True)
print(polished.method, np.round(polished.x, 3), f"cost {polished.cost:.6f}")
assert polished.cost <= results[0].cost + 1e-12
assert abs(polished.cost - 0.061652) <= 0.03 * 0.061652  # Fig. 15: 0.061652"""),
    ],
    "04_parasitic_motion.ipynb": [
        ("md", """\
# Parasitic motion (Section 4.3; Figs. 10 and 17)

When limb 2 alone moves by d2, the PRB model gives three parasitic translations
(Eqs. 9–14): e1 = l(1 − cos β2) along −x, e2 = l1(1 − cos θ2) from the amplifier lever and
e3 = a(1 − cos γ2) from the R-R leg of limb 3. With the limbs mounted as in Fig. 14, e2 and
e3 act in opposite directions, so the net z error is e2 − e3, which vanishes when
**l1 = a** (Eq. 15)."""),
        ("code", SETUP + "\nfrom cpm3prc import parasitic"),
        ("md", """\
## Table 1 (the prototype, l1 = 48 mm ≠ a = 129 mm)

Fig. 10 shows the paper's FEA of this design. Its axis is labelled 0–8 mm of output
displacement, which no 80 µm PZT can give, so its range cannot be matched; the text
reports u_z = 7.3 µm and u_x = 2.7 µm. The PRB curves below run over the full output
stroke 2Q = 160 µm."""),
        ("code", """\
display(plot.parasitic_motion(TABLE1, name="Table 1"))
e = parasitic.translations(TABLE1, 160e-6)
print(f"Table 1 at d2 = 160 um: e1 = {e.e1 * 1e6:.4f}, e2 = {e.e2 * 1e6:.4f}, "
      f"e3 = {e.e3 * 1e6:.4f}, u_z = {e.u_z * 1e6:.4f} um")
assert e.e2 > e.e3  # l1 < a: the lever's error dominates and u_z != 0"""),
        ("md", """\
## Table 2 (the optimum, l1 = a = 120 mm)

Here e2 = e3 for every d2, so the PRB model predicts **no** net z error. The right panel
compares the PRB values at the full stroke with the maxima of the paper's FEA (Fig. 17):
u_x = 10.9 µm and u_z = 0.6 µm."""),
        ("code", """\
d2 = np.linspace(0.0, 160e-6, 101)
e = parasitic.translations(TABLE2, d2)
assert np.allclose(e.e2, e.e3, rtol=1e-12, atol=0.0)  # Eq. 15: l1 = a = 120.00 mm gives e2 = e3
assert np.all(e.u_z == 0.0)
display(plot.parasitic_motion(TABLE2, name="Table 2", fea=plot.FEA_PARASITIC_TABLE2))"""),
        ("md", """\
## The gap to the FEA, honestly

The PRB e1 at the full stroke is about 0.12 µm; the paper's FEA finds u_x = 10.9 µm, about
**90 times larger**. The PRB model only captures the shortening of rigid arms, which is
quadratic in d2 and tiny; the FEA's u_x comes from the compliance of the real hinges and
links (and the FEA's 141 µm stroke is also smaller than the PRB's 160 µm). The PRB
parasitic translations are therefore useful as the paper uses them, as an objective to
minimise, and not as predictions of the real parasitic motion."""),
        ("code", """\
ux_prb = float(abs(parasitic.translations(TABLE2, 160e-6).u_x))
print(f"PRB u_x = {ux_prb * 1e6:.4f} um; FEA u_x = 10.9 um; FEA / PRB = {10.9 / (ux_prb * 1e6):.0f}")
assert abs(ux_prb * 1e6 - 0.1243) <= 0.0005  # PRB e1 = l(1 - cos(asin(2Q/l))), l = 103 mm
assert 50 < 10.9 / (ux_prb * 1e6) < 150  # the ~100x gap to the paper's FEA u_x = 10.9 um (Fig. 17)"""),
    ],
    "05_tolerance_analysis.ipynb": [
        ("md", """\
# Tolerance analysis (Section 7: wire EDM, t +- 0.01 mm)

The paper sets t >= 0.3 mm because the wire-EDM process holds the hinge thickness to
+-0.01 mm. How much does that tolerance matter for the optimised design of Table 2?
`cpm3prc.tolerance.study` samples the design (here a million times, seeded), evaluates
every model in chunks, and reports the spread of the outputs, the probability of
violating each constraint of Section 7, and local sensitivities."""),
        ("code", SETUP + "\nfrom cpm3prc import tolerance\nfrom cpm3prc.problem import Problem"),
        ("code", """\
res = tolerance.study(TABLE2, {"t": tolerance.plus_minus(0.01e-3)}, samples=1_000_000, seed=0)
print(res.format_table())"""),
        ("md", """\
Table 2 sits on the lower frequency bound (eta f_mech = 2 f_ctrl, with f_ctrl = 18 Hz), so
a thinner hinge violates it: about half the samples do. Table 2's printed r = 2.97 mm
gives t/(2r) = 0.2003, just past Eq. 20's 0.2, so the validity constraint is violated at
the nominal design already, and by the thicker half of the samples less so."""),
        ("code", """\
problem = Problem()
f_nominal = res.stats["f_mech"].nominal  # [Hz]
assert problem.eta * f_nominal >= 2 * 18  # paper: f_ctrl = 18 Hz, constraint (2) holds at Table 2
assert abs(TABLE2.t * 1e3 - 1.19) < 1e-9  # paper, Table 2: t = 1.19 mm
assert 0.4 < res.p_violation["freq_low"] < 0.6  # the active constraint: about half the samples
# f ~ t^1.25 (K ~ t^2.5, M independent of t): d ln f / d ln t = 1.25
assert abs(res.sensitivities["t"]["f_mech"] - 1.25) < 1e-6
fig = plot.tolerance_study(res)
fig"""),
    ],
}


def build(name: str, cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    nb.cells = [new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells]
    for i, cell in enumerate(nb.cells):  # stable ids keep diffs small
        cell["id"] = f"{Path(name).stem[:2]}-{i:02d}"
    return nb


def main() -> None:
    for name, cells in NOTEBOOKS.items():
        nb = build(name, cells)
        nbformat.validate(nb)
        nbformat.write(nb, HERE / name)
        print("wrote", HERE / name)


if __name__ == "__main__":
    main()
