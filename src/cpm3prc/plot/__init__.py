r"""Figures of the paper's results, computed from the library's models.

Every function returns a :class:`matplotlib.figure.Figure` built without
:mod:`matplotlib.pyplot` (no global figure registry, no display needed), with
axes labelled in the paper's display units (µm, mm, Hz, %) and a legend
wherever several series share an axes.  Save with ``fig.savefig(path)``; in a
notebook, ``display(fig)`` or end a cell with ``fig``.

* :func:`parasitic_motion` -- e1, e2, e3 and the net u_z vs the output displacement d2,
  limb 2 driven (PRB model, Eqs. 9-15): the analytic counterparts of Figs. 10 and 17;
* :func:`design_space` -- the Eq. 45 cost and the constraints over (a, t) on the slice
  l1 = a, r = 2.5 t, w = w_min, with the feasible region and Table 2 (Section 7);
* :func:`convergence` -- global-best cost vs epoch of PSO runs (Fig. 15);
* :func:`swarm_spread` -- the final designs of several PSO runs against Table 2;
* :func:`paper_vs_model` -- relative errors of the ``cpm3prc reproduce`` rows;
* :func:`tolerance_study` -- constraint-violation probabilities and local sensitivities of
  a Monte-Carlo tolerance study (:func:`cpm3prc.design.tolerance.study`).

:func:`write_figures` writes them all as PNG files.

matplotlib is an optional dependency: ``pip install cpm3prc[plot]``.  It is
imported inside the functions, so importing this module never needs it.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .. import parasitic
from ..errors import ParameterError
from ..params import CPMParameters
from ..design.problem import CONSTRAINTS, PUBLISHED_COST, PUBLISHED_OPTIMUM, VARIABLES, Problem

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..design.optimize import OptimizationResult
    from ..reproduce import Row

__all__ = [
    "FEA_PARASITIC_TABLE2",
    "parasitic_motion",
    "design_space",
    "convergence",
    "swarm_spread",
    "paper_vs_model",
    "write_figures",
    "geometry",
]

_UM = 1e6  # m -> µm
_MM = 1e3  # m -> mm

#: Maximum parasitic translations of the paper's FEA of the Table 2 design,
#: limb 2 driven over 0 .. 0.16 mm (Sec. 7.3, Fig. 17) [m].
FEA_PARASITIC_TABLE2 = {"u_x": 10.9e-6, "u_z": 0.6e-6}

#: Constraints drawn as boundary lines by :func:`design_space`, with their labels.
_CONSTRAINT_LABELS = {
    "stiffness": r"(1) $K_q/\eta = K_{PZT}$",
    "freq_low": r"(2) $\eta f_{mech} = 2 f_{ctrl}$",
    "freq_high": r"(2) $\eta f_{mech} = f_{max}/15$",
    "elastic": r"(4) Eq. 24 elastic limit",
    "validity": r"(5) $t/(2r) = 0.2$",
    "bounds": "(6) bounds",
}


def _figure(**kwargs) -> "Figure":
    """A new Figure, or an ImportError saying how to install matplotlib."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            "cpm3prc.plot needs matplotlib, which is not installed: "
            'run `pip install "cpm3prc[plot]"` (or `pip install matplotlib`)'
        ) from exc
    return Figure(layout="constrained", **kwargs)


# --- Figs. 10 and 17 -----------------------------------------------------------------


