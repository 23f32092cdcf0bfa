"""Input checks shared by the formula functions: clear errors instead of NaN."""

from __future__ import annotations

import numpy as np

from .errors import FormulaDomainError, ParameterError


def _first_bad(arr: np.ndarray, bad: np.ndarray) -> str:
    idx = np.argwhere(bad)[0]
    where = f" at index {tuple(int(i) for i in idx)}" if arr.ndim else ""
    return f"{float(arr[tuple(idx)])!r}{where}"


def _as_float(name: str, value, unit: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{name} = {value!r} is not a number or an array of numbers{' in ' + unit if unit else ''}"
        ) from None


def positive(name: str, value, unit: str) -> np.ndarray:
    """Return ``value`` as a float array; raise if any element is not finite and > 0."""
    arr = _as_float(name, value, unit)
    bad = ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        raise ParameterError(
            f"{name} = {_first_bad(arr, bad)}{' ' + unit if unit else ''} is invalid: "
            f"allowed range is finite and > 0{' ' + unit if unit else ''}"
        )
    return arr


def finite(name: str, value, unit: str, *, shape_last: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array; raise if any element is NaN or infinite.

    With ``shape_last``, the last axis must have that length (e.g. 3 for a position).
    """
    arr = _as_float(name, value, unit)
    if shape_last is not None and (arr.ndim == 0 or arr.shape[-1] != shape_last):
        raise ParameterError(
            f"{name} has shape {arr.shape}; expected (..., {shape_last}) "
            f"(last axis of length {shape_last}, in {unit})"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ParameterError(f"{name} = {_first_bad(arr, bad)} {unit} is not finite")
    return arr


def in_open_interval(name: str, value, low: float, high: float, unit: str, why: str) -> np.ndarray:
    """Raise :class:`FormulaDomainError` unless ``low < value < high`` everywhere."""
    arr = _as_float(name, value, unit)
    bad = ~((arr > low) & (arr < high))
    if bad.any():
        raise FormulaDomainError(
            f"{name} = {_first_bad(arr, bad)}{' ' + unit if unit else ''} is outside the domain of {why}: "
            f"allowed range is {low:g} < {name} < {high:g}{' ' + unit if unit else ''}"
        )
    return arr
