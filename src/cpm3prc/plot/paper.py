r"""Figures of the paper's results: parasitic motion (Figs. 10 and 17) and the
``cpm3prc reproduce`` table against the paper.

* :func:`parasitic_motion` -- e1, e2, e3 and the net u_z vs the output displacement d2,
  limb 2 driven (PRB model, Eqs. 9-15): the analytic counterparts of Figs. 10 and 17;
* :func:`paper_vs_model` -- relative errors of the ``cpm3prc reproduce`` rows.

Axes are in the paper's display units (:mod:`cpm3prc.units`: µm, mm, %).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .. import parasitic
from ..errors import ParameterError
from ..params import CPMParameters
from ..units import TO_DISPLAY, from_si
from ._common import new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..reproduce import Row

__all__ = ["parasitic_motion", "paper_vs_model"]

_UM = TO_DISPLAY["um"]  # the unit of every axis of the parasitic motion: m -> µm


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
        (e.g. :data:`cpm3prc.paper.FEA_PARASITIC_TABLE2`); None for no comparison panel.
    n : int
        number of points of the curves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    d2_max = params.amplification * params.stroke if d2_max is None else float(d2_max)
    d2 = np.linspace(0.0, d2_max, n)
    e = parasitic.translations(params, d2)
    fig = new_figure(figsize=(11.0, 4.6) if fea else (6.8, 4.6))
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
    geometry = (f"l = {from_si(params.l, 'mm'):g} mm, $l_1$ = {from_si(params.l1, 'mm'):g} mm, "
                f"a = {from_si(params.a, 'mm'):g} mm")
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
        raise ParameterError("no row has a paper value: pass the rows of cpm3prc.reproduce.rows()")
    fig = new_figure(figsize=(13.0, 0.30 * len(rows) + 1.8))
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
