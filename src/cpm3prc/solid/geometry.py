r"""One parametric solid model of the whole 3-PRC stage: the single source of its dimensions.

:func:`build` turns a design (:class:`~cpm3prc.params.CPMParameters`) and a
:class:`Layout` (every dimension the paper does not give) into a frozen
:class:`StageGeometry`: every body as disjoint axis-aligned boxes (so that
volumes, masses, centroids and inertia tensors are exact), every notch hinge
(centre, working axis, t, r, w and the two bodies it joins), the PZT seats, the
six fixing holes of Sec. 7.3, the platform and its reference point.  The
compliance network (:mod:`cpm3prc.compliance.stage`), the geometric mass model
(:func:`cpm3prc.compliance.stage.modes`),
the mobility analysis (:mod:`cpm3prc.compliance.mobility`) and the CAD export
(:mod:`cpm3prc.solid.cad`) all read their dimensions from here.

Layout of limb 1 (actuated along x; limbs 2 and 3 follow by the cyclic
permutation x -> y -> z -> x of Fig. 5, so that the three actuation axes meet at
the platform's reference point, Step 1 of Sec. 3.1).  Coordinates in the limb's
own frame, the platform centred at the origin, the limb along -x::

    plate "P"  (the x-y plane, thickness w along z): the passive P joint (Figs. 4, 11)
        platform face x = -s | 4 notch hinges | two legs, hinge centres l apart, at
        y = +-(s - h/2) | body D
    plate "A"  (the x-z plane, thickness w along y): R-R legs and amplifier (Fig. 6)
        body D | two R-R legs, hinge centres a apart, at z = +-b/2 | output block m1
        (a C-shaped frame) | lever: two arms along z, hinge centres l1 apart, l3
        apart along x, pivots on the fixing block | input block m3 hinged to the
        outer arm at l2 = l1/A_p from its pivot | PZT along x | fixing block with two
        fixing holes

Every length the paper gives is a distance between notch-hinge centres
(Sec. 3.2: "other parameters refer to the distances between the centers of
relevant notch hinges"): each hinge is a blank of length 2r along its link
and depth h = t + 2r across it, with two semicircular notches of radius r
(Fig. 6), so a link of centre distance L is a solid bar of length L - 2r.

Units: SI (m, kg, kg m^2) everywhere; :meth:`Layout.from_display_units` takes mm.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, Mapping, cast

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from .. import _kernels
from .._rigid import rigid_mass_matrix
from ..errors import GeometryError, GeometryWarning, ParameterError
from ..params import CPMParameters

__all__ = [
    "Layout",
    "Box",
    "Body",
    "Hinge",
    "Hole",
    "PZTSeat",
    "Profile",
    "StageGeometry",
    "Finding",
    "build",
    "resolve",
    "is_lever_arm",
    "effective_mass",
    "resolved_dimensions",
    "LAYOUT_SOURCES",
    "CYCLE",
]

#: Cyclic permutation x -> y -> z -> x that maps limb 1 onto limb 2 and limb 2 onto limb 3.
CYCLE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_EX, _EY, _EZ = np.eye(3)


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


class Layout(BaseModel):
    """Every dimension of the stage that the paper does not give (SI, frozen).

    A field left at ``None`` follows the rule in its ``source``; a number
    overrides it.  ``docs/theory/geometry.md`` tabulates the defaults.  The
    paper's text gives no dimensioned drawing (Figs. 5, 14 and 16 are renderings
    without scales), so every default is a stated design or machining rule, not
    a measurement.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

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

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            from ..params import _format_validation_error

            raise ParameterError(_format_validation_error(type(self), exc)) from None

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
                v = v * 1e-3
            out[k] = v
        return cls(**out)

    def replace(self, **changes: Any) -> "Layout":
        """A re-validated copy with some fields changed (SI)."""
        return type(self)(**{**self.model_dump(), **changes})


#: Field -> where its default comes from (for docs/theory/geometry.md and reports).
LAYOUT_SOURCES = {n: (f.json_schema_extra or {})["source"] for n, f in Layout.model_fields.items()}  # type: ignore[index]


# --------------------------------------------------------------------------------------
# Solids
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Box:
    """An axis-aligned box from corner ``lo`` to corner ``hi`` [m] (global axes)."""

    lo: np.ndarray
    hi: np.ndarray

    @property
    def size(self) -> np.ndarray:
        """Edge lengths along x, y, z [m]."""
        return self.hi - self.lo

    @property
    def centre(self) -> np.ndarray:
        """Centre [m]."""
        return 0.5 * (self.lo + self.hi)

    @property
    def volume(self) -> float:
        """[m^3]"""
        return float(np.prod(self.size))

    def inertia(self, mass: float) -> np.ndarray:
        """Inertia tensor about the box centre [kg m^2] for a mass ``mass`` [kg]."""
        a, b, c = self.size
        return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])

    def overlap(self, other: "Box") -> np.ndarray:
        """Overlap depth along each axis [m] (all > 0 means the interiors intersect)."""
        return np.minimum(self.hi, other.hi) - np.maximum(self.lo, other.lo)

    def transformed(self, R: np.ndarray) -> "Box":
        """The box under a permutation matrix R (stays axis-aligned)."""
        p, q = R @ self.lo, R @ self.hi
        return Box(_ro(np.minimum(p, q)), _ro(np.maximum(p, q)))


