"""The one frozen parameter model shared by every cpm3prc module.

:class:`CPMParameters` holds a complete design of the 3-PRC compliant parallel
micromanipulator (CPM) of Li & Xu (2009) in SI units: geometry, notch hinge,
material and piezo actuator.  It is immutable; variants are made with
:meth:`CPMParameters.replace`, which validates again (pydantic's
``model_copy(update=...)`` would skip validation).

Millimetres, GPa, g/cm^3 and micrometres appear only at the edges: the paper's
tables are typed in those units through :meth:`CPMParameters.from_display_units`
and reports convert back with :meth:`CPMParameters.to_display_units`.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import ParameterError

__all__ = ["CPMParameters", "DISPLAY_UNITS"]

#: Display unit of each unit family and its factor to SI: value_SI = value_display * factor.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "m": ("mm", 1e-3),
    "Pa": ("GPa", 1e9),
    "Pa_strength": ("MPa", 1e6),
    "kg/m^3": ("g/cm^3", 1e3),
    "m_stroke": ("um", 1e-6),
    "m_resolution": ("nm", 1e-9),
    "N/m": ("N/um", 1e6),
    "1": ("", 1.0),
}


def _field(description: str, unit: str, *, display: str | None = None, **limits: float) -> Any:
    """A required float field with its SI unit and display-unit family recorded."""
    return Field(
        description=f"{description} [{unit}]",
        json_schema_extra={"unit": unit, "display": display or unit},
        **limits,
    )


class CPMParameters(BaseModel):
    """A complete 3-PRC CPM design, in SI units.

    Geometry follows Table 1 and Figs. 4, 6 and 11 of Li & Xu (2009): the
    lengths are distances between the centres of the notch hinges concerned.
    Every field is required, positive and finite; ``t < 2r`` is required for the
    notch to exist.  Unknown fields are rejected.

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> round(TABLE1.t * 1e3, 3), TABLE1.beta
    (0.5, 0.05)
    >>> TABLE1.replace(w=12e-3).w
    0.012
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    # --- geometry (Table 1, Figs. 4, 6, 11) -----------------------------------------
    a: float = _field("limb distance: length of the parallel R-R leg (Fig. 4)", "m", gt=0)
    b: float = _field("platform offset (Fig. 4)", "m", gt=0)
    l: float = _field("leg length of the passive P joint (Figs. 4, 11; Eq. 4)", "m", gt=0)
    l1: float = _field("output (lever) arm of the amplifier (Fig. 6)", "m", gt=0)
    l2: float = _field("input arm of the amplifier, as used in Eq. 39 (Fig. 6)", "m", gt=0)
    l3: float = _field("length of the amplifier (Fig. 6)", "m", gt=0)
    amplification: float = _field(
        "kinematic amplification ratio A_p = d/q of the lever (Sec. 4.2)", "1", gt=0
    )
    # --- right-circular notch hinge (Fig. 6) ---------------------------------------
    t: float = _field("thinnest thickness of the notch hinge", "m", gt=0)
    r: float = _field("notch radius", "m", gt=0)
    w: float = _field("hinge width (out-of-plane thickness of the stage)", "m", gt=0)
    # --- material --------------------------------------------------------------------
    E: float = _field("Young's modulus", "Pa", gt=0)
    sigma_y: float = _field("yield strength", "Pa", display="Pa_strength", gt=0)
    nu: float = _field("Poisson's ratio", "1", gt=-1.0, lt=0.5)
    rho: float = _field("density", "kg/m^3", gt=0)
    # --- piezo actuator (P-178.50, Sec. 7) -------------------------------------------
    stroke: float = _field("PZT stroke Q", "m", display="m_stroke", gt=0)
    pzt_resolution: float = _field("PZT resolution", "m", display="m_resolution", gt=0)
    k_pzt: float = _field("PZT stiffness K_PZT", "N/m", gt=0)
    # --- mass model (identified constants, see cpm3prc.identify and docs/mass_model.md) ---
    leg_depth: float = _field(
        "in-plane depth of an R-R leg, a plate a x w x leg_depth (identified)", "m", gt=0
    )
    platform_ratio: float = _field(
        "platform cube side over hinge width w (identified)", "1", gt=0
    )

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ParameterError(_format_validation_error(type(self), exc)) from None

    @model_validator(mode="after")
    def _check_consistency(self) -> "CPMParameters":
        if not self.t < 2.0 * self.r:
            raise ValueError(
                f"t (notch thinnest thickness) = {self.t!r} m must be smaller than "
                f"2r = {2 * self.r!r} m (beta = t/(2r) = {self.t / (2 * self.r):.4g} >= 1): "
                "the notch would have no material removed; allowed range 0 < t < 2r"
            )
        return self

    # --- derived quantities (cheap, so not cached: the model is frozen) ---------------
    @property
    def beta(self) -> float:
        """Dimensionless hinge factor beta = t/(2r) of Eqs. 20 and 22 [-]."""
        return self.t / (2.0 * self.r)

    @property
    def lever_ratio(self) -> float:
        """Geometric lever ratio l1/l2 [-] (equals ``amplification`` for Table 1)."""
        return self.l1 / self.l2

    # --- variants and unit conversion ------------------------------------------------
    def replace(self, **changes: float) -> "CPMParameters":
        """Return a new, re-validated design with some fields changed (SI units).

        Raises
        ------
        ParameterError
            For an unknown field name or an invalid value.
        """
        return type(self)(**{**self.model_dump(), **changes})

    def with_material(self, name: str) -> "CPMParameters":
        """This design made of catalogue material ``name`` (sets E, nu, rho, sigma_y).

        ``name`` is a :mod:`cpm3prc.materials` entry, e.g. ``"ti6al4v"`` or
        ``"Al 7075-T6"``; geometry and actuator are unchanged.

        Raises
        ------
        ParameterError
            For a name not in the catalogue (the message lists it).
        """
        from .materials import get

        return self.replace(**get(name).as_fields())

    def with_actuator(self, name: str) -> "CPMParameters":
        """This design driven by catalogue actuator ``name`` (sets stroke, k_pzt and,
        where the maker gives it, pzt_resolution; otherwise pzt_resolution is kept).

        ``name`` is a :mod:`cpm3prc.actuators` entry, e.g. ``"p178_50"``.

        Raises
        ------
        ParameterError
            For a name not in the catalogue (the message lists it).
        """
        from .actuators import get

        return self.replace(**get(name).as_fields())

    @classmethod
    def field_unit(cls, name: str) -> str:
        """SI unit of field ``name``."""
        return cls.model_fields[name].json_schema_extra["unit"]  # type: ignore[index]

    @classmethod
    def display_unit(cls, name: str) -> tuple[str, float]:
        """Display unit of field ``name`` and its factor to SI (value_SI = value * factor)."""
        family = cls.model_fields[name].json_schema_extra["display"]  # type: ignore[index]
        return DISPLAY_UNITS[family]

    @classmethod
    def from_display_units(cls, **values: float) -> "CPMParameters":
        """Build a design from values in display units (mm, GPa, MPa, g/cm^3, um, nm, N/um).

        These are the units of the paper's tables; see :data:`DISPLAY_UNITS`.
        """
        unknown = sorted(set(values) - set(cls.model_fields))
        if unknown:
            raise ParameterError(_unknown_message(cls, unknown))
        return cls(**{k: v * cls.display_unit(k)[1] for k, v in values.items()})

    def to_display_units(self) -> dict[str, tuple[float, str]]:
        """Every field as ``{name: (value in display unit, display unit)}``."""
        out = {}
        for name in type(self).model_fields:
            unit, factor = self.display_unit(name)
            out[name] = (getattr(self, name) / factor, unit)
        return out

    def _table(self) -> list[tuple[str, str, str, str]]:
        info = type(self).model_fields
        return [
            (name, f"{value:.6g}", unit, _describe(info[name]))
            for name, (value, unit) in self.to_display_units().items()
        ]

    def __str__(self) -> str:
        lines = [f"{type(self).__name__}:"]
        for name, value, unit, _ in self._table():
            lines.append(f"  {name:<15} {value:>11} {unit}")
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        rows = [f"| {n} | {v} | {u} | {d} |" for n, v, u, d in self._table()]
        return "\n".join([f"**{type(self).__name__}**", "", "| field | value | unit | meaning |",
                          "|---|---:|---|---|", *rows])

    def _repr_html_(self) -> str:
        from html import escape

        rows = "".join(
            f"<tr><td><code>{escape(n)}</code></td><td style='text-align:right'>{escape(v)}</td>"
            f"<td>{escape(u)}</td><td>{escape(d)}</td></tr>"
            for n, v, u, d in self._table()
        )
        return (
            f"<b>{type(self).__name__}</b><table><thead><tr><th>field</th><th>value</th>"
            f"<th>unit</th><th>meaning</th></tr></thead><tbody>{rows}</tbody></table>"
        )


