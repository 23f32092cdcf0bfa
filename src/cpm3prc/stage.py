r"""Compliance-matrix model of the complete 3-PRC stage.

Every notch hinge of the stage is a 6x6 compliance (:mod:`cpm3prc.hinges`) placed
at its location and orientation; the links between hinges are rigid bodies; the
limbs are assembled in series from the base to the platform and the three
limbs in parallel at the platform, all by one linear assembly
(:class:`cpm3prc.network.Network`).  The PZTs are springs of stiffness K_PZT
along their axes.

Outputs (:func:`analyse`): actuation stiffness seen by each PZT, the platform's
6x6 compliance, the platform's motion per unit PZT input (cross-coupling and
parasitic translations and rotations), and the parasitic motion at full
stroke -- the counterparts of the paper's ANSYS results (Sec. 3.2, 5.2, 7.3,
Figs. 10 and 17).

Geometry (limb 1, actuated along x; limbs 2 and 3 follow by the cyclic
permutation x -> y -> z -> x of Fig. 5).  Every dimension the paper does not give
is an assumption listed in :data:`ASSUMPTIONS` and in docs/theory/stage.md:

* the **platform** is a cube of side s0 = ``platform_ratio`` w centred at the origin;
* the **passive P joint** (Fig. 4): a parallelogram of two legs of length l along
  x, at y = +-s0/2, with hinges turning about z, from the platform face
  x = -s0/2 to an intermediate body D at x = -s0/2 - l;
* the **R-R legs**: two legs of length a along x at z = +-b/2, hinges turning
  about y, from D to the amplifier's output block m1 (x_c = -s0/2 - l - a);
* the **amplifier** (Fig. 6): two lever arms of length l1 along y, at
  x = x_c +- l3/2, pivoting on the base at y = -l1/2, their tips hinged to m1 at
  y = +l1/2; the input block m3 is hinged to the first arm at l2 from its pivot
  and pushed along x by the PZT.  Five hinges, turning about z.  The lever
  amplifies by l1/l2; a :class:`~cpm3prc.errors.GeometryWarning` is issued when
  that differs from the design's A_p (as for :data:`cpm3prc.TABLE2`, whose l2 =
  24 mm is held from Table 1: pass ``TABLE2.replace(l2=TABLE2.l1 / 2)`` for the
  lever the paper's FEA model evidently had, 141 um / 80 um ~ 2).

With only the working-axis compliance of Eq. 27 (``hinge_model="prb"``) this
network reproduces the PRB stiffness of Eq. 39 exactly (a test checks it), so
every difference from Eq. 39 comes from the hinges' other compliances.

The model is linear: it gives no second-order shortening (the 1 - cos terms of
Eqs. 9-14); its parasitic motions are the linear cross-couplings.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np

from . import hinges
from .errors import GeometryWarning, ParameterError
from .network import Joint, Network
from .params import CPMParameters

__all__ = ["StageResult", "analyse", "build_network", "ASSUMPTIONS", "HINGE_MODELS"]

HingeModelName = Literal["exact_euler_bernoulli", "prb"]
HINGE_MODELS = ("exact_euler_bernoulli", "prb")
HingeState = Literal["plane_stress", "plane_strain"]
Links = Literal["rigid", "lever_beams"]

#: Dimensions the paper does not give, and what this model assumes for them.
ASSUMPTIONS = {
    "platform": "cube of side platform_ratio * w (the mass model's platform), centred on the axes' intersection",
    "P-joint legs": "two legs of length l, at +-s0/2 from the limb axis (the platform's edges), in the plane "
    "spanned by the limb axis and the joint's translation",
    "R-R legs": "two legs of length a, at +-b/2 from the limb axis (b of Table 1 read as their spacing)",
    "order": "platform - P joint - D - R-R legs - m1 in series along the limb axis (the paper nests the "
    "P joint between the R joints, Fig. 3g: same working-axis stiffness, different lever arms)",
    "lever": "two arms of length l1 perpendicular to the limb axis, l3 apart along it, pivots and tips "
    "symmetric about the axis; input on one arm at l2 from its pivot (Table 2: pass l2 = l1/A_p)",
    "links": "rigid (the paper's PRB assumption); only the hinges deform",
    "PZT": "a spring of stiffness K_PZT along its axis, rigid across it (the preloaded stack's guide)",
}

_EX, _EY, _EZ = np.eye(3)
# Cyclic permutation x -> y -> z -> x: limb 1 -> limb 2 -> limb 3.
_CYCLE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: Stiffness multiplier for "rigid" directions (PZT guide, PRB hinges' off-axis entries).
_RIGID = 1e6


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ParameterError(f"{name} = {value!r} is not known: use one of {', '.join(allowed)}")


def _modulus(params: CPMParameters, state: str) -> float:
    """Young's modulus [Pa] for plane stress, or E/(1 - nu^2) for a wide hinge (plane strain)."""
    _check_choice("hinge_state", state, ("plane_stress", "plane_strain"))
    return params.E if state == "plane_stress" else params.E / (1.0 - params.nu**2)


