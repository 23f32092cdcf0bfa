r"""Robust design under machining tolerances: a joint chance constraint on every constraint of G.

:func:`robust` finds the design of least cost (Eq. 45, at the nominal dimensions) whose
constraints all hold together with probability >= ``reliability`` R when the toleranced
design variables deviate from their nominal values:

.. math:: \min_x f(x)\quad\text{s.t.}\quad P\big(g_i(x + d) \le 0\ \forall i\big) \ge R,
          \quad l_1 = a,\quad x_l \le x \le x_u

Method
------
* **Sequential optimisation and reliability assessment** (SORA; Du & Chen 2004, J. Mech. Des.
  126:225-233).  Cycles of a deterministic step and a reliability step.  The deterministic
  step is SLSQP (SciPy) on the shifted constraints g_i(x - s_i) <= 0 of the allotted constraints,
  with every constraint also held at the nominal design (g(x) <= 0).  It works in the variables
  [a, t, r, w] with l1 = a built in, in the unit cube of the bounds.  The first cycle starts from
  the deterministic optimum (``x0``).  The reliability step finds each allotted constraint's
  inverse most probable point (MPP) at its target index beta_i.  The shift is s_i = x - x_MPP,i.
  The cycles stop once every performance measure is <= :data:`PM_TOL` and either no shift of a
  constraint near active at its MPP has moved by more than :data:`SHIFT_TOL` of its variable's
  spread (the shift of a constraint with slack there does not bind the deterministic step), or
  the cost has changed by at most :data:`COST_RTOL` between two deterministic steps.
* **Inverse MPP by the performance-measure approach** (PMA; Tu, Choi & Park 1999, J. Mech.
  Des. 121:557-564): maximise g_i(u) on the sphere ||u|| = beta_i of the standard normal space.
  The search is the advanced mean value iteration u <- beta n(u), n = grad g / ||grad g||
  (FORM: g linearised at each iterate).  Where g decreases between two iterates, it switches to
  the conjugate mean value step n = unit(n_k + n_{k-1} + n_{k-2}) of the hybrid mean value
  method (Youn, Choi & Park 2003, J. Mech. Des. 125:221-232).  The best point on the sphere is
  kept.  Gradients are central differences in u, all of them in one batched
  :meth:`Problem.evaluate` call per iteration.
* **Standard normal space.**  The toleranced variables are independent, so the Rosenblatt
  transform is the marginal probability transform u_j = Phi^-1(F_j(d_j)).  A
  :class:`~cpm3prc.design.tolerance.Uniform` (h) gives d = h (2 Phi(u) - 1); a
  :class:`~cpm3prc.design.tolerance.Normal` (sigma) gives d = sigma u.
  A uniform deviation is bounded (|d| < h at any beta).

Joint chance constraint: the allotment
--------------------------------------
P(any g_i > 0) <= sum_i P(g_i > 0) (Bonferroni's bound, conservative: it is exact only for
disjoint failure events).  The constraints are sorted into three sets at each cycle:

* **deterministic**: the constraints that do not depend on the toleranced variables (no change
  of g over +-1 spread of each one, or +-3 sigma for a normal, at any design the cycles visit).
  They have no spread and are held at the nominal design only;
* **negligible**: the n_c - m others of the n_c that depend on them, whose FORM probability of
  violation is below ``NEGLIGIBLE_SHARE (1 - R) / n_c`` (their performance measure at that
  beta is <= 0 at the current design).  Together they may use at most
  :data:`NEGLIGIBLE_SHARE` = 0.1 % of the budget;
* **allotted**: the m that FORM says can be violated with more than that.  Each gets the risk
  (1 - R)(1 - NEGLIGIBLE_SHARE (n_c - m) / n_c) / m, so that beta_i = Phi^-1(1 - risk_i).  At
  the deterministic optimum these are its active constraints that depend on the tolerances.
  A constraint once allotted stays allotted.  The set only grows from cycle to cycle, so the
  cycles cannot oscillate between allotments.

**The equality l1 = a** is a nominal equality.  The design has l1 = a.  When both are
toleranced, each deviates independently in the samples and in the MPP search, and the
constraints are judged at those deviated dimensions.  The bounds, too, apply to the nominal
design: a part machined 0.01 mm under w_min is not a violation (the Monte Carlo of
:func:`cpm3prc.design.tolerance.study` does not count the bounds either).

The check
---------
The final design is checked with the library's own Monte Carlo
(:func:`cpm3prc.design.tolerance.study`, ``samples`` >= 1e5 by default, ``seed``).  A sample
outside the model's domain counts as a violation there.  If P(any violation) > 1 - R (FORM's
linearisation, or a negligible constraint that was not), the risk budget is multiplied by
0.9 (1 - R) / P(any) and the cycles go on from the design reached, at most
:data:`MAX_TIGHTEN` times.  No design in the bounds that meets the target raises
:class:`~cpm3prc.errors.ReliabilityInfeasible`, naming the constraint, the best beta reached
and the target.

Only the public API of :class:`~cpm3prc.design.problem.Problem` (``evaluate``, the bounds,
``design``, ``inequalities``) is used, so any problem works, whatever its model or correction.
The toleranced fields must be design variables (a, l1, t, r, w); a tolerance of another field
(e.g. E) is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy.special import ndtr, ndtri

from .._optional import require
from ..errors import ParameterError, ReliabilityInfeasible
from ..params import CPMParameters
from ..units import MM
from . import adapters
from . import tolerance as T
from .optimize import ACTIVE_TOL, FEASIBILITY_TOL, _result, solve_slsqp
from .problem import VARIABLES, Problem, as_problem
from .results import OptimizationResult

__all__ = ["robust", "RobustResult", "check_tolerances", "MonteCarloCheck", "NEGLIGIBLE_SHARE", "MAX_CYCLES", "MAX_TIGHTEN",
           "SHIFT_TOL", "COST_RTOL", "PM_TOL"]

#: The share of the risk budget 1 - R left to the negligible constraints, together: a constraint is
#: negligible when its FORM probability of violation is below NEGLIGIBLE_SHARE (1 - R) / n (n: the
#: constraints that depend on the tolerances), i.e. its performance measure at that beta is <= 0.
NEGLIGIBLE_SHARE = 1e-3
#: Largest number of SORA cycles per run of the cycles (each: a reliability and a deterministic step).
MAX_CYCLES = 20
#: Largest number of times the risk budget is tightened after a failed Monte Carlo check.
MAX_TIGHTEN = 3
#: The cycles have converged when no shift of a constraint near active at its MPP (g >= -ACTIVE_TOL of
#: :mod:`~cpm3prc.design.optimize`) moved by more than this fraction of its variable's spread.
SHIFT_TOL = 1e-3
#: ... or the cost has changed by at most this (relative) between two deterministic steps (Du & Chen's
#: objective criterion: a model with round-off in its outputs, e.g. the network, makes the MPPs jitter) ...
COST_RTOL = 1e-5
#: ... and every allotted constraint's performance measure (normalised g at its MPP) is <= this.
PM_TOL = 1e-6
#: Largest iterations of one inverse-MPP search.
MPP_ITERS = 50
#: Step of the central differences in the standard normal space [-].
U_STEP = 1e-4
#: Step of the central differences of the deterministic step, in the unit cube of the bounds [-].
X_STEP = 1e-6
#: A shifted constraint up to this (normalised) counts as held in the deterministic step (the
#: optimiser's own feasibility tolerance, so that the robust design is feasible by its problem).
HELD_TOL = FEASIBILITY_TOL
#: The deterministic step asks SLSQP for g <= -MARGIN [-]: a constraint that jumps where it stops
#: holding (a fit rule is -1 until a part leaves its face) is then met past its edge, not on it.
MARGIN = 1e-6
#: Values passed to SLSQP are clipped to +- this (a design outside a model's domain gives inf).
_CLIP = 1e6


@dataclass(frozen=True)
class MonteCarloCheck:
    """The Monte Carlo check of a design (:func:`cpm3prc.design.tolerance.study`)."""

    samples: int
    seed: int | None
    n_invalid: int  #: samples outside the model's domain (counted as violations in :attr:`p_any`)
    p_any: float  #: P(any constraint violated), invalid samples counted as violations
    p_any_upper95: float  #: one-sided 95 % upper confidence bound of p_any (Clopper-Pearson)
    p_violation: dict  #: constraint -> P(g > 0) over the valid samples

    def as_dict(self) -> dict:
        return {"samples": self.samples, "seed": self.seed, "n_invalid": self.n_invalid, "p_any": self.p_any,
                "p_any_upper95": self.p_any_upper95, "p_violation": dict(self.p_violation)}


@dataclass(frozen=True)
class RobustResult:
    """Outcome of :func:`robust` (frozen).  Lengths in mm; g normalised (feasible <= 0)."""

    result: OptimizationResult  #: the robust design (method "robust"): design files and commands take it
    deterministic: OptimizationResult  #: the deterministic optimum it started from
    reliability: float  #: the target R of P(all constraints hold)
    tolerances: dict = field(repr=False)  #: field -> Uniform / Normal [SI]
    kind: dict = field(repr=False)  #: constraint -> "deterministic" | "negligible" | "allotted"
    risk: dict = field(repr=False)  #: allotted constraint -> its share of 1 - R (Bonferroni)
    beta: dict = field(repr=False)  #: allotted constraint -> target reliability index
    shifts: dict = field(repr=False)  #: allotted constraint -> SORA shift s = x - x_MPP [mm], (a, l1, t, r, w)
    performance: dict = field(repr=False)  #: allotted constraint -> g at its inverse MPP (<= 0 when met)
    cycles: int  #: SORA cycles done, over every run of the cycles
    tightenings: int  #: times the risk budget was tightened after a Monte Carlo check
    converged: bool  #: the last cycles converged (shifts and performance measures)
    check: MonteCarloCheck  #: the Monte Carlo check of the robust design
    history: tuple = field(repr=False, default=())  #: cost after each deterministic step

    @property
    def x(self) -> tuple[float, ...]:
        """The robust design [a, l1, t, r, w] in mm."""
        return self.result.x

    @property
    def design(self) -> CPMParameters:
        """The robust design as a full :class:`CPMParameters` (SI)."""
        return self.result.design

    @property
    def met(self) -> bool:
        """True when the Monte Carlo P(any violation) is <= 1 - R."""
        return self.check.p_any <= 1.0 - self.reliability

    @property
    def cost_increase(self) -> float:
        """The cost of robustness: cost (Eq. 45) of the robust design minus the deterministic one's."""
        return self.result.cost - self.deterministic.cost

    @property
    def cost_increase_relative(self) -> float:
        """:attr:`cost_increase` over the deterministic cost [-]."""
        return self.cost_increase / self.deterministic.cost

    def as_dict(self) -> dict:
        """JSON-ready (lengths in mm, tolerances {field: [kind, value in SI]}); :meth:`from_dict` reads it."""
        return {
            "reliability": self.reliability,
            "tolerances": {k: [type(d).__name__, getattr(d, "sigma", getattr(d, "half_width", None))]
                           for k, d in self.tolerances.items()},
            "result": self.result.as_dict(),
            "deterministic": self.deterministic.as_dict(),
            "kind": dict(self.kind), "risk": dict(self.risk), "beta": dict(self.beta),
            "shifts": {k: list(s) for k, s in self.shifts.items()}, "performance": dict(self.performance),
            "cycles": self.cycles, "tightenings": self.tightenings, "converged": self.converged,
            "check": self.check.as_dict(), "history": list(self.history),
            "cost_increase": self.cost_increase, "cost_increase_relative": self.cost_increase_relative,
        }

    to_dict = as_dict

    @classmethod
    def from_dict(cls, data: dict) -> "RobustResult":
        """The result of :meth:`as_dict` (e.g. after a JSON round trip)."""
        kinds = {"Uniform": T.Uniform, "Normal": T.Normal}
        result = OptimizationResult.from_dict(data["result"])
        det = OptimizationResult.from_dict(data["deterministic"], problem=result.problem)
        c = data["check"]
        return cls(
            result=result, deterministic=det, reliability=float(data["reliability"]),
            tolerances={k: kinds[kind](value) for k, (kind, value) in data["tolerances"].items()},
            kind=dict(data["kind"]), risk=dict(data["risk"]), beta=dict(data["beta"]),
            shifts={k: tuple(s) for k, s in data["shifts"].items()}, performance=dict(data["performance"]),
            cycles=int(data["cycles"]), tightenings=int(data["tightenings"]), converged=bool(data["converged"]),
            check=MonteCarloCheck(samples=int(c["samples"]), seed=c["seed"], n_invalid=int(c["n_invalid"]),
                                  p_any=float(c["p_any"]), p_any_upper95=float(c["p_any_upper95"]),
                                  p_violation=dict(c["p_violation"])),
            history=tuple(data.get("history", ())),
        )

    def to_pandas(self):
        """One row per constraint (needs pandas): kind, allotted risk, target beta, g at the deterministic
        and at the robust design, g at the inverse MPP, the shift of each variable [mm], P(g > 0) by the
        Monte Carlo check."""
        pd = require("pandas", "pandas", "RobustResult.to_pandas()")
        rows = []
        for k, name in enumerate(self.result.problem.inequalities):
            s = self.shifts.get(name, (float("nan"),) * len(VARIABLES))
            rows.append({"constraint": name, "kind": self.kind.get(name, "deterministic"),
                         "risk": self.risk.get(name, float("nan")), "beta": self.beta.get(name, float("nan")),
                         "g_deterministic": self.deterministic.g[k], "g_robust": self.result.g[k],
                         "g_mpp": self.performance.get(name, float("nan")),
                         **{f"s_{v} [mm]": si for v, si in zip(VARIABLES, s)},
                         "p_mc": self.check.p_violation.get(name, float("nan"))})
        return pd.DataFrame(rows).set_index("constraint")

    def _summary(self) -> str:
        target = 1.0 - self.reliability
        return (f"P(any violation) = {self.check.p_any:.4g} (<= {target:.4g}: {'met' if self.met else 'NOT met'}; "
                f"{self.check.samples} samples); cost {self.deterministic.cost:.6g} -> {self.result.cost:.6g} "
                f"({100 * self.cost_increase_relative:+.3g} %)")

    def __repr__(self) -> str:
        x = ", ".join(f"{n}={v:.6g}" for n, v in zip(VARIABLES, self.x))
        return f"<RobustResult R={self.reliability:g} [{x}] mm; {self._summary()}>"

    def _repr_html_(self) -> str:
        import html

        head = "".join(f"<th>{h}</th>" for h in ("", *(f"{n} [mm]" for n in VARIABLES), "cost"))
        rows = "".join(f"<tr><td>{label}</td>" + "".join(f"<td>{x:.5g}</td>" for x in r.x)
                       + f"<td>{r.cost:.6g}</td></tr>" for label, r in (("deterministic", self.deterministic),
                                                                          ("robust", self.result)))
        cons = "".join(
            f"<tr><td><code>{html.escape(n)}</code></td><td>{html.escape(self.kind.get(n, ''))}</td>"
            f"<td>{self.beta.get(n, float('nan')):.3g}</td><td>{self.check.p_violation.get(n, float('nan')):.4g}</td></tr>"
            for n in self.result.problem.inequalities if self.kind.get(n) != "deterministic")
        return (f"<p><b>RobustResult</b> R = {self.reliability:g}: {html.escape(self._summary())}</p>"
                f"<table><tr>{head}</tr>{rows}</table><table><tr><th>constraint</th><th>kind</th><th>beta</th>"
                f"<th>P(g &gt; 0), MC</th></tr>{cons}</table>")


