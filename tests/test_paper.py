"""cpm3prc.paper's table against the models: every number the paper computes from its own
formulas (no masses needed), and the table's own consistency.

One row per printed number; the tolerance is half a unit of its last printed digit.
The printed values are cpm3prc.paper's (transcribed from Li & Xu 2009, one home); the model
values are computed here.
"""

import numpy as np
import pytest

from cpm3prc import TABLE1, TABLE2, flexure, paper, statics, workspace
from cpm3prc.units import FACTOR, from_si
from conftest import printed_tolerance

F = np.array([0.0, paper.get("sec52_force").si, 0.0])  # Sec. 5.2's load case of Table 1 [N]
Q = np.array([0.0, paper.get("sec52_displacement").si, 0.0])  # [m]


def _published(id):
    n = paper.get(id)
    return n.id, n.where, n.printed, n.unit


PAPER_ROWS = [
    # id, where, printed, unit, computation
    (*_published("eq1_buckling_load"), lambda: flexure.buckling_load(TABLE1)),
    (*_published("eq1_buckling_stroke"),  # 468 N / 136 N/mm
     lambda: from_si(flexure.buckling_stroke(TABLE1, paper.get("fea_table1_actuation_stiffness").si), "mm")),
    # Eq. 35's force is along y: its x and z components are zero (not a printed number)
    ("eq35_actuation_force_x", "Eq. 35, Sec. 5.2", "0", "N", lambda: statics.actuation_force(TABLE1, F, Q)[0]),
    (*_published("eq35_actuation_force"), lambda: statics.actuation_force(TABLE1, F, Q)[1]),
    ("eq35_actuation_force_z", "Eq. 35, Sec. 5.2", "0", "N", lambda: statics.actuation_force(TABLE1, F, Q)[2]),
    (*_published("workspace_edge"), lambda: from_si(workspace.workspace_edge(TABLE2), "um")),  # V = (2Q)^3
]


@pytest.mark.parametrize("row_id, where, printed, unit, compute", PAPER_ROWS, ids=[r[0] for r in PAPER_ROWS])
def test_paper_number(row_id, where, printed, unit, compute):
    model = float(compute())
    paper = float(printed)
    tol = printed_tolerance(printed)
    assert abs(model - paper) <= tol, f"{row_id} ({where}): model {model:.6g} {unit}, paper {printed} {unit}"


def test_statics_example_inputs_are_the_papers():
    """F = [0, 8.1, 0] N needs q = [0, 0.2, 0] mm: the force at q is what Eq. 35 gives."""
    assert F[1] == 8.1 and Q[1] == 0.2e-3
    f = statics.actuation_force(TABLE1, F, Q)
    # external part A_p F = 16.2 N plus K_q q with K_q of Eq. 33 (56.77 N/mm, docs/theory/statics.md)
    assert f[1] == pytest.approx(2 * 8.1 + statics.actuation_stiffness(TABLE1, "eq33") * 0.2e-3, rel=1e-6)
    assert statics.actuation_stiffness(TABLE1, "eq33") == pytest.approx(56.77e3, abs=0.005e3)


def test_table1_eq39_stiffness_matches_spec_reading():
    """Eq. 39 with Table 1 gives 113.5 N/mm (FEA 136.0 N/mm), docs/theory/statics.md."""
    assert statics.actuation_stiffness(TABLE1, "eq39") == pytest.approx(113.5e3, abs=0.05e3)


def test_every_published_number_is_read_as_printed():
    """Each entry's value is its printed digits, in a known unit, of a known kind."""
    for n in paper.PUBLISHED.values():
        assert n.value == float(n.printed), n.id
        assert n.unit in FACTOR and n.kind in ("analytic", "fea", "input"), n.id
    assert paper.TABLE2_OPTIMUM == {"a": 120.0, "l1": 120.0, "t": 1.19, "r": 2.97, "w": 10.0}
    assert paper.FEA_PARASITIC_TABLE2 == {"u_x": 10.9e-6, "u_z": 0.6e-6}
    assert paper.ACTUATOR == {"stroke": 80.0, "pzt_resolution": 1.6, "k_pzt": 17.6}


def test_the_presets_take_the_papers_numbers():
    """Table 2's optimum and Section 7's actuator are read from cpm3prc.paper, bit for bit."""
    for k, v in paper.TABLE2_OPTIMUM.items():
        assert getattr(TABLE2, k) == v * FACTOR["mm"], k
    for preset in (TABLE1, TABLE2):
        for k, v in paper.ACTUATOR.items():
            assert getattr(preset, k) == v * FACTOR[preset.display_unit(k)[0]], k
