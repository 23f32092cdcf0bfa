r"""Screw-theory mobility of the 3-PRC CPM (Sec. 4.1; the analysis the paper cites as ref. [16]).

Every notch hinge of the geometry (:mod:`cpm3prc.solid`) is a revolute joint
about its working axis through its centre.  A unit twist is written
:math:`\$ = [v;\ \omega]`, with :math:`v` the velocity of the body point at the
origin (the platform's reference point P): the order of the network's coordinates
[u; theta] (:data:`cpm3prc._rigid.MOTIONS`).  So a revolute joint of axis
:math:`s` through point :math:`p` is :math:`[p\times s;\ s]` and a prismatic
joint of direction :math:`s` is :math:`[s;\ 0]`.  A wrench is
:math:`W = [f;\ m]` (force, moment about the origin, as the network's loads) and the
reciprocal product is the work :math:`W\circ\$ = f\cdot v + m\cdot\omega = W\cdot\$`
(zero: the wrench does no work on the twist).

* A **parallelogram** (two legs, each R-R) lets its coupler move with the twists
  common to both legs' spans: their intersection, computed from the hinge axes.
  The analysis finds a single translation for each of the stage's three kinds of
  parallelogram (the lever, the R-R legs and the passive P joint): the P joints of
  Fig. 11.
* A **limb** is its joints in series: its twist system is the sum of their spans;
  its **constraint wrenches** are the wrenches reciprocal to all of them.
* The **platform** moves with the twists reciprocal to all the limbs' constraint
  wrenches together.  DOF = 6 - rank(all wrenches).

Two readings of a limb (:func:`limb_twists`):

* ``"parallelograms"`` (the stage as built): lever P, R-R-leg P, P joint: three
  translations, constraint wrenches three couples.
* ``"prpr"`` (the paper's Fig. 11 / Fig. 3g reading): actuated P, R, P, R, where
  the R joints are the R-R legs' hinge lines; the last P and R have parallel
  directions and span the same twists as one cylindrical (C) joint
  (:func:`c_joint_equivalence`), so the limb is P-R-C.  Its constraint wrenches are
  two couples; the three limbs' couples together still span all three, so the
  platform has the same three translations.

:func:`compliance_check` cross-checks with the compliance network: with the PZTs
free, the platform's 6x6 compliance has three soft translational and three stiff
rotational eigen-directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as v
from .._rigid import ROTATION, TRANSLATION
from ..errors import ParameterError
from ..params import CPMParameters

__all__ = [
    "revolute",
    "prismatic",
    "reciprocal_product",
    "span",
    "intersection",
    "reciprocal_complement",
    "parallelogram_twists",
    "limb_twists",
    "MobilityResult",
    "platform_mobility",
    "c_joint_equivalence",
    "compliance_check",
    "READINGS",
]

READINGS = ("parallelograms", "prpr")
_RTOL = 1e-9


def revolute(axis, point) -> np.ndarray:
    """Unit twist [p x s; s] of a revolute joint of axis ``axis`` [-] through ``point`` [m]."""
    s = np.asarray(axis, dtype=float)
    s = s / np.linalg.norm(s)
    return np.concatenate([np.cross(np.asarray(point, dtype=float), s), s])


def prismatic(direction) -> np.ndarray:
    """Unit twist [s; 0] of a prismatic joint of direction ``direction`` [-]."""
    s = np.asarray(direction, dtype=float)
    return np.concatenate([s / np.linalg.norm(s), np.zeros(3)])


def reciprocal_product(wrench, twist) -> float:
    """Reciprocal product ``W o $ = f . v + m . omega`` of a wrench ``W = [f; m]`` (N; N m)
    and a twist ``$ = [v; omega]`` (m/s; rad/s): their dot product, the work."""
    return float(np.asarray(wrench, dtype=float) @ np.asarray(twist, dtype=float))


def _scale(M: np.ndarray) -> float:
    return max(1.0, float(np.abs(M).max())) if M.size else 1.0


def span(vectors) -> np.ndarray:
    """Orthonormal basis (columns, 6 x k) of the span of ``vectors`` (columns or a list)."""
    A = np.column_stack(vectors) if isinstance(vectors, (list, tuple)) else np.asarray(vectors, dtype=float)
    if A.size == 0:
        return np.zeros((6, 0))
    U, sv, _ = np.linalg.svd(A, full_matrices=False)
    k = int(np.sum(sv > _RTOL * _scale(A) * max(A.shape)))
    return U[:, :k]


def _null(A: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of A (columns)."""
    if A.shape[0] == 0:
        return np.eye(A.shape[1])
    _, sv, Vt = np.linalg.svd(A)
    k = int(np.sum(sv > _RTOL * _scale(A) * max(A.shape)))
    return Vt[k:].T


