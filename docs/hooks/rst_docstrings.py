"""Griffe extension for the docs build: the reST of cpm3prc's docstrings as Markdown.

The docstrings follow the numpy style with Sphinx markup (``:func:`x```, ``:math:`x```,
``.. math::`` blocks, simple ``====`` tables), which mkdocstrings would show verbatim.
This rewrites them, for the documentation only, into Markdown that the site renders:
code spans, arithmatex ``$...$`` / ``$$...$$`` and pipe tables.  Cross-reference roles
become code spans, not links, so that no unresolvable reference can break a strict build.
"""

from __future__ import annotations

import re

from griffe import Extension, Object

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|obj|exc|const):`(~?)([^`]+)`")
_MATH = re.compile(r":math:`([^`]+)`")
_DIRECTIVE = re.compile(r"^(\s*)\.\. math::\s*(.*)$")
_BORDER = re.compile(r"^\s*=+( +=+)+\s*$")


def _role(m: re.Match) -> str:
    short, target = m.groups()
    return f"`{target.rsplit('.', 1)[-1] if short else target}`"


def _math_blocks(lines: list[str]) -> list[str]:
    out, i = [], 0
    while i < len(lines):
        m = _DIRECTIVE.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent, body = m.group(1), [m.group(2)] if m.group(2).strip() else []
        i += 1
        while i < len(lines) and (not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > len(indent)):
            body.append(lines[i].strip())
            i += 1
        out += ["", indent + "$$", *(indent + b for b in body if b), indent + "$$", ""]
    return out


def _tables(lines: list[str]) -> list[str]:
    out, i = [], 0
    while i < len(lines):
        if not _BORDER.match(lines[i]):
            out.append(lines[i])
            i += 1
            continue
        spans = [m.span() for m in re.finditer(r"=+", lines[i])]
        rows, borders, i = [], 1, i + 1
        while i < len(lines) and borders < 3:
            if _BORDER.match(lines[i]):
                borders += 1
            elif lines[i].strip():
                cells = [lines[i][a:(spans[k + 1][0] if k + 1 < len(spans) else None)].strip()
                         for k, (a, _) in enumerate(spans)]
                if rows and not cells[0] and borders == 2:  # continuation line of the previous row
                    rows[-1] = [f"{p} {c}".strip() for p, c in zip(rows[-1], cells)]
                else:
                    rows.append(cells)
            i += 1
        if not rows:
            continue
        out += ["", "| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(spans)]
        out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows[1:]]
        out.append("")
    return out


def convert(text: str) -> str:
    """The reST of one docstring as Markdown."""
    text = "\n".join(_tables(_math_blocks(text.splitlines())))  # tables first: roles change widths
    text = _MATH.sub(lambda m: f"${m.group(1)}$", text)
    return _ROLE.sub(_role, text)


_SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}\s*$", re.M)
_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


def _runtime(path: str) -> object | None:
    """The live object at dotted ``path`` (module attribute), or None."""
    import importlib

    module, _, name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name, None)
    except Exception:  # not importable at build time: leave the docstring as written
        return None


def _type_name(annotation: object) -> str:
    text = getattr(annotation, "__name__", None) or str(annotation)
    return text.replace("typing.", "")


def fields_table(model: type) -> str:
    """A Markdown table of every field of pydantic ``model``: name, type, SI unit,
    default, allowed range and description (the unit's ``[...]`` removed from it).
    The type and default columns are left out when they are the same for every field."""
    fields = model.model_fields  # type: ignore[attr-defined]
    # Columns that say the same for every field (all float, all required) are left out.
    show_type = len({_type_name(i.annotation) for i in fields.values()}) > 1
    show_default = any(not i.is_required() for i in fields.values())
    head = ["field"] + ["type"] * show_type + ["unit"] + ["default"] * show_default + ["allowed", "description"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, info in fields.items():
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        description = info.description or ""
        unit = str(extra.get("unit", ""))
        m = re.search(r"\s*\[([^\]]+)\]$", description)
        if m:
            unit = unit or m.group(1)
            description = description[: m.start()]
        unit = "–" if unit in ("", "1") else unit
        default = "required" if info.is_required() else f"`{info.default!r}`"
        limits = [f"{sym} {getattr(meta, attr):g}" for meta in info.metadata
                  for attr, sym in _BOUNDS if getattr(meta, attr, None) is not None]
        cells = [f"`{name}`"] + [f"`{_type_name(info.annotation)}`"] * show_type + [unit]
        cells += [default] * show_default + [", ".join(limits) or "–", description.replace("|", "/")]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _with_fields(text: str, model: type) -> str:
    """Insert the fields table before the first numpy section (Examples, Raises, ...)."""
    table = "**Fields** (SI units; generated from the model at build time):\n\n" + fields_table(model)
    m = _SECTION.search(text)
    if m is None:
        return f"{text.rstrip()}\n\n{table}\n"
    return f"{text[:m.start()].rstrip()}\n\n{table}\n\n{text[m.start():]}"


class RstDocstrings(Extension):
    """Rewrite every docstring with :func:`convert` once the object tree is loaded; give
    every pydantic model's docstring the table of its fields (name, type, unit, default,
    range, description), so that the API reference lists all of them."""

    def on_object(self, *, obj: Object, **kwargs) -> None:
        if obj.docstring is None:
            return
        text = convert(obj.docstring.value)
        if obj.is_class:
            live = _runtime(obj.path)
            if isinstance(live, type) and hasattr(live, "model_fields"):
                text = _with_fields(text, live)
        obj.docstring.value = text
