"""cpm3prc.report: the HTML page is self-contained and its numbers are the API's."""

from __future__ import annotations

import html.parser
import math
import re

import matplotlib  # noqa: F401  (in the "test" extra: a missing install must fail, not skip)
import pytest

from cpm3prc import TABLE1, TABLE2, ParameterError, dynamics, flexure, statics, workspace
from cpm3prc.params import CPMParameters
from cpm3prc.design.problem import INEQUALITIES, Problem
from cpm3prc.report import QUANTITIES, constraint_margins, html_report, performance

DESIGNS = {"Table 1": TABLE1, "Table 2": TABLE2, "Table 2, Ti-6Al-4V": TABLE2.with_material("ti6al4v")}


class _Page(html.parser.HTMLParser):
    """Cells with data-si, every URL the page would load, and the images."""

    def __init__(self) -> None:
        super().__init__()
        self.cells: dict[tuple[str, str], tuple[float, str]] = {}
        self.loads: list[str] = []
        self.images: list[str] = []
        self._cell: tuple[str, str, float] | None = None
        self._text: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-si" in a:
            self._cell = (a["data-key"], a["data-design"], float(a["data-si"]))
            self._text = []
        for attr in ("src", "href"):
            if a.get(attr):
                (self.images if tag == "img" else self.loads).append(a[attr])
        if tag in ("script", "link", "iframe", "object", "embed"):
            self.loads.append(f"<{tag}>")

    def handle_data(self, data):
        if self._cell is not None:
            self._text.append(data)

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            key, design, si = self._cell
            self.cells[(key, design)] = (si, "".join(self._text).strip())
            self._cell = None


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> tuple[str, _Page]:
    path = html_report(DESIGNS, tmp_path_factory.mktemp("report") / "report.html")
    text = path.read_text(encoding="utf-8")
    p = _Page()
    p.feed(text)
    return text, p


def test_page_is_self_contained(page):
    text, p = page
    assert not p.loads, f"the report loads {p.loads}"
    assert not re.search(r"url\(|@import|https?://", text.split("</style>", 1)[0]), "the style loads a file"
    assert len(p.images) == len(DESIGNS) + 1  # the margins chart and one figure per design
    assert all(src.startswith("data:image/png;base64,") and len(src) > 5000 for src in p.images)


def test_designs_side_by_side_with_every_parameter(page):
    _, p = page
    for name, d in DESIGNS.items():
        for field in CPMParameters.model_fields:
            si, shown = p.cells[(field, name)]
            assert si == getattr(d, field)
            unit, factor = CPMParameters.display_unit(field)
            assert math.isclose(float(shown), getattr(d, field) / factor, rel_tol=1e-5), (field, shown)


def test_performance_numbers_are_the_apis(page):
    _, p = page
    for name, d in DESIGNS.items():
        K = statics.actuation_stiffness(d, "eq39")
        expected = {
            "f1": dynamics.natural_frequencies(d)[0],
            "K_act": K,
            "workspace_edge": workspace.workspace_edge(d),
            "resolution": workspace.output_resolution(d),
            "P_cr": flexure.buckling_load(d),
            "buckling_margin": flexure.buckling_stroke(d, K) / d.stroke,
            "elastic_margin": workspace.elastic_stroke_limit(d, 1.25) / (d.amplification * d.stroke),
        }
        for key, value in expected.items():
            si, shown = p.cells[(key, name)]
            assert si == pytest.approx(value, rel=1e-12), (name, key)
            _, _, _, factor, fmt = QUANTITIES[key]
            assert shown == format(si * factor, fmt), (name, key, shown)
        for key in QUANTITIES:  # every quantity of the table is on the page
            assert (key, name) in p.cells
    # values from the paper, through the page: Table 1 P_cr = 468 N, f = 12.6 Hz
    assert p.cells[("P_cr", "Table 1")][1] == "468"
    assert p.cells[("f1", "Table 1")][1] == "12.6"


def test_constraint_margins_are_minus_g(page):
    _, p = page
    for name, d in DESIGNS.items():
        x = [d.a * 1e3, d.l1 * 1e3, d.t * 1e3, d.r * 1e3, d.w * 1e3]
        _, g = Problem(base=d).evaluate(x)
        for j, c in enumerate(INEQUALITIES):
            si, shown = p.cells[(c, name)]
            assert si == pytest.approx(-g[j], rel=1e-12, abs=1e-15)
            assert float(shown) == pytest.approx(-g[j], abs=5e-5)
    # Table 1 (the prototype) violates the frequency floor; Table 2 meets it
    assert constraint_margins(TABLE1)["freq_low"] < 0 < constraint_margins(TABLE2)["freq_low"]
    assert p.cells[("l1_equals_a", "Table 2")][0] == 0.0


