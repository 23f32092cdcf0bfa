"""Display units of cpm3prc: the one table of factors between SI and the paper's units.

One convention everywhere: ``value_SI = value_display * FACTOR[unit]``.  Inside the
library everything is SI; millimetres, micrometres, GPa, N/mm ... appear only at the
edges (CLI, reports, presets, the design variables of :class:`~cpm3prc.design.problem.Problem`).

>>> to_si(120.0, "mm")
0.12
>>> round(from_si(128.6e3, "N/mm"), 6)
128.6
>>> round(to_si(180.0, "deg"), 12) == round(math.pi, 12)
True
"""

from __future__ import annotations

import math

from .errors import ParameterError

__all__ = ["FACTOR", "to_si", "from_si", "MM", "UM", "NM", "GPA", "MPA", "G_PER_CM3", "N_PER_MM", "N_PER_UM"]

MM = 1e-3  #: 1 mm in m
UM = 1e-6  #: 1 um in m
NM = 1e-9  #: 1 nm in m
GPA = 1e9  #: 1 GPa in Pa
MPA = 1e6  #: 1 MPa in Pa
G_PER_CM3 = 1e3  #: 1 g/cm^3 in kg/m^3
N_PER_MM = 1e3  #: 1 N/mm in N/m
N_PER_UM = 1e6  #: 1 N/um in N/m

#: Factor of each display unit to its SI unit: value_SI = value_display * FACTOR[unit].
FACTOR: dict[str, float] = {
    "m": 1.0,
    "mm": MM,
    "um": UM,
    "nm": NM,
    "mm^2": MM**2,
    "um^2": UM**2,
    "Pa": 1.0,
    "GPa": GPA,
    "MPa": MPA,
    "kg/m^3": 1.0,
    "g/cm^3": G_PER_CM3,
    "N/m": 1.0,
    "N/mm": N_PER_MM,
    "N/um": N_PER_UM,
    "Hz": 1.0,
    "N": 1.0,
    "kg": 1.0,
    "rad": 1.0,
    "mrad": 1e-3,
    "deg": math.pi / 180.0,
    "DOF": 1.0,
    "": 1.0,
    "-": 1.0,
    "1": 1.0,
}


def _factor(unit: str) -> float:
    try:
        return FACTOR[unit]
    except KeyError:
        raise ParameterError(f"unit {unit!r} is not known; known units: {', '.join(u for u in FACTOR if u)}") from None


def to_si(value, unit: str):
    """``value`` given in display ``unit`` (e.g. "mm") -> SI (e.g. m).  Arrays broadcast."""
    return value * _factor(unit)


def from_si(value, unit: str):
    """``value`` in SI -> display ``unit`` (e.g. m -> "mm").  Arrays broadcast."""
    return value / _factor(unit)
