"""The documentation site reads offline: no remote script, style or font, and typeset formulas.

The site is built once per session (``mkdocs build --strict`` into a temporary folder, a
few seconds).  Formulas are typeset at build time as MathML by docs/hooks/offline_math.py,
so the check is on the rendered markup: every page that has TeX in its Markdown has
``<math>`` elements, and no raw ``\\(``/``\\[`` delimiter is left in the text a reader sees.

docs/figures/docs_equation.png is a screenshot of the built Flexure-hinge page taken
with no network by headless Chromium (Debian's ``chromium`` package)::

    chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \\
      --disable-background-networking --disable-component-update --disable-sync \\
      --user-data-dir="$(mktemp -d)" --hide-scrollbars --window-size=1280,1400 \\
      --screenshot=docs/figures/docs_equation.png file://$SITE/theory/flexure/index.html
"""

from __future__ import annotations

import html
import html.parser
import importlib.util
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    out = tmp_path_factory.mktemp("site")
    cwd = os.getcwd()
    os.chdir(ROOT)  # mkdocs.yml names its hooks and docstring extension relative to the root
    try:
        config = load_config(str(ROOT / "mkdocs.yml"), site_dir=str(out), strict=True)
        build(config)
    finally:
        os.chdir(cwd)
    return out


class _Refs(html.parser.HTMLParser):
    """Every URL the page makes the browser load, and the text a reader sees."""

    def __init__(self) -> None:
        super().__init__()
        self.loads: list[str] = []
        self.text: list[str] = []
        self._verbatim = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag in ("script", "img", "iframe", "audio", "video", "source") and a.get("src"):
            self.loads.append(a["src"] or "")
        if tag == "link" and (a.get("rel") or "") in ("stylesheet", "preconnect", "preload", "icon"):
            self.loads.append(a.get("href") or "")
        if tag in ("pre", "code", "script", "style", "math"):
            self._verbatim += 1

    def handle_endtag(self, tag: str) -> None:
        if tag in ("pre", "code", "script", "style", "math"):
            self._verbatim = max(0, self._verbatim - 1)

    def handle_data(self, data: str) -> None:
        if not self._verbatim:
            self.text.append(data)


def _pages(site: Path) -> list[Path]:
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 20, f"only {len(pages)} pages built"
    return pages


def _parse(page: Path) -> _Refs:
    p = _Refs()
    p.feed(page.read_text(encoding="utf-8"))
    return p


def test_no_page_loads_anything_remote(site: Path) -> None:
    remote = re.compile(r"^(https?:)?//", re.I)
    bad = {}
    for page in _pages(site):
        urls = [u for u in _parse(page).loads if remote.match(u)]
        if urls:
            bad[str(page.relative_to(site))] = urls
    assert not bad, f"pages loading remote resources: {bad}"
    css = "".join(p.read_text(encoding="utf-8", errors="replace") for p in site.rglob("*.css"))
    assert not re.search(r"@import\s+url\(\s*['\"]?https?:", css), "a stylesheet imports a remote file"


def test_every_formula_is_typeset(site: Path) -> None:
    math_pages = 0
    for md in sorted((ROOT / "docs").rglob("*.md")):
        src = md.read_text(encoding="utf-8")
        src = re.sub(r"```.*?```", "", src, flags=re.S)  # code blocks,
        src = re.sub(r"`[^`\n]*`", "", src)  # code spans and indented blocks (mkdocstrings options)
        src = "\n".join(ln for ln in src.splitlines() if not ln.startswith("    "))
        if not re.search(r"\$\$|(?<!\\)\$[^$\s][^$]*\$", src):
            continue
        rel = md.relative_to(ROOT / "docs").with_suffix("")
        page = site / (rel.parent if rel.name == "index" else rel) / "index.html"
        out = page.read_text(encoding="utf-8")
        assert "<math" in out, f"{rel}: TeX in the Markdown but no MathML in the page"
        math_pages += 1
    assert math_pages >= 10, f"only {math_pages} pages with formulas found"
    leftovers = {}
    for page in _pages(site):
        text = "".join(_parse(page).text)
        raw = re.findall(r"\\\(|\\\)|\\\[|\\\]", text)
        if raw:
            leftovers[str(page.relative_to(site))] = len(raw)
    assert not leftovers, f"raw TeX delimiters visible (count per page): {leftovers}"