# --- the standard normal space --------------------------------------------------------------


class _Space:
    """The toleranced design variables and the probability transform u -> d [mm] (independent
    marginals: the Rosenblatt transform is u_j = Phi^-1(F_j(d_j)))."""

    def __init__(self, tolerances: dict):
        self.names = tuple(tolerances)
        self.index = np.array([VARIABLES.index(n) for n in self.names])
        self.uniform = np.array([isinstance(tolerances[n], T.Uniform) for n in self.names])
        self.scale = np.array([(d.half_width if isinstance(d, T.Uniform) else d.sigma) / MM
                               for d in (tolerances[n] for n in self.names)])  # [mm]
        # the reach of each variable in the screen of dependence: the band, or +-3 sigma [mm]
        self.reach = np.where(self.uniform, self.scale, 3.0 * self.scale)

    @property
    def k(self) -> int:
        return len(self.names)

    def deviation(self, U: np.ndarray) -> np.ndarray:
        """Standard normal points U (..., k) -> deviations of [a, l1, t, r, w] (..., 5) [mm]."""
        U = np.asarray(U, dtype=float)
        D = np.zeros(U.shape[:-1] + (len(VARIABLES),))
        D[..., self.index] = np.where(self.uniform, self.scale * (2.0 * ndtr(U) - 1.0), self.scale * U)
        return D


