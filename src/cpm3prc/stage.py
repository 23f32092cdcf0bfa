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

Geometry: every position, axis and link section comes from the parametric solid
of :mod:`cpm3prc.geometry` (``geometry.build(params, layout)``; its dimensions
and their sources are in docs/theory/geometry.md).  Each notch hinge of the solid
is a joint at its centre in its own frame; each rigid body is a network body (the
three fixing blocks are the ground, the platform is body 1).  The lever amplifies
by ``params.amplification`` (l2 = l1/A_p) unless ``Layout(lever="params")`` is
asked for; :data:`ASSUMPTIONS` lists the modelling assumptions.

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
from .geometry import CYCLE as _CYCLE  # limb 1 -> limb 2 -> limb 3
from .network import Joint, Network
from .params import CPMParameters

__all__ = ["StageResult", "ModalResult", "Assembly", "analyse", "modes", "build_network", "ASSUMPTIONS", "HINGE_MODELS"]

HingeModelName = Literal["exact_euler_bernoulli", "prb"]
HINGE_MODELS = ("exact_euler_bernoulli", "prb")
HingeState = Literal["plane_stress", "plane_strain"]
#: Default material state of the exact hinges: plane strain, E / (1 - nu^2).  The evidence is the
#: 3D solid FE of one notch hinge (cpm3prc.fe3d, docs/fe3d.md): for Table 1's hinge (w/t = 32) it
#: gives k_rot ~ 11.09 N m/rad against 11.25 (plane strain) and 9.94 (plane stress); for Table 2's
#: (w/t = 8.4) ~ 47.0 against 48.37 and 42.98.  The PRB hinge ("prb", Eq. 27) keeps the paper's E.
DEFAULT_HINGE_STATE = "plane_strain"
Links = Literal["rigid", "lever_beams"]

#: Modelling assumptions of the network (the dimensions are the geometry's: docs/theory/geometry.md).
ASSUMPTIONS = {
    "geometry": "every hinge position, axis and link section from cpm3prc.geometry.build(params, layout)",
    "hinges": "each notch hinge a 6x6 compliance at its centre (cpm3prc.hinges), or Eq. 27 alone ('prb')",
    "links": "rigid bodies, except the lever arms with links='lever_beams' (beams of the arm section)",
    "PZT": "a spring of K_PZT along its axis; its end fixture holds the input block against rotation and "
    "out-of-plane motion, free across the axis in the lever's plane",
    "linear": "small displacements: no second-order shortening (the 1 - cos terms of Eqs. 9-14)",
}

_EX, _EY, _EZ = np.eye(3)
#: Stiffness multiplier for "rigid" directions (PZT guide, PRB hinges' off-axis entries).  1e4 is the
#: best-conditioned choice measured: the PRB limit's error against Eq. 39 is 1.7e-6 (Table 1) at 1e4,
#: 2.5e-4 at 1e6 and 0.5 % at 1e8 (cond(K) ~ 1e12 there), and the three limbs agree to 1e-6.
_RIGID = 1e4


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ParameterError(f"{name} = {value!r} is not known: use one of {', '.join(allowed)}")


def _modulus(params: CPMParameters, state: str) -> float:
    """Young's modulus [Pa] for plane stress, or E/(1 - nu^2) for a wide hinge (plane strain)."""
    _check_choice("hinge_state", state, ("plane_stress", "plane_strain"))
    return params.E if state == "plane_stress" else params.E / (1.0 - params.nu**2)


def _resolve_state(model: str, state: str | None) -> str:
    """The hinge state to use: as given, else plane stress for the PRB hinge (Eq. 27 uses E) and
    :data:`DEFAULT_HINGE_STATE` for the exact one."""
    if state is not None:
        return state
    return "plane_stress" if model == "prb" else DEFAULT_HINGE_STATE


def _hinge_stiffness(params: CPMParameters, model: str, state: str | None = None) -> np.ndarray:
    """6x6 stiffness of one hinge at its centre, ordered [rotation; translation] in the
    hinge frame (x: working axis, y: across the notch, z: along the hinge)."""
    _check_choice("hinge_model", model, HINGE_MODELS)
    E = _modulus(params, _resolve_state(model, state))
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