def parasitic_motion(
    params: CPMParameters,
    *,
    name: str = "",
    d2_max: float | None = None,
    fea: Mapping[str, float] | None = None,
    n: int = 201,
) -> "Figure":
    r"""Parasitic translations vs output displacement, limb 2 driven (Figs. 10 and 17).

    Left panel: e1 (= -u_x), e2, e3 and the net z error u_z = e2 - e3 of the
    PRB model (:func:`cpm3prc.parasitic.translations`, Eqs. 9-15) for
    0 <= d2 <= ``d2_max``.  With ``fea``, a right panel compares the PRB value
    at ``d2_max`` with the paper's FEA maximum on a log scale (the PRB model
    captures only the arm-shortening part of the parasitic motion; the FEA's
    u_x is about 100 times larger, see docs/validation.md).

    Parameters
    ----------
    params : CPMParameters
        the design (e.g. :data:`cpm3prc.TABLE1`, :data:`cpm3prc.TABLE2`).
    name : str
        design name for the title (e.g. ``"Table 2"``).
    d2_max : float | None
        largest output displacement [m]; default the full output stroke
        A_p Q (160 µm for the P-178.50 PZT).
    fea : Mapping[str, float] | None
        the FEA maxima [m] to compare, keys ``"u_x"`` and/or ``"u_z"``
        (e.g. :data:`FEA_PARASITIC_TABLE2`); None for no comparison panel.
    n : int
        number of points of the curves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    d2_max = params.amplification * params.stroke if d2_max is None else float(d2_max)
    d2 = np.linspace(0.0, d2_max, n)
    e = parasitic.translations(params, d2)
    fig = _figure(figsize=(11.0, 4.6) if fea else (6.8, 4.6))
    if fea:
        ax, axc = fig.subplots(1, 2, width_ratios=[1.35, 1.0])
    else:
        ax, axc = fig.subplots(), None
    x = d2 * _UM
    ax.plot(x, e.e1 * _UM, lw=2, label=r"$e_1$ along $-x$ (limb 1, Eq. 9) $= -u_x$")
    ax.plot(x, e.e2 * _UM, lw=2, label=r"$e_2$ along $+z$ (lever of limb 2, Eq. 10)")
    ax.plot(x, e.e3 * _UM, lw=2, ls="--", label=r"$e_3$ along $-z$ (R-R leg of limb 3, Eq. 11)")
    ax.plot(x, e.u_z * _UM, lw=2, color="k", ls=":", label=r"net $u_z = e_2 - e_3$ (Fig. 14 mounting)")
    ax.set_xlabel(r"output displacement $d_2$ of limb 2 [µm]")
    ax.set_ylabel("parasitic translation [µm]")
    geometry = (f"l = {params.l * _MM:g} mm, $l_1$ = {params.l1 * _MM:g} mm, "
                f"a = {params.a * _MM:g} mm")
    ax.set_title(f"{name + ': ' if name else ''}PRB parasitic translations, limb 2 driven\n{geometry}",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.set_xlim(0, x[-1])
    ax.legend(fontsize=8, loc="upper left")
    if axc is not None and fea:
        _fea_panel(axc, e, fea, d2_max)
    return fig


def _fea_panel(ax, e: parasitic.ParasiticTranslations, fea: Mapping[str, float], d2_max: float) -> None:
    prb = {"u_x": abs(float(e.u_x[-1])), "u_z": abs(float(e.u_z[-1]))}
    keys = [k for k in ("u_x", "u_z") if k in fea]
    y = np.arange(len(keys))
    h = 0.36
    fea_vals = np.array([fea[k] for k in keys]) * _UM
    prb_vals = np.array([prb[k] for k in keys]) * _UM
    floor = 1e-3  # µm: left edge of the log axis, where a zero PRB value is written out
    ax.barh(y + h / 2, fea_vals, h, color="tab:red", label="paper FEA maximum (Fig. 17)")
    ax.barh(y - h / 2, np.where(prb_vals > floor, prb_vals, np.nan), h, color="tab:blue",
            label=f"PRB model at $d_2$ = {d2_max * _UM:g} µm")
    ax.set_xscale("log")
    ax.set_xlim(floor, 10 ** np.ceil(np.log10(max(fea_vals.max(), prb_vals.max()) * 3)))
    for yi, fv, pv in zip(y, fea_vals, prb_vals):
        ax.text(fv * 1.1, yi + h / 2, f"{fv:g} µm", va="center", fontsize=8)
        if pv > floor:
            ax.text(pv * 1.1, yi - h / 2, f"{pv:.3g} µm  (FEA/PRB = {fv / pv:.0f}x)", va="center", fontsize=8)
        else:
            ax.text(floor * 1.3, yi - h / 2, "0 (e2 = e3 as l1 = a, Eq. 15)", va="center", fontsize=8)
    ax.set_yticks(y, [f"$|{k[0]}_{k[2]}|$" for k in keys])
    ax.set_xlabel("maximum parasitic translation [µm] (log scale)")
    ax.set_ylabel("parasitic translation (limb 2 driven)")
    ax.set_title("PRB model vs the paper's FEA at full stroke", fontsize=10)
    ax.grid(alpha=0.3, axis="x", which="both")
    ax.legend(fontsize=8, loc="upper right")


# --- design space (Sec. 7) -----------------------------------------------------------------


def design_space(
    problem: Problem | None = None,
    *,
    r: float | None = None,
    n: int = 161,
    a_range: tuple[float, float] | None = None,
    t_range: tuple[float, float] | None = None,
) -> "Figure":
    r"""Map of the Eq. 45 cost and the constraints over (a, t), with the feasible region.

    The slice of the five-variable problem shown is l1 = a (constraint 3, so it
    holds everywhere), w = ``problem.w_min`` and, by default, r = 2.5 t: the
    validity limit t/(2r) = 0.2 of Eq. 20 held active, as it is at the optimum.
    Table 2 lies on this slice.  The feasible region (every g <= 0 of
    :meth:`cpm3prc.design.problem.Problem.evaluate`, within
    :data:`cpm3prc.design.optimize.FEASIBILITY_TOL`) is shaded, each constraint's
    boundary g = 0 is drawn and labelled, and the slice's grid optimum and
    Table 2 are marked.

    Parameters
    ----------
    problem : Problem | None
        the design problem (default :class:`~cpm3prc.design.problem.Problem` ()).
    r : float | None
        notch radius [mm] held fixed instead of r = 2.5 t (then the validity
        constraint appears as a boundary line).
    n : int
        grid points per axis.
    a_range, t_range : tuple[float, float] | None
        plotted ranges [mm]; default the bounds of a and t.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..design.optimize import FEASIBILITY_TOL

    problem = Problem() if problem is None else problem
    lo, hi = problem.bounds_mm
    a_range = (lo[0], hi[0]) if a_range is None else a_range
    t_range = (lo[2], hi[2]) if t_range is None else t_range
    a = np.linspace(*a_range, n)
    t = np.linspace(*t_range, n)
    A, T = np.meshgrid(a, t)
    R = 2.5 * T if r is None else np.full_like(T, float(r))
    W = np.full_like(A, problem.w_min * _MM)
    X = np.stack([A, A, T, R, W], axis=-1).reshape(-1, 5)
    with warnings.catch_warnings():  # the map crosses Eq. 20's range on purpose
        warnings.simplefilter("ignore")
        f, g = problem.evaluate(X)
    f = f.reshape(A.shape)
    g = g.reshape(*A.shape, len(CONSTRAINTS))
    # The inequalities G of the problem, and the bounds as one normalised column (<= 0
    # inside); l1 = a holds on the slice by construction.
    columns = {name: g[..., j] for j, name in enumerate(CONSTRAINTS)}
    columns["bounds"] = problem.bound_violation(X).reshape(A.shape)
    feasible = np.all(np.stack(list(columns.values()), axis=-1) <= FEASIBILITY_TOL, axis=-1)

    fig = _figure(figsize=(8.4, 7.2))
    ax = fig.subplots()
    levels = np.geomspace(max(float(f.min()), 1e-4), float(f.max()), 14)
    cs = ax.contour(A, T, f, levels=levels, cmap="viridis", linewidths=1.0)
    ax.clabel(cs, fmt="%.3f", fontsize=7)
    cbar = fig.colorbar(cs, ax=ax)
    cbar.set_label("Eq. 45 cost $f$ [-]")
    ax.contourf(A, T, feasible.astype(float), levels=[0.5, 1.5], colors=["tab:green"], alpha=0.18)

    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: list = [Patch(color="tab:green", alpha=0.3, label="feasible region (all $g \\leq 0$)")]
    palette = ["tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:gray", "tab:pink"]
    drawn, inactive = 0, []
    for name, label in _CONSTRAINT_LABELS.items():
        gj = columns[name]
        # The boundary is drawn at g = FEASIBILITY_TOL: "bounds" is 0, not negative, inside
        # the bounds on this slice (w sits at w_min), and "validity" is 0 up to round-off
        # everywhere when r = 2.5 t.
        if not (gj.min() < FEASIBILITY_TOL < gj.max()):
            if gj.max() <= FEASIBILITY_TOL and not (name == "validity" and r is None):
                inactive.append(label.split(" ")[0] + " " + name)
            continue
        color = palette[drawn % len(palette)]
        ax.contour(A, T, gj, levels=[FEASIBILITY_TOL], colors=[color], linewidths=2.0)
        if name == "bounds" and r is None:
            label += f" ($r = 2.5t \\geq r_{{min}}$ = {problem.r_min * _MM:g} mm)"
        handles.append(Line2D([], [], color=color, lw=2, label=label))
        drawn += 1
    if inactive:
        handles.append(Line2D([], [], ls="", label="satisfied on the whole map: " + ", ".join(inactive)))

    if feasible.any():
        k = np.unravel_index(np.argmin(np.where(feasible, f, np.inf)), f.shape)
        ax.plot(A[k], T[k], "D", color="tab:blue", ms=8, mec="k")
        handles.append(Line2D([], [], marker="D", color="tab:blue", mec="k", ls="",
                              label=f"grid optimum of the slice, f = {f[k]:.5f}"))
    ax.plot(PUBLISHED_OPTIMUM["a"], PUBLISHED_OPTIMUM["t"], "*", color="gold", ms=18, mec="k")
    handles.append(Line2D([], [], marker="*", color="gold", mec="k", ms=14, ls="",
                          label=f"Table 2 (a = {PUBLISHED_OPTIMUM['a']:.0f}, t = {PUBLISHED_OPTIMUM['t']} mm)"))
    # Below the map, outside the axes: inside, it covered the contour labels.
    fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncols=2, frameon=False)
    ax.set_xlabel("limb distance $a = l_1$ [mm]")
    ax.set_ylabel("hinge thickness $t$ [mm]")
    r_text = "r = 2.5 t (Eq. 20 limit active)" if r is None else f"r = {float(r):g} mm"
    ax.set_title(f"Design space of Sec. 7 on the slice $l_1$ = a, {r_text}, "
                 f"w = {problem.w_min * _MM:g} mm\n(l2_rule = {problem.l2_rule!r}; "
                 "cost contours log-spaced)", fontsize=10)
    return fig


