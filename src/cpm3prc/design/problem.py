r"""The Section 7 design problem as data: variables, objective Eq. 45, constraints.

Variables ``x = [a, l1, t, r, w]`` in the paper's millimetres (a row of ``X``,
shape (5,) or (n, 5)); everything else of the design comes from ``base``, a
:class:`~cpm3prc.params.CPMParameters` (material, PZT, l, l2, l3, mass model).  The
problem itself holds only its own data: bounds, targets, factors and the model.

The contract is pymoo's (:meth:`Problem.evaluate_all`):

* **F** -- the objective, Eq. 45, with the parasitic translations at the full output
  stroke A_p Q in micrometres and t, r, w in millimetres (the units that give the
  cost 0.061652 of Fig. 15 at Table 2):

  .. math:: f = e_1^2 + e_2^2 + e_3^2 + \varepsilon_1^2 + \varepsilon_2^2,\quad
            e_i = L_i\,(1 - \cos(A_p Q / L_i)),\ L = (l, l_1, a)

* **G <= 0** -- the inequalities only, each normalised (:data:`INEQUALITIES`: stiffness,
  freq_low, freq_high, elastic, validity);
* **H = 0** -- the equality l1 - a [mm] (constraint (3), Eq. 15);
* **bounds** -- ``xl <= x <= xu`` [mm] (constraint (6)), given separately.

Each constraint is stated once, in :data:`CONSTRAINT_TABLE` (its name, the paper's number,
a plain statement and its LaTeX); the names of G, the report's labels and the figures'
legends are read from it.

The outputs are assembled once, by :func:`cpm3prc._kernels.assemble`; a *model*
supplies l2, the hinge stiffness and the effective mass (:data:`PROBLEM_MODELS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Optional

import numpy as np
from pydantic import Field, PrivateAttr

from .. import _kernels as K
from .. import _validate as v
from .. import dynamics, flexure, statics
from .._frozen import FrozenModel
from ..errors import ParameterError
from ..paper import SAFETY_FACTOR
from ..params import CPMParameters
from ..presets import TABLE2
from ..solid.checks import FIT_RULES
from ..units import DISPLAY_UNITS, MM, TO_DISPLAY
from .correction import FECorrection, corrected

__all__ = [
    "Problem",
    "as_problem",
    "VARIABLES",
    "INEQUALITIES",
    "EQUALITIES",
    "Constraint",
    "CONSTRAINT_TABLE",
    "CONSTRAINT_LABELS",
    "INFEASIBLE_OFFSET",
    "PROBLEM_MODELS",
    "SOLID_MODELS",
    "FIT_INEQUALITIES",
    "FIT_LABELS",
]

#: Names of the design variables, in the column order of X.
VARIABLES = ("a", "l1", "t", "r", "w")


@dataclass(frozen=True)
class Constraint:
    """One constraint of Section 7, as the paper numbers it."""

    name: str  #: its name: a column of G (an inequality or a fit rule), "l1_equals_a" or "bounds"
    number: int | str  #: the paper's number, (1) .. (6); "—" for a rule the paper does not number
    label: str  #: the statement in plain text
    latex: str  #: the statement in LaTeX (matplotlib's mathtext)
    kind: Literal["inequality", "equality", "bounds", "fit"] = "inequality"
    source: str = "Sec. 7"  #: where it comes from (a fit rule: the solid's rule, cpm3prc.solid.checks)

    @property
    def text(self) -> str:
        """The numbered statement, e.g. ``"(1) K_q / eta <= K_PZT"``."""
        return f"({self.number}) {self.label}"


#: Every constraint of Section 7, stated once: the inequalities G <= 0 in the column order of
#: G (the order :func:`cpm3prc._kernels.assemble` returns them), the equality H (l1 = a) and the
#: bounds.  K_q is Eq. 33's, f_mech Eq. 44's (with the mass of Eq. 38), L_min Eq. 24's.
CONSTRAINT_TABLE: tuple[Constraint, ...] = (
    Constraint("stiffness", 1, "K_q / eta <= K_PZT", r"$K_q/\eta \leq K_{PZT}$"),
    Constraint("freq_low", 2, "2 f_ctrl <= eta f_mech", r"$2 f_{ctrl} \leq \eta f_{mech}$"),
    Constraint("freq_high", 2, "eta f_mech <= f_max / 15", r"$\eta f_{mech} \leq f_{max}/15$"),
    Constraint("elastic", 4, "min(l, l1, a) >= L_min, Eq. 24", r"$\min(l, l_1, a) \geq L_{min}$, Eq. 24"),
    Constraint("validity", 5, "t / (2r) <= 0.2, Eq. 20", r"$t/(2r) \leq 0.2$, Eq. 20"),
    Constraint("l1_equals_a", 3, "l1 = a, Eq. 15", r"$l_1 = a$, Eq. 15", "equality"),
    Constraint("bounds", 6, "bounds of a, l1, t, r, w", r"bounds of $a, l_1, t, r, w$", "bounds"),
    # the solid's fit rules (cpm3prc.solid.checks.FIT_RULES): columns of G after the five above,
    # in the models with a solid (SOLID_MODELS)
    *(Constraint(rule.name, "—", rule.label, rule.latex, "fit", rule.source) for rule in FIT_RULES),
)
#: Names of the inequality constraints, the columns of G (from :data:`CONSTRAINT_TABLE`; equal
#: to :data:`cpm3prc._kernels.INEQUALITIES`, the order the kernels return them: a test checks it).
INEQUALITIES: tuple[str, ...] = tuple(c.name for c in CONSTRAINT_TABLE if c.kind == "inequality")
#: Names of the solid's fit rules, the columns of G after :data:`INEQUALITIES` in the models with
#: a solid (:data:`SOLID_MODELS`): a design without a valid solid is never feasible there.
FIT_INEQUALITIES: tuple[str, ...] = tuple(c.name for c in CONSTRAINT_TABLE if c.kind == "fit")
#: Names of the equality constraints, the columns of H (l1 - a [mm]).
EQUALITIES = ("l1_minus_a",)
#: The numbered statement of every constraint of Section 7 (:attr:`Constraint.text`), by name:
#: the inequalities (the columns of G), the equality (H) and the bounds (the report's labels);
#: the fit rules' are :data:`FIT_LABELS` (:attr:`Problem.inequalities` says which a model has).
CONSTRAINT_LABELS: dict[str, str] = {c.name: c.text for c in CONSTRAINT_TABLE if c.kind != "fit"}
#: The statement of each fit rule of the solid, by name (the columns :data:`FIT_INEQUALITIES`).
FIT_LABELS: dict[str, str] = {c.name: c.text for c in CONSTRAINT_TABLE if c.kind == "fit"}
#: The models of the problem (see :class:`Problem`).
PROBLEM_MODELS = ("paper", "geometric", "network")
#: The models with a solid: their G has the solid's fit rules (:data:`FIT_INEQUALITIES`) after
#: :data:`INEQUALITIES`.
SOLID_MODELS = ("geometric", "network")
#: The models whose lever is l2 = l1 / A_p (l2_rule="lever" always).
LEVER_MODELS = ("geometric", "network")
#: Fitness offset of infeasible designs in Deb's rules (the PSO's and the adapters' costs,
#: :func:`cpm3prc._kernels.deb_fitness`).  Eq. 45 is below 2 everywhere inside the bounds
#: (each term is at most ~0.2 there: tests/test_optimize.py samples it), so 1e3 puts every
#: infeasible design behind every feasible one.
INFEASIBLE_OFFSET = 1e3
#: Rows per block in :meth:`Problem.evaluate` (temporaries of 8192 floats stay in L2 cache).
EVAL_BLOCK = 8192


def _f(description: str, unit: str, default: float, display: str | None = None, **kw):
    return Field(
        default,
        description=f"{description} [{unit}]",
        json_schema_extra={"unit": unit, "display": display or unit},
        **kw,
    )


class Problem(FrozenModel):
    """The constrained design problem of Section 7 (frozen; fields in SI).

    The defaults are the paper's.  ``base`` supplies every non-optimised
    parameter, the material and the actuator (its ``k_pzt`` is the stiffness
    constraint's K_PZT); the default is :data:`cpm3prc.TABLE2`.

    ``model`` chooses how l2, the hinge stiffness and the mass follow from a design:

    * ``"paper"`` (default) -- the paper's reading: the PRB stiffness of Eq. 39 with
      the simplified hinge of Eq. 27, l2 by ``l2_rule``, the part masses of Fig. 6
      with the identified ``leg_depth`` and ``platform_ratio`` (Eq. 38).  Table 2 is
      its optimum.
    * ``"geometric"`` -- the consistent reading: l2 = l1 / A_p, Eq. 39 with the exact
      (Euler-Bernoulli) hinge stiffness, the masses of the parametric geometry with
      Eq. 38 for any A_p; no identified constant (docs/optimisation.md).
    * ``"network"`` -- the compliance network of the solid, batched
      (:func:`cpm3prc.compliance.batch.evaluate`, its defaults): the stiffness constraint's K_q is
      the largest actuation stiffness of the three PZTs, f_mech the network's first natural
      frequency with the solid's masses (PZTs free, as Eq. 44), and the output stroke of Eq. 45
      the network's workspace edge (amplification x Q along y); l2 = l1 / A_p.  A design whose
      solid does not exist or whose network fails gives no cost (+inf, infeasible in every ranking)
      and its reason (:meth:`network`).

    ``l2_rule`` chooses the reading of the input arm l2 under ``model="paper"``:

    * ``"fixed"`` (default) -- l2 stays at ``base.l2`` (24 mm from Table 1);
      this is the reading under which Table 2 is the optimum;
    * ``"lever"`` -- l2 = l1 / A_p, keeping the lever ratio at A_p.

    ``model="geometric"`` and ``"network"`` always use ``"lever"``.

    ``fe_correction`` (models with a solid only): the model's outputs mapped onto the 3D FE's at one
    design, with a margin (:class:`cpm3prc.design.correction.FECorrection`, output space mapping);
    :func:`cpm3prc.design.verified.verified` sets it.  None (default): the model alone.
    """

    base: CPMParameters = Field(description="non-optimised parameters, material and actuator (default: TABLE2)")
    model: str = Field("paper", description="model of l2, hinge stiffness and mass: " + " | ".join(PROBLEM_MODELS))
    eta: float = _f("compensation factor on the analytic stiffness and frequency", "1", 0.85, gt=0, le=1)
    f_ctrl: float = _f("control frequency f_ctrl", "Hz", 18.0, gt=0)
    f_max: float = _f("maximum sampling rate f_max of the controller", "Hz", 1000.0, gt=0)
    n_a: float = _f("safety factor of Eq. 24", "1", SAFETY_FACTOR, gt=0)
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
    fe_correction: Optional[FECorrection] = Field(
        None, description="the model mapped onto the 3D FE, with a margin (models with a solid; None: the model alone)")

    _c: tuple = PrivateAttr(default=())
    _fields: dict = PrivateAttr(default_factory=dict)
    _plan: Any = PrivateAttr(default=None)

    def __init__(self, /, *args, **data):
        if "k_pzt" in data:
            raise ParameterError(
                f"k_pzt = {data['k_pzt']!r} N/m is not a field of Problem: the actuator lives in the "
                "design, e.g. Problem(base=TABLE2.replace(k_pzt=...)) (one home for each field)"
            )
        if (model := v.choice("model", data.get("model", "paper"), PROBLEM_MODELS)) in LEVER_MODELS:
            if data.get("l2_rule", "lever") != "lever":
                raise ParameterError(
                    f"l2_rule = {data['l2_rule']!r} with model={model!r}: the {model} model "
                    "always has l2 = l1 / A_p (l2_rule='lever')"
                )
            data["l2_rule"] = "lever"
        data.setdefault("base", TABLE2)
        if data.get("fe_correction") is not None and model not in SOLID_MODELS:
            raise ParameterError(
                f"fe_correction with model={model!r}: an FE correction maps a model with a solid onto the "
                f"3D FE of that solid; give model= one of {', '.join(SOLID_MODELS)}")
        super().__init__(*args, **data)
        for name in VARIABLES:
            lo, hi = getattr(self, f"{name}_min"), getattr(self, f"{name}_max")
            if not lo < hi:
                raise ParameterError(
                    f"bounds of {name}: lower {lo / MM:g} mm must be below upper {hi / MM:g} mm"
                )
        b = self.base
        self._c = tuple(float(x) for x in (
            b.E, b.rho, b.sigma_y, b.l, b.l2, b.l3, b.amplification, b.stroke, b.leg_depth, b.platform_ratio,
            b.k_pzt, 1.0 if self.l2_rule == "lever" else 0.0, 1.0 if self.eq24_displacement == "output" else 0.0,
            self.eta, self.f_ctrl, self.f_max, self.n_a,
        ))
        self._fields = {n: getattr(b, n) for n in type(b).model_fields} | dict(zip(K.CONSTANTS, self._c))

    # --- variants ----------------------------------------------------------------------
    def replace(self, **changes) -> "Problem":
        """A new, validated problem with some fields changed (SI units); a change to
        ``model="geometric"`` brings ``l2_rule="lever"`` with it."""
        if changes.get("model") in LEVER_MODELS and "l2_rule" not in changes:
            changes["l2_rule"] = "lever"
        return super().replace(**changes)

    @classmethod
    def from_dict(cls, data: dict) -> "Problem":
        """The problem of ``problem.model_dump(mode="json")`` (as result and design files store it)."""
        return cls(**{**data, "base": CPMParameters(**data["base"])})

    @classmethod
    def settable_fields(cls) -> dict[str, tuple[str, float]]:
        """Numeric and choice fields settable from the CLI, with (display unit, factor to SI)."""
        out = {}
        for name, info in cls.model_fields.items():
            if name in ("base", "model"):  # the model has its own CLI option (--model)
                continue
            extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
            display = extra.get("display")
            out[name] = DISPLAY_UNITS.get(str(display), ("", 1.0)) if display else ("choice", 1.0)
        return out

    # --- the variables ---------------------------------------------------------------------
    @property
    def bounds_mm(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of ``[a, l1, t, r, w]`` [mm], each shape (5,)."""
        lo = np.array([getattr(self, f"{n}_min") for n in VARIABLES]) / MM
        hi = np.array([getattr(self, f"{n}_max") for n in VARIABLES]) / MM
        return lo, hi

    @property
    def l1_bounds_mm(self) -> tuple[float, float]:
        """(lower, upper) bound of l1 [mm], the interval the repair l1 := a clips to."""
        m_to_mm = TO_DISPLAY["mm"]  # x 1e3, not / MM: the rounding the PSO always used
        return self.l1_min * m_to_mm, self.l1_max * m_to_mm

    @property
    def xl(self) -> np.ndarray:
        """Lower bounds of ``[a, l1, t, r, w]`` [mm] (pymoo's name)."""
        return self.bounds_mm[0]

    @property
    def xu(self) -> np.ndarray:
        """Upper bounds of ``[a, l1, t, r, w]`` [mm] (pymoo's name)."""
        return self.bounds_mm[1]

    def design(self, x_mm) -> CPMParameters:
        """The full :class:`CPMParameters` of one design vector ``x = [a, l1, t, r, w]`` [mm]."""
        x = v.finite("x (design vector)", x_mm, "mm", shape_last=5)
        if x.ndim != 1:
            raise ParameterError(f"x has shape {x.shape}; expected (5,) for one design")
        changes = dict(zip(VARIABLES, (float(xi) * MM for xi in x)))
        if self.l2_rule == "lever":
            changes["l2"] = float(K.l2_rule(changes["l1"], self.base.amplification, self.base.l2, True))
        return self.base.replace(**changes)

    # --- the model -----------------------------------------------------------------------
    def model_terms(self, a, l1, t, r, w, cols: dict | None = None):
        """(l2 [m], hinge stiffness k [N m/rad], effective mass M [kg]) of designs (lengths in m).

        ``cols`` (field -> column, SI) overrides fields of ``base`` (sweeps, tolerance studies).
        The geometric model's M is :func:`cpm3prc.solid.stage_effective_mass` (Eq. 38 completed,
        for any A_p, no identified constant; its lever is l2 = l1 / A_p).
        """
        c = self._fields if cols is None else cols
        if self.model == "paper":
            return K.paper_model(a, l1, t, r, w, c["E"], c["rho"], c["l2"], c["l3"], c["amplification"],
                                 c["leg_depth"], c["platform_ratio"], self.l2_rule == "lever")
        from types import SimpleNamespace

        from .. import solid

        l2 = K.l2_rule(l1, c["amplification"], c["l2"], True)
        k = K.k_exact(c["E"], w, t, r)  # exact C_thx-Mx (compliance.hinges.compliance)
        fields = {n: c[n] for n in ("rho", "b", "l", "l3", "amplification")}
        return l2, k, solid.stage_effective_mass(SimpleNamespace(**fields, a=a, l1=l1, l2=l2, t=t, r=r, w=w))

    @property
    def constants(self) -> tuple[float, ...]:
        """The problem's scalars in the order of :data:`cpm3prc._kernels.CONSTANTS` (SI; l2_rule
        and eq24_displacement as 1.0/0.0): the ``c`` of :func:`cpm3prc._kernels.paper_outputs`."""
        return self._c

    def assemble(self, a, l1, t, r, w, cols: dict | None = None):
        """:func:`cpm3prc._kernels.assemble` at designs a, l1, t, r, w [m] (unchecked arrays)
        under this problem's model (:meth:`model_terms`): the tuple (f, the five g, K39 [N/m],
        K33 [N/m], f_mech [Hz], alpha_allow [rad], L_min [m], the shortest arm [m]).  ``cols``
        (field -> column, SI) overrides fields of ``base``."""
        out, _ = self._assemble_with_stroke(a, l1, t, r, w, cols)
        return out

    def _assemble_with_stroke(self, a, l1, t, r, w, cols: dict | None = None):
        """(:meth:`assemble`'s tuple, the output stroke d of Eq. 45 [m]): the model's, then mapped by
        ``fe_correction`` when set (:func:`cpm3prc.design.correction.corrected`)."""
        c = self._fields if cols is None else cols
        if self.model == "network":
            out, d = self._network_assemble(a, l1, t, r, w, K.l2_rule(l1, c["amplification"], c["l2"], True), c)
        else:
            l2, k, M = self.model_terms(a, l1, t, r, w, cols)
            out = K.assemble(a, l1, t, r, w, c["l"], l2, c["amplification"], c["stroke"], c["E"], c["sigma_y"],
                             k, M, c["k_pzt"], self.eta, self.f_ctrl, self.f_max, self.n_a,
                             self.eq24_displacement == "output")
            d = c["amplification"] * c["stroke"]
        if self.fe_correction is not None:
            out = corrected(out, d, self.fe_correction, c["l"], l1, a, t, r, w, c["k_pzt"], self.eta, self.f_ctrl,
                            self.f_max)
            d = d * self.fe_correction.terms(a, l1, t, r, w)[2]
        return out, d

    def model_outputs(self, x_mm) -> dict[str, float]:
        """The outputs of one design x = [a, l1, t, r, w] in mm that the 3D FE also gives, by this
        problem's model (and its ``fe_correction``): ``K_q`` [N/m], the stiffness of constraint (1)
        (Eq. 33, or the network's largest actuation stiffness), ``K_act`` [N/m] (Eq. 39, or the
        network's), ``f_mech`` [Hz], ``stroke`` [m] (the output stroke of Eq. 45) and the normalised
        ``g_<name>`` of every column of G."""
        x = self._checked(np.asarray(x_mm, dtype=float).reshape(5))
        a, l1, t, r, w = (np.array([xi * MM]) for xi in x)
        out, d = self._assemble_with_stroke(a, l1, t, r, w)
        _, g = self._evaluate_checked(x[None, :])
        res = {"K_q": float(out[7][0]), "K_act": float(out[6][0]), "f_mech": float(out[8][0]),
               "stroke": float(np.ravel(d)[0])}
        return res | {f"g_{n}": float(gi) for n, gi in zip(self.inequalities, g[0])}

    def network(self, X, cols: dict | None = None):
        """The batched compliance network (:class:`cpm3prc.compliance.batch.BatchResult`) of designs
        X (n, 5) [mm], l2 = l1 / A_p, every other field from ``base`` (or the columns ``cols``,
        SI); its ``reasons`` say why a row is NaN (a row outside the formulas' domain too)."""
        X = np.asarray(X, dtype=float).reshape(-1, len(VARIABLES))
        a, l1, t, r, w = (X[:, j] * MM for j in range(5))
        c = self._fields if cols is None else cols
        return self._network_batch(a, l1, t, r, w, K.l2_rule(l1, c["amplification"], c["l2"], True), c)[0]

    def _network_batch(self, a, l1, t, r, w, l2, c):
        from ..compliance import batch

        cols = {"a": a, "l1": l1, "t": t, "r": r, "w": w, "l2": l2}
        cols.update({n: c[n] for n in type(self.base).model_fields if n not in cols})
        arrays = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in cols.values()))
        flat = {n: x.reshape(-1) for n, x in zip(cols, arrays)}
        X = np.stack([flat[n] / MM for n in VARIABLES], axis=-1)
        inside = np.all((X > 0) & (X < np.inf), axis=1) & (X[:, 2] < flexure.BETA_MAX * 2.0 * X[:, 3])
        bad = {}
        for i in np.flatnonzero(~inside):  # the validator's own message, row by row (only the bad rows)
            try:
                self._checked(X[i])
            except ParameterError as exc:  # FormulaDomainError, a non-finite length ...
                bad[int(i)] = f"design {i}: {type(exc).__name__}: {exc}"
        res = batch.evaluate(flat)  # the designs as columns: no object per design
        return res if not bad else batch.BatchResult(**{
            **{f: getattr(res, f) for f in ("actuation_stiffness", "transmission", "platform_compliance",
                                            "frequencies", "stroke", "hinge_model", "links", "pzt")},
            "reasons": tuple(bad.get(i, reason) for i, reason in enumerate(res.reasons))}), arrays[0].shape

    def _network_assemble(self, a, l1, t, r, w, l2, c):
        """:func:`cpm3prc._kernels.assemble`'s tuple from the batched network: K39 and K33 are the
        largest actuation stiffness [N/m], f_mech the first natural frequency [Hz], the output
        stroke the workspace edge along y [m]; NaN for a design the network cannot evaluate."""
        res, shape = self._network_batch(a, l1, t, r, w, l2, c)
        Kq = np.max(res.actuation_stiffness, axis=1).reshape(shape)
        fm = res.frequencies[:, 0].reshape(shape)
        d = res.workspace[:, 1].reshape(shape)
        a, l1, t, r, w = np.broadcast_arrays(a, l1, t, r, w)
        stroke, eta = c["stroke"], self.eta
        f = K.objective(c["l"], l1, a, t, r, w, d)
        aa = K.alpha_max(c["E"], c["sigma_y"], t, r, self.n_a)
        lmin = K.l_min(K.eq24_displacement(stroke, c["amplification"], self.eq24_displacement == "output"), aa)
        short = K.shortest_arm(c["l"], l1, a)
        g_st, g_lo, g_hi = K.actuation_g(Kq, fm, c["k_pzt"], eta, self.f_ctrl, self.f_max)
        return (f, g_st, g_lo, g_hi, lmin / short - 1.0, t / (2.0 * r) / K.VALIDITY_LIMIT - 1.0,
                Kq, Kq, fm, aa, lmin, short), d

    @property
    def inequalities(self) -> tuple[str, ...]:
        """Names of this problem's columns of G: :data:`INEQUALITIES`, then, in a model with a
        solid (:data:`SOLID_MODELS`), the solid's fit rules :data:`FIT_INEQUALITIES`."""
        return INEQUALITIES + (FIT_INEQUALITIES if self.model in SOLID_MODELS else ())

    def fit_constraints(self, a, l1, t, r, w, cols: dict | None = None, *, lean: bool = False) -> np.ndarray:
        """The solid's fit rules as G columns (:data:`FIT_INEQUALITIES`, normalised, feasible where
        <= 0) of designs a, l1, t, r, w [m] (arrays broadcast), shape (..., 8):
        :func:`cpm3prc.solid.batch.fit_constraints` of their solids (l2 = l1 / A_p, the default
        :class:`~cpm3prc.solid.Layout`), > 0 exactly where ``solid.build(...).check()`` finds a
        problem of that rule.  A row that is not finite and > 0 gives NaN (never feasible).
        ``cols`` (field -> column, SI) overrides fields of ``base``.  ``lean`` (the PSO's cost): a
        row that the problem's :meth:`fit_plan` proves negative inside the bounds is its bound there,
        not its value (the same feasibility and violation)."""
        from ..solid import batch

        c = self._fields if cols is None else cols
        fields = {n: c[n] for n in ("b", "l", "l3", "amplification", "rho", "stroke")}
        fields.update(a=a, l1=l1, t=t, r=r, w=w, l2=K.l2_rule(l1, c["amplification"], c["l2"], True))
        if cols is None:  # the lean path: designs inside the bounds, the other fields base's floats
            plan = self.fit_plan()
            var = dict(zip(("a", "l1", "t", "r", "w"), np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, l1, t, r, w)))))
            inner = {**fields, **{k: x.reshape(-1) for k, x in var.items()}}
            inner["l2"] = K.l2_rule(inner["l1"], c["amplification"], c["l2"], True)
            if np.all(plan.contains(inner)):
                rows = plan.lean_rows(inner) if lean else plan.rows(inner)
                return rows.reshape(var["a"].shape + (len(FIT_INEQUALITIES),))
        arrays = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in fields.values()))
        shape = arrays[0].shape
        flat = {k: x.reshape(-1) for k, x in zip(fields, arrays)}
        ok = np.logical_and.reduce([np.isfinite(x) & (x > 0) for x in flat.values()])
        out = np.full((ok.size, len(FIT_INEQUALITIES)), np.nan)
        if ok.any():  # inside the bounds, only the pairs of parts the problem's plan keeps are measured
            out[ok] = batch.fit_constraints({k: x[ok] for k, x in flat.items()}, plan=self.fit_plan() if cols is None else None)
        return out.reshape(shape + (len(FIT_INEQUALITIES),))

    def fit_plan(self):
        """The :class:`cpm3prc.solid.batch.FitPlan` of the designs inside the bounds (l2 = l1 / A_p,
        every other field from ``base``), made once: which pairs of the solid's parts can ever
        overlap or touch there (at the paper's bounds: none)."""
        if self._plan is None:
            from ..solid import batch

            b = self.base
            box = [{**{n: getattr(b, n) for n in batch.GEOMETRY_FIELDS}, "amplification": b.amplification, "stroke": b.stroke,
                    **{n: getattr(self, f"{n}_{end}") for n in VARIABLES}} for end in ("min", "max")]
            for edge in box:
                edge["l2"] = float(K.l2_rule(edge["l1"], b.amplification, b.l2, True))
            self._plan = batch.fit_plan(*box)
        return self._plan

    # --- evaluation --------------------------------------------------------------------------
    def _columns(self, X):
        X = self._checked(X)
        a, l1, t, r, w = (X[..., j] * MM for j in range(5))
        return X, a, l1, t, r, w

    def frequency(self, X) -> np.ndarray:
        """Natural frequency f_mech of Eq. 44 for designs X (5,) or (n, 5) [mm] -> [Hz], shape X.shape[:-1]."""
        X, a, l1, t, r, w = self._columns(X)
        if self.model == "paper":  # through the public formula functions (a check of the fused path)
            b = self.base
            l2 = K.l2_rule(l1, b.amplification, np.full_like(l1, b.l2), self.l2_rule == "lever")
            Kq = statics.stiffness_eq39(b.E, w, t, r, b.l, l2, a, b.amplification)
            masses = dynamics.part_masses_from_dimensions(b.rho, a, l1, l2, b.l3, w, b.leg_depth, b.platform_ratio)
            return dynamics.frequency(Kq, dynamics.effective_mass(masses, b.amplification))
        return self.assemble(a, l1, t, r, w)[8]

    def objective_terms(self, X) -> dict[str, np.ndarray]:
        """The five terms of Eq. 45 for designs X (5,) or (n, 5) [mm]: e1^2..e3^2 [um^2], eps1^2 [mm^4], eps2^2 [-]."""
        X, a, l1, t, r, w = self._columns(X)
        b = self.base
        terms = K.objective_terms(np.full_like(a, b.l), l1, a, t, r, w, b.amplification * b.stroke)
        return dict(zip(("e1^2", "e2^2", "e3^2", "eps1^2", "eps2^2"), terms))

    def evaluate(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Objective and inequality constraints for designs X, shape (5,) or (..., 5) [mm].

        Returns
        -------
        f : Eq. 45 cost, shape X.shape[:-1].
        g : inequality constraints G, shape X.shape[:-1] + (5,), columns :data:`INEQUALITIES`;
            feasible where every g <= 0 (and H = 0, and within the bounds).

        Notes
        -----
        One broadcasting numpy pass, no Python loop over designs.  X is checked
        once (finite, > 0; a row with beta = t/(2r) >= 2.3, past Eqs. 22-23, costs inf with
        its elastic g inf, infeasible, and spoils no other row) and :func:`cpm3prc._kernels.assemble`
        runs over blocks of :data:`EVAL_BLOCK` rows, so that the temporaries stay in cache.
        """
        X = self._rows(X)
        return self._evaluate_checked(X)

    def _evaluate_checked(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` of designs X [mm] that :meth:`_checked` has passed."""
        lead = X.shape[:-1]
        X = X.reshape(-1, len(VARIABLES))
        n = X.shape[0]
        f = np.empty(n)
        g = np.empty((n, len(self.inequalities)))
        with np.errstate(all="ignore"):  # overflow of extreme rows: their cost is +inf below
            for start in range(0, n, EVAL_BLOCK):
                Xb = X[start : start + EVAL_BLOCK] * MM
                out = self.assemble(Xb[:, 0], Xb[:, 1], Xb[:, 2], Xb[:, 3], Xb[:, 4])
                f[start : start + EVAL_BLOCK] = out[0]
                gb = g[start : start + EVAL_BLOCK]
                for j in range(len(INEQUALITIES)):
                    gb[:, j] = out[j + 1]
                if self.model in SOLID_MODELS:  # the solid's fit rules (a design without a solid: > 0)
                    gb[:, len(INEQUALITIES):] = self.fit_constraints(Xb[:, 0], Xb[:, 1], Xb[:, 2], Xb[:, 3], Xb[:, 4])
            # Outside the model's validity no cost ranks: Eqs. 18-19 are undefined from
            # t/(2r) = EPS_BETA_MAX on (t >= 2r: no notch), and an overflow is no cost at all.
            # Such rows cost +inf and break G (NaN -> +inf); verdict.feasibility_reasons says why.
            f[~((X[:, 2] / (2.0 * X[:, 3]) < flexure.EPS_BETA_MAX) & np.isfinite(f))] = np.inf
            g[np.isnan(g)] = np.inf
            # past beta = t/(2r) = BETA_MAX Smith's stress factor (Eqs. 22-23) is undefined: the
            # elastic constraint cannot hold (an infeasible row, never an error killing the batch)
            g[~(X[:, 2] < flexure.BETA_MAX * 2.0 * X[:, 3]), INEQUALITIES.index("elastic")] = np.inf
        return f.reshape(lead), g.reshape(lead + (len(self.inequalities),))

    def equality(self, X) -> np.ndarray:
        """H = l1 - a [mm] of designs X (5,) or (..., 5) [mm], shape X.shape[:-1] + (1,)."""
        X = np.asarray(X, dtype=float)
        return (X[..., 1] - X[..., 0])[..., None]

    def evaluate_all(self, X) -> dict[str, np.ndarray]:
        """pymoo's contract: ``{"F": f, "G": g, "H": h}`` for designs X (5,) or (..., 5) [mm]
        (F shape X.shape[:-1], G (..., 5) columns :data:`INEQUALITIES`, H (..., 1) = l1 - a [mm])."""
        f, g = self.evaluate(X)
        return {"F": f, "G": g, "H": self.equality(X)}

    def bound_violation(self, X) -> np.ndarray:
        """Largest normalised distance outside the bounds max((xl - x, x - xu) / (xu - xl)) [-], shape X.shape[:-1]."""
        X = np.asarray(X, dtype=float)
        lo, hi = self.bounds_mm
        return np.max(np.maximum(lo - X, X - hi) / (hi - lo), axis=-1)

    def ranking_columns(self, X) -> tuple[np.ndarray, np.ndarray]:
        """(f, C) for ranking any designs X [mm]: C = [G, |l1 - a| / a, bound violation], shape (..., 7).

        Every constraint of the problem as a column feasible where <= 0, for rankings of
        designs that were not repaired (Deb's rules in :func:`cpm3prc.design.optimize.fitness`).
        """
        X = self._rows(X)
        f, g = self._evaluate_checked(X)
        eq = np.abs(X[..., 1] - X[..., 0]) / X[..., 0]
        return f, np.concatenate([g, eq[..., None], self.bound_violation(X)[..., None]], axis=-1)

    def violation(self, g) -> np.ndarray:
        """Total violation sum(max(g, 0)) of constraint values g, shape (..., m); NaN counts as +inf."""
        g = np.asarray(g, dtype=float)
        return K.violation(g.reshape(-1, g.shape[-1])).reshape(g.shape[:-1])

    def is_feasible(self, X, tol: float = 0.0) -> np.ndarray:
        """True where a design X [mm] satisfies G <= tol, H = 0 (|l1 - a| <= tol a) and the bounds
        (to tol of each range); NaN is never feasible.  Shape X.shape[:-1]."""
        _, C = self.ranking_columns(X)
        return np.all(C <= tol, axis=-1)

    def unit_fitness(self, offset: float):
        """The PSO's cost of particles U (n, 5) in the unit cube: Deb-rule fitness
        (:func:`cpm3prc._kernels.deb_fitness`, infeasible designs from ``offset`` [-] up) of the
        repaired designs (:func:`cpm3prc._kernels.repair`); for the paper's model one fused kernel,
        :func:`cpm3prc._kernels.paper_fitness`.  The lean path for small swarms: no per-call checks
        (the unit cube maps into the bounds; a particle past beta's domain is infeasible)."""
        lo, span, l1_lo, l1_hi = self.unit_cube()
        if self.model == "paper":  # one fused kernel: repair, paper_outputs, deb_fitness
            c = self._c

            def cost(U):
                return K.paper_fitness(U, lo, span, l1_lo, l1_hi, MM, c, offset)

            return cost

        def cost_model(U):
            X = K.repair(lo + U * span, l1_lo, l1_hi) * MM
            out = self.assemble(X[:, 0], X[:, 1], X[:, 2], X[:, 3], X[:, 4])
            G = np.stack(out[1:6], axis=1)
            if self.model in SOLID_MODELS:
                G = np.concatenate([G, self.fit_constraints(X[:, 0], X[:, 1], X[:, 2], X[:, 3], X[:, 4], lean=True)], axis=1)
            return K.deb_fitness(out[0], G, offset)

        return cost_model

    def unit_cube(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """What maps the PSO's unit cube onto the designs: (lower bounds, ranges) of ``[a, l1, t, r, w]`` [mm], shape (5,)
        each, a design being ``lo + U span``, and l1's bounds [mm] for the repair l1 := a."""
        lo, hi = self.bounds_mm  # bounds past beta's domain are fine: those designs cost inf (infeasible)
        return (lo, hi - lo, *self.l1_bounds_mm)

    def check_bounds(self) -> None:
        """Raise (FormulaDomainError) unless every design inside the bounds is in the formulas'
        domain (beta = t/(2r) < 2.3 at the thickest t and the smallest r)."""
        if not self.t_max < flexure.BETA_MAX * 2.0 * self.r_min:
            lo, hi = self.bounds_mm
            self._checked(np.array([[lo[0], lo[1], hi[2], lo[3], lo[4]]]))

    def _rows(self, X) -> np.ndarray:
        """:meth:`_checked` X, but under ``model="network"`` only shaped (..., 5): there each bad row
        comes back NaN with its reason (:meth:`network`), never spoiling the others."""
        if self.model != "network":  # beta past Smith's domain: an infeasible row (_evaluate_checked)
            return self._checked(X, domain=False)
        X = np.asarray(X, dtype=float)
        if X.ndim == 0 or X.shape[-1] != len(VARIABLES):
            raise ParameterError(f"X (designs) has shape {X.shape}; expected (5,) or (..., 5) [mm]")
        return X

    def _checked(self, X, domain: bool = True) -> np.ndarray:
        """X as a float array (5,) or (..., 5), finite, > 0, with beta = t/(2r) < 2.3 (else raise;
        ``domain=False``: any beta, for the callers that make such rows infeasible)."""
        return v.designs("X (designs)", X, "mm", VARIABLES, flexure.BETA_MAX if domain else np.inf)

    # --- named outputs (sweep, tolerance) ------------------------------------------------------
    def outputs(self, c: dict, names) -> dict[str, np.ndarray]:
        """The outputs ``names`` (:data:`cpm3prc._kernels.OUTPUT_UNITS`, ``g_<constraint>``, ``g``)
        of designs whose every :class:`CPMParameters` field is a column (or scalar) of ``c`` [SI].

        The caller has validated ``c``; each result has the broadcast shape of the inputs.
        """
        a, l1, t, r, w = c["a"], c["l1"], c["t"], c["r"], c["w"]
        out = self.assemble(a, l1, t, r, w, cols=c)
        f, g = out[0], out[1:6]
        K39, K33, fm, aa, lmin, short = out[6:12]
        K_act = K39  # the actuation stiffness by this problem's model: Eq. 39, or the network's K_q
        # (under model="network" the K_eq39 / K_eq33 slots still hold the network's K_q, as the tolerance
        # study's default outputs read them; K_act is the name that says what it is)
        named = {"objective": f, "K_act": K_act, "K_eq39": K39, "K_eq33": K33, "f_mech": fm, "alpha_allow": aa,
                 "L_min": lmin}
        named.update({f"g_{n}": gi for n, gi in zip(INEQUALITIES, g)})
        if self.model in SOLID_MODELS and any(n == "g" or n[2:] in FIT_INEQUALITIES for n in names):
            fit = self.fit_constraints(a, l1, t, r, w, c)
            named.update({f"g_{n}": fit[..., j] for j, n in enumerate(FIT_INEQUALITIES)})
            g = (*g, *(fit[..., j] for j in range(len(FIT_INEQUALITIES))))
        result = {}
        for name in names:
            if name in named:
                result[name] = named[name]
            elif name == "g":
                result[name] = np.stack(np.broadcast_arrays(*g), axis=-1)
            elif name == "mass":
                result[name] = self.model_terms(a, l1, t, r, w, c)[2]
            elif name in ("e1", "e2", "e3"):  # exact Eqs. 12-14 at the full output stroke
                L = {"e1": c["l"], "e2": l1, "e3": a}[name]
                result[name] = L * K.one_minus_cos_asin(c["amplification"] * c["stroke"] / L)
            elif name in ("eps1", "eps2"):
                e1 = K.eps1(t, r)
                result[name] = e1 if name == "eps1" else K.eps2(e1, w)
            elif name in ("alpha_need", "stress_ratio", "stress_margin", "sigma_need"):
                d24 = K.eq24_displacement(c["stroke"], c["amplification"], self.eq24_displacement == "output")
                need = d24 / short
                result[name] = {
                    "alpha_need": need,
                    "stress_ratio": short / lmin,
                    "stress_margin": short / lmin - 1.0,
                    "sigma_need": K.stress_per_rad(c["E"], t, r) * need,
                }[name]
            else:
                raise KeyError(name)
        return result


def as_problem(problem) -> Problem:
    """``problem``, or the paper's :class:`Problem` for None; ParameterError for anything else
    (the one check of a ``problem`` argument)."""
    if problem is None:
        return Problem()
    if not isinstance(problem, Problem):
        raise ParameterError(f"problem must be a cpm3prc.design.problem.Problem, not {type(problem).__name__} "
                             f"{problem!r}; e.g. Problem(model='paper')")
    return problem