class Assembly:
    """The network of a :class:`~cpm3prc.geometry.StageGeometry` and how its nodes map
    back to the solids: ``node`` (body or arm-segment name -> network body index; the
    fixing blocks are node 0, the platform node 1), ``inputs`` (each limb's input-block
    node), ``contacts`` (each PZT's contact point [m]) and ``axes`` (each PZT's unit axis)."""

    def __init__(self, network: Network, node: dict[str, int], inputs: list[int],
                 contacts: list[np.ndarray], axes: list[np.ndarray], geometry) -> None:
        self.network = network
        self.node = node
        self.inputs = inputs
        self.contacts = contacts
        self.axes = axes
        self.geometry = geometry

    def mass_matrix(self) -> np.ndarray:
        """Global 6n x 6n rigid-body mass matrix on the network's coordinates [kg, kg m, kg m^2].

        Each body contributes its exact 6x6 mass matrix (boxes, holes; :meth:`Body.mass_matrix`);
        a lever arm modelled as beams gives each of its three nodes half of each adjacent
        segment; each hinge gives half its mass, as a point mass at its centre, to each body
        it joins.  The fixing blocks (node 0) are fixed and carry no mass.
        """
        from .geometry import _rigid_mass_matrix

        g = self.geometry
        n = self.network.n_bodies
        M = np.zeros((6 * n, 6 * n))

        def add(node: int, Mb: np.ndarray) -> None:
            if node:
                M[6 * node:6 * node + 6, 6 * node:6 * node + 6] += Mb

        for b in g.bodies:
            if b.kind == "ground":
                continue
            if b.name in self.node:
                add(self.node[b.name], b.mass_matrix())
                continue
            # a lever arm split into beam nodes: low, mid, up; boxes (pivot side, tip side)
            lo, mid, up = (self.node[f"{b.name}@{k}"] for k in ("low", "mid", "up"))
            for box, ends in zip(b.boxes, ((lo, mid), (mid, up))):
                m = b.rho * box.volume
                Mb = _rigid_mass_matrix(m, box.centre, box.inertia(m))
                for e in ends:
                    add(e, 0.5 * Mb)
        for h in g.hinges:
            Mp = _rigid_mass_matrix(0.5 * h.mass, h.centre, np.zeros((3, 3)))
            for name in h.bodies:
                add(self._hinge_node(h, name), Mp)
        return M

    def _hinge_node(self, h, name: str) -> int:
        if name in self.node:
            return self.node[name]
        if name.endswith("arm_outer") or name.endswith("arm_inner"):
            if "pivot" in h.name:
                return self.node[f"{name}@low"]
            if "tip" in h.name:
                return self.node[f"{name}@up"]
            return self.node[f"{name}@mid"]
        return 0  # a fixing block