def _ro(a) -> np.ndarray:
    """A read-only float copy: the geometry is frozen, its arrays too."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _box(x0, x1, y0, y1, z0, z1) -> Box:
    lo = _ro([min(x0, x1), min(y0, y1), min(z0, z1)])
    hi = _ro([max(x0, x1), max(y0, y1), max(z0, z1)])
    return Box(lo, hi)


@dataclass(frozen=True)
class Hole:
    """A cylindrical through hole [m]: centre, unit axis, diameter, depth; in body ``body``."""

    name: str
    body: str
    centre: np.ndarray
    axis: np.ndarray
    diameter: float
    depth: float

    @property
    def volume(self) -> float:
        return math.pi * self.diameter**2 / 4.0 * self.depth


@dataclass(frozen=True)
class Body:
    """A rigid body of the stage: disjoint boxes minus holes, of density ``rho``.

    ``kind`` is ``"platform"``, ``"link"``, ``"block"`` or ``"ground"``; ``limb`` is
    0, 1, 2 (None for the platform).  ``plate`` names the planar profile(s) the body
    is cut from (``"P"``, ``"A"`` or both).
    """

    name: str
    kind: str
    limb: int | None
    boxes: tuple[Box, ...]
    rho: float
    holes: tuple[Hole, ...] = ()
    plate: tuple[str, ...] = ()

    @property
    def volume(self) -> float:
        """[m^3]"""
        return sum(b.volume for b in self.boxes) - sum(h.volume for h in self.holes)

    @property
    def mass(self) -> float:
        """[kg]"""
        return self.rho * self.volume

    @property
    def centroid(self) -> np.ndarray:
        """[m]"""
        m = sum(b.volume * b.centre for b in self.boxes) - sum(h.volume * h.centre for h in self.holes)
        return cast(np.ndarray, m / self.volume)  # m is an array (sum of volume * centre)

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor about the centroid [kg m^2], shape (3, 3)."""
        c = self.centroid
        J = np.zeros((3, 3))
        for b in self.boxes:
            m = self.rho * b.volume
            J += b.inertia(m) + m * _shift(b.centre - c)
        for h in self.holes:
            m = self.rho * h.volume
            R2, L = (h.diameter / 2.0) ** 2, h.depth
            ax = np.asarray(h.axis, dtype=float)
            own = m * ((3 * R2 + L * L) / 12.0 * (np.eye(3) - np.outer(ax, ax)) + R2 / 2.0 * np.outer(ax, ax))
            J -= own + m * _shift(h.centre - c)
        return J

    def mass_matrix(self) -> np.ndarray:
        """6x6 rigid-body mass matrix on the network coordinates [theta; u] of
        :mod:`cpm3prc.compliance.network` (rotation, translation of the point at the origin):
        M = T(c)^T diag(J_c, m I) T(c), c the centroid [kg, kg m, kg m^2 blocks]."""
        return rigid_mass_matrix(self.mass, self.centroid, self.inertia)


def _shift(d: np.ndarray) -> np.ndarray:
    """Parallel-axis term (|d|^2 I - d d^T) per unit mass [m^2]."""
    return float(d @ d) * np.eye(3) - np.outer(d, d)


def hinge_volume(t, r, w):
    """Volume [m^3] of a right-circular notch hinge (Fig. 6): its blank 2r x (t + 2r) x w minus
    two semicircular notches of radius r, w (2r (t + 2r) - pi r^2); t, r, w [m], arrays broadcast."""
    return w * (2.0 * r * (t + 2.0 * r) - math.pi * r**2)


def _platform_box(d) -> tuple:
    """The platform cube, centred on the reference point P, as (x0, x1, y0, y1, z0, z1) [m]."""
    s = d["s"]
    return (-s, s, -s, s, -s, s)


