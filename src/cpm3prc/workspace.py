r"""Workspace, resolution and elastic limit, Section 4.4 and Eqs. 21-24.

With PZT strokes 0 <= q_i <= Q and the micro-motion kinematics d = -p (Eq. 8),
the workspace is a cube of edge A_p Q: :math:`V = (2Q)^3` for A_p = 2.  It holds
only while the hinges stay elastic; Eq. 24 bounds the shortest arm:

.. math:: \inf(l, l_1, a) \ge \frac{E (1+\beta)^{9/20} n_a\, d}{\beta^2 f(\beta)\,\sigma_y}

where d is the displacement the arms turn through.  The paper substitutes
d2 = Q (the PZT stroke) into Eqs. 12-14; the arms actually turn through the
output stroke A_p Q.  :func:`min_arm_length` offers both, labelled.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from . import _kernels
from . import _validate as v
from . import flexure
from .kinematics import _others_sq, _outside_stroke
from .paper import SAFETY_FACTOR
from .params import CPMParameters

__all__ = [
    "workspace_edge",
    "workspace_volume",
    "output_resolution",
    "min_arm_length",
    "elastic_stroke_limit",
    "contains",
]


@v.takes_params
@v.finite_output('workspace edge', 'm')
def workspace_edge(params: CPMParameters) -> float:
    """Edge length A_p Q of the cubic workspace [m] (Section 4.4: 160 um for Q = 80 um)."""
    return params.amplification * params.stroke


@v.takes_params
@v.finite_output('workspace volume', 'm^3')
def workspace_volume(params: CPMParameters) -> float:
    """Workspace volume V = (A_p Q)^3 [m^3] (Section 4.4)."""
    return workspace_edge(params) ** 3


@v.takes_params
@v.finite_output('output resolution', 'm')
def output_resolution(params: CPMParameters) -> float:
    """Platform resolution A_p x PZT resolution [m] (FEA of Table 2: 2.8 nm)."""
    return params.amplification * params.pzt_resolution


def _displacement(params: CPMParameters, displacement: str) -> float:
    v.choice("displacement", displacement, ("stroke", "output"),
             hint="'stroke' is Q, as the paper substitutes into Eq. 24; 'output' is A_p Q, what the arms turn through")
    return _kernels.eq24_displacement(params.stroke, params.amplification, displacement == "output")


@v.takes_params
@v.finite_output('minimum arm length (Eq. 24)', 'm')
def min_arm_length(
    params: CPMParameters,
    n_a: float = SAFETY_FACTOR,
    displacement: Literal["stroke", "output"] = "stroke",
) -> float:
    """Shortest arm length allowed by Eq. 24 [m].

    Parameters
    ----------
    n_a : float
        safety factor [-] (default 1.25, :data:`cpm3prc.paper.SAFETY_FACTOR`, Section 7).
    displacement : Literal["stroke", "output"]
        ``"stroke"`` uses d = Q as the paper does; ``"output"`` uses
        d = A_p Q, the displacement the arms really turn through.
    """
    d = _displacement(params, displacement)
    return _kernels.l_min(d, flexure.allowable_rotation(params, n_a))


@v.takes_params
@v.finite_output('elastic stroke limit', 'm')
def elastic_stroke_limit(params: CPMParameters, n_a: float = SAFETY_FACTOR) -> float:
    """Largest output displacement [m] keeping every hinge within sigma_y / n_a (Eqs. 12-14, 22).

    The arm that turns most is the shortest of l, l1 and a.
    """
    return min(params.l, params.l1, params.a) * flexure.allowable_rotation(params, n_a)


@v.takes_params
def contains(params: CPMParameters, p) -> np.ndarray:
    """True where position p [m], shape (..., 3), is reachable within the strokes.

    Uses the exact inverse kinematics (Eq. 4); returns a boolean array of shape (...).
    Non-finite positions are reported as not contained.
    """
    p = v.shape("p (platform position)", v.as_float("p (platform position)", p, "m"), 3, "m")
    with np.errstate(over="ignore", invalid="ignore"):  # huge positions: inf, reported as not contained
        arg = params.l**2 - _others_sq(p)
        real = np.all(arg > 0, axis=-1) & np.all(np.isfinite(p), axis=-1)
        d = -p - params.l + np.sqrt(np.where(arg > 0, arg, params.l**2))
        return real & ~np.any(_outside_stroke(params, d), axis=-1)
