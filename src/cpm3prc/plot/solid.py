"""The solid's drawing: the stage as three orthographic views or an isometric, dimensioned.

* :func:`geometry` -- a dimensioned drawing of a :class:`cpm3prc.solid.StageGeometry`
  (the parametric solid of :func:`cpm3prc.solid.build`), in mm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _validate
from ..errors import ParameterError
from ..units import TO_DISPLAY
from ._common import new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["geometry"]

_MM = TO_DISPLAY["mm"]  # the drawing's unit: m -> mm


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
    _validate.choice("view", view, ("three", "iso"))
    if not hasattr(geom, "bodies") or not hasattr(geom, "hinges"):
        raise ParameterError(f"geom must be a cpm3prc.solid.StageGeometry, got {type(geom).__name__}")
    if view == "iso":
        if ax is None:
            fig = new_figure(figsize=(8.0, 7.0))
            ax = fig.subplots()
        _iso_view(ax, geom)
        _geometry_legend(ax, geom, loc="center left", holes=False)
        return ax.figure
    if ax is None:
        fig = new_figure(figsize=(13.0, 12.0))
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