def intersection(A, B) -> np.ndarray:
    """Basis of span(A) n span(B) (columns), from the null space of [A, -B]."""
    A, B = span(A), span(B)
    N = _null(np.hstack([A, -B]))
    return span(A @ N[: A.shape[1]]) if N.size else np.zeros((6, 0))


def reciprocal_complement(twists) -> np.ndarray:
    """Basis (columns) of the wrenches reciprocal to every twist in ``twists`` (the
    constraint wrenches of a twist system), or, applied to wrenches, of the twists
    reciprocal to them (the reciprocal product is the dot product, symmetric)."""
    T = span(twists)
    if T.shape[1] == 0:
        return np.eye(6)
    return span(_null(T.T))


def _geometry_of(params_or_geometry, layout=None):
    """A StageGeometry from a design (built with ``layout``) or as given (then no layout)."""
    from .. import solid

    if isinstance(params_or_geometry, CPMParameters):
        return solid.build(params_or_geometry, layout)
    if isinstance(params_or_geometry, solid.StageGeometry):
        if layout is not None:
            raise ParameterError("a StageGeometry already has its layout: give layout only with a CPMParameters")
        return params_or_geometry
    raise ParameterError(
        f"mobility needs a CPMParameters or a StageGeometry, got {type(params_or_geometry).__name__}")


def _check_limb(limb) -> int:
    return v.whole("limb", limb, 0, 2)


def parallelogram_twists(geom, limb: int, legs: tuple[str, str]) -> np.ndarray:
    """Twists of the coupler of a parallelogram of two legs of limb ``limb`` relative to
    its base: the intersection of the two legs' R-R spans, from the hinge axes."""
    limb = _check_limb(limb)
    spans = []
    for leg in legs:
        name = f"limb{limb}.{leg}"
        # the leg's hinges to the parallelogram's base and coupler (not the lever's input hinge,
        # which belongs to the actuation branch)
        joints = [revolute(h.axis, h.centre) for h in geom.hinges
                  if name in h.bodies and not h.name.endswith("lever_input")]
        if len(joints) != 2:
            raise ParameterError(f"{name} has {len(joints)} hinges; a parallelogram leg has 2")
        spans.append(span(joints))
    return intersection(*spans)


def limb_twists(geom, limb: int, reading: str = "parallelograms", *, actuated_free: bool = True) -> dict:
    """The twist system of limb ``limb`` (0, 1, 2) of a :class:`~cpm3prc.solid.StageGeometry`.

    ``reading``: ``"parallelograms"`` or ``"prpr"`` (see the module docstring).
    ``actuated_free``: include the actuated P joint (mobility); False locks it.
    Returns ``{"joints": {name: twist basis}, "twists": basis (6 x k),
    "wrenches": constraint-wrench basis (6 x (6 - k))}``.
    """
    v.choice("reading", reading, READINGS)
    limb = _check_limb(limb)
    joints: dict[str, np.ndarray] = {}
    lever = parallelogram_twists(geom, limb, ("arm_outer", "arm_inner"))
    if actuated_free:
        joints["P (lever, actuated)"] = lever
    if reading == "parallelograms":
        joints["P (R-R legs)"] = parallelogram_twists(geom, limb, ("rr_leg_upper", "rr_leg_lower"))
        joints["P (passive P joint)"] = parallelogram_twists(geom, limb, ("p_leg_upper", "p_leg_lower"))
    else:
        hs = {h.name.split(".", 1)[1]: h for h in geom.hinges if h.limb == limb}
        m1_end, d_end = hs["rr_hinge_upper_m1"], hs["rr_hinge_upper_D"]
        axis = m1_end.axis
        # the R joints on the limb axis (the legs' mid-line between z = +-b/2), as in Fig. 11
        mid = lambda h: h.centre - (h.centre @ m1_end.across) * m1_end.across  # noqa: E731
        joints["R (R-R legs, m1 end)"] = span([revolute(axis, mid(m1_end))])
        joints["P (passive P joint)"] = parallelogram_twists(geom, limb, ("p_leg_upper", "p_leg_lower"))
        joints["R (R-R legs, D end)"] = span([revolute(axis, mid(d_end))])
    twists = span([j for basis in joints.values() for j in basis.T])
    return {"joints": joints, "twists": twists, "wrenches": reciprocal_complement(twists)}


