"""What can be physically wrong with a built solid: overlapping or touching parts, notches
that do not fit their bodies, walls thinner than ``layout.min_wall``, arms shorter than the
stroke they carry.  :func:`check` finds them (:meth:`StageGeometry.check
<cpm3prc.solid.construction.StageGeometry.check>` calls it); each is a :class:`Finding`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError
from ..units import TO_DISPLAY

__all__ = ["Finding", "check", "TOUCH_TOLERANCE"]


@dataclass(frozen=True)
class Finding:
    """One physical problem found by :meth:`StageGeometry.check`."""

    kind: str  #: "overlap", "contact", "notch_fit", "thin_wall", "short_arm"
    parts: tuple[str, ...]
    size: float  #: the size of the clash or shortfall [m]
    message: str


_MM = TO_DISPLAY["mm"]  # the messages' unit: m -> mm

#: [m] faces closer than this touch (touching faces are not an overlap); the compliance network's
#: frames use it too (cpm3prc.compliance.frames).
TOUCH_TOLERANCE = 1e-9


def check(g, *, raise_on_error: bool = True) -> list[Finding]:
    """Find what is physically wrong with the solid ``g`` (a
    :class:`~cpm3prc.solid.construction.StageGeometry`): overlapping parts, notches that do not
    fit their bodies, walls thinner than ``layout.min_wall``, arms shorter than the stroke.

    Returns the findings (empty when the stage is sound); with ``raise_on_error``
    (default) raises :class:`~cpm3prc.errors.GeometryError` naming the parts and
    the size of each clash.
    """
    found = _overlaps(g) + _notch_fits(g) + _walls(g) + _arms(g)
    if found and raise_on_error:
        raise GeometryError(f"the stage geometry has {len(found)} problem(s): " + _summarise(found))
    return found


def _summarise(found: list[Finding]) -> str:
    """The findings' messages, the three limbs' copies of one problem said once."""
    groups: dict[str, list[int]] = {}
    for f in found:
        limbs = sorted({int(k) for k in re.findall(r"limb(\d)\.", f.message)})
        key = re.sub(r"limb\d\.", "limb{k}.", f.message)
        groups.setdefault(key, []).extend(limbs or [-1])
    out = []
    for key, limbs in groups.items():
        ks = sorted(set(k for k in limbs if k >= 0))
        if len(ks) > 1:
            out.append(key.replace("limb{k}.", f"limb{ks[0]}.") + f" (and the same in limb(s) {', '.join(map(str, ks[1:]))})")
        else:
            out.append(key.replace("limb{k}.", f"limb{ks[0]}." if ks else ""))
    return "; ".join(out)


def _solids(g):
    for b in g.bodies:
        for bx in b.boxes:
            yield b.name, bx
    for hg in g.hinges:
        yield hg.name, hg.blank


def _overlaps(g) -> list[Finding]:
    """Interiors that intersect, and faces that touch between parts that are not joined
    (in a monolithic plate, touching outlines would weld two moving parts together)."""
    items = list(_solids(g))
    joined = {frozenset((hg.name, n)) for hg in g.hinges for n in hg.bodies}
    lo = np.array([bx.lo for _, bx in items])
    hi = np.array([bx.hi for _, bx in items])
    ov = np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None])
    inside = np.all(ov > TOUCH_TOLERANCE, axis=2)
    touch = np.all(ov > -TOUCH_TOLERANCE, axis=2) & (np.sum(ov > TOUCH_TOLERANCE, axis=2) >= 2) & ~inside
    found, seen = [], set()
    for kind, mask in (("overlap", inside), ("contact", touch)):
        for i, j in zip(*np.nonzero(np.triu(mask, 1))):
            a, b = items[i][0], items[j][0]
            if a == b or (a, b) in seen or frozenset((a, b)) in joined:
                continue
            seen.add((a, b))
            if kind == "overlap":
                depth = float(np.min(ov[i, j]))
                msg = f"{a} and {b} overlap by {depth * _MM:.3g} mm"
            else:
                depth = float(np.sort(ov[i, j])[1])
                msg = (f"{a} and {b} touch over a face {depth * _MM:.3g} mm wide without a hinge "
                       f"between them (leave layout.clearance = {g.layout.clearance * _MM:.3g} mm)")
            found.append(Finding(kind, (a, b), depth, msg))
    return found


def _notch_fits(g) -> list[Finding]:
    """Each hinge's blank must sit whole on the faces of each body it joins."""
    out = []
    names = {b.name: b for b in g.bodies}
    for hg in g.hinges:
        bl = hg.blank
        cross = np.abs(hg.along) < 0.5
        need = float(np.prod(bl.size[cross]))
        for bname in hg.bodies:
            covered = 0.0
            for bx in names[bname].boxes:
                ov = bx.overlap(bl)
                if abs(float(np.abs(hg.along) @ ov)) > 1e-9:  # not touching the blank's end face
                    continue
                covered += float(np.prod(np.maximum(ov[cross], 0.0)))
            if covered < need * (1.0 - 1e-9):
                short = (need - covered) / hg.w
                out.append(Finding("notch_fit", (hg.name, bname), short,
                                   f"the notch hinge {hg.name} (blank {hg.blank_depth * _MM:.3g} mm x "
                                   f"{hg.w * _MM:.3g} mm) does not fit the face of {bname} "
                                   f"(short by {short * _MM:.3g} mm of its depth)"))
    return out


