"""Exceptions and warnings raised by cpm3prc.

Every error about user input subclasses :class:`ValueError` through
:class:`CPMValueError`, and its message names the quantity, the value received,
its unit and the allowed range, so that ``except ValueError`` keeps working for
callers that do not know this package.

Warning policy (see ``docs/errors.md``):

* :class:`FormulaValidityWarning` -- a formula is used outside the range in
  which its source guarantees its accuracy, but the value is still finite and
  meaningful (Eq. 20: the simplified Paros--Weisbord compliances behind
  Eqs. 18--19 are within 10 % only for ``0 < t/(2r) <= 0.2``).  Computation goes on.
* :class:`FormulaDomainError` -- a formula is used where it has no meaning at
  all (Eq. 22: ``beta = t/(2r)`` must satisfy ``0 < beta < 2.3``).  Computation stops.
* :class:`GeometryWarning` -- a model that builds the geometry finds dimensions
  that contradict each other (:mod:`cpm3prc.compliance.stage`: the lever ratio l1/l2 differs
  from the amplification A_p).  Computation goes on with the dimensions given.
"""

from __future__ import annotations

__all__ = [
    "CPMValueError",
    "ParameterError",
    "FormulaDomainError",
    "UnreachablePositionError",
    "ConvergenceError",
    "LoadStepFailure",
    "GeometryError",
    "ReliabilityInfeasible",
    "FormulaValidityWarning",
    "GeometryWarning",
    "UnitsWarning",
]


class CPMValueError(ValueError):
    """Base class of every cpm3prc error about a bad input value."""


class ParameterError(CPMValueError):
    """A design parameter is missing, unknown, non-finite or outside its range."""


class FormulaDomainError(CPMValueError):
    """A formula is evaluated outside the domain in which it is defined."""


class UnreachablePositionError(CPMValueError):
    """A platform position or joint displacement lies outside the reachable set."""


class GeometryError(CPMValueError):
    """A stage geometry is physically wrong: parts overlap, a notch does not fit its body,
    a wall is too thin or an arm is shorter than its stroke (:mod:`cpm3prc.solid.checks`)."""


class ReliabilityInfeasible(CPMValueError):
    """No design within the bounds meets a reliability target under the tolerances given
    (:func:`cpm3prc.design.robust.robust`): ``constraint`` names the constraint that cannot be met,
    ``beta_reached`` the best reliability index found for it [-] and ``beta_target`` the one
    needed [-] (the CLI exits 3 with the message)."""

    def __init__(self, message: str, *, constraint: str | None = None, beta_reached: float = float("nan"),
                 beta_target: float = float("nan")) -> None:
        super().__init__(message)
        self.constraint = constraint
        self.beta_reached = beta_reached
        self.beta_target = beta_target


class ConvergenceError(RuntimeError):
    """An iterative solver did not converge (a numerical failure, not bad input)."""


class LoadStepFailure(Exception):
    """What the errors of a stepped (load- or displacement-controlled) nonlinear solve carry:
    ``step`` (1-based), ``factor`` (its load factor), ``residual`` (relative) and ``path`` (the
    steps converged before it).  Mixed into the co-rotational network's
    :class:`~cpm3prc.compliance.corotational.NonlinearSolveError` and the nonlinear 3D FE's
    :class:`~cpm3prc.fem.nonlinear.NonlinearFEError`."""

    def __init__(self, message: str, *, step: int, factor: float, residual: float, path) -> None:
        super().__init__(message)
        self.step = step
        self.factor = factor
        self.residual = residual
        self.path = path


class FormulaValidityWarning(UserWarning):
    """A formula is evaluated outside its documented accuracy range (e.g. Eq. 20)."""


class GeometryWarning(UserWarning):
    """A design's dimensions contradict each other (e.g. lever ratio l1/l2 != A_p)."""


class UnitsWarning(UserWarning):
    """Values look like they are in another unit than the API takes (e.g. metres given
    to :meth:`CPMParameters.from_display_units`, which takes mm)."""