@dataclass(frozen=True)
class Hinge:
    """A right-circular notch hinge (Fig. 6).

    ``axis`` is the working (rotation) axis, ``along`` the direction of the link
    through the hinge, ``across`` = axis x along the direction across the notch;
    ``t`` thinnest section, ``r`` notch radius, ``w`` width along ``axis`` [m].
    It joins ``bodies[0]`` to ``bodies[1]``.
    """

    name: str
    limb: int
    centre: np.ndarray
    axis: np.ndarray
    along: np.ndarray
    t: float
    r: float
    w: float
    bodies: tuple[str, str]
    rho: float

    @property
    def across(self) -> np.ndarray:
        """Unit vector across the notch, axis x along [-]."""
        return np.cross(self.axis, self.along)

    @property
    def blank_depth(self) -> float:
        """h = t + 2r [m]."""
        return self.t + 2.0 * self.r

    @property
    def volume(self) -> float:
        """Blank 2r x h x w minus two semicircular notches (pi r^2 w in all) [m^3]."""
        return hinge_volume(self.t, self.r, self.w)

    @property
    def mass(self) -> float:
        """[kg]"""
        return self.rho * self.volume

    @property
    def blank(self) -> Box:
        """The hinge's blank as an axis-aligned box [m]."""
        half = (np.abs(self.along) * self.r + np.abs(self.across) * self.blank_depth / 2.0
                + np.abs(self.axis) * self.w / 2.0)
        return Box(self.centre - half, self.centre + half)

    @property
    def notch_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres of the two notch circles [m] (on the blank's faces)."""
        off = (self.t / 2.0 + self.r) * self.across
        return self.centre + off, self.centre - off

    def frame(self) -> np.ndarray:
        """Hinge axes as columns, as :mod:`cpm3prc.compliance.stage` orders them: x = working axis,
        y = across the notch, z = along the link."""
        return np.column_stack([self.axis, self.across, self.along])


@dataclass(frozen=True)
class PZTSeat:
    """Piezo stack of a limb: its axis (unit, direction of push), the seat point on the
    fixing block and the contact point on the input block m3 [m]; length [m]."""

    limb: int
    axis: np.ndarray
    seat: np.ndarray
    contact: np.ndarray
    length: float
    seat_body: str
    input_body: str


@dataclass(frozen=True)
class Profile:
    """One planar plate of a limb, for a 2D drawing (DXF for wire EDM).

    ``origin`` and the unit vectors ``u``, ``v`` map plane coordinates to space;
    ``rects`` are disjoint (u0, u1, v0, v1) rectangles [m]; ``notches`` are the
    (u, v, radius) of the semicircular notches on rectangle edges (material
    removed); ``holes`` are (u, v, radius) through holes; ``thickness`` [m] along
    ``normal``, centred on the plane.
    """

    name: str
    limb: int
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    thickness: float
    rects: tuple[tuple[float, float, float, float], ...]
    notches: tuple[tuple[float, float, float], ...]
    holes: tuple[tuple[float, float, float], ...]

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the plate, u x v [-]."""
        return np.cross(self.u, self.v)

    @property
    def area(self) -> float:
        """Area of the profile [m^2]: rectangles - notch semicircles - holes."""
        rect = sum((u1 - u0) * (v1 - v0) for u0, u1, v0, v1 in self.rects)
        return rect - sum(math.pi * r * r / 2.0 for *_, r in self.notches) - sum(
            math.pi * r * r for *_, r in self.holes)


@dataclass(frozen=True)
class Finding:
    """One physical problem found by :meth:`StageGeometry.check`."""

    kind: str  #: "overlap", "contact", "notch_fit", "thin_wall", "short_arm"
    parts: tuple[str, ...]
    size: float  #: the size of the clash or shortfall [m]
    message: str


@dataclass(frozen=True)
class StageGeometry:
    """The solid model of a design (frozen).  Build it with :func:`build`.

    Attributes are SI: bodies (:class:`Body`), hinges (:class:`Hinge`), PZT
    seats, fixing holes, profiles (plates for DXF), the platform's name and its
    reference point P [m] (Sec. 4.2: the origin of the fixed frame O).
    """

    params: CPMParameters
    layout: Layout
    bodies: tuple[Body, ...]
    hinges: tuple[Hinge, ...]
    pzt: tuple[PZTSeat, ...]
    holes: tuple[Hole, ...]
    profiles: tuple[Profile, ...]
    platform: str = "platform"
    reference_point: np.ndarray = field(default_factory=lambda: _ro(np.zeros(3)))
    #: every resolved dimension of limb 1 [m] (read-only; see :func:`resolved_dimensions`)
    dims: Mapping[str, float] = field(default_factory=dict)

    # --- look-ups ------------------------------------------------------------------
    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise ParameterError(f"no body named {name!r}; bodies: {', '.join(b.name for b in self.bodies)}")

    @property
    def moving_bodies(self) -> tuple[Body, ...]:
        return tuple(b for b in self.bodies if b.kind != "ground")

    # --- mass properties -----------------------------------------------------------
    @property
    def volume(self) -> float:
        """Volume of the whole solid (bodies and hinges) [m^3]."""
        return sum(b.volume for b in self.bodies) + sum(h.volume for h in self.hinges)

    @property
    def mass(self) -> float:
        """Mass of the whole stage, fixing blocks included [kg]."""
        return sum(b.mass for b in self.bodies) + sum(h.mass for h in self.hinges)

    @property
    def moving_mass(self) -> float:
        """Mass of everything but the fixing blocks [kg] (hinges to ground count half)."""
        ground = {b.name for b in self.bodies if b.kind == "ground"}
        m = sum(b.mass for b in self.moving_bodies)
        for h in self.hinges:
            m += h.mass * sum(0.5 for n in h.bodies if n not in ground)
        return m

    def mass_table(self) -> list[dict[str, Any]]:
        """One row per body: name, kind, limb, volume [m^3], mass [kg], centroid [m],
        principal moments of inertia about the centroid [kg m^2]."""
        rows = []
        for b in self.bodies:
            rows.append({"name": b.name, "kind": b.kind, "limb": b.limb, "volume_m3": b.volume,
                         "mass_kg": b.mass, "centroid_m": b.centroid.tolist(),
                         "principal_inertia_kg_m2": np.linalg.eigvalsh(b.inertia).tolist()})
        return rows

    def to_pandas(self):
        """:meth:`mass_table` as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.mass_table()).set_index("name")

    def lumped_masses(self) -> dict[str, float]:
        """The parts m0..m4 of Eq. 38, from the solids [kg]: m0 the platform, m1 one output
        block, m2 one lever arm, m3 one input block, m4 one R-R leg (each with half of its
        hinges' material)."""
        half: dict[str, float] = {}
        for h in self.hinges:
            for n in h.bodies:
                half[n] = half.get(n, 0.0) + 0.5 * h.mass
        get = lambda n: self.body(n).mass + half.get(n, 0.0)  # noqa: E731
        return {"m0": get("platform"), "m1": get("limb0.m1"), "m2": get("limb0.arm_outer"),
                "m3": get("limb0.m3"), "m4": get("limb0.rr_leg_upper"),
                "m_P_leg": get("limb0.p_leg_upper"), "m_D": get("limb0.D")}

    # --- checks --------------------------------------------------------------------
    def check(self, *, raise_on_error: bool = True) -> list[Finding]:
        """Find what is physically wrong: overlapping parts, notches that do not fit their
        bodies, walls thinner than ``layout.min_wall``, arms shorter than the stroke.

        Returns the findings (empty when the stage is sound); with ``raise_on_error``
        (default) raises :class:`~cpm3prc.errors.GeometryError` naming the parts and
        the size of each clash.
        """
        found = _overlaps(self) + _notch_fits(self) + _walls(self) + _arms(self)
        if found and raise_on_error:
            raise GeometryError(f"the stage geometry has {len(found)} problem(s): " + _summarise(found))
        return found

    def __repr__(self) -> str:
        return (f"StageGeometry({len(self.bodies)} bodies, {len(self.hinges)} hinges, "
                f"{len(self.holes)} fixing holes, mass {self.mass:.3f} kg, "
                f"moving {self.moving_mass:.3f} kg)")

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td><code>{b.name}</code></td><td>{b.kind}</td><td style='text-align:right'>"
            f"{b.mass * 1e3:.1f}</td></tr>" for b in self.bodies)
        return (f"<b>StageGeometry</b>: {len(self.hinges)} hinges, {len(self.holes)} fixing holes, "
                f"total {self.mass:.3f} kg<table><thead><tr><th>body</th><th>kind</th>"
                f"<th>mass [g]</th></tr></thead><tbody>{rows}</tbody></table>")


