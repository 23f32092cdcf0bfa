"""A design report: one self-contained HTML page, designs and models side by side.

:func:`html_report` writes, for one or more designs, the parameters, every performance
number and each constraint's margin in **one column per design and model**, each column
labelled with the model that computed it; a model that does not compute a quantity
shows a dash, never another model's number.  The models (:data:`COLUMN_MODELS`):

==============  ======================================================================
``paper``       the paper's pseudo-rigid-body (PRB) model: Eq. 39 with the hinge of
                Eq. 27, l2 by the problem's ``l2_rule``, the masses of Eq. 38 with the
                identified constants (:mod:`cpm3prc.design.identify`)
``geometric``   Eq. 39 with the exact hinges, l2 = l1 / A_p, the masses of the
                parametric solid (``Problem(model="geometric")``)
``network``     the compliance network of the whole stage built from its solid
                (:func:`cpm3prc.compliance.stage.analyse` and ``modes``, their defaults)
``fe3d``        a saved 3D finite-element result of the same design
                (:class:`cpm3prc.fem.stage3d.Stage3DResult`), where one is given
==============  ======================================================================

The page also holds the drawing of each design (:func:`cpm3prc.plot.geometry`), a quick
Monte-Carlo tolerance study under the paper's wire-EDM tolerance (t within
:data:`cpm3prc.design.tolerance.WIRE_EDM_T`, :func:`cpm3prc.design.tolerance.study`)
under each model of the design problem, the warnings the models raised, and marks the
constraints at zero margin (within :data:`ACTIVE_TOL`) as *active*.  Figures are inlined
as base64 PNG: the page loads nothing from the network (no script, no style sheet, no
font, no image from outside the file).

Every number is computed by the library's models, each cited where it is defined:

==========================  =====================================================  ==========
quantity                    computed by (PRB models)                               source
==========================  =====================================================  ==========
first natural frequency     :meth:`cpm3prc.design.problem.Problem.outputs`         Eq. 44
actuation stiffness         the same, ``K_eq39``                                   Eq. 39
workspace edge and volume   A_p Q, (A_p Q)^3                                       Sec. 4.4
resolution                  A_p times the PZT resolution                           Sec. 4.4
peak hinge stress           :func:`cpm3prc.flexure.sigma_max` at full stroke       Eq. 22
yield margin                sigma_y / peak stress                                  Eqs. 21-22
elastic-stroke margin       :func:`cpm3prc.workspace.elastic_stroke_limit` / A_p Q  Eqs. 12-14, 22
buckling load and margin    :func:`cpm3prc.flexure.buckling_load`; stroke at        Eq. 1,
                            buckling P_cr / K over the PZT stroke Q                Sec. 3.2
parasitic translations      :func:`cpm3prc.parasitic.translations` at A_p Q         Eqs. 9-15
constraint margins          :meth:`cpm3prc.design.problem.Problem.evaluate` (-g)   Sec. 7
==========================  =====================================================  ==========

The network's and the FE's stiffness, amplification, parasitic motion (PZT 2 at full
stroke) and frequency are their own (linear models: no 1 - cos shortening).  A
constraint's margin is -g of the normalised constraint
(:data:`cpm3prc.design.problem.INEQUALITIES`): positive = satisfied, with that fraction
of its limit to spare; negative = violated.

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
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from . import __version__, flexure, parasitic, units, workspace
from . import _validate as v
from .design.problem import (
    CONSTRAINT_LABELS,
    FIT_LABELS,
    INEQUALITIES,
    PROBLEM_MODELS,
    VARIABLES,
    Problem,
)
from .errors import ParameterError
from .params import CPMParameters

__all__ = [
    "ACTIVE_TOL",
    "COLUMN_MODELS",
    "MODEL_LABELS",
    "QUANTITIES",
    "TOLERANCE_SAMPLES",
    "assess",
    "constraint_margins",
    "html_page",
    "html_report",
    "margin_class",
    "performance",
    "side_by_side",
    "tolerance_summary",
]

#: The models of the report's columns (see the module docstring), in column order.
COLUMN_MODELS = ("paper", "geometric", "network", "fe3d")
#: Each column model's label on the page.
MODEL_LABELS = {"paper": "paper PRB", "geometric": "geometric", "network": "compliance network",
                "fe3d": "3D FE"}
#: What each column model is, as the page's legend says it.
MODEL_NOTES = {
    "paper": "the paper's pseudo-rigid-body model: Eq. 39 with the hinge of Eq. 27, the masses of Eq. 38 "
             "with two constants identified from the paper's results",
    "geometric": "Eq. 39 with the exact hinges, l2 = l1 / A_p, the masses of the parametric solid; "
                 "no identified constant",
    "network": "the compliance network of the whole stage built from its solid (cpm3prc.compliance.stage "
               "with its defaults: hinge model {hinge}, links {links}), its modes with the solid's masses",
    "fe3d": "a saved 3D finite-element result of this design (quadratic tetrahedra, scikit-fem)",
}
#: A constraint whose margin -g is within +-ACTIVE_TOL (a fraction of its limit) is *active*.
ACTIVE_TOL = 1e-3
#: The models of the design problem whose tolerance study the report runs: the closed-form ones.  The
#: network model's Monte Carlo solves one network per sample (minutes per thousand samples on two
#: cores): ``cpm3prc tolerance --design-file`` runs it.
TOLERANCE_MODELS = ("paper", "geometric")
#: Samples of the report's quick tolerance study (the standard error of a probability p is
#: sqrt(p (1 - p) / n) <= 0.005 at 1e4).
TOLERANCE_SAMPLES = 10_000


def _q(label: str, si_unit: str, unit: str, fmt: str) -> tuple[str, str, str, float, str]:
    """A row of :data:`QUANTITIES`: ``unit`` is a key of :data:`cpm3prc.units.FACTOR`."""
    return label, si_unit, units.label(unit), units.TO_DISPLAY[unit], fmt


#: The performance numbers of :func:`performance`: key -> (label, SI unit, display unit as
#: typeset, factor display-from-SI (:data:`cpm3prc.units.TO_DISPLAY`), format).  A model
#: gives the keys it computes (:func:`performance`), the page a dash for the others.
QUANTITIES: dict[str, tuple[str, str, str, float, str]] = {
    "f1": _q("first natural frequency", "Hz", "Hz", ".4g"),
    "K_act": _q("actuation stiffness K (PZT 2)", "N/m", "N/mm", ".4g"),
    "amplification": _q("amplification A_p (PRB models: the design's input)", "1", "", ".4g"),
    "l2_used": _q("input arm l2 the model uses", "m", "mm", ".4g"),
    "mass": _q("effective mass M (Eq. 38)", "kg", "kg", ".4g"),
    "workspace_edge": _q("workspace cube edge A_p Q (Sec. 4.4)", "m", "um", ".4g"),
    "workspace_volume": _q("workspace volume", "m^3", "mm^3", ".4g"),
    "resolution": _q("platform resolution (Sec. 4.4)", "m", "nm", ".4g"),
    "sigma_peak": _q("peak hinge stress at full stroke (PRB: Eq. 22)", "Pa", "MPa", ".4g"),
    "yield_margin": _q("yield margin sigma_y / peak stress", "1", "", ".3f"),
    "elastic_margin": _q("elastic-stroke margin (the problem's n_a) / A_p Q", "1", "", ".3f"),
    "P_cr": _q("buckling load of one hinge (Eq. 1)", "N", "N", ".0f"),
    "buckling_margin": _q("buckling margin: stroke at P_cr / K over Q (Sec. 3.2)", "1", "", ".3f"),
    "parasitic_ux": _q("parasitic u_x, PZT 2 at full stroke (PRB: -e1, Eq. 9)", "m", "um", ".4g"),
    "parasitic_uz": _q("parasitic u_z, PZT 2 at full stroke (PRB: e2 - e3, Eq. 15)", "m", "um", ".4g"),
    "parasitic_e1": _q("parasitic e1 at A_p Q (Eq. 9)", "m", "um", ".4g"),
    "parasitic_e2": _q("parasitic e2 at A_p Q (Eq. 10)", "m", "um", ".4g"),
    "parasitic_e3": _q("parasitic e3 at A_p Q (Eq. 11)", "m", "um", ".4g"),
    "parasitic_theta": _q("largest parasitic rotation, PZT 2 at full stroke", "rad", "deg", ".3g"),
}


def _check_params(params) -> CPMParameters:
    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    return params


def _check_problem(problem, params: CPMParameters) -> Problem:
    if problem is None:
        return Problem(base=params)
    if not isinstance(problem, Problem):
        raise ParameterError(f"problem must be a cpm3prc.design.problem.Problem, got {type(problem).__name__}")
    return problem.replace(base=params)


def _model_problem(problem: Problem, model: str) -> Problem:
    """``problem`` (the design's own: targets, factors, l2 rule) under PRB ``model`` (another model
    without the design's FE correction: that maps the design's own model only)."""
    return problem if problem.model == model else problem.replace(model=model, fe_correction=None)


def model_label(model: str, problem: Problem | None = None) -> str:
    """The column label of ``model`` (:data:`MODEL_LABELS`); the design's own model with an FE
    correction (:class:`cpm3prc.design.correction.FECorrection`) says so, with its level and margin."""
    label = MODEL_LABELS.get(model, model)
    c = problem.fe_correction if problem is not None and problem.model == model else None
    if c is None:
        return label
    return label + f" + 3D FE correction (level {c.level}, margin {c.margin:g})"


def _x_mm(params: CPMParameters) -> np.ndarray:
    return np.array([getattr(params, k) * units.TO_DISPLAY["mm"] for k in VARIABLES])


def performance(params: CPMParameters, model: str = "paper", *, problem: Problem | None = None,
                fe=None) -> dict[str, float]:
    """The performance numbers one model gives for one design, SI (keys of :data:`QUANTITIES`).

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    model : str
        One of :data:`COLUMN_MODELS`: ``"paper"`` or ``"geometric"`` (the PRB readings of the
        problem), ``"network"`` (the compliance network of the stage's solid) or ``"fe3d"``
        (a saved 3D FE result, ``fe``).
    problem : Problem or None
        The design problem the design belongs to (e.g. its design file's): its ``n_a``, its
        ``l2_rule`` for the paper model.  Default ``Problem(base=params)``, the paper's.
    fe : cpm3prc.fem.stage3d.Stage3DResult or None
        With ``model="fe3d"``: the FE result of this design (its design must be ``params``).

    Returns
    -------
    dict of str to float
        Only the quantities the model computes: ``f1`` [Hz], ``K_act`` [N/m],
        ``amplification`` [-], ``l2_used`` [m], ``mass`` [kg], ``workspace_edge`` [m],
        ``workspace_volume`` [m^3], ``resolution`` [m], ``sigma_peak`` [Pa], the margins
        [-], ``P_cr`` [N], the parasitic translations [m] and rotation [rad].
    """
    params = _check_params(params)
    v.choice("model", model, COLUMN_MODELS)
    problem = _check_problem(problem, params)
    if model in ("paper", "geometric"):
        return _prb(params, _model_problem(problem, model))
    if model == "network":
        return _corrected(_network(params), params, problem)
    if fe is None:
        raise ParameterError("model='fe3d' needs fe, a saved 3D FE result of this design (cpm3prc fe --out)")
    return _fe(params, fe)


def _prb(params: CPMParameters, problem: Problem) -> dict[str, float]:
    out = {k: float(np.ravel(val)[0]) for k, val in problem.outputs(
        params.model_dump(), ("K_eq39", "f_mech", "mass")).items()}
    K = out["K_eq39"]
    d_out = params.amplification * params.stroke  # full output displacement [m]
    alpha = d_out / min(params.l, params.l1, params.a)
    with warnings.catch_warnings():  # a design outside Eq. 20's range still gets its numbers
        warnings.simplefilter("ignore")
        sigma = float(flexure.sigma_max(params.E, params.t, params.r, alpha))
        e = parasitic.translations(params, d_out)
        elastic = float(workspace.elastic_stroke_limit(params, problem.n_a)) / d_out
        buckling = float(flexure.buckling_stroke(params, K)) / params.stroke
    lever = problem.l2_rule == "lever"
    return {
        "f1": out["f_mech"], "K_act": K, "amplification": params.amplification,
        "l2_used": params.l1 / params.amplification if lever else params.l2, "mass": out["mass"],
        **_stroke(params, params.amplification),
        "sigma_peak": sigma, "yield_margin": params.sigma_y / sigma, "elastic_margin": elastic,
        "P_cr": float(flexure.buckling_load(params)), "buckling_margin": buckling,
        "parasitic_ux": float(e.u_x), "parasitic_uz": float(e.u_z),
        "parasitic_e1": float(e.e1), "parasitic_e2": float(e.e2), "parasitic_e3": float(e.e3),
    }


def _stroke(params: CPMParameters, amplification: float) -> dict[str, float]:
    edge = amplification * params.stroke
    return {"workspace_edge": edge, "workspace_volume": edge ** 3,
            "resolution": amplification * params.pzt_resolution}


def _rigid_motion(K: float, amp: float, par: Mapping[str, float], params: CPMParameters) -> dict[str, float]:
    """The rows a network or FE result gives: stiffness, amplification, stroke, parasitic motion."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        buckling = float(flexure.buckling_stroke(params, K)) / params.stroke
    return {"K_act": K, "amplification": amp, "l2_used": params.l1 / params.amplification,
            **_stroke(params, amp), "P_cr": float(flexure.buckling_load(params)), "buckling_margin": buckling,
            "parasitic_ux": par["u_x"], "parasitic_uz": par["u_z"],
            "parasitic_theta": max(abs(par[k]) for k in ("theta_x", "theta_y", "theta_z"))}


def _network(params: CPMParameters) -> dict[str, float]:
    from . import solid
    from .compliance import stage

    geom = solid.build(params)
    res = stage.analyse(params, geometry=geom)
    modes = stage.modes(params, 1, geometry=geom)
    return {"f1": float(modes.frequencies[0]),
            **_rigid_motion(float(res.actuation_stiffness[1]), float(res.amplification[1]),
                            res.parasitic_at_full_stroke(1), params)}


def _corrected(perf: dict[str, float], params: CPMParameters, problem: Problem) -> dict[str, float]:
    """The network's numbers under the problem's FE correction, when it has one (the model the design
    was designed with): stiffness, first frequency and the stroke's rows scaled by its terms."""
    c = problem.fe_correction if problem.model == "network" else None
    if c is None:
        return perf
    cK, cf, cd, _ = (float(np.ravel(x)[0]) for x in c.terms(*(getattr(params, n) for n in VARIABLES)))
    out = dict(perf)
    out.update(K_act=perf["K_act"] * cK, f1=perf["f1"] * cf, amplification=perf["amplification"] * cd,
               **_stroke(params, perf["amplification"] * cd))
    return out


def _fe(params: CPMParameters, fe) -> dict[str, float]:
    design = getattr(fe, "design", None)
    if not isinstance(design, Mapping):
        raise ParameterError(f"fe must be a cpm3prc.fem.stage3d.Stage3DResult, got {type(fe).__name__}")
    # every field the FE result records but l2 (the solid builds the lever with l2 = l1 / A_p)
    for name in [*VARIABLES, *(k for k in design if k in CPMParameters.model_fields and k not in VARIABLES)]:
        if name != "l2" and not np.isclose(float(design.get(name, np.nan)), getattr(params, name), rtol=1e-9, atol=0.0):
            unit, factor = CPMParameters.display_unit(name)
            raise ParameterError(
                f"the 3D FE result is of another design: its {name} = {float(design.get(name, np.nan)) / factor:g} "
                f"{unit}, the design's {getattr(params, name) / factor:g} {unit}")
    sigma = float(np.max(fe.von_mises_max))
    return {"f1": float(fe.frequencies[0]), "sigma_peak": sigma, "yield_margin": params.sigma_y / sigma,
            **_rigid_motion(float(fe.actuation_stiffness[1]), float(fe.amplification[1]),
                            fe.parasitic_at_full_stroke(1), params)}


#: The rows of :func:`side_by_side` (what every model of the stage gives).
SIDE_BY_SIDE = ("K_act", "amplification", "workspace_edge", "resolution", "f1", "parasitic_ux", "parasitic_uz")


def side_by_side(columns: Mapping[str, Mapping[str, float]], keys=SIDE_BY_SIDE, *,
                 own: str | None = None, labels: Mapping[str, str] | None = None) -> list[str]:
    """Lines of a text table: one row per quantity ``keys``, one column per model.

    ``columns``: model name (a key of :data:`MODEL_LABELS`) -> its :func:`performance`;
    ``own``: the column of the model the design was designed with (marked so); ``labels``: column ->
    label where it is not :data:`MODEL_LABELS`' (e.g. :func:`model_label`'s).  A model that does not
    give a quantity shows "-"; display units as the page's.
    """
    from ._text import text_table

    head = ["quantity", "unit", *((labels or {}).get(m, MODEL_LABELS.get(m, m)) + (" (designed with)" if m == own else "")
                                  for m in columns)]
    body = []
    for key in keys:
        label, _, unit, factor, fmt = QUANTITIES[key]
        body.append([label, unit.replace("µ", "u"),
                     *(format(perf[key] * factor, fmt) if key in perf else "-" for perf in columns.values())])
    return text_table(head, body)


def beside_designed_with(columns: Mapping[str, Mapping[str, float]], own_model: str, own: Mapping[str, float],
                         problem: Problem | None = None) -> list[str]:
    """:func:`side_by_side` of ``columns`` with the column of the model the design was designed with
    (``own``, its :func:`performance` under ``problem``) added and marked; keyed apart from the plain
    model's column when ``problem`` carries an FE correction, and labelled by :func:`model_label`."""
    key = own_model if problem is None or problem.fe_correction is None else own_model + "+fe"
    return side_by_side({**columns, key: own}, own=key, labels={key: model_label(own_model, problem)})


def constraint_margins(params: CPMParameters, problem: Problem | None = None) -> dict[str, float]:
    """Each Section 7 constraint's margin for one design under ``problem``'s model: -g [-].

    Parameters
    ----------
    params : CPMParameters
        The design.
    problem : Problem or None
        The problem whose constraints are checked (its model, targets and factors, with
        ``base=params``); default ``Problem(base=params)`` (the paper's).

    Returns
    -------
    dict of str to float
        The inequalities of :data:`cpm3prc.design.problem.INEQUALITIES`, then ``l1_equals_a``
        (-|l1 - a| / a) and ``bounds`` (the smallest normalised distance to a bound, (x - xl)
        or (xu - x) over (xu - xl): 0 at a bound, negative outside); positive where satisfied.
    """
    problem = _check_problem(problem, _check_params(params))
    x = _x_mm(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, g = problem.evaluate(x)
    out = {name: -float(gi) for name, gi in zip(problem.inequalities, np.atleast_1d(g))}  # with a solid: its fit rules
    out["l1_equals_a"] = -abs(float(problem.equality(x)[0])) / float(x[0])
    lo, hi = problem.bounds_mm
    out["bounds"] = float(np.min(np.minimum(x - lo, hi - x) / (hi - lo)))  # = -bound_violation outside
    return {k: val + 0.0 for k, val in out.items()}  # + 0.0: no "-0" for a constraint met exactly


def tolerance_summary(params: CPMParameters, problem: Problem | None = None, *,
                      samples: int = TOLERANCE_SAMPLES, seed: int = 0) -> dict[str, Any]:
    """P(violation) of each constraint under the paper's wire-EDM tolerance, one model.

    A Monte Carlo of :func:`cpm3prc.design.tolerance.study` with t uniform within
    +- :data:`~cpm3prc.design.tolerance.WIRE_EDM_T` [m], ``samples`` samples, under
    ``problem``'s model (default the paper's problem).

    Returns
    -------
    dict
        ``model``, ``tolerance`` (text, mm), ``samples``, ``seed``, ``p_violation``
        (constraint -> probability), ``p_any_violation``, ``n_invalid``.
    """
    from .design import tolerance as T

    problem = _check_problem(problem, _check_params(params))
    res = T.study(params, {"t": T.Uniform(T.WIRE_EDM_T)}, samples=samples, seed=seed, problem=problem,
                  sensitivity_fields=[])
    return {"model": problem.model, "tolerance": f"t +-{T.WIRE_EDM_T * units.TO_DISPLAY['mm']:g} mm, uniform",
            "samples": res.n_samples, "seed": seed, "p_violation": dict(res.p_violation),
            "p_any_violation": res.p_any_violation, "n_invalid": res.n_invalid}


def assess(params: CPMParameters, problem: Problem | None = None, *, fe=None,
           tolerance_samples: int | None = TOLERANCE_SAMPLES) -> dict[str, Any]:
    """Everything the report shows of one design, each number under its model (SI).

    Parameters
    ----------
    params : CPMParameters
        The design.
    problem : Problem or None
        The problem it was designed with (its model is ``"designed_with"``); default the paper's.
    fe : Stage3DResult or None
        A saved 3D FE result of this design: adds the ``fe3d`` column.
    tolerance_samples : int or None
        Samples of the tolerance study under each model of the problem; None or 0: none.

    Returns
    -------
    dict
        ``designed_with`` (model name), ``performance`` (model -> :func:`performance`),
        ``constraint_margins`` (problem model -> :func:`constraint_margins`), ``tolerance``
        (model of :data:`TOLERANCE_MODELS` -> :func:`tolerance_summary`), ``warnings`` (list of
        [model, message]).
    """
    problem = _check_problem(problem, _check_params(params))
    models = [m for m in COLUMN_MODELS if m != "fe3d" or fe is not None]
    notes: list[list[str]] = []

    def run(model: str, fn, *a, **k):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = fn(*a, **k)
        for w in caught:
            if [model, str(w.message)] not in notes:
                notes.append([model, str(w.message)])
        return out

    perf = {m: run(m, performance, params, m, problem=problem, fe=fe) for m in models}
    judged = {m: _model_problem(problem, m) for m in PROBLEM_MODELS}
    margins = {m: run(m, constraint_margins, params, p) for m, p in judged.items()}
    tol = ({m: run(m, tolerance_summary, params, p, samples=tolerance_samples) for m, p in judged.items()
            if m in TOLERANCE_MODELS} if tolerance_samples else {})
    return {"designed_with": problem.model, "performance": perf, "constraint_margins": margins,
            "tolerance": tol, "warnings": notes, "labels": {m: model_label(m, problem) for m in COLUMN_MODELS}}


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figures(designs: Mapping[str, CPMParameters], assessed: Mapping[str, dict]) -> list[tuple[str, str]]:
    from . import plot, solid

    out = []
    for name, params in designs.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            geom = solid.build(params)
        out.append((f"{name}: the stage's solid, three views with the main dimensions [mm]",
                    _png(plot.geometry(geom))))
    series = {f"{n} ({MODEL_LABELS[m]})": marg for n, a in assessed.items()
              for m, marg in a["constraint_margins"].items()}
    out.append(("Margin of each Section 7 constraint, every design under every model of the problem",
                _png(plot.margins(series))))
    for name, params in designs.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fig = plot.parasitic_motion(params, name=name)
        out.append((f"{name}: parasitic translations vs output displacement (paper PRB model, Eqs. 9-15)",
                    _png(fig)))
    return out


def _td(value: float | None, fmt: str, factor: float, key: str, design: str, model: str,
        cls: str = "", suffix: str = "") -> str:
    if value is None:
        return (f"<td class='na' data-key='{html.escape(key)}' data-design='{html.escape(design)}' "
                f"data-model='{model}' title='not computed by this model'>–</td>")
    shown = format(value * factor, fmt)
    if shown.startswith("-") and float(shown) == 0.0:  # no "-0.0000" for a margin at its limit
        shown = ("+" if "+" in fmt else "") + shown[1:]
    c = f' class="{cls}"' if cls else ""
    return (f'<td{c} data-key="{html.escape(key)}" data-design="{html.escape(design)}" data-model="{model}" '
            f'data-si="{value!r}">{html.escape(shown)}{suffix}</td>')


def margin_class(margin: float) -> str:
    """``"bad"`` (violated: below -ACTIVE_TOL), ``"active"`` (within +-ACTIVE_TOL) or ``"ok"``."""
    return "bad" if margin < -ACTIVE_TOL else ("active" if margin <= ACTIVE_TOL else "ok")


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 90em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .5em 0; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; }
td[data-si] { text-align: right; font-variant-numeric: tabular-nums; }
td.na { text-align: center; color: #aaa; }
th { background: #f2f2f2; text-align: left; }
th.design { text-align: center; background: #e4e9f2; }
th.model { font-weight: normal; font-size: .85em; text-align: center; }
th.own { background: #dfe8d8; }
td.bad { background: #fde2e2; color: #900; font-weight: bold; }
td.active { background: #fff3cd; color: #7a5a00; font-weight: bold; }
td.ok { background: #e6f4ea; }
.tag { font-size: .75em; background: #fff3cd; color: #7a5a00; border-radius: .3em; padding: 0 .3em; }
.unit { color: #666; }
ul.warn li { color: #7a3e00; }
figure { display: inline-block; margin: .5em 1em .5em 0; vertical-align: top; }
figure img { max-width: 100%; }
figcaption { font-size: .9em; color: #444; }
"""


def html_report(designs: Mapping[str, CPMParameters], path: str | os.PathLike, *,
                title: str = "cpm3prc design report", figures: bool = True,
                problem: Problem | Mapping[str, Problem] | None = None, fe: Mapping[str, Any] | None = None,
                tolerance_samples: int | None = TOLERANCE_SAMPLES) -> Path:
    """Write one self-contained HTML page comparing ``designs`` side by side.

    The page is :func:`html_page` (same arguments); it is written atomically (no partial
    file at ``path``, whose directory must exist).  Returns the path written.
    """
    from ._io import write_atomic

    page = html_page(designs, title=title, figures=figures, problem=problem, fe=fe,
                     tolerance_samples=tolerance_samples).encode("utf-8")

    def write(fh: IO[bytes]) -> None:
        fh.write(page)

    out = Path(path)
    write_atomic(out, write)
    return out


def _labels(assessed, names) -> dict[str, dict[str, str]]:
    return {n: assessed[n].get("labels", {}) for n in names}


def _header(names: list[str], models: Mapping[str, list[str]], own: Mapping[str, str], first: str,
            labels: Mapping[str, Mapping[str, str]] | None = None) -> str:
    top = "".join(f"<th class='design' colspan='{len(models[n])}'>{html.escape(n)}</th>" for n in names)
    sub = "".join(
        f"<th class='model{' own' if m == own[n] else ''}' data-design='{html.escape(n)}' data-model='{m}'>"
        f"{html.escape(labels[n].get(m, MODEL_LABELS[m]) if labels else MODEL_LABELS[m])}"
        f"{'<br><small>designed with</small>' if m == own[n] else ''}</th>"
        for n in names for m in models[n])
    return (f"<table><tr><th rowspan='2'>{first}</th><th rowspan='2'>unit</th>{top}</tr>"
            f"<tr>{sub}</tr>")


def html_page(designs: Mapping[str, CPMParameters], *, title: str = "cpm3prc design report",
              figures: bool = True, problem: Problem | Mapping[str, Problem] | None = None,
              fe: Mapping[str, Any] | None = None, tolerance_samples: int | None = TOLERANCE_SAMPLES,
              assessed: Mapping[str, dict] | None = None) -> str:
    """The self-contained HTML page of :func:`html_report`, as a string.

    Parameters
    ----------
    designs : Mapping[str, CPMParameters]
        Name -> design, in order.
    title : str
        Page title.
    figures : bool
        Inline the figures: each design's drawing, the margins chart, the PRB parasitic
        motion (base64 PNG; needs matplotlib, the ``[plot]`` extra).
    problem : Problem, Mapping[str, Problem] or None
        The problem each design was designed with (its model is marked "designed with"):
        one for all, or one per design name (e.g. each design file's own); default the
        paper's ``Problem(base=design)``.
    fe : Mapping[str, Stage3DResult] or None
        Design name -> a saved 3D FE result of that design: adds its ``3D FE`` column.
    tolerance_samples : int or None
        Samples of each quick tolerance study (default :data:`TOLERANCE_SAMPLES`); 0 or None: none.
    assessed : Mapping[str, dict] or None
        The designs' :func:`assess` results if already computed (then ``problem``, ``fe``
        and ``tolerance_samples`` are not used).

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
    if assessed is None:
        fe = dict(fe or {})
        given = {n: (problem.get(n) if isinstance(problem, Mapping) else problem) for n in names}
        assessed = {n: assess(designs[n], given[n], fe=fe.get(n), tolerance_samples=tolerance_samples)
                    for n in names}
    own = {n: assessed[n]["designed_with"] for n in names}
    perf_models = {n: list(assessed[n]["performance"]) for n in names}
    judged_models = {n: list(assessed[n]["constraint_margins"]) for n in names}
    parts = [(f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"),
             f"<h1>{html.escape(title)}</h1>",
             (f"<p>cpm3prc {html.escape(__version__)}, {_dt.date.today().isoformat()}. Models of Li &amp; Xu, "
             "J Intell Robot Syst 55:377-402 (2009) and the library's models of the stage's solid. Every "
             "number is computed by the library; each column names the model that computed it, and a dash "
             "marks a quantity that model does not give.</p>"),
             "<ul>" + "".join(f"<li><b>{html.escape(MODEL_LABELS[m])}</b>: {html.escape(_model_note(m))}</li>"
                              for m in COLUMN_MODELS if any(m in perf_models[n] for n in names)) + "</ul>"]
    parts += _parameters(designs, names)
    parts += _performance(assessed, names, perf_models, own)
    parts += _constraints(assessed, names, judged_models, own)
    parts += _tolerance(assessed, names, {n: list(assessed[n]["tolerance"]) for n in names}, own)
    parts += _evidence(assessed, names)
    parts += _warnings(assessed, names)
    if figures:
        parts.append("<h2>Figures</h2>")
        for caption, data in _figures(designs, assessed):
            parts.append(f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _model_note(model: str) -> str:
    """:data:`MODEL_NOTES` of ``model``, the network's with the defaults :func:`cpm3prc.compliance.stage.analyse`
    runs with (read from its signature, so that the page names what was computed)."""
    import inspect

    from .compliance import stage

    defaults = inspect.signature(stage.analyse).parameters
    return MODEL_NOTES[model].format(hinge=defaults["hinge_model"].default, links=defaults["links"].default)


def _identified(field: str) -> bool:
    """A constant identified from the paper's results (cpm3prc.design.identify), not a design parameter."""
    return "(identified)" in (CPMParameters.model_fields[field].description or "")


def _parameters(designs: Mapping[str, CPMParameters], names: list[str]) -> list[str]:
    head = "".join(f"<th class='design'>{html.escape(n)}</th>" for n in names)
    out = []
    for identified in (False, True):
        if identified:
            out.append("<h3>Constants identified from the paper's results</h3><p>Not design parameters: "
                       "the paper does not give its masses, so these two constants of its mass model "
                       "(Eq. 38) are identified from its published results "
                       "(<code>cpm3prc.design.identify</code>). Only the paper PRB model uses them.</p>")
        else:
            out.append("<h2>Parameters</h2>")
        out.append(f"<table><tr><th>field</th><th>unit</th>{head}</tr>")
        for field, info in CPMParameters.model_fields.items():
            if _identified(field) != identified:
                continue
            unit, factor = CPMParameters.display_unit(field)
            desc = (info.description or "").rsplit(" [", 1)[0]
            tag = " <span class='tag'>identified</span>" if identified else ""
            cells = "".join(_td(getattr(designs[n], field), ".6g", 1.0 / factor, field, n, "input") for n in names)
            out.append(f"<tr><th title='{html.escape(desc)}'>{field}{tag}</th>"
                       f"<td class='unit'>{html.escape(units.label(unit))}</td>{cells}</tr>")
        out.append("</table>")
    return out


def _performance(assessed, names, models, own) -> list[str]:
    out = ["<h2>Performance, each model's own numbers</h2>", _header(names, models, own, "quantity", _labels(assessed, names))]
    for key, (label, _, unit, factor, fmt) in QUANTITIES.items():
        row = []
        for n in names:
            for m in models[n]:
                val = assessed[n]["performance"][m].get(key)
                cls = ("bad" if val < 1.0 else "ok") if val is not None and key.endswith("_margin") else ""
                row.append(_td(val, fmt, factor, key, n, m, cls))
        out.append(f"<tr><th>{html.escape(label)}</th><td class='unit'>{html.escape(unit)}</td>{''.join(row)}</tr>")
    out.append("</table><p>Margins are ratios: above 1 is safe, below 1 (red) is not. The PRB models' "
               "parasitic motion is second order (1 - cos, Eqs. 9-15); the network's and the FE's is "
               "their linear cross-coupling.</p>")
    return out


def _constraints(assessed, names, models, own) -> list[str]:
    out = ["<h2>Constraints of Section 7: margin -g under each model of the problem</h2>",
           _header(names, models, own, "constraint", _labels(assessed, names))]
    shown = {k for n in names for m in models[n] for k in assessed[n]["constraint_margins"][m]}
    for key, text in {**CONSTRAINT_LABELS, **{k: t for k, t in FIT_LABELS.items() if k in shown}}.items():
        row = []
        for n in names:
            for m in models[n]:
                val = assessed[n]["constraint_margins"][m].get(key)  # a fit rule: only the models with a solid
                cls = margin_class(val) if val is not None else ""
                row.append(_td(val, "+.4f", 1.0, key, n, m, cls, " active" if cls == "active" else ""))
        out.append(f"<tr><th>{html.escape(text)}</th><td class='unit'>–</td>{''.join(row)}</tr>")
    out.append(f"</table><p>Positive: satisfied, with that fraction of the limit to spare; <b>active</b> "
               f"(amber): at the limit, |margin| &le; {ACTIVE_TOL:g}; negative (red): violated.</p>")
    return out


def _tolerance(assessed, names, models, own) -> list[str]:
    if not all(assessed[n]["tolerance"] for n in names):
        return []
    first = next(iter(assessed[names[0]]["tolerance"].values()))
    out = [(f"<h2>Tolerance: probability of violating each constraint</h2><p>Monte Carlo of "
           f"{first['samples']} samples (seed {first['seed']}), {html.escape(first['tolerance'])} (the paper's "
           "wire-EDM tolerance), every constraint judged by the model of its column. The compliance "
           "network's study solves one network per sample (minutes per thousand): "
           "<code>cpm3prc tolerance --design-file</code> runs it.</p>"),
           _header(names, models, own, "constraint", _labels(assessed, names))]
    fit = [k for k in FIT_LABELS if any(k in assessed[n]["tolerance"][m]["p_violation"] for n in names for m in models[n])]
    for key in (*INEQUALITIES, *fit, "any"):
        row = []
        for n in names:
            for m in models[n]:
                t = assessed[n]["tolerance"][m]
                p = t["p_any_violation"] if key == "any" else t["p_violation"].get(key)
                row.append(_td(p, ".2%", 1.0, f"p_{key}", n, m, "bad" if p is not None and p > 0.05 else ""))
        label = "any constraint" if key == "any" else {**CONSTRAINT_LABELS, **FIT_LABELS}[key]
        out.append(f"<tr><th>{html.escape(label)}</th><td class='unit'>P</td>{''.join(row)}</tr>")
    out.append("</table><p>Red: above 5 %. An active constraint is violated by about half the parts.</p>")
    return out


def _evidence(assessed, names) -> list[str]:
    """The FE checks of each design's FE-verified loop (``assessed[name]["fe_evidence"]``: the design
    file's :class:`cpm3prc.design.verified.FECheck` dicts), one table per design that has them."""
    from .design.correction import FE_JUDGED

    out = []
    for n in names:
        checks = assessed[n].get("fe_evidence") or []
        if not checks:
            continue
        head = "".join(f"<th>{h}</th>" for h in ("check", "role", "level", "a", "t", "r", "w",
                                                   *(f"g {k}" for k in FE_JUDGED), "meets the margin"))
        rows = []
        for c in checks:
            x = c["x_mm"]
            g = "".join(f"<td class='{margin_class(-c['g_fe'][k])}'>{c['g_fe'][k]:+.4f}</td>" for k in FE_JUDGED)
            rows.append(f"<tr><td>{c['index']}</td><td>{html.escape(c['role'])}</td><td>{c['level']}</td>"
                        + "".join(f"<td>{xi:.4f}</td>" for xi in (x[0], x[2], x[3], x[4])) + g
                        + f"<td class='{'ok' if c['meets'] else 'bad'}'>{'yes' if c['meets'] else 'no'}</td></tr>")
        out += [f"<h2>FE evidence: {html.escape(n)}</h2><p>Every 3D FE check of the FE-verified loop "
                "(cpm3prc.design.verified) recorded in the design file: the candidate [mm], the mesh level, "
                "each FE-judged constraint by the FE (normalised, feasible &le; 0, without the margin) and "
                "whether it meets the margin.</p>", f"<table><tr>{head}</tr>{''.join(rows)}</table>"]
    return out


def _warnings(assessed, names) -> list[str]:
    items = [f"<li><b>{html.escape(n)}</b>, {html.escape(MODEL_LABELS.get(m, m))}: {html.escape(msg)}</li>"
             for n in names for m, msg in assessed[n]["warnings"]]
    return ["<h2>Warnings</h2>", f"<ul class='warn'>{''.join(items)}</ul>" if items else "<p>None.</p>"]
