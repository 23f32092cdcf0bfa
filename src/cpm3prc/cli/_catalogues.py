"""``--set material=NAME`` / ``--set actuator=NAME``: catalogue entries for any subcommand.

:func:`split` takes the items of a repeatable ``--set`` option, removes the two catalogue
names and returns the rest (for the command's own fields) with a function that applies
the chosen material and actuator to a design (:meth:`CPMParameters.with_material`,
:meth:`CPMParameters.with_actuator`).  An unknown catalogue entry is the library's
ParameterError, whose message lists the catalogue (exit 2 through ``C.guarded``).
"""

from __future__ import annotations

from typing import Callable

from . import _common as C

__all__ = ["FIELDS", "split"]

#: The ``--set`` names handled here, with the catalogue module each reads.
FIELDS = ("material", "actuator")


def split(items: list[str] | None, option: str = "--set"
          ) -> tuple[list[str], str, Callable]:
    """``(other items, label suffix, apply)`` from the ``NAME=VALUE`` items of ``option``.

    ``apply(design)`` returns the design made of the chosen material and driven by the
    chosen actuator (unchanged when neither is given); the label suffix is e.g.
    ``" (material ti6al4v)"``.  Each catalogue name may be given once.
    """
    from .. import actuators, materials

    mine = [it for it in items or [] if it.partition("=")[0].strip() in FIELDS]
    rest = [it for it in items or [] if it.partition("=")[0].strip() not in FIELDS]
    chosen = {name: text for _, name, text in C.parse_assignments(mine, option, FIELDS)}
    for name, text in chosen.items():  # fail now, with the catalogue listed
        (materials if name == "material" else actuators).get(text)

    def apply(design):
        if "material" in chosen:
            design = design.with_material(chosen["material"])
        if "actuator" in chosen:
            design = design.with_actuator(chosen["actuator"])
        return design

    suffix = ", ".join(f"{k} {v}" for k, v in chosen.items())
    return rest, (f" ({suffix})" if suffix else ""), apply