# --- Fig. 15 and the spread of the runs ------------------------------------------------------


def convergence(results: Sequence["OptimizationResult"], *, logx: bool = True,
                logy: bool = False) -> "Figure":
    """Global-best cost vs epoch of PSO runs, overlaid (Fig. 15).

    Iterations at which a run had not yet found a feasible design (fitness at
    or above :data:`cpm3prc.design.optimize.INFEASIBLE_OFFSET`) are not drawn.  The epoch
    axis is logarithmic by default: the runs settle within about 200 epochs and then
    stay flat until the stop rule fires (500 epochs without change), which a linear
    axis spends most of its width on.  The legend sits to the right of the axes.

    Parameters
    ----------
    results : Sequence[OptimizationResult]
        :class:`~cpm3prc.design.optimize.OptimizationResult` of one or more runs.
    logx : bool
        logarithmic epoch axis.
    logy : bool
        logarithmic cost axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..design.optimize import INFEASIBLE_OFFSET

    results = _check_results(results)
    fig = _figure(figsize=(9.6, 4.8))
    ax = fig.subplots()
    for res in results:
        h = np.asarray(res.history, dtype=float)
        h = np.where(h < INFEASIBLE_OFFSET, h, np.nan)
        ax.plot(np.arange(1, h.size + 1), h, lw=1.3,
                label=f"seed {res.seed}: {res.n_iter} epochs, f = {res.cost:.6f}")
    ax.axhline(PUBLISHED_COST, color="k", ls="--", lw=1.2, label=f"Fig. 15 final cost {PUBLISHED_COST}")
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel("epoch (PSO iteration" + (", log scale)" if logx else ")"))
    ax.set_ylabel("global-best cost gBest, Eq. 45 [-]")
    ax.set_title(f"PSO convergence ({len(results)} run{'s' if len(results) > 1 else ''}, "
                 f"{results[0].problem.l2_rule!r} reading of l2; cf. Fig. 15)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              ncols=2 if len(results) > 12 else 1)
    return fig


def swarm_spread(results: Sequence["OptimizationResult"]) -> "Figure":
    """Final designs of several PSO runs against Table 2.

    Left: thickness t vs limb distance a = l1; right: notch radius r vs t with
    the validity limit r = 2.5 t (Eq. 20).  Colour: final cost (Eq. 45).

    Parameters
    ----------
    results : Sequence[OptimizationResult]
        :class:`~cpm3prc.design.optimize.OptimizationResult` of one or more runs.

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = _check_results(results)
    X = np.array([r.x for r in results])
    cost = np.array([r.cost for r in results])
    ia, it, ir, iw = (VARIABLES.index(k) for k in ("a", "t", "r", "w"))
    fig = _figure(figsize=(10.5, 4.4))
    ax1, ax2 = fig.subplots(1, 2)
    vmin, vmax = min(cost.min(), PUBLISHED_COST), max(cost.max(), PUBLISHED_COST)
    if vmax <= vmin:
        vmax = vmin * (1 + 1e-6)
    kw = dict(c=cost, cmap="viridis", vmin=vmin, vmax=vmax, s=45, edgecolors="k", zorder=3)
    sc = ax1.scatter(X[:, ia], X[:, it], label=f"final designs of {len(results)} PSO runs", **kw)
    ax2.scatter(X[:, it], X[:, ir], label=f"final designs of {len(results)} PSO runs", **kw)
    star = dict(marker="*", color="gold", ms=18, mec="k", ls="", zorder=4)
    ax1.plot(PUBLISHED_OPTIMUM["a"], PUBLISHED_OPTIMUM["t"], label="Table 2", **star)
    ax2.plot(PUBLISHED_OPTIMUM["t"], PUBLISHED_OPTIMUM["r"], label="Table 2", **star)
    tt = np.array(ax2.get_xlim())
    ax2.plot(tt, 2.5 * tt, "k--", lw=1, label="r = 2.5 t (Eq. 20 limit)")
    ax2.set_xlim(*tt)
    ax1.set_xlabel("limb distance $a = l_1$ [mm]")
    ax1.set_ylabel("hinge thickness $t$ [mm]")
    ax2.set_xlabel("hinge thickness $t$ [mm]")
    ax2.set_ylabel("notch radius $r$ [mm]")
    w_lo, w_hi = f"{X[:, iw].min():.3f}", f"{X[:, iw].max():.3f}"
    w_text = (f"w = {w_lo} mm in every run" if w_lo == w_hi else f"w = {w_lo} to {w_hi} mm over the runs")
    w_text += f" (Table 2: {PUBLISHED_OPTIMUM['w']:.2f} mm)"
    ax1.set_title("Final designs vs Table 2\n" + w_text, fontsize=10)
    ax2.set_title("Notch radius vs thickness", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.colorbar(sc, ax=[ax1, ax2]).set_label("final cost $f$ (Eq. 45) [-]")
    return fig


def _check_results(results) -> list:
    results = list(results)
    if not results:
        raise ValueError("results is empty: pass at least one OptimizationResult (cpm3prc.design.optimize.optimize)")
    return results


# --- paper vs library ----------------------------------------------------------------------


def paper_vs_model(rows: Sequence["Row"]) -> "Figure":
    """Relative error (model - paper) / paper of the ``cpm3prc reproduce`` rows.

    Rows without a paper value are skipped.  ``analytic`` rows (the paper's own
    formula results, expected to match) and ``fea`` rows (the paper's ANSYS
    results, a model gap) are coloured apart; the x axis is symmetric-log so
    that 0.01 % and 300 % are both readable.

    Parameters
    ----------
    rows : Sequence[Row]
        rows of :func:`cpm3prc.reproduce.rows`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows = [r for r in rows if r.rel_error is not None]
    if not rows:
        raise ValueError("no row has a paper value: pass the rows of cpm3prc.reproduce.rows()")
    fig = _figure(figsize=(13.0, 0.30 * len(rows) + 1.8))
    ax = fig.subplots()
    y = np.arange(len(rows))[::-1]
    colors = {"analytic": "tab:blue", "fea": "tab:red"}
    labels = {"analytic": "analytic: the paper's own formula result",
              "fea": "fea: the paper's ANSYS result (PRB model gap)"}
    pct = [100.0 * float(r.rel_error or 0.0) for r in rows]  # every row left has a paper value
    for kind in ("analytic", "fea"):
        sel = [i for i, r in enumerate(rows) if r.kind == kind]
        if sel:
            ax.plot([pct[i] for i in sel], y[sel], "o", color=colors[kind], ms=7, label=labels[kind])
            ax.hlines(y[sel], 0, [pct[i] for i in sel], color=colors[kind], lw=1.5)
    for yi, p in zip(y, pct):
        ax.annotate(f"{p:+.2f} %", (p, yi), xytext=(6 if p >= 0 else -6, 0),
                    textcoords="offset points", ha="left" if p >= 0 else "right", va="center",
                    fontsize=7)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlim(-3000, 10000)  # room for the labels of the largest gaps (-100 %, +300 %)
    ax.set_yticks(y, [_row_label(r) for r in rows], fontsize=8)
    ax.set_xlabel("relative error (model - paper) / paper [%]\n(symmetric log scale, linear within ±1 %)")
    ax.set_ylabel("quantity of Li & Xu (2009), where it is printed")
    ax.set_title("Paper vs library: Li & Xu (2009) numbers against cpm3prc", fontsize=10)
    ax.grid(alpha=0.3, axis="x", which="both")
    ax.set_ylim(-0.7, len(rows) - 0.3)
    fig.legend(fontsize=8, loc="outside upper center", ncols=2, frameon=False)
    return fig


def _row_label(row: "Row") -> str:
    """A reproduce row as a reader names it: quantity, where the paper prints it, unit."""
    unit = "" if row.unit in ("", "-", "1") else f" [{row.unit}]"
    where = f" ({row.where})" if row.where else ""
    return f"{row.quantity}{where}{unit}"


def tolerance_study(result, outputs: Sequence[str] = ("f_mech", "K_eq39", "objective")) -> "Figure":
    """Probability of violating each constraint, and d ln(output)/d ln(field), of a tolerance study.

    Parameters
    ----------
    result : ToleranceResult
        A :class:`cpm3prc.design.tolerance.ToleranceResult`.
    outputs : Sequence[str]
        outputs whose sensitivities are drawn: names that ``result.sensitivities``
        has (:data:`cpm3prc.design.tolerance.SENSITIVITY_OUTPUTS`).

    Raises
    ------
    ParameterError
        For an output the study has no sensitivity of.

    Returns
    -------
    matplotlib.figure.Figure
    """
    known = set(next(iter(result.sensitivities.values()), {}))
    unknown = [o for o in outputs if o not in known]
    if unknown:
        from ..errors import ParameterError

        raise ParameterError(
            f"no sensitivity of {', '.join(map(repr, unknown))} in this study; available: {', '.join(sorted(known))}"
        )
    fig = _figure(figsize=(11.0, 4.2))
    ax1, ax2 = fig.subplots(1, 2, width_ratios=(1.0, 1.3))
    names = list(CONSTRAINTS) + ["any"]
    p = [100 * result.p_violation[c] for c in CONSTRAINTS] + [100 * result.p_any_violation]
    nominal = ["violated" if result.nominal_g[c] > 0 else "satisfied" for c in CONSTRAINTS] + [""]
    colors = ["tab:red" if n == "violated" else "tab:blue" for n in nominal[:-1]] + ["tab:gray"]
    y = np.arange(len(names))[::-1]
    ax1.barh(y, p, color=colors)
    for yi, pi in zip(y, p):
        ax1.annotate(f"{pi:.1f} %", (pi, yi), xytext=(4, 0), textcoords="offset points", va="center", fontsize=8)
    ax1.set_yticks(y, names)
    ax1.set_xlim(0, 115)
    ax1.set_xlabel("probability of violation P(g > 0) [%]")
    ax1.set_ylabel("constraint of Section 7")
    from matplotlib.patches import Patch

    ax1.legend(handles=[Patch(color="tab:blue", label="satisfied at the nominal design"),
                        Patch(color="tab:red", label="violated at the nominal design"),
                        Patch(color="tab:gray", label="any constraint")], fontsize=7, loc="upper right")
    tol = ", ".join(result.tolerances)
    ax1.set_title(f"{result.n_valid} valid samples, tolerances on {tol}", fontsize=9)
    fields = list(result.sensitivities)
    x = np.arange(len(fields))
    width = 0.8 / max(len(outputs), 1)
    for k, out in enumerate(outputs):
        vals = [result.sensitivities[f][out] for f in fields]
        ax2.bar(x + (k - (len(outputs) - 1) / 2) * width, vals, width, label=out)
    ax2.axhline(0, color="k", lw=0.8)
    ax2.set_xticks(x, fields)
    ax2.set_xlabel("design field")
    ax2.set_ylabel("local sensitivity d ln(output) / d ln(field) [-]")
    ax2.set_title("sensitivities at the nominal design", fontsize=9)
    ax2.grid(alpha=0.3, axis="y")
    ax2.legend(fontsize=8)
    return fig


# --- all of them ---------------------------------------------------------------------------


def write_figures(
    directory: str | os.PathLike,
    *,
    results: Sequence["OptimizationResult"] | None = None,
    table: Sequence["Row"] | None = None,
    dpi: int = 150,
) -> list[Path]:
    """Write every figure of this module as PNG into ``directory`` (created if needed).

    Parameters
    ----------
    directory : str | os.PathLike
        output directory.
    results : Sequence[OptimizationResult] | None
        PSO runs for the convergence and spread figures; default the
        paper's protocol (:func:`cpm3prc.reproduce.protocol_runs`, ten runs).
    table : Sequence[Row] | None
        rows for the paper-vs-model figure; default
        :func:`cpm3prc.reproduce.rows` (which runs the protocol itself).
    dpi : int
        resolution of the PNG files.

    Returns
    -------
    list of pathlib.Path
        The files written: ``parasitic_table1.png``, ``parasitic_table2.png``,
        ``design_space.png``, ``convergence.png``, ``swarm_spread.png``,
        ``paper_vs_model.png``.
    """
    from .. import reproduce
    from ..presets import TABLE1, TABLE2

    from .._io import write_atomic

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    for name in FIGURE_FILES:  # refuse before the work what the final write would fail on
        if (out / name).is_dir():
            raise ParameterError(f"{out / name} is a directory: cannot write the figure {name} there")
    results = reproduce.protocol_runs() if results is None else list(results)
    table = reproduce.rows() if table is None else list(table)
    figures = {
        "parasitic_table1.png": lambda: parasitic_motion(TABLE1, name="Table 1"),
        "parasitic_table2.png": lambda: parasitic_motion(TABLE2, name="Table 2", fea=FEA_PARASITIC_TABLE2),
        "design_space.png": lambda: design_space(),
        "convergence.png": lambda: convergence(results),
        "swarm_spread.png": lambda: swarm_spread(results),
        "paper_vs_model.png": lambda: paper_vs_model(table),
    }
    written = []
    for filename, make in figures.items():
        path = out / filename
        fig = make()

        def save(fh, fig=fig) -> None:
            fig.savefig(fh, dpi=dpi, format="png")

        write_atomic(path, save)  # no partial PNG at path
        written.append(path)
    return written


#: The files :func:`write_figures` writes.
FIGURE_FILES = ("parasitic_table1.png", "parasitic_table2.png", "design_space.png", "convergence.png",
                "swarm_spread.png", "paper_vs_model.png")


# --- the stage's geometry (issue 9) ------------------------------------------------------

#: Fill colour of each body kind and of the notch hinges in :func:`geometry`.
_KIND_COLOURS = {"platform": "#4c72b0", "link": "#8fbc8f", "block": "#c9b27c", "ground": "#8c8c8c",
                 "hinge": "#d62728"}
#: The three orthographic views of :func:`geometry`: (horizontal axis, vertical axis,
#: axis towards the viewer, sign of that axis, title).  Third-angle projection: the top
#: view above the front view, the right-side view to its right.
_PZT_COLOUR = "#ff9f1c"


def _pzt_box(geom, seat):
    """The piezo stack drawn as a square bar 0.8 w across, from its seat to m3 [m]."""
    from ..solid import Box

    half = 0.4 * geom.params.w * (1.0 - np.abs(seat.axis))
    return Box(np.minimum(seat.seat, seat.contact) - half, np.maximum(seat.seat, seat.contact) + half)


_VIEWS = {
    "top": (0, 1, 2, +1.0, "top view (from +z)"),
    "front": (0, 2, 1, -1.0, "front view (from -y)"),
    "side": (1, 2, 0, +1.0, "right-side view (from +x)"),
}
_AXIS = "xyz"


def geometry(geom, ax=None, view: str = "three") -> "Figure":
    """A dimensioned drawing of the stage: three orthographic views or an isometric.

    Bodies are filled rectangles coloured by kind (platform, link, block, ground =
    fixing block), notch hinges red, with their two semicircular notches drawn where
    the view looks along the hinge's axis; fixing holes as circles, the PZT stacks as
    hatched bars.  The main dimensions of limb 1 (the limb along -x) are labelled with
    dimension lines, in mm: the P-joint legs ``l`` and the platform side (top view),
    the R-R legs ``a`` and their spacing ``b``, the lever ``l1``, ``l2`` and ``l3``
    (front view).  All are hinge-centre distances (Sec. 3.2).  A detail panel shows
    one notch hinge with ``t`` and ``r``.

    Parameters
    ----------
    geom : cpm3prc.solid.StageGeometry
        The solid model (SI, [m]); drawn in mm.
    ax : matplotlib Axes or sequence of Axes, optional
        ``view="iso"``: one Axes to draw in.  ``view="three"``: a sequence of three
        Axes (top, front, side) to draw in; the detail panel and legend are then
        left out.  Default: a new figure.
    view : {"three", "iso"}
        Three orthographic views (default) or one isometric view.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..errors import ParameterError

    if view not in ("three", "iso"):
        raise ParameterError(f"view = {view!r} is invalid: allowed values are 'three', 'iso'")
    if not hasattr(geom, "bodies") or not hasattr(geom, "hinges"):
        raise ParameterError(f"geom must be a cpm3prc.solid.StageGeometry, got {type(geom).__name__}")
    if view == "iso":
        if ax is None:
            fig = _figure(figsize=(8.0, 7.0))
            ax = fig.subplots()
        _iso_view(ax, geom)
        _geometry_legend(ax, geom, loc="center left", holes=False)
        return ax.figure
    if ax is None:
        fig = _figure(figsize=(13.0, 12.0))
        grid = fig.subplots(2, 2, width_ratios=[1.0, 1.0], height_ratios=[1.0, 1.0])
        axes = {"top": grid[0, 0], "front": grid[1, 0], "side": grid[1, 1]}
        axes["top"].sharex(axes["front"])
        axes["side"].sharey(axes["front"])
        detail = grid[0, 1]
    else:
        try:
            top, front, side = ax
        except (TypeError, ValueError):
            raise ParameterError("with view='three', ax must be a sequence of three Axes (top, front, side)") from None
        axes, detail = {"top": top, "front": front, "side": side}, None
        fig = top.figure
    for name, a in axes.items():
        _ortho_view(a, geom, name)
    _dimension_top(axes["top"], geom)
    _dimension_front(axes["front"], geom)
    if detail is not None:
        _hinge_detail(detail, geom)
        _geometry_legend(detail, geom, loc="lower center")
        p = geom.params
        fig.suptitle(f"3-PRC stage: a = {p.a * _MM:.4g} mm, $l_1$ = {p.l1 * _MM:.4g} mm, "
                     f"t = {p.t * _MM:.4g} mm, r = {p.r * _MM:.4g} mm, w = {p.w * _MM:.4g} mm; "
                     f"mass {geom.mass:.3g} kg (third-angle projection, mm)", fontsize=11)
    return fig


def _ortho_view(ax, geom, name: str) -> None:
    from matplotlib.patches import Circle, Rectangle, Wedge

    iu, iv, idepth, sign, title = _VIEWS[name]
    items = []  # (depth, kind, box)
    for b in geom.bodies:
        for bx in b.boxes:
            items.append((sign * bx.hi[idepth], b.kind, bx))
    for hg in geom.hinges:
        items.append((sign * hg.blank.hi[idepth] if sign > 0 else sign * hg.blank.lo[idepth], "hinge", hg))
    items.sort(key=lambda it: it[0])
    for _, kind, obj in items:
        box = obj.blank if kind == "hinge" else obj
        lo, hi = box.lo * _MM, box.hi * _MM
        ax.add_patch(Rectangle((lo[iu], lo[iv]), hi[iu] - lo[iu], hi[iv] - lo[iv], facecolor=_KIND_COLOURS[kind],
                               edgecolor="k", lw=0.4, zorder=2 if kind != "hinge" else 3))
        if kind == "hinge" and abs(obj.axis[idepth]) > 0.5:
            for c in obj.notch_centres:  # the notches, seen along the hinge axis
                out = np.sign(c - obj.centre) @ obj.across
                phi = np.degrees(np.arctan2(out * obj.across[iv], out * obj.across[iu]))
                ax.add_patch(Wedge((c[iu] * _MM, c[iv] * _MM), obj.r * _MM, phi + 180.0, phi + 360.0,
                                   facecolor="white", edgecolor=_KIND_COLOURS["hinge"], lw=0.6, zorder=4))
    for hole in geom.holes:
        if abs(hole.axis[idepth]) > 0.5:
            ax.add_patch(Circle((hole.centre[iu] * _MM, hole.centre[iv] * _MM), hole.diameter / 2 * _MM,
                                facecolor="white", edgecolor="k", lw=0.6, zorder=5))
    for seat in geom.pzt:
        box = _pzt_box(geom, seat)
        lo, hi = box.lo * _MM, box.hi * _MM
        ax.add_patch(Rectangle((lo[iu], lo[iv]), hi[iu] - lo[iu], hi[iv] - lo[iv], facecolor=_PZT_COLOUR,
                               edgecolor="k", lw=0.4, hatch="////", zorder=1))
    lo = np.min([bx.lo for b in geom.bodies for bx in b.boxes], axis=0) * _MM
    hi = np.max([bx.hi for b in geom.bodies for bx in b.boxes], axis=0) * _MM
    # the same square window in every view, so that shared axes line up at one scale
    pad = 0.08 * float(np.max(hi - lo))
    lo_all, hi_all = float(np.min(lo)) - pad, float(np.max(hi)) + pad
    ax.set_xlim(lo_all, hi_all)
    ax.set_ylim(lo_all, hi_all)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{_AXIS[iu]} [mm]")
    ax.set_ylabel(f"{_AXIS[iv]} [mm]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.15)


def _dim(ax, p0, p1, offset, text, *, fontsize=8, colour="#1f3b73") -> None:
    """A dimension line between p0 and p1 [mm], shifted by ``offset`` (a 2-vector) with
    extension lines, arrows at both ends and the label at its middle."""
    p0, p1, off = np.asarray(p0, float), np.asarray(p1, float), np.asarray(offset, float)
    q0, q1 = p0 + off, p1 + off
    for p, q in ((p0, q0), (p1, q1)):
        ext = q + 0.15 * off
        ax.plot([p[0], ext[0]], [p[1], ext[1]], color=colour, lw=0.5, zorder=6)
    ax.annotate("", xy=q1, xytext=q0, zorder=6,
                arrowprops=dict(arrowstyle="<|-|>", color=colour, lw=0.8, shrinkA=0, shrinkB=0, mutation_scale=7))
    mid = 0.5 * (q0 + q1)
    d = q1 - q0
    vertical = abs(d[1]) > abs(d[0])
    ax.text(mid[0], mid[1], text, fontsize=fontsize, color=colour, zorder=7, ha="center", va="center",
            rotation=90 if vertical else 0,
            bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.9))


def _dimension_top(ax, geom) -> None:
    """Top view (x, y): the P-joint legs l and the platform side (limb 1)."""
    d, p = geom.dims, geom.params
    s, yP = d["s"] * _MM, d["yP"] * _MM
    x1, x2 = d["xP1"] * _MM, d["xP2"] * _MM
    span = _span(geom)
    _dim(ax, (x2, yP), (x1, yP), (0.0, 0.06 * span + (s - yP)), f"l = {p.l * _MM:.4g}")
    ax.annotate(f"platform: cube of side {2 * s:.4g}", xy=(s, s), xytext=(0.05 * span, 0.12 * span),
                fontsize=8, color="#1f3b73", zorder=7,
                arrowprops=dict(arrowstyle="-|>", color="#1f3b73", lw=0.8, mutation_scale=8),
                bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.9))