def _walls(g) -> list[Finding]:
    out = []
    L = g.layout
    for b in g.bodies:
        for bx in b.boxes:
            thin = float(np.min(bx.size))
            if thin < L.min_wall - 1e-12:
                out.append(Finding("thin_wall", (b.name,), L.min_wall - thin,
                                   f"{b.name} has a wall of {thin * _MM:.3g} mm, thinner than "
                                   f"layout.min_wall = {L.min_wall * _MM:.3g} mm"))
        for hole in b.holes:
            # the hole's circle must lie inside one box of its body, with min_wall around it
            perp = np.abs(hole.axis) < 0.5
            walls = [float(np.min(np.minimum(hole.centre - bx.lo, bx.hi - hole.centre)[perp])) - hole.diameter / 2.0
                     for bx in b.boxes if np.all(hole.centre >= bx.lo - 1e-12) and np.all(hole.centre <= bx.hi + 1e-12)]
            wall = max(walls) if walls else -np.inf
            if wall < L.min_wall - 1e-12:
                if np.isfinite(wall):
                    msg = (f"{hole.name} leaves a wall of {wall * _MM:.3g} mm in {b.name}, thinner than "
                           f"layout.min_wall = {L.min_wall * _MM:.3g} mm")
                else:
                    msg = f"{hole.name} (at {np.round(hole.centre * _MM, 3).tolist()} mm) lies outside {b.name}"
                out.append(Finding("thin_wall", (hole.name, b.name),
                                   L.min_wall - wall if np.isfinite(wall) else hole.diameter, msg))
        for i, h1 in enumerate(b.holes):
            for h2 in b.holes[i + 1:]:
                gap = float(np.linalg.norm(h1.centre - h2.centre)) - 0.5 * (h1.diameter + h2.diameter)
                if gap < L.min_wall - 1e-12:
                    out.append(Finding("thin_wall", (h1.name, h2.name), L.min_wall - gap,
                                       f"{h1.name} and {h2.name} leave {gap * _MM:.3g} mm between them, "
                                       f"less than layout.min_wall = {L.min_wall * _MM:.3g} mm"))
    return out


def _arms(g) -> list[Finding]:
    """Every arm must be longer than the motion it carries (else L(1 - cos(d/L)) of
    Eqs. 9-14 has no meaning): l, a, l1 than the output stroke A_p Q, l2 than Q."""
    p, d = g.params, g.dims
    out_stroke = p.l1 / d["l2"] * p.stroke  # the lever as built
    out = []
    for name, length, stroke in (("l (P-joint legs)", p.l, out_stroke), ("a (R-R legs)", p.a, out_stroke),
                                 ("l1 (lever arm)", p.l1, out_stroke), ("l2 (input arm)", d["l2"], p.stroke)):
        if length <= stroke:
            out.append(Finding("short_arm", (name,), stroke - length,
                               f"{name} = {length * _MM:.4g} mm is not longer than the stroke it carries, "
                               f"{stroke * _MM:.4g} mm"))
    for name, length in (("l (P-joint legs)", p.l), ("a (R-R legs)", p.a), ("l1 (lever arm)", p.l1)):
        if length - 2 * p.r < g.layout.min_wall:
            out.append(Finding("notch_fit", (name,), g.layout.min_wall - (length - 2 * p.r),
                               f"{name} = {length * _MM:.4g} mm leaves {(length - 2 * p.r) * _MM:.3g} mm of "
                               f"link between its two hinges of length 2r = {2 * p.r * _MM:.3g} mm"))
    return out