def _assemble(geom, Kh: np.ndarray, links: str, free_pzt, *, pzt: str = "spring") -> Assembly:
    """Assemble the network of a geometry.

    Each rigid body of the geometry is one network body (the fixing blocks are the
    ground, 0; the platform is 1); each notch hinge is a joint of stiffness ``Kh``
    (in the hinge frame) at its centre; with ``links="lever_beams"`` each lever arm is
    three nodes (pivot end, input height, tip end) joined by two beams of the arm's
    section; each PZT is a spring of K_PZT along its axis at its contact point, rigid
    across it (the stack's guide).  PZT ``free_pzt`` (an int, or ``"all"``) gets no
    axial stiffness; ``pzt="free"`` frees them all.
    """
    p = geom.params
    node: dict[str, int] = {}
    count = 2
    for b in geom.bodies:
        if b.kind == "ground":
            node[b.name] = 0
        elif b.kind == "platform":
            node[b.name] = 1
        elif links == "lever_beams" and b.name.rsplit(".", 1)[1] in ("arm_outer", "arm_inner"):
            for k in ("low", "mid", "up"):
                node[f"{b.name}@{k}"] = count
                count += 1
        else:
            node[b.name] = count
            count += 1
    net = Network(n_bodies=count)
    tmp = Assembly(net, node, [], [], [], geom)
    for h in geom.hinges:
        a, b = (tmp._hinge_node(h, n) for n in h.bodies)
        net.add(Joint(a, b, h.centre, h.frame(), Kh, h.name))
    if links == "lever_beams":
        for b in geom.bodies:
            if b.name in node or b.kind != "link":
                continue
            pivot = next(h for h in geom.hinges if b.name in h.bodies and "pivot" in h.name)
            # width (w, the hinge axis), depth (the arm's, across the notch), along the arm
            axes = np.column_stack([pivot.axis, pivot.across, pivot.along])
            for box, (ka, kb) in zip(b.boxes, (("low", "mid"), ("mid", "up"))):  # pivot side, tip side
                length = float(np.abs(pivot.along) @ box.size)
                depth = float(np.abs(pivot.across) @ box.size)
                Kb = beam_stiffness(p.E, p.nu, length, p.w, depth)
                net.add(Joint(node[f"{b.name}@{ka}"], node[f"{b.name}@{kb}"], box.centre, axes, Kb,
                              f"{b.name} beam {ka}-{kb}"))
    inputs, contacts, axes_out = [], [], []
    rigid = _RIGID * p.k_pzt
    arm2 = (p.l1 / 4) ** 2  # rotational scale of the guide [m^2]
    for seat in geom.pzt:
        free = pzt == "free" or free_pzt == seat.limb or free_pzt == "all"
        k_axial = 0.0 if free else p.k_pzt
        R = np.linalg.matrix_power(_CYCLE, seat.limb)
        # axis: K_PZT; out of the lever's plane and in rotation: held by the preloaded stack's
        # end fixture (rigid); in the lever's plane, across the axis: free, because the input
        # hinge sits beside the arm and moves by theta (ad/2 + r) across the axis to first order
        K_pzt = np.diag([rigid * arm2] * 3 + [k_axial, rigid, 0.0])
        m3 = node[seat.input_body]
        net.add(Joint(0, m3, seat.contact, R, K_pzt, f"limb{seat.limb}.PZT"))
        inputs.append(m3)
        contacts.append(seat.contact)
        axes_out.append(seat.axis)
    return Assembly(net, node, inputs, contacts, axes_out, geom)