def _dimension_front(ax, geom) -> None:
    """Front view (x, z): R-R legs a and b, lever l1, l2, l3 (limb 1)."""
    d, p = geom.dims, geom.params
    m = _MM
    span = _span(geom)
    zR, xR1, xR2 = d["zR"] * m, d["xR1"] * m, d["xR2"] * m
    _dim(ax, (xR2, zR), (xR1, zR), (0.0, 0.05 * span), f"a = {p.a * m:.4g}")
    xb = 0.5 * (xR1 + xR2)  # b inside the R-R parallelogram, which is empty
    _dim(ax, (xb, -zR), (xb, zR), (0.0, 0.0), f"b = {p.b * m:.4g}")
    xo, xi = d["xarm_out"] * m, d["xarm_in"] * m
    zp, zt, zin = d["zpiv"] * m, d["ztip"] * m, d["zin"] * m
    top = d["zF_hi"] * m
    _dim(ax, (xo, zt), (xi, zt), (0.0, top - zt + 0.05 * span), f"$l_3$ = {p.l3 * m:.4g}")
    # l1 and l2 between the two arms (the space inside the lever is empty)
    _dim(ax, (xo, zp), (xo, zt), (0.62 * (xi - xo), 0.0), f"$l_1$ = {p.l1 * m:.4g}")
    _dim(ax, (xo, zp), (xo, zin), (0.30 * (xi - xo), 0.0), f"$l_2$ = {d['l2'] * m:.4g}")