def _evaluate(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f, G of designs X (..., 5) [mm] by ``problem.evaluate`` in one call; a row outside every
    model's domain (a dimension <= 0 or not finite) and a NaN count as +inf."""
    X = np.asarray(X, dtype=float)
    flat = X.reshape(-1, len(VARIABLES))
    ok = np.all(np.isfinite(flat) & (flat > 0), axis=1)
    f = np.full(flat.shape[0], np.inf)
    G = np.full((flat.shape[0], len(problem.inequalities)), np.inf)
    if ok.any():
        f[ok], G[ok] = problem.evaluate(flat[ok])
    f[np.isnan(f)], G[np.isnan(G)] = np.inf, np.inf
    return f.reshape(X.shape[:-1]), G.reshape(X.shape[:-1] + (G.shape[-1],))


def _unit(v: np.ndarray) -> np.ndarray:
    """Rows of v scaled to unit length (non-finite entries by their sign; a zero row stays zero)."""
    v = np.nan_to_num(v, nan=0.0, posinf=1.0, neginf=-1.0)
    scale = np.max(np.abs(v), axis=-1, keepdims=True)
    v = np.divide(v, scale, out=np.zeros_like(v), where=scale > 0)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def _directions(k: int) -> np.ndarray:
    """The 2k axis and 2^k diagonal unit directions of R^k, (2k + 2^k, k)."""
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * k, indexing="ij")).reshape(k, -1).T / np.sqrt(k)
    return np.vstack([np.eye(k), -np.eye(k), corners])


