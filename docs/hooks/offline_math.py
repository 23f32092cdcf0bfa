"""MkDocs hook: typeset every formula at build time, as MathML, so that pages need no network.

``pymdownx.arithmatex`` (``generic: true``) leaves each formula in the page as
``<span class="arithmatex">\\( ... \\)</span>`` (inline) or
``<div class="arithmatex">\\[ ... \\]</div>`` (display), for a script to typeset in the
reader's browser.  That script used to come from a CDN, so offline every page showed raw
TeX.  This hook converts the TeX to MathML with the pure-Python ``latex2mathml`` package
(a dependency of the ``[docs]`` extra) once the page is rendered, including the API pages
that mkdocstrings writes.  Browsers render MathML natively (MathML Core: Chromium 109+,
Firefox, Safari); no script and no font is fetched.

A formula that ``latex2mathml`` cannot convert (or whose command it does not know) fails the build (strict), naming the page
and the TeX, rather than shipping raw TeX silently.
"""

from __future__ import annotations

import html
import re

from latex2mathml.converter import convert

_INLINE = re.compile(r'<span class="arithmatex">\\\((.*?)\\\)</span>', re.S)
_DISPLAY = re.compile(r'<div class="arithmatex">\\\[(.*?)\\\]</div>', re.S)


#: Environments latex2mathml renders badly, rewritten to ones it renders well: ``aligned``
#: (its ``&`` came out as text, on one line) as ``align*``; the matrices with fixed
#: delimiters as ``matrix`` inside stretchy ``\left ... \right`` fences.
_REWRITES = [
    (re.compile(r"\\begin\{aligned\}"), r"\\begin{align*}"),
    (re.compile(r"\\end\{aligned\}"), r"\\end{align*}"),
    *[(re.compile(rf"\\begin\{{{env}\}}(.*?)\\end\{{{env}\}}", re.S),
       rf"\\left{left}\\begin{{matrix}}\1\\end{{matrix}}\\right{right}")
      for env, left, right in (("bmatrix", "[", "]"), ("pmatrix", "(", ")"),
                               ("vmatrix", "|", "|"), ("Bmatrix", r"\\{", r"\\}"))],
]
#: Text a formula must not show: a command latex2mathml passed through, or a literal ``&``.
_LEFTOVER = re.compile(r">(\\[A-Za-z]+|&amp;|&)<")


def _prepare(tex: str) -> str:
    for pattern, repl in _REWRITES:
        tex = pattern.sub(repl, tex)
    return tex


def _mathml(tex: str, display: str, where: str) -> str:
    source = html.unescape(tex).strip()
    try:
        out = convert(_prepare(source), display=display)
    except Exception as exc:  # latex2mathml raises several exception types
        raise RuntimeError(f"{where}: cannot typeset {source!r}: {exc}") from exc
    unknown = _LEFTOVER.findall(out)  # latex2mathml passes unknown commands through as text
    if unknown:
        raise RuntimeError(f"{where}: cannot typeset {source!r}: unknown command(s) or stray "
                           f"alignment {unknown}")
    cls = "arithmatex arithmatex-display" if display == "block" else "arithmatex"
    tag = "div" if display == "block" else "span"
    return f'<{tag} class="{cls}">{out}</{tag}>'


_TAG = re.compile(r"<(/?)([a-zA-Z][a-zA-Z0-9]*)[^>]*>")
_BARE = re.compile(r"\\\((.+?)\\\)")
_VERBATIM = {"pre", "code", "script", "style", "textarea", "math"}


def _bare(page_html: str, where: str) -> str:
    """Typeset the ``\\( ... \\)`` left bare in text, e.g. a heading's entry in the table of
    contents (the toc extension keeps the heading's text, not its arithmatex span).  Text
    inside code, scripts and formulas is left alone, and so are attributes."""
    out, depth, pos = [], 0, 0
    for m in _TAG.finditer(page_html):
        text = page_html[pos:m.start()]
        out.append(text if depth else _BARE.sub(
            lambda f: _mathml(f.group(1), "inline", where), text))
        out.append(m.group(0))
        if m.group(2).lower() in _VERBATIM and not m.group(0).endswith("/>"):
            depth = max(0, depth + (-1 if m.group(1) else 1))
        pos = m.end()
    out.append(page_html[pos:])
    return "".join(out)


def typeset(page_html: str, where: str = "page") -> str:
    """Replace every arithmatex formula in ``page_html`` by its MathML."""
    page_html = _DISPLAY.sub(lambda m: _mathml(m.group(1), "block", where), page_html)
    page_html = _INLINE.sub(lambda m: _mathml(m.group(1), "inline", where), page_html)
    return _bare(page_html, where)


def on_post_page(output: str, page, config) -> str:  # noqa: ANN001 (MkDocs hook signature)
    return typeset(output, page.file.src_path)
