r"""The effective mass of the whole stage from its solids (Eq. 38 completed), vectorised over
designs so that the design problem can evaluate it inside its objective.

It runs the construction's arithmetic (:func:`cpm3prc.solid.construction.limb_solids`) on
floats or on arrays of designs, without building a :class:`~cpm3prc.solid.construction.StageGeometry`.
"""

from __future__ import annotations

from typing import Any

from .construction import limb_solids, platform_box
from .layout import Layout, resolved_dimensions
from .parts import hinge_volume
from ..errors import ParameterError
from ..params import CPMParameters

__all__ = ["stage_effective_mass"]


def _box_mass_and_pivot_inertia(rho, bx, pivot, axis_idx):
    """Mass [kg] of a box (x0, x1, y0, y1, z0, z1) and its moment of inertia [kg m^2] about
    the line through ``pivot`` (a point of the limb frame) along coordinate axis ``axis_idx``."""
    ext = [bx[1] - bx[0], bx[3] - bx[2], bx[5] - bx[4]]
    c = [0.5 * (bx[0] + bx[1]), 0.5 * (bx[2] + bx[3]), 0.5 * (bx[4] + bx[5])]
    m = rho * ext[0] * ext[1] * ext[2]
    perp = [k for k in range(3) if k != axis_idx]
    I = m * sum(ext[k] ** 2 / 12.0 + (c[k] - pivot[k]) ** 2 for k in perp)
    return m, I


def stage_effective_mass(params, layout: Layout | None = None):
    r"""Effective mass [kg] of the whole stage on one PZT coordinate q, from its solids.

    Eq. 38 completed: the kinetic energy of every moving body of the geometry under
    the PRB motion of one axis, d = A_p q (docs/theory/geometry.md).  Along the
    driven limb's axis the platform, that limb's output block m1, its body D and
    its four legs translate with d, its two lever arms pivot with their tips on d,
    and its input block moves with q; the limb whose P joint takes the motion has
    two P legs pivoting (tips on d); the limb whose R-R legs take it has those two
    legs pivoting and its D and P legs translating with d:

    .. math::
        M = A^2\,\Big[m_0 + m_1 + 2m_D + 4m_P + 2m_{RR}
            + \frac{I_{arm,out} + I_{arm,in}}{l_1^2} + \frac{2 I_P}{l^2} + \frac{2 I_{RR}}{a^2}\Big] + m_3

    with A = l1/l2 the lever ratio as built (A_p unless ``Layout(lever="params")``), I the
    moments of inertia of the pivoting links about their pivots (the outer arm carries the
    input hinge's half) and each hinge's mass split half and half between the bodies it joins.  No identified
    constant.  For Eq. 38 as printed (five parts) use :meth:`~cpm3prc.solid.construction.StageGeometry.lumped_masses`
    with :func:`cpm3prc.dynamics.effective_mass`.

    Parameters
    ----------
    params : CPMParameters, or any object with attributes rho [kg/m^3], t, r, w, a, b,
        l, l1, l2, l3 [m] and amplification [-] as floats or broadcastable arrays.
    layout : Layout, optional
        The dimensions the paper does not give (default ``Layout()``).

    Returns
    -------
    float or numpy.ndarray
        [kg], broadcast over the inputs.
    """
    layout = Layout() if layout is None else layout
    if not isinstance(layout, Layout):
        raise ParameterError(f"layout must be a cpm3prc.solid.Layout, got {type(layout).__name__}")
    p = params
    need = ("rho", "t", "r", "w", "a", "b", "l", "l1", "l2", "l3", "amplification")
    missing = [k for k in need if not hasattr(p, k)]
    if missing:
        raise ParameterError(
            f"stage_effective_mass needs a CPMParameters, or an object with the attributes {', '.join(need)} "
            f"(SI, floats or arrays); {type(p).__name__} has no {', '.join(missing)}")
    if not isinstance(p, CPMParameters):  # arrays: the same checks CPMParameters makes
        from .. import _validate as v

        for k in need:
            v.positive(k, getattr(p, k), "" if k == "amplification" else ("kg/m^3" if k == "rho" else "m"))
    d = resolved_dimensions(p, layout)
    solids, hinges = limb_solids(p, d)
    rho = p.rho
    hinge_mass = rho * hinge_volume(p.t, p.r, p.w)
    # half of each hinge to each of its bodies (the platform gets its halves from 3 limbs)
    half: dict[str, Any] = {}  # floats or arrays (vectorised designs)
    for *_, a, b in hinges:
        for n in (a, b):
            half[n] = half.get(n, 0.0) + 0.5 * hinge_mass

    def mass(name):
        return sum(_box_mass_and_pivot_inertia(rho, bx, (0, 0, 0), 0)[0] for bx in solids[name][1]) + half[name]

    def pivot_inertia(name, pivot, axis_idx, hinge_points):
        I = sum(_box_mass_and_pivot_inertia(rho, bx, pivot, axis_idx)[1] for bx in solids[name][1])
        perp = [k for k in range(3) if k != axis_idx]
        for pt in hinge_points:  # the link's hinge halves, as point masses
            I = I + 0.5 * hinge_mass * sum((pt[k] - pivot[k]) ** 2 for k in perp)
        return I

    m0 = _box_mass_and_pivot_inertia(rho, platform_box(d), (0, 0, 0), 0)[0] + 3.0 * 2.0 * 0.5 * hinge_mass
    m1, mD, m3 = mass("m1"), mass("D"), mass("m3")
    mP, mRR = mass("p_leg_upper"), mass("rr_leg_upper")
    zp, ztip, zin, xo = d["zpiv"], d["ztip"], d["zin"], d["xarm_out"]
    piv_o = (xo, 0.0, zp)
    I_arm_outer = pivot_inertia("arm_outer", piv_o, 1, [(xo, 0.0, ztip), (d["xin"], 0.0, zin)])
    piv_i = (d["xarm_in"], 0.0, zp)
    I_arm_inner = pivot_inertia("arm_inner", piv_i, 1, [(d["xarm_in"], 0.0, ztip)])
    yP = d["yP"]
    I_P = pivot_inertia("p_leg_upper", (d["xP2"], yP, 0.0), 2, [(d["xP1"], yP, 0.0), (d["xP2"], yP, 0.0)])
    zR = d["zR"]
    I_RR = pivot_inertia("rr_leg_upper", (d["xR2"], 0.0, zR), 1, [(d["xR1"], 0.0, zR), (d["xR2"], 0.0, zR)])
    ap2 = (p.l1 / d["l2"]) ** 2  # the lever as built: A_p, or l1/l2 with Layout(lever="params")
    translating = m0 + m1 + 2.0 * mD + 4.0 * mP + 2.0 * mRR
    pivoting = (I_arm_outer + I_arm_inner) / p.l1**2 + 2.0 * I_P / p.l**2 + 2.0 * I_RR / p.a**2
    # the hinges' point masses above counted the pivot hinge half at zero distance; the
    # pivot halves of the links in half[] were added to mass() only, which pivoting links
    # do not use, so nothing is counted twice
    return ap2 * (translating + pivoting) + m3