_DIRECTIONS = {k: _directions(k) for k in range(1, len(VARIABLES) + 1)}


def _inverse_mpp(problem: Problem, space: _Space, x: np.ndarray, cols, betas) -> tuple[np.ndarray, np.ndarray]:
    """Inverse MPPs of the constraints ``cols`` (columns of G) at the design x (5,) [mm], each on its
    sphere ||u|| = beta: (u* (m, k), g(u*) (m,)).  AMV, with the CMV step where g decreases (HMV)."""
    cols, betas = np.asarray(cols, dtype=int), np.asarray(betas, dtype=float)
    m, k = len(cols), space.k
    steps = np.vstack([np.zeros(k), U_STEP * np.eye(k), -U_STEP * np.eye(k)])  # (1 + 2k, k)
    rows = np.arange(m)

    def probe(U):  # g and its gradient in u at the points U (m, k), one evaluate call
        P = U[:, None, :] + steps[None]
        G = _evaluate(problem, x + space.deviation(P))[1][rows, :, cols]  # (m, 1 + 2k)
        return G[:, 0], (G[:, 1:k + 1] - G[:, k + 1:]) / (2.0 * U_STEP)

    g0, grad = probe(np.zeros((m, k)))
    best_u, best_g = np.zeros((m, k)), g0.copy()
    # the start on the sphere: the mean value step beta n(0), or the best of the 2k axis and 2^k
    # diagonal directions where that is higher (a constraint that is flat where it holds, e.g. a fit
    # rule that is -1 until a part leaves its face, gives FORM no direction)
    dirs = np.concatenate([_unit(grad)[:, None, :], np.broadcast_to(_DIRECTIONS[k], (m,) + _DIRECTIONS[k].shape)], axis=1)
    trial = _evaluate(problem, x + space.deviation(betas[:, None, None] * dirs))[1][rows, :, cols]
    start = np.argmax(np.where(np.isfinite(trial), trial, np.inf), axis=1)
    n_hist = [dirs[rows, start]]
    U = betas[:, None] * n_hist[-1]
    prev_g = np.full(m, -np.inf)
    done = betas == 0
    for _ in range(MPP_ITERS):
        g, grad = probe(U)
        better = (g > best_g) | ((best_u == 0).all(axis=1) & ~done)  # the first point on the sphere
        best_u[better & ~done], best_g[better & ~done] = U[better & ~done], g[better & ~done]
        n = _unit(grad)
        cmv = (g < prev_g) & (len(n_hist) >= 2)  # g decreased: the conjugate mean value step
        if cmv.any():
            n = np.where(cmv[:, None], _unit(n + n_hist[-1] + n_hist[-2]), n)
        n = np.where((np.linalg.norm(n, axis=1) > 0)[:, None], n, n_hist[-1])  # a flat g: keep the direction
        n_hist.append(n)
        U_new = betas[:, None] * n
        moved = np.linalg.norm(U_new - U, axis=1) > 1e-6 * np.maximum(betas, 1.0)
        done |= ~moved | ~np.isfinite(g)
        prev_g = g
        if done.all():
            break
        U = np.where(done[:, None], U, U_new)
    return best_u, best_g


