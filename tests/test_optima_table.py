"""docs/optimisation.md's table of the optima from every route is what scripts/optima_table.py computed.

The cheap columns are recomputed here: each optimum's cost by the problem it was designed with and
the 3D FE margins from the saved FE results (benchmarks/fe3d_results/).  The Monte Carlo column
(1e5 samples; the network's takes minutes) is read from the script's record, and for the closed-form
models recomputed with fewer samples and compared within five binomial standard errors.
"""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import optima_table as OT  # noqa: E402

RECORD = json.loads(OT.RECORD.read_text())
DOC = (ROOT / "docs" / "optimisation.md").read_text()
#: Relative tolerance of a docs number against the computed one: the table prints 4-6 significant
#: digits, so a relative 1e-3 of the value (and 5e-5 absolute for the margins printed to 4 decimals).
RTOL, ATOL = 1e-3, 5e-5


def _doc_row(route: str) -> list[str]:
    for line in DOC.splitlines():
        if line.startswith(f"| {route} |"):
            return [c.strip() for c in line.strip("|").split("|")]
    raise AssertionError(f"docs/optimisation.md has no row for {route!r}")


def _numbers(cell: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+", cell)]


@pytest.mark.parametrize("route", [r["route"] for r in OT.routes()])
def test_the_docs_row_is_the_computed_optimum(route):
    spec = next(r for r in OT.routes() if r["route"] == route)
    rec = next(r for r in RECORD["rows"] if r["route"] == route)
    cells = _doc_row(route)
    p, d = spec["problem"], spec["design"]
    x = np.array([getattr(d, n) * 1e3 for n in ("a", "l1", "t", "r", "w")])
    cost = float(p.evaluate(x)[0])
    assert cost == pytest.approx(rec["cost"], rel=1e-9)
    assert cells[1] == p.model + (" + FE correction" if p.fe_correction is not None else "")
    assert _numbers(cells[2]) == pytest.approx([x[0], x[2], x[3], x[4]], rel=RTOL)
    assert float(cells[3]) == pytest.approx(cost, rel=RTOL)
    plain = p.replace(fe_correction=None)
    for level, col in ((1, 4), (2, 5)):
        fe = OT._fe(spec["fe"][level])
        if fe is None:
            assert cells[col] == "not run"
            continue
        g = OT.fe_constraints(plain, fe)
        margins = [-g["freq_low"], min(-g[n] for n in g if n != "freq_low")]
        assert _numbers(cells[col]) == pytest.approx(margins, rel=RTOL, abs=ATOL)
    assert _numbers(cells[6])[0] == pytest.approx(100 * rec["p_any"], rel=RTOL, abs=5e-3)


@pytest.mark.parametrize("route", ["paper model (Table 2)", "geometric"])
def test_the_monte_carlo_column_recomputes(route):
    spec = next(r for r in OT.routes() if r["route"] == route)
    rec = next(r for r in RECORD["rows"] if r["route"] == route)
    n = 20_000
    res = OT.T.study(spec["design"], {k: OT.T.plus_minus(OT.TOLERANCE_M) for k in OT.TOLERATED}, samples=n, seed=7,
                     problem=OT.mc_problem(spec["problem"]))
    se = np.sqrt(max(rec["p_any"] * (1 - rec["p_any"]), 1e-4) / n)
    assert abs(res.p_any_violation - rec["p_any"]) <= 5 * se