# --------------------------------------------------------------------------------------
# Construction
# --------------------------------------------------------------------------------------


def resolved_dimensions(params, layout: Layout) -> dict[str, Any]:
    """Every dimension of limb 1 [m], from the design and the layout's rules.

    ``params`` is a :class:`CPMParameters` or any object with the attributes t, r, w,
    a, b, l, l1, l2, l3, amplification as floats or broadcastable arrays (the
    vectorised mass model of :func:`effective_mass` passes arrays).
    Keys: s (platform half side), h (link depth), ad (arm depth), bd (block depth),
    l2 (input arm), and the hinge-centre coordinates along the limb (see the module
    docstring).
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


def build(params: CPMParameters, layout: Layout | None = None, *, check: bool = True) -> StageGeometry:
    """Build the solid model of a design.

    Parameters
    ----------
    params : CPMParameters
        The design (SI): lengths a, b, l, l1, l3 and the hinge t, r, w [m], the
        amplification A_p [-], the density rho [kg/m^3].  ``params.l2`` [m] is used
        only with ``layout.lever == "params"``; otherwise l2 = l1/A_p.
    layout : Layout, optional
        The dimensions the paper does not give (default: ``Layout()``, the rules of
        docs/theory/geometry.md).
    check : bool
        Run :meth:`StageGeometry.check` and raise :class:`~cpm3prc.errors.GeometryError`
        on interfering or unbuildable geometry (default True).

    Returns
    -------
    StageGeometry

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> g = build(TABLE1)
    >>> len(g.hinges), len(g.holes)
    (39, 6)
    """
    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    layout = Layout() if layout is None else layout
    if not isinstance(layout, Layout):
        raise ParameterError(f"layout must be a cpm3prc.solid.geometry.Layout, got {type(layout).__name__}")
    _lever_warning(params, layout)
    d = resolved_dimensions(params, layout)
    bodies: list[Body] = []
    hinges: list[Hinge] = []
    seats: list[PZTSeat] = []
    profiles: list[Profile] = []
    bodies.append(Body("platform", "platform", None, (_box(*_platform_box(d)),), params.rho))
    R = np.eye(3)
    for limb in range(3):
        b, h, seat, prof = _limb(params, layout, d, limb, R)
        bodies += b
        hinges += h
        seats.append(seat)
        profiles += prof
        R = CYCLE @ R
    holes = tuple(hole for body in bodies for hole in body.holes)
    geom = StageGeometry(params=params, layout=layout, bodies=tuple(bodies), hinges=tuple(hinges),
                         pzt=tuple(seats), holes=holes, profiles=tuple(profiles),
                         dims=MappingProxyType({k: float(v) for k, v in d.items()}))
    if check:
        geom.check()
    return geom


def _lever_warning(params: CPMParameters, layout: Layout) -> None:
    if layout.lever == "params":
        if not np.isclose(params.lever_ratio, params.amplification, rtol=1e-9):
            warnings.warn(
                f"layout.lever='params': the lever is built with l2 = {params.l2 * 1e3:.6g} mm, so it "
                f"amplifies by l1/l2 = {params.lever_ratio:.4g}, not by A_p = {params.amplification:.4g}",
                GeometryWarning, stacklevel=3)
    elif not np.isclose(params.lever_ratio, params.amplification, rtol=1e-9):
        warnings.warn(
            f"params.l2 = {params.l2 * 1e3:.6g} mm gives l1/l2 = {params.lever_ratio:.4g} != A_p = "
            f"{params.amplification:.4g}; the geometry builds the lever with l2 = l1/A_p = "
            f"{_kernels.l2_rule(params.l1, params.amplification, params.l2, True) * 1e3:.6g} mm "
            "(pass Layout(lever='params') to use params.l2)",
            GeometryWarning, stacklevel=3)


def _limb_solids(p, d: dict[str, Any]):
    """Limb 1's solids in its own frame, as plain arithmetic on the dimensions ``d``
    (so that it runs on floats for :func:`build` and on arrays for :func:`effective_mass`).

    Returns ``bodies``: name -> (kind, [(x0, x1, y0, y1, z0, z1), ...] with x0 <= x1 ...,
    plates), and ``hinges``: [(name, centre, axis, along, body_a, body_b)].
    """
    r, hw = p.r, p.w / 2.0
    h, ad, bd, s = d["h"], d["ad"], d["bd"], d["s"]
    bodies: dict[str, tuple] = {}
    hinges: list[tuple] = []
    # plate P (x-y, thickness along z): passive P joint
    yP, xP1, xP2 = d["yP"], d["xP1"], d["xP2"]
    for tag, sign in (("upper", 1.0), ("lower", -1.0)):
        y = sign * yP
        bodies[f"p_leg_{tag}"] = ("link", [(xP2 + r, xP1 - r, y - h / 2, y + h / 2, -hw, hw)], ("P",))
        hinges.append((f"p_hinge_{tag}_platform", (xP1, y, 0.0), _EZ, _EX, "platform", f"p_leg_{tag}"))
        hinges.append((f"p_hinge_{tag}_D", (xP2, y, 0.0), _EZ, _EX, f"p_leg_{tag}", "D"))
    # body D, in both plates: the P plate's block, and the A plate's block above and below it
    xD0, xD1, zR = d["xD0"], d["xD1"], d["zR"]
    zDo = zR + h / 2.0
    bodies["D"] = ("block", [(xD0, xD1, -s, s, -hw, hw), (xD0, xD1, -hw, hw, hw, zDo),
                             (xD0, xD1, -hw, hw, -zDo, -hw)], ("P", "A"))
    # plate A (x-z, thickness along y): R-R legs
    xR1, xR2 = d["xR1"], d["xR2"]
    for tag, sign in (("upper", 1.0), ("lower", -1.0)):
        z = sign * zR
        bodies[f"rr_leg_{tag}"] = ("link", [(xR2 + r, xR1 - r, -hw, hw, z - h / 2, z + h / 2)], ("A",))
        hinges.append((f"rr_hinge_{tag}_D", (xR1, 0.0, z), _EY, _EX, f"rr_leg_{tag}", "D"))
        hinges.append((f"rr_hinge_{tag}_m1", (xR2, 0.0, z), _EY, _EX, "m1", f"rr_leg_{tag}"))
    # m1: a C-frame: the bar facing D (hosts the R-R hinges) and the top bar over the arm tips
    xF, xo, xi, zt = d["xF"], d["xarm_out"], d["xarm_in"], d["zm1_top"]
    bodies["m1"] = ("block", [(xF - bd, xF, -hw, hw, d["zF_lo"], d["zF_hi"]),
                              (xo - ad / 2, xF - bd, -hw, hw, zt, zt + bd)], ("A",))
    # lever arms, each as two boxes split at the input height (the network's beam nodes)
    zp, ztip, zin = d["zpiv"], d["ztip"], d["zin"]
    for tag, x in (("outer", xo), ("inner", xi)):
        bodies[f"arm_{tag}"] = ("link", [(x - ad / 2, x + ad / 2, -hw, hw, zp + r, zin),
                                         (x - ad / 2, x + ad / 2, -hw, hw, zin, ztip - r)], ("A",))
        hinges.append((f"lever_pivot_{tag}", (x, 0.0, zp), _EY, _EZ, "base", f"arm_{tag}"))
        hinges.append((f"lever_tip_{tag}", (x, 0.0, ztip), _EY, _EZ, f"arm_{tag}", "m1"))
    # input block m3 and its hinge to the outer arm at l2 from the pivot
    xm0, xm1 = d["xm3_0"], d["xm3_1"]
    bodies["m3"] = ("block", [(xm0, xm1, -hw, hw, zin - bd / 2, zin + bd / 2)], ("A",))
    hinges.append(("lever_input", (d["xin"], 0.0, zin), _EY, _EX, "m3", "arm_outer"))
    # fixing block (ground): the bar under the pivots and the PZT seat post
    xb0, xb1, zb0, zb1, xseat = d["xbase0"], d["xbase1"], d["zbase0"], d["zbase1"], d["xseat"]
    bodies["base"] = ("ground", [(xb0, xb1, -hw, hw, zb0, zb1), (xb0, xseat, -hw, hw, zb1, zin + bd / 2)], ("A",))
    return bodies, hinges


def _limb(p: CPMParameters, L: Layout, d: dict[str, float], limb: int, R: np.ndarray):
    """Bodies, hinges, PZT seat and profiles of limb ``limb`` (limb-1 coordinates mapped by R)."""
    pre = f"limb{limb}."
    solids, hinge_specs = _limb_solids(p, d)
    hinges = [
        Hinge(pre + name, limb, _ro(R @ np.asarray(c, dtype=float)), _ro(R @ axis), _ro(R @ along), p.t, p.r, p.w,
              (a if a == "platform" else pre + a, pre + b), p.rho)
        for name, c, axis, along, a, b in hinge_specs
    ]
    zhole = 0.5 * (d["zbase0"] + d["zbase1"])
    holes = [
        Hole(pre + f"fixing_hole_{k}", pre + "base", _ro(R @ np.array([x, 0.0, zhole])), _ro(R @ _EY),
             L.hole_diameter, p.w)
        for k, x in enumerate((d["xbase0"] + L.hole_edge_distance, d["xbase1"] - L.hole_edge_distance))
    ]
    bodies = tuple(
        Body(pre + name, kind, limb, tuple(_box(*bx).transformed(R) for bx in boxes), p.rho,
             tuple(holes) if name == "base" else (), plate)
        for name, (kind, boxes, plate) in solids.items()
    )
    seat = PZTSeat(limb, _ro(R @ _EX), _ro(R @ np.array([d["xseat"], 0.0, d["zin"]])),
                   _ro(R @ np.array([d["xm3_0"], 0.0, d["zin"]])), L.pzt_length, pre + "base", pre + "m3")
    profiles = _profiles(p, d, limb, R, bodies, tuple(hinges))
    return bodies, hinges, seat, profiles


def _profiles(p, d, limb, R, bodies, hinges) -> list[Profile]:
    """The limb's two plates as 2D profiles: P in (x, y) of limb 1, A in (x, z)."""
    out = []
    hw = p.w / 2.0
    for plate, (iu, iv), normal_idx in (("P", (0, 1), 2), ("A", (0, 2), 1)):
        u_ax, v_ax = R @ np.eye(3)[iu], R @ np.eye(3)[iv]
        Rinv = R.T
        rects, notches, holes = [], [], []
        for b in bodies:
            if plate not in b.plate:
                continue
            if b.name.endswith(".D"):  # the block is whole in each plate's drawing
                boxes_local = [bx.transformed(Rinv) for bx in b.boxes]
                lo = np.min([bx.lo for bx in boxes_local], axis=0)
                hi = np.max([bx.hi for bx in boxes_local], axis=0)
                if plate == "P":
                    lo[2], hi[2] = -hw, hw
                else:
                    lo[1], hi[1] = -hw, hw
                rects.append((lo[iu], hi[iu], lo[iv], hi[iv]))
                continue
            for bx in b.boxes:
                loc = bx.transformed(Rinv)
                rects.append((loc.lo[iu], loc.hi[iu], loc.lo[iv], loc.hi[iv]))
            for hole in b.holes:
                c = Rinv @ hole.centre
                holes.append((c[iu], c[iv], hole.diameter / 2.0))
        for hg in hinges:
            ax = Rinv @ hg.axis
            if abs(ax[normal_idx]) < 0.5:
                continue
            bl = hg.blank.transformed(Rinv)
            rects.append((bl.lo[iu], bl.hi[iu], bl.lo[iv], bl.hi[iv]))
            for c in hg.notch_centres:
                cl = Rinv @ c
                notches.append((cl[iu], cl[iv], hg.r))
        out.append(Profile(f"limb{limb}_{plate}", limb, np.zeros(3), u_ax, v_ax, p.w,
                           cast("tuple[tuple[float, float, float, float], ...]",
                                tuple(tuple(float(x) for x in q) for q in rects)),
                           cast("tuple[tuple[float, float, float], ...]",
                                tuple(tuple(float(x) for x in q) for q in notches)),
                           cast("tuple[tuple[float, float, float], ...]",
                                tuple(tuple(float(x) for x in q) for q in holes))))
    return out