def _reliability_index(problem, space, x, col, beta_hi) -> float:
    """The FORM reliability index of constraint ``col`` at x (the beta where its performance measure
    crosses 0), by bisection on [0, beta_hi]; 0 if violated at the nominal design, beta_hi if held there."""
    lo, hi = 0.0, float(beta_hi)
    if _inverse_mpp(problem, space, x, [col], [0.0])[1][0] > 0:
        return 0.0
    if _inverse_mpp(problem, space, x, [col], [hi])[1][0] <= 0:
        return hi
    for _ in range(20):  # to 1e-6 of beta_hi
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _inverse_mpp(problem, space, x, [col], [mid])[1][0] <= 0 else (lo, mid)
    return lo


# --- the deterministic step -----------------------------------------------------------------


class _Shifted:
    """SLSQP's view of the shifted problem in u = [a, t, r, w] in the unit cube (l1 = a): the cost
    f(x), the constraints -g(x) (all) and -g_i(x + d_i) (allotted), all with their central-difference
    Jacobians from one batched evaluate call per point."""

    def __init__(self, problem: Problem, shifts: dict[int, np.ndarray]):
        self.problem = problem
        self.lo, hi = adapters.reduced_bounds(problem)
        self.span = hi - self.lo
        self.cols = np.array(list(shifts), dtype=int)
        self.D = np.vstack([np.zeros(len(VARIABLES)), *(shifts[c] for c in self.cols)])  # (1 + p, 5) [mm]
        self._key: bytes | None = None

    def x(self, z) -> np.ndarray:
        return adapters.expand(self.lo + np.asarray(z, dtype=float) * self.span)

    def _values(self, Z):  # Z (..., 4) -> f (...), c (..., n_g + p)
        X = self.x(Z)[..., None, :] + self.D  # (..., 1 + p, 5)
        f, G = _evaluate(self.problem, X)
        c = np.concatenate([-G[..., 0, :], -G[..., 1 + np.arange(len(self.cols)), self.cols]], axis=-1)
        return np.clip(f[..., 0], -_CLIP, _CLIP), np.clip(c, -_CLIP, _CLIP)

    def _at(self, z):
        z = np.asarray(z, dtype=float)
        if self._key != z.tobytes():
            n = z.size
            Z = np.vstack([z, z + X_STEP * np.eye(n), z - X_STEP * np.eye(n)])
            f, c = self._values(Z)
            self._cache = (f[0], c[0], (f[1:n + 1] - f[n + 1:]) / (2 * X_STEP),
                           ((c[1:n + 1] - c[n + 1:]) / (2 * X_STEP)).T)
            self._key = z.tobytes()
        return self._cache

    def fun(self, z):
        return self._at(z)[0]

    def jac(self, z):
        return self._at(z)[2]

    def cons(self, z):
        return self._at(z)[1]

    def cons_jac(self, z):
        return self._at(z)[3]

    def solve(self, x_start: np.ndarray) -> tuple[np.ndarray, float, int]:
        """SLSQP from x_start (5,) [mm] -> (design (5,) [mm], largest violation, the G column of it)."""
        from scipy.optimize import minimize

        z0 = np.clip((np.asarray(x_start, dtype=float)[[0, 2, 3, 4]] - self.lo) / self.span, 0.0, 1.0)
        sol = minimize(self.fun, z0, jac=self.jac, method="SLSQP", bounds=[(0.0, 1.0)] * z0.size,
                       constraints=[{"type": "ineq", "fun": lambda z: self.cons(z) - MARGIN, "jac": self.cons_jac}],
                       options={"maxiter": 300, "ftol": 1e-12})
        z = np.clip(sol.x, 0.0, 1.0)
        c = self._values(z)[1]
        worst = int(np.argmin(c))
        n_g = len(self.problem.inequalities)
        col = worst if worst < n_g else int(self.cols[worst - n_g])
        return self.x(z), float(max(-c[worst], 0.0)), col


