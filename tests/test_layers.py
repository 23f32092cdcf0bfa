"""The import graph runs one way, and the folders show it (issue 17).

Layers, each importing only from itself and the layers below it:

    paper (the flat modules at the top of the package) -> solid -> compliance -> fem
    -> design -> reports, plots, reproduce and the CLI

Every module of the package is parsed (ast, nothing is imported).  Every import counts for
the layering: at import time, lazy ones inside functions, and those under
``if TYPE_CHECKING:``; for cycles, every import that can run.  docs/api/index.md draws the
same layers (a test below reads its table).
"""

import ast
from pathlib import Path

import pytest

import cpm3prc

PKG = Path(cpm3prc.__file__).parent
#: The docs of this checkout (beside the tests; the package may be installed elsewhere, not editable).
API_DOCS = Path(__file__).resolve().parents[1] / "docs" / "api"
#: The layers, bottom first: a package, or the flat modules of the paper's models ("").
LAYERS = ("", "solid", "compliance", "fem", "design", "top")
#: Modules of the top layer (reports, plots, reproduce and the CLI; "" is the package face).
TOP_LAYER = ("reproduce", "report", "plot", "cli", "__main__")


def layer(module: str) -> int:
    """Index in :data:`LAYERS` of a module named below cpm3prc ("" is the package itself)."""
    head = module.split(".")[0] if module else ""
    if head in TOP_LAYER:
        return LAYERS.index("top")
    if head in LAYERS:
        return LAYERS.index(head)
    return 0


def _name(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _resolve(module: str, node: ast.ImportFrom | ast.Import, is_pkg: bool) -> list[str]:
    """Package-internal modules an import statement names (relative to ``module``)."""
    if isinstance(node, ast.Import):
        return [a.name.split(".", 1)[1] for a in node.names if a.name.startswith("cpm3prc.")]
    if node.level == 0:
        if not (node.module or "").startswith("cpm3prc"):
            return []
        base = (node.module or "").split(".")[1:]
    else:
        here = module.split(".") if module else []
        pkg = here if is_pkg else here[:-1]
        base = pkg[: len(pkg) - (node.level - 1)] + ((node.module or "").split(".") if node.module else [])
    if node.module is None or node.level and not node.module:
        return [".".join(base + [a.name]) for a in node.names]  # from . import x: x may be a module
    return [".".join(base)] + [".".join(base + [a.name]) for a in node.names]


def _graph():
    modules = {_name(p): p for p in PKG.rglob("*.py")}
    every, top = {}, {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        is_pkg = path.name == "__init__.py"
        lazy, typing_only = set(), set()
        for node in ast.walk(tree):
            is_typing = isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) or is_typing:
                for sub in ast.walk(node):
                    if isinstance(sub, (ast.Import, ast.ImportFrom)):
                        (typing_only if is_typing else lazy).add(id(sub))
        every[name], top[name] = set(), set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                targets = {t for t in _resolve(name, node, is_pkg) if t in modules and t != name}
                if id(node) in typing_only:  # never runs; the layering still counts it
                    every[name] |= targets
                    continue
                every[name] |= targets
                if id(node) not in lazy:
                    top[name] |= targets
    return modules, every, top


MODULES, EVERY, TOP = _graph()


def test_the_graph_sees_the_package():
    assert {"design.problem", "_kernels", "design.optimize", "statics", "solid.construction"} <= set(MODULES)
    assert "_kernels" in EVERY["statics"] and "design.problem" in EVERY["design.optimize"]
    assert {layer(m) for m in MODULES} == set(range(len(LAYERS)))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_import_stays_in_its_layer_or_below(module):
    """No import runs back up a layer, lazy and type-checking imports included."""
    bad = sorted(t for t in EVERY[module] if layer(t) > layer(module))
    assert not bad, f"{module} (layer {LAYERS[layer(module)]!r}) imports {bad} from above"


def test_the_paper_layer_imports_nothing_of_the_design_tool():
    paper = [m for m in MODULES if layer(m) == 0]
    assert {"flexure", "kinematics", "parasitic", "workspace", "statics", "dynamics"} <= set(paper)
    for m in paper:
        assert all(layer(t) == 0 for t in EVERY[m]), (m, EVERY[m])


def test_the_api_page_draws_the_same_layers():
    """docs/api/index.md lists every public module once, in the row of its layer."""
    import re

    page = (API_DOCS / "index.md").read_text()
    rows = [line for line in page.splitlines() if line.startswith("| ") and "`cpm3prc" in line]
    listed = {}
    for k, row in enumerate(rows):
        for name in re.findall(r"`cpm3prc(?:\.([\w.]+))?`", row):
            listed[name] = k
    public = sorted(m for m in MODULES if m and not any(p.startswith("_") for p in m.split("."))
                    and not m.startswith("cli.") and m != "__main__")
    missing = [m for m in public if m not in listed]
    assert not missing, f"docs/api/index.md does not list {missing}"
    for a in public:  # rows run bottom layer first, and a row holds one layer
        for b in public:
            if layer(a) < layer(b):
                assert listed[a] < listed[b], f"{a} is listed after {b}, which is a layer above it"


def test_every_public_module_is_in_the_api_reference():
    """Each public module (the CLI's subcommand modules too) has a ``::: cpm3prc.<module>``
    directive on one of the docs/api pages, so its docstrings are rendered."""
    import re

    files = sorted(API_DOCS.glob("*.md"))
    assert len(files) >= 7, f"the API pages are not at {API_DOCS}"
    pages = "\n".join(p.read_text() for p in files)
    documented = set(re.findall(r"^::: cpm3prc(?:\.([\w.]+))?\s*$", pages, re.M))
    public = sorted(m for m in MODULES if not any(p.startswith("_") for p in m.split(".")) and m != "__main__")
    missing = [m or "cpm3prc" for m in public if m not in documented]
    assert not missing, f"no '::: cpm3prc.<module>' directive in docs/api/*.md for {missing}"


def test_kernels_import_nothing_of_the_package():
    assert EVERY["_kernels"] == set()


#: Cycles through lazy imports tolerated (none: issue 12 broke params <-> _validate and params <-> presets).
_KNOWN_LAZY: set[tuple[str, ...]] = set()


def test_no_import_cycles_even_through_lazy_imports():
    """No cycle through any import that can run, also those inside functions."""
    assert {tuple(c) for c in _cycles(EVERY)} <= _KNOWN_LAZY, _cycles(EVERY)


def _cycles(graph):
    seen, stack, cycles = set(), [], []

    def visit(m):
        if m in stack:
            cycles.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for t in sorted(graph[m]):
            if t.startswith(m + "."):  # a package importing its own submodule is no cycle
                continue
            visit(t)
        stack.pop()

    for m in sorted(graph):
        visit(m)
    return cycles


def test_no_import_cycles():
    cycles = _cycles(TOP)  # the imports that run when a module is imported
    assert not cycles, cycles