# --------------------------------------------------------------------------------------
# The effective mass of the whole geometry (Eq. 38 completed), vectorised
# --------------------------------------------------------------------------------------


def _box_mass_and_pivot_inertia(rho, bx, pivot, axis_idx):
    """Mass [kg] of a box (x0, x1, y0, y1, z0, z1) and its moment of inertia [kg m^2] about
    the line through ``pivot`` (a point of the limb frame) along coordinate axis ``axis_idx``."""
    ext = [bx[1] - bx[0], bx[3] - bx[2], bx[5] - bx[4]]
    c = [0.5 * (bx[0] + bx[1]), 0.5 * (bx[2] + bx[3]), 0.5 * (bx[4] + bx[5])]
    m = rho * ext[0] * ext[1] * ext[2]
    perp = [k for k in range(3) if k != axis_idx]
    I = m * sum(ext[k] ** 2 / 12.0 + (c[k] - pivot[k]) ** 2 for k in perp)
    return m, I


def effective_mass(params, layout: Layout | None = None):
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
    constant.  For Eq. 38 as printed (five parts) use :meth:`StageGeometry.lumped_masses`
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
        raise ParameterError(f"layout must be a cpm3prc.solid.geometry.Layout, got {type(layout).__name__}")
    p = params
    need = ("rho", "t", "r", "w", "a", "b", "l", "l1", "l2", "l3", "amplification")
    missing = [k for k in need if not hasattr(p, k)]
    if missing:
        raise ParameterError(
            f"effective_mass needs a CPMParameters, or an object with the attributes {', '.join(need)} "
            f"(SI, floats or arrays); {type(p).__name__} has no {', '.join(missing)}")
    if not isinstance(p, CPMParameters):  # arrays: the same checks CPMParameters makes
        from .. import _validate as v

        for k in need:
            v.positive(k, getattr(p, k), "" if k == "amplification" else ("kg/m^3" if k == "rho" else "m"))
    d = resolved_dimensions(p, layout)
    solids, hinges = _limb_solids(p, d)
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

    m0 = _box_mass_and_pivot_inertia(rho, _platform_box(d), (0, 0, 0), 0)[0] + 3.0 * 2.0 * 0.5 * hinge_mass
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