# --- the method -----------------------------------------------------------------------------


def check_tolerances(tolerances) -> dict:
    """``tolerances`` as a dict, checked for :func:`robust`: a non-empty mapping of design variables
    (a, l1, t, r, w) to :class:`~cpm3prc.design.tolerance.Uniform` / :class:`~cpm3prc.design.tolerance.Normal`
    [m] with a spread > 0 (ParameterError otherwise, naming what is wrong)."""
    if not isinstance(tolerances, Mapping) or not tolerances:
        raise ParameterError(f"tolerances = {tolerances!r} is invalid: give a non-empty mapping design variable -> "
                             "tolerance.Uniform / tolerance.Normal [m], e.g. {'t': tolerance.plus_minus(0.01e-3)}")
    for name, d in tolerances.items():
        if name not in VARIABLES:
            raise ParameterError(f"toleranced field {name!r} is not a design variable: robust() takes tolerances of "
                                 f"{', '.join(VARIABLES)} [m] (a tolerance of another field: tolerance.study)")
        if not isinstance(d, (T.Uniform, T.Normal)):
            raise ParameterError(f"tolerance of {name!r} must be a tolerance.Uniform or tolerance.Normal, not {d!r}")
        if (d.half_width if isinstance(d, T.Uniform) else d.sigma) <= 0:
            raise ParameterError(f"tolerance of {name!r} = {d!r} has no spread: give a spread > 0 [m], or leave "
                                 f"{name!r} out of the tolerances")
    return dict(tolerances)


def _check_input(tolerances, reliability, samples) -> tuple[dict, float, int]:
    tolerances = check_tolerances(tolerances)
    if isinstance(reliability, bool) or not isinstance(reliability, (int, float, np.floating)) or not (
            0.0 < float(reliability) < 1.0):
        raise ParameterError(f"reliability = {reliability!r} is invalid: allowed range is 0 < reliability < 1 "
                             "(the probability that every constraint holds, e.g. 0.95)")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ParameterError(f"samples = {samples!r} is invalid: the Monte Carlo check needs a whole number >= 1")
    return tolerances, float(reliability), int(samples)


def _start(problem: Problem, x0, seed) -> OptimizationResult:
    if x0 is None:
        return solve_slsqp(problem, seed=seed)
    if isinstance(x0, OptimizationResult):
        return x0
    x = np.asarray(x0, dtype=float)
    if x.shape != (len(VARIABLES),):
        raise ParameterError(f"x0 has shape {x.shape}; expected an OptimizationResult or a design "
                             f"[a, l1, t, r, w] (5,) in mm")
    return solve_slsqp(problem, starts=x[None, :], seed=seed)


def _depends(problem, space, x) -> np.ndarray:
    """Columns of G that change over +-reach of each toleranced variable at x (the others: deterministic)."""
    D = np.zeros((1 + 2 * space.k, len(VARIABLES)))
    for j, (i, h) in enumerate(zip(space.index, space.reach)):
        D[1 + j, i], D[1 + space.k + j, i] = h, -h
    G = _evaluate(problem, x + D)[1]
    return np.any(G[1:] != G[0], axis=0)


