"""Block-wise evaluation shared by :mod:`cpm3prc.sweep` and :mod:`cpm3prc.tolerance`.

Memory stays bounded whatever the number of designs: arrays are processed in
blocks of ``chunk_size`` rows, and every model formula is elementwise in the
rows, so a block's results do not depend on where the block boundaries fall.
"""

from __future__ import annotations

import numbers
from typing import Iterator

import numpy as np

from . import _kernels
from .flexure import EPS_BETA_MAX
from .errors import ParameterError
from .params import CPMParameters

#: Default rows per block: 65536 rows x ~40 temporaries x 8 B ~ 20 MB of scratch.
DEFAULT_CHUNK = 65536

FIELDS: tuple[str, ...] = tuple(CPMParameters.model_fields)


def check_count(name: str, value, *, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``; raise ParameterError for 0, negatives, floats, bools."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(
            f"{name} = {value!r} is invalid: it must be a whole number (int) >= {minimum}"
        )
    if value < minimum:
        raise ParameterError(f"{name} = {value!r} is invalid: allowed range is >= {minimum}")
    return int(value)


def blocks(n: int, chunk_size: int) -> Iterator[tuple[int, int]]:
    """(start, stop) of consecutive blocks of at most ``chunk_size`` rows covering range(n)."""
    for start in range(0, n, chunk_size):
        yield start, min(start + chunk_size, n)


def check_fields(names, what: str) -> None:
    """Raise ParameterError naming every valid field if any of ``names`` is not a field."""
    unknown = [n for n in names if n not in FIELDS]
    if unknown:
        raise ParameterError(
            f"unknown {what} {', '.join(map(repr, unknown))}: valid fields of CPMParameters are "
            + ", ".join(f"{n} [{CPMParameters.field_unit(n)}]" for n in FIELDS)
        )


#: Reasons a design leaves the domain of the model, in the order they are tested.
INVALID_REASONS = ("not_finite", "not_positive", "nu_out_of_range", "t_ge_2r", "eps_undefined")


def domain_masks(cols: dict) -> dict[str, np.ndarray]:
    """Per reason of :data:`INVALID_REASONS`, where a design is outside the model's domain.

    The domain is that of :class:`CPMParameters`: every field finite, every field
    but ``nu`` > 0, -1 < nu < 0.5, and t < 2r (the notch exists; then
    beta = t/(2r) < 1 is inside Smith's 0 < beta < 2.3); and, as
    :func:`cpm3prc.flexure.eps1` requires, t/(2r) < 0.7467 where the stiffness
    ratios of Eqs. 18-19 (and so the objective, Eq. 45) are defined
    (``"eps_undefined"``).  A design counts once, under the first reason it meets.
    """
    arrays = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    # Scalar fields (the un-toleranced ones) are tested once, not broadcast per sample.
    scalar_finite = all(np.isfinite(a) for a in arrays.values() if a.ndim == 0)
    scalar_pos = all(a > 0 for n, a in arrays.items() if a.ndim == 0 and n != "nu")
    bad_finite = np.full(shape, not scalar_finite)
    bad_pos = np.full(shape, not scalar_pos)
    for name, a in arrays.items():
        if a.ndim == 0:
            continue
        bad_finite |= ~np.isfinite(a)
        if name != "nu":
            bad_pos |= ~(a > 0)
    nu = arrays["nu"]
    bad_nu = ~((nu > -1.0) & (nu < 0.5)) & np.ones(shape, dtype=bool)
    bad_t = ~(arrays["t"] < 2.0 * arrays["r"]) & np.ones(shape, dtype=bool)
    bad_eps = ~(arrays["t"] < 2.0 * EPS_BETA_MAX * arrays["r"]) & np.ones(shape, dtype=bool)
    taken = bad_finite.copy()
    out = {"not_finite": bad_finite}
    reasons = (("not_positive", bad_pos), ("nu_out_of_range", bad_nu), ("t_ge_2r", bad_t), ("eps_undefined", bad_eps))
    for reason, bad in reasons:
        out[reason] = bad & ~taken
        taken |= bad
    return out


def evaluate_rows(problem, cols: dict, names) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Outputs ``names`` of a block of designs given as 1-D columns (or scalars).

    Returns (outputs of the valid rows only, validity mask of all rows).  Invalid
    rows are not evaluated (no NaN, no warning): the caller counts them.
    """
    masks = domain_masks(cols)
    valid = np.atleast_1d(~np.logical_or.reduce(list(masks.values())))
    every = bool(valid.all())
    sub = {}
    for k, v in cols.items():
        a = np.asarray(v, dtype=float)
        sub[k] = float(a) if a.ndim == 0 else (a if every else a[valid])
    m = int(valid.sum())
    out = _kernels.outputs(problem, sub, names)
    return {k: np.broadcast_to(v, (m,)) if np.ndim(v) == 0 else v for k, v in out.items()}, valid