# --------------------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------------------

_TOL = 1e-9  # [m] touching faces are not an overlap


def _summarise(found: list[Finding]) -> str:
    """The findings' messages, the three limbs' copies of one problem said once."""
    import re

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


def _solids(g: StageGeometry):
    for b in g.bodies:
        for bx in b.boxes:
            yield b.name, bx
    for hg in g.hinges:
        yield hg.name, hg.blank


def _overlaps(g: StageGeometry) -> list[Finding]:
    """Interiors that intersect, and faces that touch between parts that are not joined
    (in a monolithic plate, touching outlines would weld two moving parts together)."""
    items = list(_solids(g))
    joined = {frozenset((hg.name, n)) for hg in g.hinges for n in hg.bodies}
    lo = np.array([bx.lo for _, bx in items])
    hi = np.array([bx.hi for _, bx in items])
    ov = np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None])
    inside = np.all(ov > _TOL, axis=2)
    touch = np.all(ov > -_TOL, axis=2) & (np.sum(ov > _TOL, axis=2) >= 2) & ~inside
    found, seen = [], set()
    for kind, mask in (("overlap", inside), ("contact", touch)):
        for i, j in zip(*np.nonzero(np.triu(mask, 1))):
            a, b = items[i][0], items[j][0]
            if a == b or (a, b) in seen or frozenset((a, b)) in joined:
                continue
            seen.add((a, b))
            if kind == "overlap":
                depth = float(np.min(ov[i, j]))
                msg = f"{a} and {b} overlap by {depth * 1e3:.3g} mm"
            else:
                depth = float(np.sort(ov[i, j])[1])
                msg = (f"{a} and {b} touch over a face {depth * 1e3:.3g} mm wide without a hinge "
                       f"between them (leave layout.clearance = {g.layout.clearance * 1e3:.3g} mm)")
            found.append(Finding(kind, (a, b), depth, msg))
    return found