def _checked(problem, x, tolerances, samples, seed) -> MonteCarloCheck:
    from scipy.stats import beta as beta_dist

    st = T.study(problem.design(x), tolerances, samples=samples, seed=seed, problem=problem,
                 outputs=("objective",), sensitivity_fields=())
    n_fail = round(st.p_any_violation * st.n_valid) + st.n_invalid if st.n_valid else st.n_samples
    upper = 1.0 if n_fail >= st.n_samples else float(beta_dist.ppf(0.95, n_fail + 1, st.n_samples - n_fail))
    return MonteCarloCheck(samples=st.n_samples, seed=st.seed, n_invalid=st.n_invalid, p_any=n_fail / st.n_samples,
                           p_any_upper95=upper, p_violation=dict(st.p_violation))


def robust(
    problem: Problem | None,
    tolerances: Mapping[str, T.Uniform | T.Normal],
    reliability: float = 0.95,
    *,
    x0: OptimizationResult | np.ndarray | None = None,
    samples: int = 100_000,
    seed: int | None = 0,
    restarts: int = 4,
) -> RobustResult:
    """The design of least cost whose constraints hold together with probability >= ``reliability``
    under ``tolerances`` (SORA with the PMA inverse MPP, Bonferroni's allotment; the module docstring).

    Parameters
    ----------
    problem : the design problem (any model; None: the paper's).
    tolerances : design variable (a, l1, t, r, w) -> :class:`~cpm3prc.design.tolerance.Uniform` /
        :class:`~cpm3prc.design.tolerance.Normal` [m], each with a spread > 0 (e.g.
        ``{"t": tolerance.plus_minus(0.01e-3)}``).
    reliability : R, the target P(every constraint holds) [-], 0 < R < 1.
    x0 : where the cycles start: an :class:`OptimizationResult` of ``problem`` (the deterministic
        optimum, used as is), a design (5,) [mm] (polished by :func:`solve_slsqp` from there), or
        None: :func:`solve_slsqp` with its 20 random starts.
    samples : samples of the Monte Carlo check (:func:`cpm3prc.design.tolerance.study`), >= 1.
    seed : seed of the Monte Carlo check, of the restarts and of the default deterministic optimum.
    restarts : random starts (uniform in the bounds, from ``seed``) tried by a deterministic step
        whose start ends infeasible, before the target is declared out of reach.

    Returns
    -------
    RobustResult
        with the Monte Carlo check (``met`` is True: else it raises).

    Raises
    ------
    ParameterError
        Empty tolerances, a field that is not a design variable, a spread <= 0 (a negative one:
        by the tolerance classes), R outside (0, 1), samples < 1.
    ReliabilityInfeasible
        No design in the bounds meets the shifted constraints (the tolerances are wider than the
        feasible region allows, or R so close to 1 that the shifts cannot be met), or the Monte
        Carlo check still fails after :data:`MAX_TIGHTEN` tightenings: the message names the
        constraint, the best reliability index reached and the target.
    """
    problem = as_problem(problem)
    tolerances, reliability, samples = _check_input(tolerances, reliability, samples)
    if isinstance(restarts, bool) or not isinstance(restarts, (int, np.integer)) or restarts < 0:
        raise ParameterError(f"restarts = {restarts!r} is invalid: give a whole number >= 0")
    det = _start(problem, x0, seed)
    if det.problem is not problem and det.problem.model_dump() != problem.model_dump():
        raise ParameterError("x0 is a result of another problem: give a result of this problem, or its design x")
    space = _Space(tolerances)
    names = problem.inequalities
    x = np.array(det.x, dtype=float)
    spread = _depends(problem, space, x)
    allotted: list[int] = []
    budget = 1.0 - reliability
    rng = np.random.default_rng(seed)
    lo, hi = problem.bounds_mm
    starts = [lo + rng.random(len(VARIABLES)) * (hi - lo) for _ in range(restarts)]
    history: list[float] = []
    cycles = tightenings = 0
    while True:
        x, shifts, perf, betas, risks, kinds, converged, n = _cycles(problem, space, x, det, spread, allotted,
                                                                     budget, starts, history)
        cycles += n
        check = _checked(problem, x, tolerances, samples, seed)
        if check.p_any <= 1.0 - reliability:
            break
        if tightenings == MAX_TIGHTEN:
            worst = max(check.p_violation, key=lambda c: check.p_violation[c])
            raise ReliabilityInfeasible(
                f"the Monte Carlo check ({check.samples} samples) of the robust design still gives P(any violation) "
                f"= {check.p_any:.4g} > 1 - R = {1 - reliability:.4g} after {tightenings} tightenings of the risk "
                f"budget (most violated: {worst!r}, P = {check.p_violation[worst]:.4g}); FORM and Bonferroni's "
                "allotment do not reach this target here", constraint=worst,
                beta_reached=float(-ndtri(check.p_any)), beta_target=float(-ndtri(1 - reliability)))
        budget *= 0.9 * (1.0 - reliability) / check.p_any
        tightenings += 1
    res = _result(problem, x, "converged" if converged else "not_converged", cycles, seed, history, "robust")
    return RobustResult(
        result=res, deterministic=det, reliability=reliability, tolerances=tolerances, kind=kinds,
        risk={names[c]: risks[c] for c in allotted}, beta={names[c]: betas[c] for c in allotted},
        shifts={names[c]: tuple(float(s) for s in shifts[c]) for c in allotted},
        performance={names[c]: float(perf[c]) for c in allotted}, cycles=cycles, tightenings=tightenings,
        converged=converged, check=check, history=tuple(history))


