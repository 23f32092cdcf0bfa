"""cpm3prc: analytical design and optimisation of the 3-PRC compliant parallel
micromanipulator of Li & Xu, J Intell Robot Syst 55:377-402 (2009).

SI units everywhere inside; see :class:`CPMParameters`.
"""

from .errors import (
    ConvergenceError,
    CPMValueError,
    FormulaDomainError,
    FormulaValidityWarning,
    GeometryError,
    GeometryWarning,
    ParameterError,
    ReliabilityInfeasible,
    UnitsWarning,
    UnreachablePositionError,
)
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for type checkers and the API docs; at run time they load on first use
    from .params import CPMParameters
    from .presets import TABLE1, TABLE2, TABLE2_LEVER

__version__ = "0.1.0"

#: Names loaded on first use (PEP 562), so that ``import cpm3prc.cli`` does not pay for numpy and
#: pydantic before the command line can catch Ctrl-C (issue 12: an interrupt at start-up is one
#: line and exit 130, not a traceback).
_LAZY = {"CPMParameters": "params", "TABLE1": "presets", "TABLE2": "presets", "TABLE2_LEVER": "presets"}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'cpm3prc' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "CPMParameters",
    "TABLE1",
    "TABLE2",
    "TABLE2_LEVER",
    "CPMValueError",
    "ParameterError",
    "FormulaDomainError",
    "UnreachablePositionError",
    "ConvergenceError",
    "FormulaValidityWarning",
    "GeometryWarning",
    "GeometryError",
    "ReliabilityInfeasible",
    "UnitsWarning",
    "__version__",
]