def test_every_constraint_has_one_label_from_the_problem():
    from cpm3prc.design import problem
    from cpm3prc import report
    from cpm3prc.plot import design

    assert report.CONSTRAINT_LABELS is problem.CONSTRAINT_LABELS  # the table and the chart
    assert design.CONSTRAINT_LABELS is problem.CONSTRAINT_LABELS
    assert set(problem.CONSTRAINT_LABELS) == set(INEQUALITIES) | {"l1_equals_a", "bounds"}
    assert set(constraint_margins(TABLE2)) == set(problem.CONSTRAINT_LABELS)


def test_margins_and_physics():
    perf = performance(TABLE2)
    assert perf["yield_margin"] == pytest.approx(TABLE2.sigma_y / perf["sigma_peak"])
    assert perf["parasitic_uz"] == 0.0  # l1 = a (Eq. 15)
    assert perf["workspace_volume"] == pytest.approx(perf["workspace_edge"] ** 3)


def test_bad_input():
    with pytest.raises(ParameterError, match="empty"):
        html_report({}, "x.html")
    with pytest.raises(ParameterError, match="not a CPMParameters"):
        html_report({"a": 3}, "x.html")


# --- cpm3prc report (src/cpm3prc/cli/report.py) ---------------------------------------


def _cells(path) -> dict:
    p = _Page()
    p.feed(path.read_text(encoding="utf-8"))
    return p.cells


def test_cli_report_presets_side_by_side(tmp_path, capsys):
    from cpm3prc.cli import main

    out = tmp_path / "r.html"
    assert main(["report", "--design", "table1", "--design", "table2", "--html", str(out)]) == 0
    cells = _cells(out)
    assert cells[("t", "Table 1")][0] == TABLE1.t and cells[("t", "Table 2")][0] == TABLE2.t
    assert cells[("P_cr", "Table 1")][1] == "468"
    assert "2 design(s)" in capsys.readouterr().out


def test_cli_report_catalogue_and_design_file(tmp_path, capsys):
    from cpm3prc.cli import main
    from cpm3prc.design.designfile import load_design_file, save_design_file
    from cpm3prc.design.optimize import PSOSettings, optimize

    runs = [optimize(Problem(), seed=s, settings=PSOSettings(max_iter=40), progress=False) for s in (0, 1)]
    f = tmp_path / "runs.json"
    save_design_file(f, runs)
    out = tmp_path / "r.html"
    code = main(["report", "--design-file", str(f), "--run", "1", "--design", "table2",
                 "--set", "material=ti6al4v", "--html", str(out), "--no-figures", "--json"])
    assert code == 0
    data = __import__("json").loads(capsys.readouterr().out)
    names = list(data["designs"])
    assert names == ["runs.json, run 1 (material ti6al4v)", "Table 2 (material ti6al4v)"]
    expected = load_design_file(f).design(run=1).with_material("ti6al4v")
    cells = _cells(out)
    assert cells[("a", names[0])][0] == expected.a and cells[("E", names[1])][0] == 113.8e9
    assert data["designs"][names[1]]["performance"]["f1"] == pytest.approx(
        dynamics.natural_frequencies(TABLE2.with_material("ti6al4v"))[0])


@pytest.mark.parametrize("argv, message", [
    (["--set", "material=wood"], "unknown material 'wood'; the catalogue has"),
    (["--run", "2"], "right after the --design-file"),
    (["--set", "colour=red"], "unknown field 'colour'"),
])
def test_cli_report_bad_input_exits_2(tmp_path, capsys, argv, message):
    from cpm3prc.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["report", *argv, "--html", str(tmp_path / "r.html")])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "r.html").exists()


def test_a_design_file_is_judged_by_its_own_problem(tmp_path, capsys):
    """A design optimised with model="geometric" is reported with that model: its frequency is the
    geometric model's (at the active bound, margin 0), not the paper model's, and the page says so."""
    import json

    from cpm3prc.cli import main
    from cpm3prc.design.designfile import load_design_file

    runs = tmp_path / "geo.json"
    assert main(["optimize", "--model", "geometric", "--runs", "1", "--seed", "2", "--out", str(runs),
                 "--quiet"]) in (0, 3)
    capsys.readouterr()
    file = load_design_file(runs)
    page = tmp_path / "r.html"
    assert main(["report", "--design-file", str(runs), "--html", str(page), "--json", "--no-figures"]) == 0
    got = next(iter(json.loads(capsys.readouterr().out)["designs"].values()))
    assert got["model"] == "geometric"
    x = [getattr(file.design(), k) * 1e3 for k in ("a", "l1", "t", "r", "w")]
    import numpy as np

    assert got["performance"]["f1"] == pytest.approx(float(np.ravel(file.problem.frequency(x))[0]), rel=1e-9)
    assert got["constraint_margins"]["freq_low"] == pytest.approx(0.0, abs=1e-3)  # the active bound
    assert "model: geometric" in page.read_text()
    with pytest.raises(ParameterError, match="problem must be a cpm3prc.design.problem.Problem"):
        performance(TABLE2, problem="paper")