def _kind(twists: np.ndarray) -> list[str]:
    """Name a twist basis: translations along axes, rotations about axes."""
    names = []
    rot = span(twists[ROTATION]) if twists.size else np.zeros((3, 0))
    n_rot = rot.shape[1] if np.any(np.abs(twists[ROTATION]) > 1e-9) else 0
    n_tr = twists.shape[1] - n_rot
    if n_tr:
        names.append(f"{n_tr} translation{'s' if n_tr > 1 else ''}")
    if n_rot:
        names.append(f"{n_rot} rotation{'s' if n_rot > 1 else ''}")
    return names


@dataclass(frozen=True)
class MobilityResult:
    """Screw-theory mobility of the platform.

    ``dof``: degrees of freedom; ``kinds``: e.g. ``("3 translations",)``;
    ``platform_twists`` (6 x dof) basis; ``limb_wrenches``: each limb's constraint
    wrenches (6 x k); ``reading``; ``actuated_locked_dof``: the DOF with the three
    actuated joints locked (0: the actuators determine the pose).
    """

    dof: int
    kinds: tuple[str, ...]
    platform_twists: np.ndarray
    limb_wrenches: tuple[np.ndarray, ...]
    limb_twists: tuple[np.ndarray, ...]
    reading: str
    actuated_locked_dof: int

    @property
    def pure_translations(self) -> bool:
        """True if every platform twist has zero angular velocity."""
        return bool(np.allclose(self.platform_twists[ROTATION], 0.0, atol=1e-9))

    def summary(self) -> str:
        lines = [f"reading {self.reading!r}: platform DOF = {self.dof} ({', '.join(self.kinds)})"]
        for k, (T, W) in enumerate(zip(self.limb_twists, self.limb_wrenches)):
            couples = bool(np.allclose(W[:3], 0.0, atol=1e-9))  # no force: W = [f; m]
            lines.append(f"  limb {k}: {T.shape[1]} twists, {W.shape[1]} constraint wrenches"
                         f"{' (pure couples)' if couples else ''}")
        lines.append(f"  with the actuated joints locked: DOF = {self.actuated_locked_dof}")
        return "\n".join(lines)


def platform_mobility(params_or_geometry, reading: str = "parallelograms", layout=None) -> MobilityResult:
    """Mobility of the platform from the geometry's joint axes (Sec. 4.1).

    Parameters
    ----------
    params_or_geometry : CPMParameters or StageGeometry
        The design (lengths in m) or a geometry built from it.
    reading : str
        ``"parallelograms"`` (default; the stage as built) or ``"prpr"`` (Fig. 11).
    layout : Layout, optional
        Used when a CPMParameters is given.

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> res = platform_mobility(TABLE1)
    >>> res.dof, res.kinds, res.pure_translations
    (3, ('3 translations',), True)
    """
    geom = _geometry_of(params_or_geometry, layout)

    def platform(actuated_free: bool):
        limbs = [limb_twists(geom, k, reading, actuated_free=actuated_free) for k in range(3)]
        W = span([w for L in limbs for w in L["wrenches"].T])
        return limbs, reciprocal_complement(W) if W.shape[1] else np.eye(6)

    limbs, T = platform(True)
    _, T_locked = platform(False)
    return MobilityResult(
        dof=T.shape[1],
        kinds=tuple(_kind(T)),
        platform_twists=T,
        limb_wrenches=tuple(L["wrenches"] for L in limbs),
        limb_twists=tuple(L["twists"] for L in limbs),
        reading=reading,
        actuated_locked_dof=T_locked.shape[1],
    )


