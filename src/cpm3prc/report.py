"""A design report: one self-contained HTML page, several designs side by side.

:func:`html_report` writes the parameters, every performance number and each
constraint's margin of one or more designs, in columns, with the figures inlined as
base64 PNG: the page loads nothing from the network (no script, no style sheet, no font,
no image from outside the file).  :func:`performance` and :func:`constraint_margins`
return the same numbers as dictionaries, in SI.

Every number is computed by the library's models, each cited where it is defined:

==========================  =====================================================  ==========
quantity                    computed by                                            source
==========================  =====================================================  ==========
first natural frequency     :func:`cpm3prc.dynamics.natural_frequencies`           Eq. 44
actuation stiffness         :func:`cpm3prc.statics.actuation_stiffness` (Eq. 39)   Eq. 39
workspace edge and volume   :func:`cpm3prc.workspace.workspace_edge`, ``_volume``  Sec. 4.4
resolution                  :func:`cpm3prc.workspace.output_resolution`            Sec. 4.4
peak hinge stress           :func:`cpm3prc.flexure.sigma_max` at full stroke       Eq. 22
yield margin                sigma_y / peak stress                                  Eqs. 21-22
elastic-stroke margin       :func:`cpm3prc.workspace.elastic_stroke_limit` / A_p Q  Eqs. 12-14, 22
buckling load and margin    :func:`cpm3prc.flexure.buckling_load`; stroke at        Eq. 1,
                            buckling P_cr / K over the PZT stroke Q                Sec. 3.2
parasitic translations      :func:`cpm3prc.parasitic.translations` at A_p Q         Eqs. 9-15
constraint margins          :meth:`cpm3prc.design.problem.Problem.evaluate` (-g)           Sec. 7
==========================  =====================================================  ==========

The peak stress is at the full output displacement A_p Q on the shortest of the arms
l, l1 and a, whose hinge turns most (alpha = A_p Q / min(l, l1, a)).  A constraint's
margin is -g of the normalised constraint (:data:`cpm3prc.design.problem.INEQUALITIES`):
positive = satisfied, with that fraction of its limit to spare; negative = violated.

Example::

    from cpm3prc import TABLE1, TABLE2
    from cpm3prc.report import html_report
    html_report({"Table 1": TABLE1, "Table 2": TABLE2}, "report.html")
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import os
import warnings
from pathlib import Path
from typing import IO, Mapping

import numpy as np

from . import __version__, dynamics, flexure, parasitic, statics, units, workspace
from .errors import ParameterError
from .params import CPMParameters
from .design.problem import CONSTRAINT_LABELS, INEQUALITIES, VARIABLES, Problem

__all__ = ["QUANTITIES", "performance", "constraint_margins", "html_report", "html_page"]

def _q(label: str, si_unit: str, unit: str, fmt: str) -> tuple[str, str, str, float, str]:
    """A row of :data:`QUANTITIES`: ``unit`` is a key of :data:`cpm3prc.units.FACTOR`."""
    return label, si_unit, units.label(unit), units.TO_DISPLAY[unit], fmt


#: The performance numbers of :func:`performance`: key -> (label, SI unit, display unit as
#: typeset, factor display-from-SI (:data:`cpm3prc.units.TO_DISPLAY`), format).
QUANTITIES: dict[str, tuple[str, str, str, float, str]] = {
    "f1": _q("first natural frequency (Eq. 44)", "Hz", "Hz", ".4g"),
    "K_act": _q("actuation stiffness K (Eq. 39)", "N/m", "N/um", ".4g"),
    "workspace_edge": _q("workspace cube edge A_p Q (Sec. 4.4)", "m", "um", ".4g"),
    "workspace_volume": _q("workspace volume", "m^3", "mm^3", ".4g"),
    "resolution": _q("platform resolution (Sec. 4.4)", "m", "nm", ".4g"),
    "sigma_peak": _q("peak hinge stress at full stroke (Eq. 22)", "Pa", "MPa", ".4g"),
    "yield_margin": _q("yield margin sigma_y / peak stress", "1", "", ".3f"),
    "elastic_margin": _q("elastic-stroke margin (the problem's n_a) / A_p Q", "1", "", ".3f"),
    "P_cr": _q("buckling load of one hinge (Eq. 1)", "N", "N", ".0f"),
    "buckling_margin": _q("buckling margin: stroke at P_cr over Q (Sec. 3.2)", "1", "", ".3f"),
    "parasitic_e1": _q("parasitic e1 = -u_x at A_p Q (Eq. 9)", "m", "um", ".4g"),
    "parasitic_e2": _q("parasitic e2 at A_p Q (Eq. 10)", "m", "um", ".4g"),
    "parasitic_e3": _q("parasitic e3 at A_p Q (Eq. 11)", "m", "um", ".4g"),
    "parasitic_uz": _q("net parasitic u_z = e2 - e3 at A_p Q (Eq. 15)", "m", "um", ".4g"),
}


def performance(params: CPMParameters, problem: Problem | None = None) -> dict[str, float]:
    """Every performance number of one design, SI units (keys of :data:`QUANTITIES`).

    Parameters
    ----------
    params : CPMParameters
        The design.
    problem : Problem or None
        The design problem it belongs to (e.g. a design file's): its model gives the first
        natural frequency (``model="geometric"``: the geometric masses, l2 = l1/A_p) and its
        ``n_a`` the elastic margin.  Default ``Problem(base=params)``: the paper's model.

    Returns
    -------
    dict of str to float
        ``f1`` [Hz], ``K_act`` [N/m], ``workspace_edge`` [m], ``workspace_volume`` [m^3],
        ``resolution`` [m], ``sigma_peak`` [Pa], ``yield_margin`` [-], ``elastic_margin``
        [-], ``P_cr`` [N], ``buckling_margin`` [-], ``parasitic_e1`` .. ``parasitic_uz`` [m].
    """
    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    problem = _check_problem(problem, params)
    d_out = params.amplification * params.stroke  # full output displacement [m]
    K = statics.actuation_stiffness(params, "eq39")
    alpha = d_out / min(params.l, params.l1, params.a)
    with warnings.catch_warnings():  # a design outside Eq. 20's range still gets its numbers
        warnings.simplefilter("ignore")
        sigma = float(flexure.sigma_max(params.E, params.t, params.r, alpha))
        e = parasitic.translations(params, d_out)
        out = {
            "f1": (float(np.min(dynamics.natural_frequencies(params))) if problem.model == "paper"
                   else float(np.ravel(problem.frequency(_x_mm(params)))[0])),
            "K_act": float(K),
            "workspace_edge": float(workspace.workspace_edge(params)),
            "workspace_volume": float(workspace.workspace_volume(params)),
            "resolution": float(workspace.output_resolution(params)),
            "sigma_peak": sigma,
            "yield_margin": params.sigma_y / sigma,
            "elastic_margin": float(workspace.elastic_stroke_limit(params, problem.n_a)) / d_out,
            "P_cr": float(flexure.buckling_load(params)),
            "buckling_margin": float(flexure.buckling_stroke(params, K)) / params.stroke,
        }
    out |= {"parasitic_e1": float(e.e1), "parasitic_e2": float(e.e2), "parasitic_e3": float(e.e3),
            "parasitic_uz": float(e.u_z)}
    return out


def _check_problem(problem, params: CPMParameters) -> Problem:
    if problem is None:
        return Problem(base=params)
    if not isinstance(problem, Problem):
        raise ParameterError(f"problem must be a cpm3prc.design.problem.Problem, got {type(problem).__name__}")
    return problem


def _x_mm(params: CPMParameters) -> np.ndarray:
    return np.array([getattr(params, k) * units.TO_DISPLAY["mm"] for k in VARIABLES])


def constraint_margins(params: CPMParameters, problem: Problem | None = None) -> dict[str, float]:
    """Each Section 7 constraint's margin for one design: -g, positive where satisfied [-].

    Parameters
    ----------
    params : CPMParameters
        The design.
    problem : Problem or None
        The problem whose constraints are checked; default ``Problem(base=params)`` (the
        paper's targets, bounds and factors, the design's own material and PZT).

    Returns
    -------
    dict of str to float
        The inequalities of :data:`cpm3prc.design.problem.INEQUALITIES`, then ``l1_equals_a``
        (-|l1 - a| / a) and ``bounds`` (-largest normalised distance outside the bounds).
    """
    problem = _check_problem(problem, params)
    x = _x_mm(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, g = problem.evaluate(x)
    out = {name: -float(gi) for name, gi in zip(INEQUALITIES, np.atleast_1d(g))}
    out["l1_equals_a"] = -abs(float(problem.equality(x)[0])) / float(x[0])
    out["bounds"] = -float(problem.bound_violation(x))
    return {k: v + 0.0 for k, v in out.items()}  # + 0.0: no "-0" for a constraint met exactly


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figures(designs: Mapping[str, CPMParameters],
             margins: Mapping[str, Mapping[str, float]]) -> list[tuple[str, str]]:
    from . import plot

    out = [("Margin of each Section 7 constraint, designs side by side", _png(plot.margins(margins)))]
    for name, params in designs.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fig = plot.parasitic_motion(params, name=name)
        out.append((f"{name}: parasitic translations vs output displacement (PRB model, Eqs. 9-15)",
                    _png(fig)))
    return out


def _td(value: float, fmt: str, factor: float, key: str, design: str, cls: str = "") -> str:
    shown = format(value * factor, fmt)
    c = f' class="{cls}"' if cls else ""
    return (f'<td{c} data-key="{html.escape(key)}" data-design="{html.escape(design)}" '
            f'data-si="{value!r}">{html.escape(shown)}</td>')


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 80em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .5em 0; }
th, td { border: 1px solid #ccc; padding: .3em .7em; }
td[data-si] { text-align: right; font-variant-numeric: tabular-nums; }
th { background: #f2f2f2; text-align: left; }
td.bad { background: #fde2e2; color: #900; font-weight: bold; }
td.ok { background: #e6f4ea; }
.unit { color: #666; }
figure { display: inline-block; margin: .5em 1em .5em 0; }
figcaption { font-size: .9em; color: #444; }
"""


def html_report(designs: Mapping[str, CPMParameters], path: str | os.PathLike, *,
                title: str = "cpm3prc design report", figures: bool = True,
                problem: Problem | Mapping[str, Problem] | None = None) -> Path:
    """Write one self-contained HTML page comparing ``designs`` side by side.

    The page is :func:`html_page`; it is written atomically (no partial file at ``path``).

    Parameters
    ----------
    designs : Mapping[str, CPMParameters]
        Name -> design, one column each, in order (e.g. ``{"Table 2": TABLE2}``).
    path : str or os.PathLike
        The HTML file to write (its directory must exist).
    title : str
        Page title.
    figures : bool
        Inline the figures (base64 PNG; needs matplotlib, the ``[plot]`` extra).
    problem : Problem or None
        Problem whose constraints are checked; default each design's own
        ``Problem(base=design)``.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ParameterError
        For no design, or a value that is not a CPMParameters.
    """
    from ._io import write_atomic

    page = html_page(designs, title=title, figures=figures, problem=problem).encode("utf-8")

    def write(fh: IO[bytes]) -> None:
        fh.write(page)

    out = Path(path)
    write_atomic(out, write)
    return out


def html_page(designs: Mapping[str, CPMParameters], *, title: str = "cpm3prc design report",
              figures: bool = True, problem: Problem | Mapping[str, Problem] | None = None) -> str:
    """The self-contained HTML page of :func:`html_report`, as a string.

    Parameters
    ----------
    designs : Mapping[str, CPMParameters]
        Name -> design, one column each, in order.
    title : str
        Page title.
    figures : bool
        Inline the figures (base64 PNG; needs matplotlib, the ``[plot]`` extra).
    problem : Problem, Mapping[str, Problem] or None
        Problem whose model and constraints each design is judged by: one for all, or one per
        design name (e.g. each design file's own); default each design's own
        ``Problem(base=design)``, the paper's model.  The page names each design's model.

    Returns
    -------
    str
        The page.

    Raises
    ------
    ParameterError
        For no design, or a value that is not a CPMParameters.
    """
    designs = dict(designs)
    if not designs:
        raise ParameterError("designs is empty: give at least one {name: CPMParameters}")
    for name, d in designs.items():
        if not isinstance(d, CPMParameters):
            raise ParameterError(f"design {name!r} is a {type(d).__name__}, not a CPMParameters")
    names = list(designs)
    given = {n: (problem.get(n) if isinstance(problem, Mapping) else problem) for n in names}
    problems: dict[str, Problem] = {n: _check_problem(p, designs[n]) for n, p in given.items()}
    head = "".join(f"<th>{html.escape(n)}<br><small>model: {html.escape(problems[n].model)}</small></th>"
                   for n in names)
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>",
             f"<p>cpm3prc {html.escape(__version__)}, {_dt.date.today().isoformat()}. "
             "Models of Li &amp; Xu, J Intell Robot Syst 55:377-402 (2009). Every number is "
             "computed by the library; <code>data-si</code> holds its SI value.</p>"]

    # parameters, display units
    parts.append(f"<h2>Parameters</h2><table><tr><th>field</th><th>unit</th>{head}</tr>")
    for field, info in CPMParameters.model_fields.items():
        unit, factor = CPMParameters.display_unit(field)
        desc = (info.description or "").rsplit(" [", 1)[0]
        cells = "".join(_td(getattr(designs[n], field), ".6g", 1.0 / factor, field, n) for n in names)
        parts.append(f"<tr><th title='{html.escape(desc)}'>{field}</th>"
                     f"<td class='unit'>{html.escape(unit)}</td>{cells}</tr>")
    parts.append("</table>")

    # performance
    perf = {n: performance(designs[n], problems[n]) for n in names}
    parts.append(f"<h2>Performance</h2><table><tr><th>quantity</th><th>unit</th>{head}</tr>")
    for key, (label, _, unit, factor, fmt) in QUANTITIES.items():
        row = []
        for n in names:
            v = perf[n][key]
            cls = ("bad" if v < 1.0 else "ok") if key.endswith("_margin") else ""
            row.append(_td(v, fmt, factor, key, n, cls))
        parts.append(f"<tr><th>{html.escape(label)}</th><td class='unit'>{html.escape(unit)}</td>"
                     f"{''.join(row)}</tr>")
    parts.append("</table><p>Margins are ratios: above 1 is safe, below 1 (red) is not.</p>")

    # constraints
    margins = {n: constraint_margins(designs[n], problems[n]) for n in names}
    parts.append("<h2>Constraints of Section 7: margin -g</h2>"
                 f"<table><tr><th>constraint</th><th>unit</th>{head}</tr>")
    for key, text in CONSTRAINT_LABELS.items():
        cells = "".join(_td(margins[n][key], "+.4f", 1.0, key, n,
                            "bad" if margins[n][key] < -1e-9 else "ok") for n in names)
        parts.append(f"<tr><th>{html.escape(text)}</th><td class='unit'>–</td>{cells}</tr>")
    parts.append("</table><p>Positive: satisfied, with that fraction of the limit to spare; "
                 "negative (red): violated.</p>")

    if figures:
        parts.append("<h2>Figures</h2>")
        for caption, data in _figures(designs, margins):
            parts.append(f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)
