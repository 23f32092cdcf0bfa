"""Catalogue of piezo stack actuators: stroke, stiffness, resolution and blocking force.

Values are stored in SI (m, N/m, N) and were typed from the source named in each entry,
in the units printed there (um, N/um, nm, N).  A value the source does not give is
``None``, with the reason in ``notes``; nothing here is estimated from other values.

* ``p178_50`` -- the paper's actuator (Li & Xu 2009, Sec. 7): Physik Instrumente
  P-178.50.  The paper gives the stroke (80 um), the resolution (1.6 nm) and the
  stiffness K_PZT = 17.6 N/um used in its constraint (1); it does not give the
  blocking force.
* ``sa030318``, ``sa050536``, ``sa070742`` -- PiezoDrive SA series 150 V stacks,
  from the maker's "SA Stack Actuators" data sheet (range +/-10 %, blocking force,
  stiffness).  PiezoDrive does not specify a resolution: a piezo stack's resolution
  is set by the noise of its amplifier and sensor, not by the stack.  The data sheet's
  blocking force is not stiffness x range (e.g. SA050536: 900 N against
  28 N/um x 56 um = 1568 N); both numbers are kept as printed.

Use :func:`get` (or :meth:`cpm3prc.CPMParameters.with_actuator`) with a name; names are
matched without case, spaces, hyphens, dots or underscores (``"P-178.50"`` is
``p178_50``).

Examples
--------
>>> from cpm3prc import actuators
>>> a = actuators.get("P-178.50")
>>> round(a.stroke * 1e6), round(a.stiffness / 1e6, 1), round(a.resolution * 1e9, 1)
(80, 17.6, 1.6)
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _catalogue
from .paper import PUBLISHED
from .units import N_PER_UM, UM

__all__ = ["Actuator", "ACTUATORS", "get", "names"]


@dataclass(frozen=True)
class Actuator:
    """One piezo stack actuator, SI units.

    Attributes
    ----------
    key : str
        Catalogue name (lower case), e.g. ``"p178_50"``.
    name : str
        Maker and model.
    stroke : float
        Nominal stroke (free displacement at full drive voltage) [m].
    stiffness : float
        Axial stiffness [N/m].
    resolution : float or None
        Positioning resolution [m]; ``None`` where the maker does not specify one.
    blocking_force : float or None
        Blocking force (force at zero displacement, full voltage) [N]; ``None`` where the
        source does not give it.
    source : str
        The data sheet (or paper) and the values as printed there.
    notes : str
        Values missing and why, voltage range, anything needed to read the numbers.
    """

    key: str
    name: str
    stroke: float
    stiffness: float
    resolution: float | None
    blocking_force: float | None
    source: str
    notes: str = ""

    def as_fields(self) -> dict[str, float]:
        """The :class:`~cpm3prc.CPMParameters` fields this actuator sets (SI):
        ``stroke``, ``k_pzt`` and, where known, ``pzt_resolution``."""
        out = {"stroke": self.stroke, "k_pzt": self.stiffness}
        if self.resolution is not None:
            out["pzt_resolution"] = self.resolution
        return out


_PIEZODRIVE = ("PiezoDrive, 'SA Stack Actuators -- 150V Piezoelectric Stack Actuators' data "
               "sheet (columns: range +/-10 % [um], length [mm], cross-section [mm], "
               "capacitance [uF], mass [g], blocking force [N], stiffness [N/um], resonance "
               "[kHz])")
_PD_NOTE = ("0-150 V drive; resolution not specified by the maker (set by the amplifier and "
            "sensor noise): with_actuator keeps the design's pzt_resolution")

_ENTRIES = [
    Actuator("p178_50", "Physik Instrumente (PI) P-178.50",
             stroke=PUBLISHED["sec7_pzt_stroke"].si, stiffness=PUBLISHED["sec7_k_pzt"].si,
             resolution=PUBLISHED["sec7_pzt_resolution"].si,
             blocking_force=None,
             source="Li & Xu (2009), Sec. 7, citing PI: 'P-178.50 ... stroke of Q = 80 um "
                    "with a resolution of 1.6 nm'; constraint (1) 'K_PZT = 17.6 N/um'",
             notes="blocking force: not given by the paper, and the P-178 data sheet is not "
                   "among the sources used here"),
    Actuator("sa030318", "PiezoDrive SA030318 (3 x 3 x 18 mm)",
             stroke=25 * UM, stiffness=18 * N_PER_UM, resolution=None, blocking_force=330.0,
             source=_PIEZODRIVE + ": SA030318 range 25 um, length 18 mm, 3x3, blocking "
                    "force 330 N, stiffness 18 N/um, resonance 83 kHz",
             notes=_PD_NOTE),
    Actuator("sa050536", "PiezoDrive SA050536 (5 x 5 x 36 mm)",
             stroke=56 * UM, stiffness=28 * N_PER_UM, resolution=None, blocking_force=900.0,
             source=_PIEZODRIVE + ": SA050536 range 56 um, length 36 mm, 5x5, blocking "
                    "force 900 N, stiffness 28 N/um, resonance 42 kHz",
             notes=_PD_NOTE),
    Actuator("sa070742", "PiezoDrive SA070742 (7 x 7 x 42 mm)",
             stroke=70 * UM, stiffness=51 * N_PER_UM, resolution=None, blocking_force=1800.0,
             source=_PIEZODRIVE + ": SA070742 range 70 um, length 42 mm, 7x7, blocking "
                    "force 1800 N, stiffness 51 N/um, resonance 36 kHz",
             notes=_PD_NOTE),
]

#: The catalogue, keyed by :attr:`Actuator.key`.
ACTUATORS: dict[str, Actuator] = {a.key: a for a in _ENTRIES}


_LOOKUP = _catalogue.index(ACTUATORS, {"pip17850": "p178_50", "p178": "p178_50"})


def names() -> list[str]:
    """The catalogue names, as accepted by :func:`get`."""
    return list(ACTUATORS)


def get(name: str) -> Actuator:
    """The catalogue entry called ``name`` (case, spaces, ``-``, ``.``, ``_`` ignored).

    Raises
    ------
    ParameterError
        For a name not in the catalogue; the message lists the catalogue.
    """
    return _catalogue.get("actuator", name, ACTUATORS, _LOOKUP)