def _span(geom) -> float:
    lo = np.min([bx.lo for b in geom.bodies for bx in b.boxes], axis=0)
    hi = np.max([bx.hi for b in geom.bodies for bx in b.boxes], axis=0)
    return float(np.max(hi - lo)) * _MM


def _hinge_detail(ax, geom) -> None:
    """One notch hinge (limb 1's R-R leg hinge at D) drawn large, with t and r."""
    from matplotlib.patches import Rectangle, Wedge

    hg = next((h for h in geom.hinges if h.name.endswith("rr_hinge_upper_D")), geom.hinges[0])
    t, r = hg.t * _MM, hg.r * _MM
    h = t + 2 * r
    # local drawing: along the link horizontal, across vertical, centre at the origin
    hl = geom.dims.get("h", hg.blank_depth) * _MM  # the leg's depth (the blank's by default)
    hb = geom.dims.get("bd", 2 * hg.blank_depth) * _MM  # the block's depth
    ax.add_patch(Rectangle((-3 * r, -hl / 2), 2 * r, hl, facecolor=_KIND_COLOURS["link"], edgecolor="k", lw=0.6))
    ax.add_patch(Rectangle((r, -hb / 2), 2 * r, hb, facecolor=_KIND_COLOURS["block"], edgecolor="k", lw=0.6))
    ax.text(-2 * r, -hl / 2 - 0.25 * r, "R-R leg", fontsize=8, ha="center", va="top")
    ax.text(2 * r, -hb / 2 - 0.25 * r, "block D", fontsize=8, ha="center", va="top")
    ax.add_patch(Rectangle((-r, -h / 2), 2 * r, h, facecolor=_KIND_COLOURS["hinge"], edgecolor="k", lw=0.6))
    for sgn in (+1, -1):
        ax.add_patch(Wedge((0.0, sgn * h / 2), r, 180 if sgn > 0 else 0, 360 if sgn > 0 else 180,
                           facecolor="white", edgecolor="k", lw=0.6))
    _dim(ax, (0.0, -t / 2), (0.0, t / 2), (0.0, 0.0), "", colour="#1f3b73")
    ax.text(0.15 * r, 0.0, f"t = {t:.3g}", fontsize=9, color="#1f3b73", va="center", ha="left",
            bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.9))
    ang = np.radians(225.0)
    ax.annotate("", xy=(r * np.cos(ang), h / 2 + r * np.sin(ang)), xytext=(0.0, h / 2),
                arrowprops=dict(arrowstyle="-|>", color="#1f3b73", lw=0.8, mutation_scale=8))
    ax.text(-0.8 * r, h / 2 - 0.75 * r, f"r = {r:.3g}", fontsize=9, color="#1f3b73", ha="right", va="center",
            bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.9))
    _dim(ax, (-r, h / 2), (r, h / 2), (0.0, 0.5 * r + max(hb - h, 0) / 2), f"2r = {2 * r:.3g}")
    ext = max(hb, h) / 2
    ax.set_xlim(-4.5 * r, 4.5 * r)
    ax.set_ylim(-ext - 4.5 * r, ext + 1.5 * r)
    ax.set_aspect("equal", adjustable="box")
    ax.set_title(f"detail: a notch hinge (Fig. 6), w = {hg.w * _MM:.3g} mm deep into the page", fontsize=10)
    ax.set_xlabel("along the link [mm]")
    ax.set_ylabel("across the notch [mm]")