def c_joint_equivalence(params_or_geometry, limb: int = 0, layout=None) -> dict:
    """Fig. 3g: the passive P joint followed by the R-R legs' R joint spans the same twists
    as one cylindrical joint along the R axis.

    Returns ``{"p_then_r": basis, "c_joint": basis, "equal": bool, "axis": unit vector,
    "prpr_equals_prc": bool}``: the last P and R of the limb's PRPR chain, a C joint
    (rotation about and translation along the same line), and whether the whole PRPR
    limb spans the same twists as P-R-C.
    """
    geom = _geometry_of(params_or_geometry, layout)
    L = limb_twists(geom, limb, "prpr")
    P = L["joints"]["P (passive P joint)"]
    R = L["joints"]["R (R-R legs, D end)"]
    pr = span([*P.T, *R.T])
    axis = R[ROTATION, 0] / np.linalg.norm(R[ROTATION, 0])
    c = span([R[:, 0], prismatic(axis)])
    same = pr.shape[1] == c.shape[1] == intersection(pr, c).shape[1]
    prc = span([*L["joints"]["P (lever, actuated)"].T, *L["joints"]["R (R-R legs, m1 end)"].T, *c.T])
    whole_same = prc.shape[1] == L["twists"].shape[1] == intersection(prc, L["twists"]).shape[1]
    return {"p_then_r": pr, "c_joint": c, "equal": bool(same), "axis": axis,
            "prpr_equals_prc": bool(whole_same), "p_direction": P[TRANSLATION, 0] / np.linalg.norm(P[TRANSLATION, 0])}


def compliance_check(params, *, length: float | None = None, layout=None,
                     hinge_model: str = "exact_euler_bernoulli") -> dict:
    """Cross-check with the compliance network (:mod:`cpm3prc.compliance.stage`), PZTs free.

    ``params``: a CPMParameters (built with ``layout``) or a StageGeometry; ``hinge_model``:
    as :func:`cpm3prc.compliance.stage.analyse` (a name of :data:`cpm3prc.compliance.stage.HINGE_MODELS`).

    The platform's 6x6 compliance C ([u; theta] per [force; moment] at its centre) is made
    dimensionally uniform with a length ``length`` [m] (default: the platform's half
    side), C~ = S C S with S = diag(1, 1, 1, L, L, L), and eigen-decomposed.  Returns
    the three largest (soft) and three smallest (stiff) compliances [m/N], whether the
    soft eigenvectors are translations and the stiff ones rotations (their share of
    the other kind below 1 %), and the ratio soft_min / stiff_max.
    """
    from . import stage

    geom = _geometry_of(params, layout)
    params = geom.params
    if length is None:
        L = geom.dims["s"]
    else:
        try:
            L = float(length) if not isinstance(length, (bool, str, bytes)) else float("nan")
        except (TypeError, ValueError):
            L = float("nan")
        if not (np.isfinite(L) and L > 0):
            raise ParameterError(f"length = {length!r} m is invalid: allowed range is finite and > 0 m")
    Kh = stage.hinge_stiffness(params, hinge_model)
    asm = stage.assemble(geom, Kh, stage.DEFAULT_LINKS, free_pzt="all")
    C = np.column_stack([asm.network.solve({1: col})[1] for col in np.eye(6)])
    S = np.ones(6)
    S[ROTATION] = L
    S = np.diag(S)
    Cs = S @ (0.5 * (C + C.T)) @ S
    lam, V = np.linalg.eigh(Cs)
    soft, stiff = lam[3:], lam[:3]
    soft_translational = bool(np.all(np.linalg.norm(V[ROTATION, 3:], axis=0) < 0.1))
    stiff_rotational = bool(np.all(np.linalg.norm(V[TRANSLATION, :3], axis=0) < 0.1))
    return {
        "length_m": L,
        "soft_compliances_m_per_N": soft.tolist(),
        "stiff_compliances_m_per_N": stiff.tolist(),
        "soft_are_translations": soft_translational,
        "stiff_are_rotations": stiff_rotational,
        "stiffness_ratio": float(soft.min() / stiff.max()),
    }
