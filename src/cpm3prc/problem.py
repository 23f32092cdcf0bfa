r"""The Section 7 design problem as data: variables, objective Eq. 45, constraints.

Variables ``x = [a, l1, t, r, w]`` in the paper's millimetres (rows of ``X``,
shape (n, 5)); everything else of the design comes from ``base``, a
:class:`~cpm3prc.params.CPMParameters` (material, PZT, l, l2, l3, mass model).

Objective (Eq. 45), with the parasitic translations at the full output
stroke A_p Q in micrometres and t, r, w in millimetres (the units that give the
cost 0.061652 of Fig. 15 at Table 2):

.. math:: f = e_1^2 + e_2^2 + e_3^2 + \varepsilon_1^2 + \varepsilon_2^2,\quad
          e_i = L_i\,(1 - \cos(A_p Q / L_i)),\ L = (l, l_1, a)

Constraints, each normalised so that the design is feasible where g <= 0:

==================  ==================================================  =======
name                constraint                                          paper
==================  ==================================================  =======
``stiffness``       K_q / eta <= K_PZT  (K_q of Eq. 33)                  (1)
``freq_low``        2 f_ctrl <= eta f_mech  (f_mech of Eq. 44)           (2)
``freq_high``       eta f_mech <= f_max / 15                             (2)
``l1_equals_a``     |l1 - a| / a <= 0                                    (3), Eq. 15
``elastic``         min(l, l1, a) >= L_min of Eq. 24                     (4)
``validity``        t / (2r) <= 0.2                                      (5), Eq. 20
``bounds``          lower <= x <= upper                                  (6)
==================  ==================================================  =======
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from . import _validate as v
from . import _kernels, dynamics, flexure, statics
from .errors import ParameterError
from .params import CPMParameters

__all__ = ["Problem", "VARIABLES", "CONSTRAINTS", "PUBLISHED_OPTIMUM", "PUBLISHED_COST"]

#: Names of the design variables, in the column order of X.
VARIABLES = ("a", "l1", "t", "r", "w")
#: Names of the constraint columns of g.
CONSTRAINTS = ("stiffness", "freq_low", "freq_high", "l1_equals_a", "elastic", "validity", "bounds")
#: Table 2, the paper's optimum [mm].
PUBLISHED_OPTIMUM = {"a": 120.00, "l1": 120.00, "t": 1.19, "r": 2.97, "w": 10.00}
#: The final global-best cost of Fig. 15.
PUBLISHED_COST = 0.061652

_MM = 1e-3  # mm -> m
#: Rows per block in :meth:`Problem.evaluate` (temporaries of 8192 floats stay in L2 cache).
EVAL_BLOCK = 8192


def _f(description: str, unit: str, default: float, display: str | None = None, **kw):
    return Field(
        default,
        description=f"{description} [{unit}]",
        json_schema_extra={"unit": unit, "display": display or unit},
        **kw,
    )


class Problem(BaseModel):
    """The constrained design problem of Section 7 (frozen; fields in SI).

    The defaults are the paper's.  ``base`` supplies every non-optimised
    parameter; the default is :data:`cpm3prc.TABLE2`.

    ``l2_rule`` chooses the reading of the amplifier's input arm l2, which the
    paper does not state for the optimised design:

    * ``"fixed"`` (default) -- l2 stays at ``base.l2`` (24 mm from Table 1);
      this is the reading under which Table 2 is the optimum;
    * ``"lever"`` -- l2 = l1 / A_p, keeping the lever ratio at A_p = 2
      (physically consistent, optimum elsewhere; see docs/optimisation.md).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    base: CPMParameters = Field(description="non-optimised parameters (default: TABLE2)")
    eta: float = _f("compensation factor on the analytic stiffness and frequency", "1", 0.85, gt=0, le=1)
    f_ctrl: float = _f("control frequency f_ctrl", "Hz", 18.0, gt=0)
    f_max: float = _f("maximum sampling rate f_max of the controller", "Hz", 1000.0, gt=0)
    k_pzt: float = _f("PZT stiffness K_PZT", "N/m", 17.6e6, display="N/m_pzt", gt=0)
    n_a: float = _f("safety factor of Eq. 24", "1", 1.25, gt=0)
    a_min: float = _f("lower bound of a", "m", 60e-3, gt=0)
    a_max: float = _f("upper bound of a", "m", 160e-3, gt=0)
    l1_min: float = _f("lower bound of l1", "m", 60e-3, gt=0)
    l1_max: float = _f("upper bound of l1", "m", 160e-3, gt=0)
    t_min: float = _f("lower bound of t (wire-EDM limit)", "m", 0.3e-3, gt=0)
    t_max: float = _f("upper bound of t", "m", 2e-3, gt=0)
    r_min: float = _f("lower bound of r", "m", 2e-3, gt=0)
    r_max: float = _f("upper bound of r", "m", 6e-3, gt=0)
    w_min: float = _f("lower bound of w", "m", 10e-3, gt=0)
    w_max: float = _f("upper bound of w", "m", 16e-3, gt=0)
    l2_rule: Literal["fixed", "lever"] = Field("fixed", description="reading of l2 (see class docstring)")
    eq24_displacement: Literal["stroke", "output"] = Field(
        "stroke", description="displacement in Eq. 24: 'stroke' Q as printed, or 'output' A_p Q"
    )

    def __init__(self, /, **data):
        if "base" not in data:
            from .presets import TABLE2  # presets sit above this module

            data["base"] = TABLE2
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ParameterError(_format(exc)) from None
        for name in VARIABLES:
            lo, hi = getattr(self, f"{name}_min"), getattr(self, f"{name}_max")
            if not lo < hi:
                raise ParameterError(
                    f"bounds of {name}: lower {lo / _MM:g} mm must be below upper {hi / _MM:g} mm"
                )

    # --- variants ----------------------------------------------------------------------
    def replace(self, **changes) -> "Problem":
        """A new, validated problem with some fields changed (SI units)."""
        data = {k: getattr(self, k) for k in type(self).model_fields}
        return type(self)(**{**data, **changes})

    @classmethod
    def settable_fields(cls) -> dict[str, tuple[str, float]]:
        """Numeric and choice fields settable from the CLI, with (display unit, factor to SI)."""
        out = {}
        for name, info in cls.model_fields.items():
            if name == "base":
                continue
            extra = info.json_schema_extra or {}
            display = extra.get("display")
            out[name] = _DISPLAY.get(display, ("", 1.0)) if display else ("choice", 1.0)
        return out

    # --- the variables ---------------------------------------------------------------------
    @property
    def bounds_mm(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of ``[a, l1, t, r, w]`` [mm], each shape (5,)."""
        lo = np.array([getattr(self, f"{n}_min") for n in VARIABLES]) / _MM
        hi = np.array([getattr(self, f"{n}_max") for n in VARIABLES]) / _MM
        return lo, hi

    def design(self, x_mm) -> CPMParameters:
        """The full :class:`CPMParameters` of one design vector ``x = [a, l1, t, r, w]`` [mm]."""
        x = v.finite("x (design vector)", x_mm, "mm", shape_last=5)
        if x.ndim != 1:
            raise ParameterError(f"x has shape {x.shape}; expected (5,) for one design")
        changes = dict(zip(VARIABLES, (float(xi) * _MM for xi in x)))
        if self.l2_rule == "lever":
            changes["l2"] = changes["l1"] / self.base.amplification
        return self.base.replace(**changes)

    # --- evaluation --------------------------------------------------------------------------
    def _columns(self, X):
        X = v.finite("X (designs)", X, "mm", shape_last=5)
        if X.ndim == 1:
            raise ParameterError(f"X has shape {X.shape}; expected (n, 5) designs [a, l1, t, r, w] in mm")
        bad = ~(X > 0)
        if bad.any():
            i, j = (int(k) for k in np.argwhere(bad)[0])
            raise ParameterError(
                f"X[{i}, {j}] ({VARIABLES[j]}) = {float(X[i, j])!r} mm is invalid: every variable must be > 0 mm"
            )
        a, l1, t, r, w = (X[..., j] * _MM for j in range(5))
        b = self.base
        l2 = l1 / b.amplification if self.l2_rule == "lever" else np.full_like(l1, b.l2)
        return X, a, l1, t, r, w, l2

    def frequency(self, X) -> np.ndarray:
        """Natural frequency f_mech of Eq. 44 for designs X (n, 5) [mm] -> [Hz], shape (n,)."""
        X, a, l1, t, r, w, l2 = self._columns(X)
        return self._frequency(a, l1, t, r, w, l2)

    def _frequency(self, a, l1, t, r, w, l2):
        b = self.base
        K = statics.stiffness_eq39(b.E, w, t, r, b.l, l2, a, b.amplification)
        masses = dynamics.part_masses_from_dimensions(b.rho, a, l1, l2, b.l3, w, b.leg_depth, b.platform_ratio)
        return dynamics.frequency(K, dynamics.effective_mass(masses))

    def objective_terms(self, X) -> dict[str, np.ndarray]:
        """The five terms of Eq. 45 for designs X (n, 5) [mm]: e1^2..e3^2 [um^2], eps1^2 [mm^4], eps2^2 [-]."""
        X, a, l1, t, r, w, l2 = self._columns(X)
        return self._terms(a, l1, t, r, w)

    def _terms(self, a, l1, t, r, w):
        stroke = self.base.amplification * self.base.stroke  # full output stroke 2Q [m]

        def e(L):  # Eq. 45 uses 1 - cos(2Q/L) (the small-angle form of Eqs. 12-14), in um
            return _kernels.arm_error_um(L, stroke)

        mm2 = 1.0 / _MM**2
        return {
            "e1^2": e(np.full_like(a, self.base.l)) ** 2,
            "e2^2": e(l1) ** 2,
            "e3^2": e(a) ** 2,
            "eps1^2": (flexure.eps1(t, r) * mm2) ** 2,
            "eps2^2": flexure.eps2(t, r, w) ** 2,
        }

    def evaluate(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Objective and constraints for designs X, shape (n, 5) [mm].

        Returns
        -------
        f : Eq. 45 cost, shape (n,).
        g : constraint values, shape (n, 7), columns :data:`CONSTRAINTS`;
            a design is feasible where every g <= 0.

        Notes
        -----
        One broadcasting numpy pass, no Python loop over designs.  X is checked
        once (finite, > 0, beta = t/(2r) < 2.3) and the fused kernels of
        :mod:`cpm3prc._kernels` (the same expressions as the public formula
        functions, without their per-call checks) run over blocks of
        :data:`EVAL_BLOCK` rows, so that the temporaries stay in cache.
        """
        X = self._checked(X)
        lead = X.shape[:-1]
        X = X.reshape(-1, len(VARIABLES))
        n = X.shape[0]
        f = np.empty(n)
        g = np.empty((n, len(CONSTRAINTS)))
        cols = self._base_columns()
        for start in range(0, n, EVAL_BLOCK):
            Xb = X[start : start + EVAL_BLOCK]
            for j, name in enumerate(VARIABLES):
                cols[name] = Xb[:, j] * _MM
            out = _kernels.outputs(self, cols, ("objective", "g"), x_mm=Xb)
            f[start : start + EVAL_BLOCK] = out["objective"]
            g[start : start + EVAL_BLOCK] = out["g"]
        return f.reshape(lead), g.reshape(lead + (len(CONSTRAINTS),))

    def _base_columns(self) -> dict:
        """Every field of ``base`` as a float (SI), the columns the kernels read."""
        return {name: getattr(self.base, name) for name in type(self.base).model_fields}

    def _checked(self, X) -> np.ndarray:
        """X as a float array (..., 5), finite, > 0, with beta = t/(2r) < 2.3 (else raise)."""
        X = np.asarray(X, dtype=float)
        if X.ndim >= 2 and X.shape[-1] == len(VARIABLES):
            # one pass for the common, valid case; the exact messages below otherwise
            if np.all((X > 0) & (X < np.inf)) and np.all(X[..., 2] < flexure.BETA_MAX * 2.0 * X[..., 3]):
                return X
        X = self._columns(X)[0]
        flexure.f_beta(X[..., 2] / (2.0 * X[..., 3]))  # raises FormulaDomainError (Eqs. 22-23)
        return X

    def violation(self, g) -> np.ndarray:
        """Total constraint violation sum(max(g, 0)) of constraint values g, shape (..., 7)."""
        return np.sum(np.maximum(np.asarray(g), 0.0), axis=-1)


_DISPLAY = {"m": ("mm", 1e-3), "Hz": ("Hz", 1.0), "1": ("", 1.0), "N/m_pzt": ("N/um", 1e6)}

def _format(exc: ValidationError) -> str:
    msgs = []
    for err in exc.errors():
        name = str(err["loc"][0]) if err.get("loc") else ""
        if err["type"] == "extra_forbidden":
            msgs.append(
                f"unknown field {name!r} for Problem; valid fields: "
                + ", ".join(n for n in Problem.model_fields)
            )
            continue
        info = Problem.model_fields.get(name)
        unit = (info.json_schema_extra or {}).get("unit", "") if info else ""
        msgs.append(f"{name} = {err.get('input')!r} {unit}: {err['msg']}".replace(" 1:", ":"))
    return "invalid Problem: " + "; ".join(msgs)
