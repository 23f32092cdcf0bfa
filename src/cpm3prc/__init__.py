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
    UnitsWarning,
    UnreachablePositionError,
)
from .params import CPMParameters
from .presets import TABLE1, TABLE2, TABLE2_LEVER

__version__ = "0.1.0"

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
    "UnitsWarning",
    "__version__",
]