def _hinge_stiffness(params: CPMParameters, model: str, state: str = "plane_stress") -> np.ndarray:
    """6x6 stiffness of one hinge at its centre, ordered [rotation; translation] in the
    hinge frame (x: working axis, y: across the notch, z: along the hinge)."""
    _check_choice("hinge_model", model, HINGE_MODELS)
    E = _modulus(params, state)
    C = hinges.compliance_matrix("exact_euler_bernoulli", E, params.nu, params.t, params.r, params.w, at="centre")
    # hinges orders [ux, uy, uz, thx, thy, thz]; the network orders [rotation; translation].
    order = [3, 4, 5, 0, 1, 2]
    K = np.linalg.inv(C)[np.ix_(order, order)]
    if model == "prb":
        k = float(hinges.compliance("paros_weisbord_simplified", E, params.nu, params.t,
                                    params.r, params.w)["thx_Mx"]) ** -1
        K = np.diag(np.diag(K) * _RIGID)
        K[0, 0] = k  # working axis: Eq. 27
    return K


def beam_stiffness(E: float, nu: float, length: float, width: float, depth: float) -> np.ndarray:
    """6x6 stiffness of a uniform rectangular beam between its two ends, referred to its centre.

    Frame and order as the hinges': [rotation x, y, z; translation x, y, z] with x along
    ``width`` [m], y along ``depth`` [m], z along the beam of ``length`` [m]; E [Pa], nu [-].
    Euler-Bernoulli bending, Timoshenko shear (kappa = 5/6), torsion with Roark's
    J = (b c^3 / 3)(1 - 0.63 c/b), b >= c (12 % below the exact value for a square).
    """
    G = E / (2.0 * (1.0 + nu))
    A = width * depth
    Ix = width * depth**3 / 12.0  # bending about x, across the depth
    Iy = depth * width**3 / 12.0
    c, b = min(width, depth), max(width, depth)
    J = b * c**3 / 3.0 * (1.0 - 0.63 * c / b)
    kappa = 5.0 / 6.0
    C = np.diag([
        length / (E * Ix),
        length / (E * Iy),
        length / (G * J),
        length**3 / (12.0 * E * Iy) + length / (kappa * G * A),
        length**3 / (12.0 * E * Ix) + length / (kappa * G * A),
        length / (E * A),
    ])
    return np.linalg.inv(C)


def _frame(working, across, along) -> np.ndarray:
    """Hinge axes as columns: x = working axis, y = across the notch, z = along the hinge."""
    return np.column_stack([working, across, along])


class _Bodies:
    """Hands out body numbers."""

    def __init__(self, first: int) -> None:
        self.next = first

    def new(self) -> int:
        self.next += 1
        return self.next - 1


