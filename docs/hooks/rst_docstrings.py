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


class RstDocstrings(Extension):
    """Rewrite every docstring with :func:`convert` once the object tree is loaded."""

    def on_object(self, *, obj: Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = convert(obj.docstring.value)