def _cycles(problem, space, x, det, spread, allotted, budget, starts, history):
    """SORA's cycles from x, with the risk ``budget`` shared among the ``allotted`` columns of G.
    ``spread`` (the columns that depend on the tolerances) and ``allotted`` only grow, in place.
    Returns (x, shifts, performance, betas, risks, kinds, converged, cycles)."""
    names = problem.inequalities
    previous: dict[int, np.ndarray] = {}
    costs: list[float] = []  # after each deterministic step of these cycles
    for cycle in range(1, MAX_CYCLES + 1):
        spread |= _depends(problem, space, x)  # a constraint may start to depend on them at a new design
        candidates = np.flatnonzero(spread)
        # the allotment: a candidate that FORM says can be violated with more than a negligible
        # probability (its performance measure at beta_neg > 0) joins it
        beta_neg = float(-ndtri(NEGLIGIBLE_SHARE * budget / max(len(candidates), 1)))
        rest = [c for c in candidates if c not in allotted]
        if rest:
            g_neg = _inverse_mpp(problem, space, x, rest, [beta_neg] * len(rest))[1]
            allotted.extend(c for c, g in zip(rest, g_neg) if g > 0)
        m = len(allotted)
        kinds = {n: ("deterministic" if not spread[c] else "allotted" if c in allotted else "negligible")
                 for c, n in enumerate(names)}
        if not m:  # no constraint can be violated: the design is its own robust design
            return x, {}, {}, {}, {}, kinds, True, cycle - 1
        share = budget * (1.0 - NEGLIGIBLE_SHARE * (len(candidates) - m) / len(candidates)) / m
        beta_t = float(-ndtri(share))
        U, perf = _inverse_mpp(problem, space, x, allotted, [beta_t] * m)
        shifts = {c: -space.deviation(u) for c, u in zip(allotted, U)}  # s = x - x_MPP [mm]
        betas, risks = {c: beta_t for c in allotted}, {c: share for c in allotted}
        perf_d = dict(zip(allotted, perf))
        # converged: every allotted constraint holds at its MPP, and the shifts of those near active there
        # (the ones that bind the deterministic step) have stopped moving
        moved = [np.max(np.abs(shifts[c] - previous[c])[space.index] / space.scale) if c in previous else np.inf
                 for c, p in zip(allotted, perf) if p >= -ACTIVE_TOL]
        settled = len(costs) >= 2 and abs(costs[-1] - costs[-2]) <= COST_RTOL * abs(costs[-1])
        if max(perf) <= PM_TOL and (max(moved, default=0.0) <= SHIFT_TOL or settled):
            return x, shifts, perf_d, betas, risks, kinds, True, cycle - 1
        previous = shifts
        step = _Shifted(problem, {c: -s for c, s in shifts.items()})  # g_i(x - s_i) = g_i(x + d_i)
        best = None
        for start in [x, np.array(det.x), *starts]:
            xs, viol, col = step.solve(start)
            if best is None or viol < best[1]:
                best = (xs, viol, col)
            if viol <= HELD_TOL:
                break
        assert best is not None
        if best[1] > HELD_TOL:
            _refuse(problem, space, best, beta_t, names)
        x = best[0]
        costs.append(float(_evaluate(problem, x)[0]))
        history.append(costs[-1])
    return x, shifts, perf_d, betas, risks, kinds, False, MAX_CYCLES


def _refuse(problem, space, best, beta_t, names):
    xs, viol, col = best
    g_nom = float(_evaluate(problem, xs)[1][col])
    reached = _reliability_index(problem, space, xs, col, beta_t)
    where = ("at its nominal value" if g_nom > 0 else f"at its inverse MPP (the beta it reaches there: {reached:.3g})")
    design = ", ".join(f"{n} = {x:.4g}" for n, x in zip(VARIABLES, xs))
    raise ReliabilityInfeasible(
        f"no design within the bounds meets the reliability target: at the least violating design found "
        f"({design} mm) constraint {names[col]!r} is violated by {viol:.3g} (normalised) {where}, against the "
        f"target beta = {beta_t:.3g} (P(g > 0) <= {float(ndtr(-beta_t)):.3g}); the tolerances are wider than the "
        "feasible region allows, or R is too close to 1", constraint=names[col], beta_reached=reached,
        beta_target=beta_t)