def _limb_joints(params: CPMParameters, Kh: np.ndarray, k_axial: float, bodies: _Bodies, links: str):
    """Joints of limb 1 in its own coordinates (limb axis x)."""
    s = params.platform_ratio * params.w / 2.0
    l, a, l1, l3, b, r = params.l, params.a, params.l1, params.l3, params.b, params.r
    l2 = params.l2
    platform, ground = 1, 0
    xc = -s - l - a
    joints = []
    # Passive P joint: legs along x at y = +-s, turning about z (across: y).
    D = bodies.new()
    for y in (s, -s):
        leg = bodies.new()
        frame = _frame(_EZ, _EY, _EX)
        joints.append(Joint(platform, leg, np.array([-s, y, 0.0]), frame, Kh, "P joint, platform end"))
        joints.append(Joint(leg, D, np.array([-s - l, y, 0.0]), frame, Kh, "P joint, D end"))
    # R-R legs: along x at z = +-b/2, turning about y (across: z).
    m1 = bodies.new()
    for z in (b / 2, -b / 2):
        leg = bodies.new()
        frame = _frame(_EY, _EZ, _EX)
        joints.append(Joint(D, leg, np.array([-s - l, 0.0, z]), frame, Kh, "R-R leg, D end"))
        joints.append(Joint(leg, m1, np.array([xc, 0.0, z]), frame, Kh, "R-R leg, m1 end"))
    # Amplifier: arms along y at x = xc -+ l3/2, turning about z (across: x).
    arm_frame = _frame(_EZ, _EX, _EY)
    y_in = -l1 / 2 + l2
    input_node = None
    for k, x in enumerate((xc - l3 / 2, xc + l3 / 2)):
        low = bodies.new()
        joints.append(Joint(ground, low, np.array([x, -l1 / 2, 0.0]), arm_frame, Kh, "lever pivot"))
        if links == "rigid":
            up = node = low
        else:  # the arm as two w x w beams, pivot -> input height -> tip, between the hinges
            node, up = bodies.new(), bodies.new()
            for a_body, b_body, y0, y1 in ((low, node, -l1 / 2 + r, y_in), (node, up, y_in, l1 / 2 - r)):
                Kb = beam_stiffness(params.E, params.nu, y1 - y0, params.w, params.w)
                joints.append(Joint(a_body, b_body, np.array([x, (y0 + y1) / 2, 0.0]), arm_frame, Kb, "lever arm beam"))
        joints.append(Joint(up, m1, np.array([x, l1 / 2, 0.0]), arm_frame, Kh, "lever tip"))
        if k == 0:
            input_node = node
    # Input hinge: m3 pushes arm A along x at l2 from its pivot (hinge along x, across y).
    m3 = bodies.new()
    x_in = xc - l3 / 2
    point = np.array([x_in, y_in, 0.0])
    joints.append(Joint(m3, input_node, point, _frame(_EZ, _EY, _EX), Kh, "lever input"))
    # PZT: ground -> m3, axial stiffness k_axial along x, rigid across (the stack's guide).
    rigid = _RIGID * params.k_pzt
    arm2 = (l1 / 4) ** 2  # rotational scale of the guide [m^2]
    K_pzt = np.diag([rigid * arm2] * 3 + [k_axial, rigid, rigid])
    joints.append(Joint(ground, m3, point, np.eye(3), K_pzt, "PZT"))
    return joints, m3, point


def _rotate(joint: Joint, R: np.ndarray) -> Joint:
    return Joint(joint.a, joint.b, R @ joint.point, R @ joint.axes, joint.stiffness, joint.name)


def build_network(
    params: CPMParameters,
    hinge_model: HingeModelName = "exact_euler_bernoulli",
    *,
    hinge_state: HingeState = "plane_stress",
    links: Links = "rigid",
    free_pzt: int | None = None,
) -> tuple[Network, list[int], list[np.ndarray]]:
    """Assemble the stage (body 0: ground, body 1: platform).

    PZT ``free_pzt`` (0, 1, 2) gets no axial stiffness (it is the one loaded); the
    others are springs of stiffness ``params.k_pzt``.  Returns the network, the
    input-block body of each limb, and each PZT's contact point [m].
    """
    _check_choice("links", links, ("rigid", "lever_beams"))
    _check_lever(params)
    return _build_network(params, _hinge_stiffness(params, hinge_model, hinge_state), links, free_pzt)


def _check_lever(params: CPMParameters, stacklevel: int = 3) -> None:
    """Warn (GeometryWarning, pointing at the caller of the public function) if l1/l2 != A_p."""
    if not np.isclose(params.lever_ratio, params.amplification, rtol=1e-9):
        warnings.warn(
            f"the lever ratio l1/l2 = {params.lever_ratio:.4g} differs from the amplification "
            f"A_p = {params.amplification:.4g}: the stage model builds the lever from l1 and l2, so "
            f"it amplifies by {params.lever_ratio:.4g}; for A_p use l2 = l1/A_p = {params.l1 / params.amplification:.6g} m",
            GeometryWarning,
            stacklevel=stacklevel,
        )


def _build_network(params: CPMParameters, Kh: np.ndarray, links: str, free_pzt: int | None):
    """:func:`build_network` without its checks, from the hinge stiffness ``Kh``."""
    bodies = _Bodies(first=2)
    all_joints, inputs, points = [], [], []
    R = np.eye(3)
    for limb in range(3):
        k_axial = 0.0 if free_pzt == limb else params.k_pzt
        joints, m3, point = _limb_joints(params, Kh, k_axial, bodies, links)
        all_joints += [_rotate(j, R) for j in joints]
        inputs.append(m3)
        points.append(R @ point)
        R = _CYCLE @ R
    net = Network(n_bodies=bodies.next)
    for j in all_joints:
        net.add(j)
    return net, inputs, points


