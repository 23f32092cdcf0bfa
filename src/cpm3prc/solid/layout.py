r"""The dimensions of the stage that the paper does not give: :class:`Layout`, the rules
behind its defaults (:data:`LAYOUT_SOURCES`) and every dimension of limb 1 they resolve to
(:func:`resolved_dimensions`).

Every length the paper gives is a distance between notch-hinge centres (Sec. 3.2: "other
parameters refer to the distances between the centers of relevant notch hinges"); the layout
adds the rest (platform side, link and block depths, clearances, the fixing blocks and their
holes, the PZT's length), each a stated design or machining rule (docs/theory/geometry.md).

Units: SI (m) everywhere; :meth:`Layout.from_display_units` takes mm.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator

from .. import _kernels
from .._frozen import FrozenModel
from ..errors import ParameterError
from ..units import MM

__all__ = ["Layout", "LAYOUT_SOURCES", "LAYOUT_MAX_LENGTH", "resolved_dimensions"]

#: Largest length a Layout field may take [m]: a stage of more than a metre is not a micromanipulator.
LAYOUT_MAX_LENGTH = 1.0


def _lf(description: str, source: str, *, default: Any = None, unit: str = "m", **limits: Any) -> Any:
    if unit == "m":
        limits.setdefault("le", LAYOUT_MAX_LENGTH)
    return Field(
        default,
        description=f"{description} [{unit}]" if unit else description,
        json_schema_extra={"unit": unit, "source": source},
        **limits,
    )


class Layout(FrozenModel):
    """Every dimension of the stage that the paper does not give (SI, frozen).

    A field left at ``None`` follows the rule in its ``source``; a number
    overrides it.  ``docs/theory/geometry.md`` tabulates the defaults.  The
    paper's text gives no dimensioned drawing (Figs. 5, 14 and 16 are renderings
    without scales), so every default is a stated design or machining rule, not
    a measurement.
    """

    platform_side: float | None = _lf(
        "edge of the cubic mobile platform",
        "rule: 3 w, so that each limb's plate (thickness w) meets a face of the cube with w of "
        "clearance on either side for the other two limbs' plates", gt=0)
    link_depth: float | None = _lf(
        "in-plane depth h of the legs, equal to the hinge blank",
        "rule: t + 2r, the blank of a right-circular notch hinge whose two semicircular notches of "
        "radius r leave the thinnest section t (Fig. 6; Paros & Weisbord 1965)", gt=0)
    arm_depth: float | None = _lf(
        "in-plane depth of the two lever arms",
        "rule: w, square arms (the w x w bars of the mass model of Eq. 38, docs/mass_model.md)", gt=0)
    block_depth: float | None = _lf(
        "depth of the blocks that carry hinges (D, m1, m3, the PZT seat)",
        "rule: 2 (t + 2r), so that a notch of depth r leaves at least one blank depth of solid "
        "behind it", gt=0)
    clearance: float = _lf(
        "gap between parts that move relative to each other",
        "machining rule: 2 mm, far above the 0.25 mm wire-EDM kerf and the 0.16 mm output stroke",
        default=2e-3, gt=0)
    base_depth: float = _lf(
        "depth of each limb's fixing block (the ground bar under the lever pivots)",
        "machining rule: 20 mm, room for a fixing hole of 5.5 mm with 7 mm walls", default=20e-3, gt=0)
    hole_diameter: float = _lf(
        "diameter of the six fixing holes (two per limb, Sec. 7.3)",
        "ISO 273 medium clearance hole for an M5 screw: 5.5 mm", default=5.5e-3, gt=0)
    hole_edge_distance: float = _lf(
        "distance from a fixing hole's centre to the end of its fixing block",
        "machining rule: 2 hole diameters", default=11e-3, gt=0)
    min_wall: float = _lf(
        "thinnest wall allowed outside the notch hinges (StageGeometry.check)",
        "machining rule: 1 mm for wire-EDM of aluminium and titanium plate", default=1e-3, gt=0)
    pzt_length: float = _lf(
        "length of the piezo stack between its seat and the input block",
        "Sec. 7.1: the P-178.50 is 68 mm long", default=68e-3, gt=0)
    lever: Literal["amplification", "params"] = Field(
        "amplification",
        description="where the input arm l2 comes from: 'amplification' (l2 = l1/A_p, the "
        "lever amplifies by params.amplification) or 'params' (params.l2 as given; warns when "
        "l1/l2 != A_p)",
        json_schema_extra={"unit": "", "source": "Sec. 4.2: A_p = l1/l2"},
    )
    nesting: Literal["serial"] = Field(
        "serial",
        description="how a limb's joints are nested: 'serial' (platform - P joint - R-R legs - "
        "amplifier along the limb axis, the PRPR order of Fig. 11). The nested layout of Figs. 14 "
        "and 16 is not dimensioned in the paper and is not offered.",
        json_schema_extra={"unit": "", "source": "Fig. 11 (PRPR chain)"},
    )

    @field_validator("*", mode="before")
    @classmethod
    def _numbers_only(cls, value: Any, info: Any) -> Any:
        field = cls.model_fields[info.field_name]
        if (field.json_schema_extra or {}).get("unit") == "m":  # type: ignore[union-attr]
            if isinstance(value, (bool, str, bytes)) or (value is not None and not isinstance(value, (int, float))
                                                           and not hasattr(value, "__float__")):
                raise ValueError(
                    f"{info.field_name} = {value!r} is not a length: give a number in m "
                    f"(Layout.from_display_units takes mm), or None for the rule")
        return value

    @classmethod
    def from_display_units(cls, **values: Any) -> "Layout":
        """Build a layout from lengths in mm (choices as strings)."""
        out = {}
        for k, v in values.items():
            info = cls.model_fields.get(k)
            is_len = info is not None and (info.json_schema_extra or {}).get("unit") == "m"  # type: ignore[union-attr]
            if is_len and v is not None:
                if isinstance(v, (bool, str, bytes)) or not isinstance(v, (int, float)):
                    raise ParameterError(f"Layout.{k} = {v!r} is not a length: give a number in mm")
                v = v * MM
            out[k] = v
        return cls(**out)


#: Field -> where its default comes from (for docs/theory/geometry.md and reports).
LAYOUT_SOURCES = {n: (f.json_schema_extra or {})["source"] for n, f in Layout.model_fields.items()}  # type: ignore[index]


def resolved_dimensions(params, layout: Layout) -> dict[str, Any]:
    """Every dimension of limb 1 [m], from the design and the layout's rules.

    ``params`` is a :class:`CPMParameters` or any object with the attributes t, r, w,
    a, b, l, l1, l2, l3, amplification as floats or broadcastable arrays (the
    vectorised mass model of :func:`cpm3prc.solid.mass.stage_effective_mass` passes arrays).
    Keys: s (platform half side), h (link depth), ad (arm depth), bd (block depth),
    l2 (input arm), and the hinge-centre coordinates along the limb (see
    :mod:`cpm3prc.solid.construction`).
    """
    p, L = params, layout
    h_blank = p.t + 2.0 * p.r
    d: dict[str, Any] = {}
    d["s"] = (L.platform_side if L.platform_side is not None else 3.0 * p.w) / 2.0
    d["h"] = L.link_depth if L.link_depth is not None else h_blank
    d["ad"] = L.arm_depth if L.arm_depth is not None else p.w
    d["bd"] = L.block_depth if L.block_depth is not None else 2.0 * h_blank
    d["l2"] = _kernels.l2_rule(p.l1, p.amplification, p.l2, L.lever == "amplification")
    r, s, bd = p.r, d["s"], d["bd"]
    d["xP1"] = -s - r  # P-joint hinges, platform end
    d["xP2"] = d["xP1"] - p.l  # P-joint hinges, D end
    d["xD1"] = d["xP2"] - r  # D: [xD0, xD1]
    d["xD0"] = d["xD1"] - bd
    d["xR1"] = d["xD0"] - r  # R-R hinges, D end
    d["xR2"] = d["xR1"] - p.a  # R-R hinges, m1 end
    d["xF"] = d["xR2"] - r  # m1's face towards D
    d["yP"] = s - d["h"] / 2.0  # P legs at y = +-yP
    d["zR"] = p.b / 2.0  # R-R legs at z = +-zR
    # lever: arms along z at x = xA -+ l3/2; pivots z = -l1/2, tips z = +l1/2
    d["xA"] = d["xF"] - bd - 2.0 * L.clearance - d["ad"] / 2.0 - p.l3 / 2.0
    d["zpiv"] = -p.l1 / 2.0
    d["ztip"] = p.l1 / 2.0
    d["zin"] = d["zpiv"] + d["l2"]
    d["xarm_out"] = d["xA"] - p.l3 / 2.0
    d["xarm_in"] = d["xA"] + p.l3 / 2.0
    d["xin"] = d["xarm_out"] - d["ad"] / 2.0 - r  # input hinge centre
    d["xm3_1"] = d["xin"] - r
    d["xm3_0"] = d["xm3_1"] - bd
    d["xseat"] = d["xm3_0"] - L.pzt_length
    d["xbase0"] = d["xseat"] - bd
    d["xbase1"] = d["xarm_in"] + d["ad"] / 2.0 + L.clearance
    d["zbase1"] = d["zpiv"] - r
    d["zbase0"] = d["zbase1"] - L.base_depth
    d["zm1_top"] = d["ztip"] + r  # m1's top bar from here up by bd
    d["zF_lo"] = -(d["zR"] + d["h"] / 2.0)
    d["zF_hi"] = np.maximum(d["zR"] + d["h"] / 2.0, d["zm1_top"] + bd)
    return d