def test_display_formula_markup(site: Path) -> None:
    """Eq. 27 on the flexure page becomes a display <math> with a fraction and a power."""
    out = (site / "theory" / "flexure" / "index.html").read_text(encoding="utf-8")
    blocks = re.findall(r'<div class="arithmatex arithmatex-display"><math[^>]*display="block"[^>]*>(.*?)</math>',
                        out, re.S)
    assert blocks, "no display formula on the flexure page"
    assert any("<mfrac>" in b and "<msup>" in b for b in blocks)


def test_hook_converts_and_leaves_code_alone() -> None:
    spec = importlib.util.spec_from_file_location("offline_math", ROOT / "docs/hooks/offline_math.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    page = ('<p><span class="arithmatex">\\(a &lt; b\\)</span></p>'
            '<div class="arithmatex">\\[k = \\frac{1}{2}\\]</div>'
            '<a>heading \\(x_1\\)</a><code>re.compile(r"\\(x\\)")</code>'
            '<nav aria-label="t \\(y\\)"></nav>')
    out = mod.typeset(page)
    assert out.count("<math") == 3
    assert re.search(r"<mo>(&lt;|&#x0*3C;)</mo>", out, re.I), "the escaped < was not unescaped"
    assert "<mfrac>" in out and "<msub>" in out
    assert '<code>re.compile(r"\\(x\\)")</code>' in out
    assert 'aria-label="t \\(y\\)"' in out
    # aligned equations become a table (not a line with literal "&"), matrices get stretchy fences
    aligned = mod.typeset('<div class="arithmatex">\\[\\begin{aligned} a &amp;= b \\\\ c &amp;= d '
                          '\\end{aligned}\\]</div>')
    assert aligned.count("<mtr>") == 2 and ">&amp;<" not in aligned and ">&<" not in aligned
    matrix = mod.typeset('<span class="arithmatex">\\(\\begin{bmatrix} 1 &amp; 2 \\end{bmatrix}\\)</span>')
    assert matrix.count('stretchy="true"') == 2 and "<mtable>" in matrix
    with pytest.raises(RuntimeError, match="cannot typeset"):
        mod.typeset('<span class="arithmatex">\\(x^\\)</span>', "bad.md")
    with pytest.raises(RuntimeError, match="unknown command"):
        mod.typeset('<span class="arithmatex">\\(\\notacommand x\\)</span>', "bad.md")


@pytest.mark.parametrize("page, model", [
    ("api/parameters", "cpm3prc.params:CPMParameters"),
    ("api/design", "cpm3prc.design.problem:Problem"),
    ("api/design", "cpm3prc.design.optimize:PSOSettings"),
])
def test_api_reference_lists_every_model_field(site: Path, page: str, model: str) -> None:
    """Each pydantic field has a row with its unit and its description (docs/hooks/rst_docstrings.py)."""
    import importlib

    module, name = model.split(":")
    cls = getattr(importlib.import_module(module), name)
    out = (site / page / "index.html").read_text(encoding="utf-8")
    rows = re.findall(r"<tr>(.*?)</tr>", out, re.S)
    missing = []
    for field, info in cls.model_fields.items():
        row = next((r for r in rows if f"<td><code>{field}</code></td>" in r), None)
        description = (info.description or "").rsplit(" [", 1)[0]
        unit = (info.json_schema_extra or {}).get("unit") if isinstance(info.json_schema_extra, dict) else None
        if row is None or html.escape(description, quote=False).split("(")[0].strip()[:25] not in row:
            missing.append(field)
        elif unit and unit != "1" and f"<td>{html.escape(unit, quote=False)}</td>" not in row:
            missing.append(f"{field} (unit {unit})")
    assert not missing, f"{page}: {name} fields without a complete row: {missing}"
