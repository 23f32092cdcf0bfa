"""The import graph runs one way (issue 11): formula kernels -> models -> problem -> studies -> CLI.

Every module of the package is parsed (ast, nothing is imported).  All imports count for the
layering, also the lazy ones inside functions (and, for the formula and model layers, those
under ``if TYPE_CHECKING:``); for cycles, every import that can run: at import time (top level)
and inside functions.
"""

import ast
from pathlib import Path

import pytest

import cpm3prc

PKG = Path(cpm3prc.__file__).parent
#: The formula and model layers.
LOW = ("_kernels", "_validate", "errors", "params", "units", "paper", "flexure", "kinematics", "parasitic",
       "statics", "workspace", "dynamics", "hinges", "network", "stage", "geometry", "mobility", "fe", "fe3d")
#: What those layers must never import.
HIGH = ("problem", "optimize", "pareto", "sweep", "tolerance", "cli", "plot", "report", "adapters", "reproduce")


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
                    every[name] |= targets if name in LOW else set()
                    continue
                every[name] |= targets
                if id(node) not in lazy:
                    top[name] |= targets
    return modules, every, top


MODULES, EVERY, TOP = _graph()


def test_the_graph_sees_the_package():
    assert {"problem", "_kernels", "optimize", "statics"} <= set(MODULES)
    assert "_kernels" in EVERY["statics"] and "problem" in EVERY["optimize"]


@pytest.mark.parametrize("module", [m for m in LOW if m in MODULES])
def test_formula_and_model_layers_import_nothing_above_them(module):
    bad = sorted(t for t in EVERY[module] if t.split(".")[0] in HIGH)
    assert not bad, f"{module} imports {bad}"


def test_kernels_import_nothing_of_the_package():
    assert EVERY["_kernels"] == set()


#: Cycles through lazy imports tolerated (none: issue 12 broke params <-> _validate and params <-> presets).
_KNOWN_LAZY: set[tuple[str, ...]] = set()


def test_no_import_cycles_even_through_lazy_imports():
    """No cycle through any import that can run, also those inside functions (Problem.to_pymoo
    imports adapters lazily; adapters imports Problem only for type checking)."""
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