@dataclass(frozen=True)
class StageResult:
    """Results of the compliance model (SI)."""

    hinge_model: str
    hinge_state: str
    links: str
    actuation_stiffness: np.ndarray  #: force / input displacement of each PZT [N/m], shape (3,)
    transmission: np.ndarray  #: platform [theta (rad); u (m)] per unit input of each PZT [-], (6, 3)
    platform_compliance: np.ndarray  #: platform [theta; u] per unit [moment; force] at its centre, (6, 6)
    stroke: float  #: PZT stroke Q [m]

    def actuation_force(self, limb: int, force: float, q: float) -> float:
        """PZT force [N] holding an external platform force ``force`` [N] along limb
        ``limb``'s axis at input displacement ``q`` [m]: K q + A F (reciprocity), the
        compliance-model counterpart of Eq. 35."""
        return float(self.actuation_stiffness[limb] * q + self.amplification[limb] * force)

    @property
    def amplification(self) -> np.ndarray:
        """Output translation along each limb's axis per unit input [-], shape (3,)."""
        return np.array([self.transmission[3 + k, k] for k in range(3)])

    def parasitic_at_full_stroke(self, limb: int = 1) -> dict[str, float]:
        """Platform motion when PZT ``limb`` (0, 1, 2; default limb 2, the y axis) moves by Q.

        Translations [m], rotations [rad].
        """
        q = self.transmission[:, limb] * self.stroke
        names = ("theta_x", "theta_y", "theta_z", "u_x", "u_y", "u_z")
        return dict(zip(names, (float(v) for v in q)))


def analyse(
    params: CPMParameters,
    hinge_model: HingeModelName = "exact_euler_bernoulli",
    *,
    hinge_state: HingeState = "plane_stress",
    links: Links = "lever_beams",
) -> StageResult:
    """Run the compliance model of the whole stage.

    Parameters
    ----------
    params : the design (uses every geometric field, the hinge, the material, the
        PZT stiffness and stroke, and ``platform_ratio`` for the platform size).
    hinge_model : ``"exact_euler_bernoulli"`` (default; full 6x6 compliance of
        :mod:`cpm3prc.hinges`) or ``"prb"`` (only the working-axis compliance of
        Eq. 27, every other direction rigid: the PRB model of the paper).
    hinge_state : ``"plane_stress"`` (default; E, as the paper's formulas) or
        ``"plane_strain"`` (E / (1 - nu^2): a wide hinge, w >> t, bends as a plate).
        The two bracket the three-dimensional hinge (docs/theory/hinges.md).
    links : ``"lever_beams"`` (default: the amplifier's lever arms as w x w
        Euler-Bernoulli beams between their hinges, the cross-section of the mass
        model's bars; every other link rigid) or ``"rigid"`` (the PRB assumption).

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> from cpm3prc.statics import actuation_stiffness
    >>> prb = analyse(TABLE1, "prb", links="rigid")
    >>> round(float(prb.actuation_stiffness[1] / actuation_stiffness(TABLE1, "eq39")), 3)
    1.0
    """
    _check_choice("links", links, ("rigid", "lever_beams"))
    _check_lever(params)
    Kh = _hinge_stiffness(params, hinge_model, hinge_state)  # once: one warning, one computation
    stiffness = np.empty(3)
    transmission = np.empty((6, 3))
    for limb in range(3):
        net, inputs, points = _build_network(params, Kh, links, free_pzt=limb)
        axis = np.eye(3)[limb]
        q = net.solve({inputs[limb]: Network.force_at(points[limb], axis)})
        # The limb-1 PZT pushes along -x in the limb frame's sense of d; report magnitudes per unit input.
        delta = float(Network.motion_at(q[inputs[limb]], points[limb]) @ axis)
        stiffness[limb] = 1.0 / delta
        transmission[:, limb] = q[1] / delta
    net, _, _ = _build_network(params, Kh, links, free_pzt=None)
    compliance = np.column_stack([net.solve({1: col})[1] for col in np.eye(6)])
    return StageResult(
        hinge_model=hinge_model,
        hinge_state=hinge_state,
        links=links,
        actuation_stiffness=stiffness,
        transmission=transmission,
        platform_compliance=compliance,
        stroke=params.stroke,
    )