def _geometry_legend(ax, geom, loc: str, holes: bool = True) -> None:
    from matplotlib.patches import Patch

    names = {"platform": "mobile platform", "link": "link (leg, lever arm)", "block": "block (D, m1, m3)",
             "ground": "fixing block (ground)", "hinge": "notch hinge"}
    handles = [Patch(facecolor=_KIND_COLOURS[k], edgecolor="k", label=v) for k, v in names.items()]
    handles.append(Patch(facecolor=_PZT_COLOUR, edgecolor="k", hatch="////" if holes else None, label="PZT stack"))
    if holes:
        handles.append(Patch(facecolor="white", edgecolor="k", label=f"fixing hole ({len(geom.holes)})"))
    ax.legend(handles=handles, loc=loc, fontsize=8, ncol=2, framealpha=0.95)


def _iso_view(ax, geom) -> None:
    """Isometric view: each box's three visible faces, far boxes first."""
    from matplotlib.patches import Polygon

    view = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)  # towards the viewer
    ey = np.array([-1.0, -1.0, 2.0]) / np.sqrt(6.0)  # z up on the page
    ex = np.cross(ey, view)  # (-1, 1, 0)/sqrt 2, so that ex x ey = view (not a mirror image)
    shade = {0: 0.80, 1: 0.92, 2: 1.0}  # x, y, z faces
    items = [(b.kind, bx) for b in geom.bodies for bx in b.boxes] + [("hinge", hg.blank) for hg in geom.hinges]
    items += [("pzt", _pzt_box(geom, seat)) for seat in geom.pzt]
    items.sort(key=lambda it: float(it[1].centre @ view))
    from matplotlib.colors import to_rgb

    for kind, bx in items:
        lo, hi = bx.lo * _MM, bx.hi * _MM
        base = np.array(to_rgb(_KIND_COLOURS[kind] if kind != "pzt" else _PZT_COLOUR))
        for axis in range(3):  # the face at hi[axis] faces the viewer
            i, j = [k for k in range(3) if k != axis]
            corners = []
            for a, b in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = hi.copy()
                p[i] = lo[i] if a == 0 else hi[i]
                p[j] = lo[j] if b == 0 else hi[j]
                corners.append((p @ ex, p @ ey))
            ax.add_patch(Polygon(corners, closed=True, facecolor=base * shade[axis], edgecolor="k", lw=0.25))
    pts = np.array([[bx.lo, bx.hi] for _, bx in items]).reshape(-1, 3) * _MM
    u, v = pts @ ex, pts @ ey
    pad = 0.05 * float(max(np.ptp(u), np.ptp(v)))
    ax.set_xlim(u.min() - pad, u.max() + pad)
    ax.set_ylim(v.min() - pad, v.max() + pad)
    # axis triad in the lower right corner
    L = 0.08 * float(max(np.ptp(u), np.ptp(v)))
    o = np.array([u.max() - 1.2 * L, v.min() + 1.2 * L])
    for k, name in enumerate("xyz"):
        e = np.eye(3)[k]
        tip = o + L * np.array([e @ ex, e @ ey])
        ax.annotate("", xy=tip, xytext=o, arrowprops=dict(arrowstyle="-|>", color="k", lw=0.8, mutation_scale=8))
        ax.text(*(o + 1.25 * (tip - o)), name, fontsize=9, ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_axis_off()
    p = geom.params
    ax.set_title(f"3-PRC stage, isometric view (a = {p.a * _MM:.4g} mm, $l_1$ = {p.l1 * _MM:.4g} mm, "
                 f"w = {p.w * _MM:.4g} mm; mass {geom.mass:.3g} kg)", fontsize=10)