def _notch_fits(g: StageGeometry) -> list[Finding]:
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
                                   f"the notch hinge {hg.name} (blank {hg.blank_depth * 1e3:.3g} mm x "
                                   f"{hg.w * 1e3:.3g} mm) does not fit the face of {bname} "
                                   f"(short by {short * 1e3:.3g} mm of its depth)"))
    return out


def _walls(g: StageGeometry) -> list[Finding]:
    out = []
    L = g.layout
    for b in g.bodies:
        for bx in b.boxes:
            thin = float(np.min(bx.size))
            if thin < L.min_wall - 1e-12:
                out.append(Finding("thin_wall", (b.name,), L.min_wall - thin,
                                   f"{b.name} has a wall of {thin * 1e3:.3g} mm, thinner than "
                                   f"layout.min_wall = {L.min_wall * 1e3:.3g} mm"))
        for hole in b.holes:
            # the hole's circle must lie inside one box of its body, with min_wall around it
            perp = np.abs(hole.axis) < 0.5
            walls = [float(np.min(np.minimum(hole.centre - bx.lo, bx.hi - hole.centre)[perp])) - hole.diameter / 2.0
                     for bx in b.boxes if np.all(hole.centre >= bx.lo - 1e-12) and np.all(hole.centre <= bx.hi + 1e-12)]
            wall = max(walls) if walls else -np.inf
            if wall < L.min_wall - 1e-12:
                if np.isfinite(wall):
                    msg = (f"{hole.name} leaves a wall of {wall * 1e3:.3g} mm in {b.name}, thinner than "
                           f"layout.min_wall = {L.min_wall * 1e3:.3g} mm")
                else:
                    msg = f"{hole.name} (at {np.round(hole.centre * 1e3, 3).tolist()} mm) lies outside {b.name}"
                out.append(Finding("thin_wall", (hole.name, b.name),
                                   L.min_wall - wall if np.isfinite(wall) else hole.diameter, msg))
        for i, h1 in enumerate(b.holes):
            for h2 in b.holes[i + 1:]:
                gap = float(np.linalg.norm(h1.centre - h2.centre)) - 0.5 * (h1.diameter + h2.diameter)
                if gap < L.min_wall - 1e-12:
                    out.append(Finding("thin_wall", (h1.name, h2.name), L.min_wall - gap,
                                       f"{h1.name} and {h2.name} leave {gap * 1e3:.3g} mm between them, "
                                       f"less than layout.min_wall = {L.min_wall * 1e3:.3g} mm"))
    return out


