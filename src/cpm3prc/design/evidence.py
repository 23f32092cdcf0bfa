"""The evidence of a design beyond its model: :class:`FECheck`, one 3D FE check of the FE-verified loop
(:mod:`cpm3prc.design.verified`), as the design file keeps it (:mod:`cpm3prc.design.designfile`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .problem import VARIABLES

__all__ = ["FECheck"]


@dataclass(frozen=True)
class FECheck:
    """One check of a candidate by the truth (the 3D FE): the evidence of :func:`cpm3prc.design.verified.verified`."""

    index: int  #: 0, 1, ... in the order run
    x: tuple[float, ...]  #: the candidate [a, l1, t, r, w] in mm
    level: int  #: the FE mesh level
    source: str  #: "fe3d" or the stand-in's name
    g_fe: dict[str, float]  #: the FE-judged constraints by the FE (:data:`cpm3prc.design.correction.FE_JUDGED`), no margin [-]
    g_predicted: dict[str, float]  #: the same by the corrected model the candidate was designed with [-] ({} for a finer check)
    correction_used: dict[str, Any]  #: the correction the candidate was designed with (FECorrection, JSON)
    correction_found: dict[str, Any]  #: the correction identified at this candidate
    meets: bool  #: every FE-judged g_fe <= -margin and every geometric g <= 0
    wall_seconds: float  #: the check's wall time [s]
    role: str = "candidate"  #: "candidate" (default level) or "finer" (the next finer level's check)
    fe: dict[str, Any] = field(default_factory=dict, repr=False)  #: the truth's full result (to_dict())

    @property
    def worst(self) -> float:
        """The largest FE-judged constraint value by the FE [-] (<= 0: feasible, without margin)."""
        return max(self.g_fe.values())

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict (lengths in mm, g normalised)."""
        return {"index": self.index, "role": self.role, "x_mm": list(self.x), "level": self.level,
                "source": self.source, "g_fe": self.g_fe, "g_predicted": self.g_predicted,
                "correction_used": self.correction_used, "correction_found": self.correction_found,
                "meets": self.meets, "wall_seconds": self.wall_seconds, "fe": self.fe}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "FECheck":
        """The check of :meth:`as_dict`."""
        return cls(index=int(d["index"]), x=tuple(float(x) for x in d["x_mm"]), level=int(d["level"]),
                   source=str(d["source"]), g_fe={k: float(x) for k, x in d["g_fe"].items()},
                   g_predicted={k: float(x) for k, x in d["g_predicted"].items()},
                   correction_used=dict(d["correction_used"]), correction_found=dict(d["correction_found"]),
                   meets=bool(d["meets"]), wall_seconds=float(d["wall_seconds"]), role=str(d.get("role", "candidate")),
                   fe=dict(d.get("fe", {})))

    def row(self) -> dict[str, Any]:
        """One flat row (pandas): design [mm], level, the FE's g and the prediction's, meets."""
        out: dict[str, Any] = {"check": self.index, "role": self.role, "level": self.level, "source": self.source}
        out.update(dict(zip(VARIABLES, self.x)))
        out.update({f"g_fe_{k}": x for k, x in self.g_fe.items()})
        out.update({f"g_model_{k}": x for k, x in self.g_predicted.items()})
        out.update({"meets": self.meets, "wall_s": self.wall_seconds})
        return out