def build_network(
    params: CPMParameters,
    hinge_model: HingeModelName = "exact_euler_bernoulli",
    *,
    hinge_state: HingeState | None = None,
    links: Links = "rigid",
    free_pzt: int | None = None,
    layout=None,
) -> tuple[Network, list[int], list[np.ndarray]]:
    """Assemble the stage from its geometry (:func:`cpm3prc.geometry.build`; body 0:
    the fixing blocks, body 1: the platform).

    PZT ``free_pzt`` (0, 1, 2) gets no axial stiffness (it is the one loaded); the
    others are springs of stiffness ``params.k_pzt`` [N/m].  Returns the network, the
    input-block body of each limb, and each PZT's contact point [m].
    """
    from . import geometry

    _check_choice("links", links, ("rigid", "lever_beams"))
    geom = geometry.build(params, layout)
    asm = _assemble(geom, _hinge_stiffness(params, hinge_model, hinge_state), links, free_pzt)
    return asm.network, asm.inputs, asm.contacts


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
    hinge_state: HingeState | None = None,
    links: Links = "lever_beams",
    layout=None,
    geometry=None,
) -> StageResult:
    """Run the compliance model of the whole stage, built from its geometry.

    Parameters
    ----------
    params : CPMParameters
        The design (SI): the hinge t, r, w [m], E [Pa], nu [-], k_pzt [N/m], stroke [m].
        Every position, axis and link section comes from
        :func:`cpm3prc.geometry.build` ``(params, layout)``.
    hinge_model : str
        ``"exact_euler_bernoulli"`` (default; full 6x6 compliance of
        :mod:`cpm3prc.hinges`) or ``"prb"`` (only the working-axis compliance of
        Eq. 27, every other direction rigid: the PRB model of the paper).
    hinge_state : str
        ``"plane_strain"`` (E / (1 - nu^2): a wide hinge bends as a plate) or
        ``"plane_stress"`` (E, as the paper's formulas).  Default None: plane strain for
        the exact hinges (:data:`DEFAULT_HINGE_STATE`; the 3D solid FE of one hinge is
        closer to it for both Table 1's and Table 2's hinges, docs/fe3d.md) and plane
        stress for ``"prb"`` (Eq. 27 as printed).
    links : str
        ``"lever_beams"`` (default: the amplifier's lever arms as Euler-Bernoulli /
        Timoshenko beams of the geometry's arm section between their hinges; every
        other link rigid) or ``"rigid"`` (the PRB assumption).
    layout : cpm3prc.geometry.Layout, optional
        The dimensions the paper does not give (default ``Layout()``).
    geometry : cpm3prc.geometry.StageGeometry, optional
        A geometry already built (then ``layout`` must be None).

    Examples
    --------
    >>> from cpm3prc import TABLE1
    >>> from cpm3prc.statics import actuation_stiffness
    >>> prb = analyse(TABLE1, "prb", links="rigid")
    >>> round(float(prb.actuation_stiffness[1] / actuation_stiffness(TABLE1, "eq39")), 3)
    1.0
    """
    _check_choice("links", links, ("rigid", "lever_beams"))
    geom = _geometry(params, layout, geometry, stacklevel=3)
    Kh = _hinge_stiffness(geom.params, hinge_model, hinge_state)  # once: one warning, one computation
    stiffness = np.empty(3)
    transmission = np.empty((6, 3))
    for limb in range(3):
        asm = _assemble(geom, Kh, links, free_pzt=limb)
        axis = asm.axes[limb]
        q = asm.network.solve({asm.inputs[limb]: Network.force_at(asm.contacts[limb], axis)})
        delta = float(Network.motion_at(q[asm.inputs[limb]], asm.contacts[limb]) @ axis)
        stiffness[limb] = 1.0 / delta
        transmission[:, limb] = q[1] / delta
    asm = _assemble(geom, Kh, links, free_pzt=None)
    compliance = np.column_stack([asm.network.solve({1: col})[1] for col in np.eye(6)])
    return StageResult(
        hinge_model=hinge_model,
        hinge_state=_resolve_state(hinge_model, hinge_state),
        links=links,
        actuation_stiffness=stiffness,
        transmission=transmission,
        platform_compliance=compliance,
        stroke=geom.params.stroke,
    )


def _geometry(params, layout, geometry, stacklevel: int = 3):
    from . import geometry as _g

    if geometry is not None:
        if not isinstance(geometry, _g.StageGeometry):
            raise ParameterError(f"geometry must be a StageGeometry, got {type(geometry).__name__}")
        if layout is not None:
            raise ParameterError("give either layout or geometry, not both")
        if params is not None and params != geometry.params:
            raise ParameterError("geometry was built from other parameters than params: pass "
                                 "geometry.build(params) or params=geometry.params")
        return geometry
    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", GeometryWarning)
        geom = _g.build(params, layout)
    for w in caught:  # re-issue at the caller of the public function
        warnings.warn(w.message, w.category, stacklevel=stacklevel)
    return geom


def _mode_kinds(freqs, shapes, phi, M, L) -> tuple[str, ...]:
    """Name each mode by the platform's dominant motion; rotations compared on the length L [m].

    Within a group of close frequencies (within 5 %) the names are given greedily without
    repetition, largest component first: the modes of a (nearly) degenerate group mix the
    axes arbitrarily, and any rotation of an exactly degenerate group is a mode too."""
    names = ("theta_x", "theta_y", "theta_z", "u_x", "u_y", "u_z")
    scale = np.array([L, L, L, 1.0, 1.0, 1.0])
    kinds = ["internal"] * len(freqs)
    k = 0
    while k < len(freqs):
        group = [k]
        while group[-1] + 1 < len(freqs) and np.isclose(freqs[group[-1] + 1], freqs[k], rtol=0.05, atol=1e-9):
            group.append(group[-1] + 1)
        comps = {j: np.abs(shapes[:, j] * scale) for j in group}
        moving = [j for j in group
                  if float(shapes[:, j] @ M[:6, :6] @ shapes[:, j]) / float(phi[:, j] @ M @ phi[:, j]) > 0.05]
        used: set[int] = set()
        for j, axis in sorted(((j, a) for j in moving for a in range(6)), key=lambda ja: -comps[ja[0]][ja[1]]):
            if kinds[j] == "internal" and axis not in used:
                kinds[j] = names[axis]
                used.add(axis)
        k = group[-1] + 1
    return tuple(kinds)


