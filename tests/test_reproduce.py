import json

import pytest

from cpm3prc import TABLE1, flexure, statics
from cpm3prc.cli import main
from cpm3prc.reproduce import rows
from conftest import printed_tolerance

REQUIRED_IDS = {"eq1_buckling_load", "eq1_buckling_stroke", "eq35_actuation_force", "workspace_edge"}


def test_json_schema_and_required_ids(capsys):
    assert main(["reproduce", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    got = {r["id"]: r for r in data["rows"]}
    assert REQUIRED_IDS <= set(got)
    for r in data["rows"]:
        assert set(r) >= {"id", "quantity", "where", "paper", "model", "unit", "rel_error", "kind"}
        assert r["kind"] in ("analytic", "fea")
    assert got["eq1_buckling_load"]["unit"] == "N"
    assert got["eq1_buckling_stroke"]["unit"] == "mm"
    assert got["workspace_edge"]["unit"] == "um"
    assert got["eq1_buckling_load"]["model"] == pytest.approx(flexure.buckling_load(TABLE1))
    f = statics.actuation_force(TABLE1, [0, 8.1, 0], [0, 0.2e-3, 0])[1]
    assert got["eq35_actuation_force"]["model"] == pytest.approx(f)


@pytest.mark.parametrize("row", [r for r in rows() if r.kind == "analytic" and r.printed], ids=lambda r: r.id)
def test_every_analytic_row_matches_its_printed_digits(row):
    assert abs(row.model - row.paper) <= printed_tolerance(row.printed), (
        f"{row.id}: model {row.model} {row.unit} vs paper {row.printed}"
    )


def test_fea_rows_are_reported_with_their_gap():
    fea = [r for r in rows() if r.kind == "fea"]
    assert fea, "the FEA comparisons must be in the table"
    for r in fea:
        assert r.paper is not None and r.rel_error == pytest.approx((r.model - r.paper) / r.paper)


def test_text_table_lists_every_row(capsys):
    assert main(["reproduce"]) == 0
    out = capsys.readouterr().out
    for r in rows():
        assert r.id in out


def test_unknown_command_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["nonsense"])
    assert exc.value.code == 2