def _describe(info: Any) -> str:
    return (info.description or "").rsplit(" [", 1)[0]


def _range_text(info: Any, unit: str) -> str:
    parts = []
    for meta in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            bound = getattr(meta, attr, None)
            if bound is not None:
                parts.append(f"{sym} {bound:g}")
    return ("finite and " + " and ".join(parts) + (f" {unit}" if unit else "")).strip()


def _unknown_message(cls: type[CPMParameters], names: list[str]) -> str:
    return (
        f"unknown field(s) {', '.join(map(repr, names))} for {cls.__name__}; "
        f"valid fields: {', '.join(cls.model_fields)}"
    )


def _format_validation_error(cls: type[CPMParameters], exc: ValidationError) -> str:
    msgs = []
    unknown = []
    for err in exc.errors():
        loc = err.get("loc") or ()
        name = str(loc[0]) if loc else ""
        if err["type"] == "extra_forbidden":
            unknown.append(name)
            continue
        info = cls.model_fields.get(name)
        if info is None:  # model-level check (t < 2r)
            msgs.append(str(err["msg"]).removeprefix("Value error, "))
            continue
        unit = info.json_schema_extra["unit"]  # type: ignore[index]
        unit = "" if unit == "1" else unit
        if err["type"] == "missing":
            msgs.append(f"{name} ({_describe(info)}) is missing: give a value" + (f" in {unit}" if unit else ""))
        else:
            msgs.append(
                f"{name} ({_describe(info)}) = {err.get('input')!r}{' ' + unit if unit else ''} is invalid: "
                f"allowed range is {_range_text(info, unit)}"
            )
    if unknown:
        msgs.append(_unknown_message(cls, unknown))
    return f"invalid {cls.__name__}: " + "; ".join(msgs)