@dataclass(frozen=True)
class ModalResult:
    """Lowest natural frequencies [Hz] and mode shapes of the stage's network.

    ``shapes`` (6, n): the platform's [theta (rad); u (m)] in each mass-normalised mode;
    ``kinds`` names each mode by the platform's dominant motion (e.g. "u_y", "theta_z"; within
    a group of frequencies within 5 % each axis is named once), or "internal" when the platform
    carries less than 5 % of the mode's kinetic energy.
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    kinds: tuple[str, ...]
    pzt: str
    total_mass: float  #: moving mass in the model [kg]

    def to_dict(self) -> dict:
        return {"frequencies_Hz": self.frequencies.tolist(), "kinds": list(self.kinds),
                "platform_shapes": self.shapes.tolist(), "pzt": self.pzt, "moving_mass_kg": self.total_mass}


def modes(
    params: CPMParameters,
    n_modes: int = 6,
    *,
    hinge_model: HingeModelName = "exact_euler_bernoulli",
    hinge_state: HingeState | None = None,
    links: Links = "lever_beams",
    pzt: str = "free",
    layout=None,
    geometry=None,
) -> ModalResult:
    """The lowest ``n_modes`` natural frequencies [Hz] of the stage from its geometry.

    Stiffness: the compliance network (:func:`analyse`'s options); mass: each body's
    6-DOF rigid-body mass matrix from the solids (:meth:`Assembly.mass_matrix`);
    solved as K phi = omega^2 M phi with :func:`scipy.linalg.eigh`.  ``pzt="free"``
    (default: the mechanism alone, as Eq. 44 and, by its frequencies, the paper's FEA)
    or ``"spring"`` (each PZT a spring of K_PZT along its axis).
    """
    import scipy.linalg

    _check_choice("pzt", pzt, ("free", "spring"))
    _check_choice("links", links, ("rigid", "lever_beams"))
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ParameterError(f"n_modes = {n_modes!r} is invalid: allowed range is a whole number >= 1")
    geom = _geometry(params, layout, geometry, stacklevel=3)
    Kh = _hinge_stiffness(geom.params, hinge_model, hinge_state)
    asm = _assemble(geom, Kh, links, free_pzt=None, pzt=pzt)
    K = asm.network.stiffness()[6:, 6:]
    M = asm.mass_matrix()[6:, 6:]
    # a node with no mass (e.g. a massless beam node) would make M singular: it has none here,
    # every node carries half a segment or a body; check anyway for a clear error
    if np.any(np.diag(M) <= 0):
        raise ParameterError("the mass matrix has a node without mass; the geometry is degenerate")
    if n_modes > K.shape[0]:
        raise ParameterError(f"n_modes = {n_modes} is invalid: this network has {K.shape[0]} degrees of "
                             f"freedom; allowed range is 1 .. {K.shape[0]}")
    n = int(n_modes)
    lam, phi = scipy.linalg.eigh(K, M, subset_by_index=[0, n - 1])
    freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    shapes = phi[:6, :]  # network body 1 (the platform) is the first block after the ground
    kinds = _mode_kinds(freqs, shapes, phi, M, geom.dims["s"])
    moving = float(sum(M[6 * i + 3, 6 * i + 3] for i in range(M.shape[0] // 6)))
    return ModalResult(frequencies=freqs, shapes=shapes, kinds=tuple(kinds), pzt=pzt, total_mass=moving)
