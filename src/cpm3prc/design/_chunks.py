"""Block-wise evaluation shared by :mod:`cpm3prc.design.sweep` and :mod:`cpm3prc.design.tolerance`.

Memory stays bounded whatever the number of designs: arrays are processed in
blocks of ``chunk_size`` rows, and every model formula is elementwise in the
rows, so a block's results do not depend on where the block boundaries fall.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from .. import _kernels, _optional, _validate
from ..flexure import EPS_BETA_MAX
from ..errors import ParameterError
from ..params import DOMAIN, CPMParameters

#: Default rows per block: 65536 rows x ~40 temporaries x 8 B ~ 20 MB of scratch.
DEFAULT_CHUNK = 65536

FIELDS: tuple[str, ...] = tuple(CPMParameters.model_fields)


def check_count(name: str, value, *, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int >= ``minimum``; raise ParameterError for 0, negatives, floats, bools."""
    if name == "chunk_size":
        return _validate.chunk_size(value)
    return _validate.whole(name, value, minimum, maximum)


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


def check_outputs(outputs, known: dict[str, str]) -> tuple[str, ...]:
    """``outputs`` as a tuple of names of ``known`` (name -> SI unit); raise ParameterError
    listing every known output [unit] if one is unknown or none is given."""
    names = tuple(outputs)
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise ParameterError(
            f"unknown output(s) {', '.join(map(repr, unknown)) or '(none given)'}; valid outputs: "
            + ", ".join(f"{n} [{u}]" for n, u in known.items())
        )
    return names


def import_dask():
    """The dask module (with dask.array), or an ImportError saying how to install it."""
    what = "dask arrays in cpm3prc.design.sweep / cpm3prc.design.tolerance"
    dask = _optional.require("dask", "dask", what)
    _optional.require("dask.array", "dask", what)
    return dask


#: Reasons a design leaves the domain of the model, in the order they are tested.
#: The last one is found after evaluation: a design inside every declared domain
#: whose formulas still give a non-finite number (e.g. an arm shorter than the
#: output stroke makes asin in the e-terms of Eq. 29 undefined).
INVALID_REASONS = ("not_finite", "not_positive", "nu_out_of_range", "t_ge_2r", "eps_undefined",
                   "outside_domain", "sigma_y_ge_E", "arm_shorter_than_stroke", "output_not_finite")


def domain_masks(cols: dict) -> dict[str, np.ndarray]:
    """Per reason of :data:`INVALID_REASONS`, where a design is outside the model's domain.

    The domain is that of :class:`CPMParameters`: every field finite, every field
    but ``nu`` > 0, -1 < nu < 0.5, and t < 2r (the notch exists; then
    beta = t/(2r) < 1 is inside Smith's 0 < beta < 2.3); and, as
    :func:`cpm3prc.flexure.eps1` requires, t/(2r) < 0.7467 where the stiffness
    ratios of Eqs. 18-19 (and so the objective, Eq. 45) are defined
    (``"eps_undefined"``); every field inside its declared range
    (:data:`cpm3prc.params.DOMAIN`, ``"outside_domain"``); sigma_y < E; and each arm
    l, l1, a at least the output stroke d = A_p Q it turns through (Eqs. 12-14:
    asin(d / L) needs d <= L; ``"arm_shorter_than_stroke"``).
    A design counts once, under the first reason it meets.  ``"output_not_finite"``
    is set by :func:`evaluate_rows` (False here).
    """
    arrays = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    # Scalar fields (the un-toleranced ones) are tested once, not broadcast per sample.
    scalar_finite = all(np.isfinite(a) for a in arrays.values() if a.ndim == 0)
    scalar_pos = all(a > 0 for n, a in arrays.items() if a.ndim == 0 and n != "nu")
    bad_finite = np.full(shape, not scalar_finite)
    bad_pos = np.full(shape, not scalar_pos)
    bad_dom = np.zeros(shape, dtype=bool)
    for name, a in arrays.items():
        lo, hi, _ = DOMAIN[name]
        outside = ~((a > lo) & (a < hi)) if name == "nu" else ~((a >= lo) & (a <= hi))
        if a.ndim == 0:
            bad_dom |= bool(outside)
            continue
        bad_finite |= ~np.isfinite(a)
        if name != "nu":
            bad_pos |= ~(a > 0)
        bad_dom |= outside
    nu = arrays["nu"]
    ones = np.ones(shape, dtype=bool)
    bad_nu = ~((nu > -1.0) & (nu < 0.5)) & ones
    bad_t = ~(arrays["t"] < 2.0 * arrays["r"]) & ones
    bad_eps = ~(arrays["t"] < 2.0 * EPS_BETA_MAX * arrays["r"]) & ones
    bad_sy = ~(arrays["sigma_y"] < arrays["E"]) & ones
    d = arrays["amplification"] * arrays["stroke"]
    bad_arm = ~((arrays["l"] >= d) & (arrays["l1"] >= d) & (arrays["a"] >= d)) & ones
    taken = bad_finite.copy()
    out = {"not_finite": bad_finite}
    reasons = (("not_positive", bad_pos), ("nu_out_of_range", bad_nu), ("t_ge_2r", bad_t),
               ("eps_undefined", bad_eps), ("outside_domain", bad_dom), ("sigma_y_ge_E", bad_sy),
               ("arm_shorter_than_stroke", bad_arm))
    for reason, bad in reasons:
        out[reason] = bad & ~taken
        taken |= bad
    out["output_not_finite"] = np.zeros(shape, dtype=bool)
    return out


def evaluate_rows(problem, cols: dict, names, *, with_reasons: bool = False):
    """Outputs ``names`` of a block of designs given as 1-D columns (or scalars).

    Returns (outputs of the valid rows only, validity mask of all rows), and with
    ``with_reasons`` also the masks of :func:`domain_masks` (``"output_not_finite"``
    filled in).  Rows outside the domain are not evaluated (no NaN, no warning);
    rows whose outputs are not all finite are marked invalid afterwards.  The
    caller counts them.
    """
    masks = domain_masks(cols)
    valid = np.atleast_1d(~np.logical_or.reduce(list(masks.values())))
    every = bool(valid.all())
    sub = {}
    for k, v in cols.items():
        a = np.asarray(v, dtype=float)
        sub[k] = float(a) if a.ndim == 0 else (a if every else a[valid])
    m = int(valid.sum())
    with np.errstate(all="ignore"):  # non-finite results are marked invalid just below
        out = _kernels.outputs(problem, sub, names) if m else {k: np.empty(0) for k in names}
    out = {k: np.broadcast_to(v, (m,)) if np.ndim(v) == 0 else v for k, v in out.items()}
    finite = np.ones(m, dtype=bool)
    for v in out.values():
        finite &= np.isfinite(v)
    if not finite.all():
        idx = np.flatnonzero(valid)[~finite]
        valid = valid.copy()
        valid[idx] = False
        nf = np.zeros(valid.shape, dtype=bool)
        nf[idx] = True
        masks["output_not_finite"] = nf if np.shape(masks["not_finite"]) == valid.shape else nf
        out = {k: v[finite] for k, v in out.items()}
    if with_reasons:
        return out, valid, masks
    return out, valid
