"""Display units of cpm3prc: the one table of factors between SI and the paper's units.

One convention everywhere: ``value_SI = value_display * FACTOR[unit]`` and
``value_display = value_SI * TO_DISPLAY[unit]`` (``TO_DISPLAY[u]`` is ``1 / FACTOR[u]``).
Inside the library everything is SI; millimetres, micrometres, GPa, N/mm ... appear only
at the edges (CLI, reports, plots, presets, the design variables of
:class:`~cpm3prc.design.problem.Problem`).

* :data:`FACTOR` / :data:`TO_DISPLAY`: each display unit's factor to and from SI;
  :func:`to_si` and :func:`from_si` apply them (``from_si(x, u) == x * TO_DISPLAY[u]``,
  bit for bit).
* :data:`DISPLAY_UNITS`: the display unit of each family of quantities (a design's lengths
  in mm, strokes in um, moduli in GPa ...), the units of the paper's tables.
* :data:`LABEL`: how a unit is typeset in figures and HTML (``"um"`` -> ``"µm"``).
* :data:`MM`, :data:`UM` ...: the factors to SI as names, for code that types a length
  in display units (``0.2 * MM``).

>>> to_si(120.0, "mm")
0.12
>>> round(from_si(128.6e3, "N/mm"), 6)
128.6
>>> round(to_si(180.0, "deg"), 12) == round(math.pi, 12)
True
>>> DISPLAY_UNITS["m_stroke"]
('um', 1e-06)
"""

from __future__ import annotations

import math
from fractions import Fraction

from .errors import ParameterError

__all__ = ["FACTOR", "TO_DISPLAY", "DISPLAY_UNITS", "LABEL", "to_si", "from_si", "label",
           "MM", "UM", "NM", "GPA", "MPA", "G_PER_CM3", "N_PER_MM", "N_PER_UM"]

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
    "mm^3": MM**3,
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

#: Factor of SI to each display unit: value_display = value_SI * TO_DISPLAY[unit], the inverse
#: of the decimal factor (1e3 for mm, 1e9 for nm, exactly: not 1 / 1e-9 = 999999999.9999999).
TO_DISPLAY: dict[str, float] = {unit: float(1 / Fraction(repr(f))) for unit, f in FACTOR.items()}

#: Display unit of each family of quantities and its factor to SI (value_SI = value * factor).
#: A family is the SI unit, with a suffix where one SI unit has two display units.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {family: (unit, FACTOR[unit]) for family, unit in {
    "m": "mm",               # the lengths of a design (the paper's Tables 1-2)
    "m_stroke": "um",        # strokes, workspaces and parasitic motions
    "m_resolution": "nm",    # resolutions
    "m^2": "mm^2",           # areas (eps1 of Eq. 45)
    "m^3": "mm^3",           # volumes (the workspace's)
    "Pa": "GPa",             # elastic moduli
    "Pa_strength": "MPa",    # strengths and stresses
    "kg/m^3": "g/cm^3",      # densities
    "N/m": "N/um",           # an actuator's stiffness (the catalogues' unit)
    "N/m_stage": "N/mm",     # the stage's stiffness (the paper's Fig. 8 and Sec. 7.3)
    "Hz": "Hz",              # frequencies
    "1": "",                 # dimensionless
}.items()}

#: How a unit is typeset in figures and HTML, where it differs from its ASCII key.
LABEL: dict[str, str] = {"um": "µm", "um^2": "µm²", "mm^2": "mm²", "mm^3": "mm³", "N/um": "N/µm",
                         "g/cm^3": "g/cm³", "deg": "°"}


def _factor(unit: str) -> float:
    try:
        return FACTOR[unit]
    except KeyError:
        raise ParameterError(f"unit {unit!r} is not known; known units: {', '.join(u for u in FACTOR if u)}") from None


def to_si(value, unit: str):
    """``value`` given in display ``unit`` (a key of :data:`FACTOR`, e.g. "mm") -> SI (e.g. m).
    Arrays broadcast; an unknown unit raises ParameterError."""
    return value * _factor(unit)


def from_si(value, unit: str):
    """``value`` in SI -> display ``unit`` (a key of :data:`FACTOR`, e.g. m -> "mm"):
    ``value * TO_DISPLAY[unit]``.  Arrays broadcast; an unknown unit raises ParameterError."""
    _factor(unit)
    return value * TO_DISPLAY[unit]


def label(unit: str) -> str:
    """``unit`` (a key of :data:`FACTOR`) as typeset in figures and HTML: ``label("um") == "µm"``."""
    _factor(unit)
    return LABEL.get(unit, unit)
