"""Regression table: every number the paper computes from its own formulas (no masses needed).

One row per printed number; the tolerance is half a unit of its last printed digit.
The values are transcribed from Li & Xu (2009); the model values are computed here.
"""

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, flexure, statics, workspace
from conftest import printed_tolerance

MM, UM = 1e3, 1e6

PAPER_ROWS = [
    # id, where, printed, unit, computation
    ("eq1_buckling_load", "Eq. 1, Sec. 3.2", "468", "N", lambda: flexure.buckling_load(TABLE1)),
    (
        "eq1_buckling_stroke",
        "Sec. 3.2 (468 N / 136 N/mm)",
        "3.44",
        "mm",
        lambda: flexure.buckling_stroke(TABLE1, 136.0e3) * MM,
    ),
    (
        "eq35_actuation_force_x",
        "Eq. 35, Sec. 5.2",
        "0",
        "N",
        lambda: statics.actuation_force(TABLE1, [0, 8.1, 0], [0, 0.2e-3, 0])[0],
    ),
    (
        "eq35_actuation_force_y",
        "Eq. 35, Sec. 5.2",
        "27.55",
        "N",
        lambda: statics.actuation_force(TABLE1, [0, 8.1, 0], [0, 0.2e-3, 0])[1],
    ),
    (
        "eq35_actuation_force_z",
        "Eq. 35, Sec. 5.2",
        "0",
        "N",
        lambda: statics.actuation_force(TABLE1, [0, 8.1, 0], [0, 0.2e-3, 0])[2],
    ),
    ("workspace_edge", "Sec. 4.4, V = (2Q)^3", "160", "um", lambda: workspace.workspace_edge(TABLE2) * UM),
]


@pytest.mark.parametrize("row_id, where, printed, unit, compute", PAPER_ROWS, ids=[r[0] for r in PAPER_ROWS])
def test_paper_number(row_id, where, printed, unit, compute):
    model = float(compute())
    paper = float(printed)
    tol = printed_tolerance(printed)
    assert abs(model - paper) <= tol, f"{row_id} ({where}): model {model:.6g} {unit}, paper {printed} {unit}"


def test_statics_example_inputs_are_the_papers():
    """F = [0, 8.1, 0] N needs q = [0, 0.2, 0] mm: the force at q is what Eq. 35 gives."""
    f = statics.actuation_force(TABLE1, np.array([0, 8.1, 0]), np.array([0, 0.2e-3, 0]))
    # external part A_p F = 16.2 N plus K_q q with K_q of Eq. 33 (56.77 N/mm, docs/theory/statics.md)
    assert f[1] == pytest.approx(2 * 8.1 + statics.actuation_stiffness(TABLE1, "eq33") * 0.2e-3, rel=1e-6)
    assert statics.actuation_stiffness(TABLE1, "eq33") == pytest.approx(56.77e3, abs=0.005e3)


def test_table1_eq39_stiffness_matches_spec_reading():
    """Eq. 39 with Table 1 gives 113.5 N/mm (FEA 136.0 N/mm), docs/theory/statics.md."""
    assert statics.actuation_stiffness(TABLE1, "eq39") == pytest.approx(113.5e3, abs=0.05e3)