def _arms(g: StageGeometry) -> list[Finding]:
    """Every arm must be longer than the motion it carries (else L(1 - cos(d/L)) of
    Eqs. 9-14 has no meaning): l, a, l1 than the output stroke A_p Q, l2 than Q."""
    p, d = g.params, g.dims
    out_stroke = p.l1 / d["l2"] * p.stroke  # the lever as built
    out = []
    for name, length, stroke in (("l (P-joint legs)", p.l, out_stroke), ("a (R-R legs)", p.a, out_stroke),
                                 ("l1 (lever arm)", p.l1, out_stroke), ("l2 (input arm)", d["l2"], p.stroke)):
        if length <= stroke:
            out.append(Finding("short_arm", (name,), stroke - length,
                               f"{name} = {length * 1e3:.4g} mm is not longer than the stroke it carries, "
                               f"{stroke * 1e3:.4g} mm"))
    for name, length in (("l (P-joint legs)", p.l), ("a (R-R legs)", p.a), ("l1 (lever arm)", p.l1)):
        if length - 2 * p.r < g.layout.min_wall:
            out.append(Finding("notch_fit", (name,), g.layout.min_wall - (length - 2 * p.r),
                               f"{name} = {length * 1e3:.4g} mm leaves {(length - 2 * p.r) * 1e3:.3g} mm of "
                               f"link between its two hinges of length 2r = {2 * p.r * 1e3:.3g} mm"))
    return out


def resolve(params, layout=None, geometry=None, *, stacklevel: int = 3) -> "StageGeometry":
    """The solid that a public function of the design tool works on: ``geometry`` as given
    (checked against ``params``), else :func:`build` ``(params, layout)`` with its warnings
    re-issued ``stacklevel`` frames up (at the caller of that public function).

    Parameters
    ----------
    params : CPMParameters or None
        The design (SI); may be None when ``geometry`` is given.
    layout : Layout, optional
        The layout rules of :func:`build`; not with ``geometry``.
    geometry : StageGeometry, optional
        A solid built already.
    """
    if geometry is not None:
        if not isinstance(geometry, StageGeometry):
            raise ParameterError(f"geometry must be a StageGeometry, got {type(geometry).__name__}")
        if layout is not None:
            raise ParameterError("give either layout or geometry, not both")
        if params is not None and params != geometry.params:
            raise ParameterError("geometry was built from other parameters than params: pass "
                                 "geometry.build(params) or params=geometry.params")
        return geometry
    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", GeometryWarning)
        geom = build(params, layout)
    for w in caught:  # re-issue at the caller of the public function
        warnings.warn(w.message, w.category, stacklevel=stacklevel)
    return geom

def is_lever_arm(name: str) -> bool:
    """True for the lever arms' bodies (``"<limb>.arm_outer"``, ``"<limb>.arm_inner"``)."""
    return name.rsplit(".", 1)[-1] in ("arm_outer", "arm_inner")

