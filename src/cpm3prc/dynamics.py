r"""Lagrange dynamics and modal analysis of the 3-PRC CPM, Eqs. 36-44.

Generalised coordinates: the PZT displacements q [m].  The equation of motion
(Eq. 37) is :math:`M\ddot q + K q + G = F` with diagonal

.. math::
    M = 4m_0 + 4m_1 + \tfrac{8}{3}m_2 + m_3 + \tfrac{40}{3}m_4 \quad\text{(Eq. 38)},\qquad
    K = k\left(\frac{4A_p^2}{l^2} + \frac{5}{l_2^2} + \frac{4A_p^2}{a^2}\right) \quad\text{(Eq. 39)},

:math:`G = [0, G, 0]`, :math:`G = 2(m_0 + 3m_1 + 6m_2 + 3m_3 + 6m_4)g` (Eq. 40).
The coefficients of Eq. 38 are kinetic-energy factors (derived in
``docs/theory/dynamics.md``): a part translating with the output d = A_p q counts
A_p^2 times its mass, a bar of mass m pivoting at one end whose tip moves with d
counts A_p^2 m / 3, a part moving with the PZT counts m.  The paper prints them
for A_p = 2; :func:`mass_coefficients` gives them for any lever ratio.

The masses are the identified model: each mass is density x volume of a part whose
dimensions follow Fig. 6 (see :func:`part_masses`); two dimensions are identified
constants (``leg_depth`` and ``platform_ratio``), fitted by :mod:`cpm3prc.design.identify`
to the paper's published results.  The stage's modes with the solid's own masses and no
identified constant are the design tool's: :func:`cpm3prc.compliance.stage.modes`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from . import _kernels
from . import _validate as v
from . import statics
from .params import CPMParameters

__all__ = [
    "PartMasses",
    "part_masses_from_dimensions",
    "part_masses",
    "effective_mass",
    "mass_matrix",
    "stiffness_matrix",
    "gravity_vector",
    "ModalResult",
    "modal_analysis",
    "natural_frequencies",
    "frequency",
    "MASS_COEFFICIENTS",
    "state_space",
    "DEFAULT_DAMPING_RATIO",
    "mass_coefficients",
    "GRAVITY_COEFFICIENTS",
    "STANDARD_GRAVITY",
]

#: Factors of m0..m4 in the effective mass of Eq. 38 as printed (A_p = 2).
MASS_COEFFICIENTS = _kernels.MASS_COEFFICIENTS
#: Factors of m0..m4 inside G = 2 (m0 + 3 m1 + 6 m2 + 3 m3 + 6 m4) g, Eq. 40.
GRAVITY_COEFFICIENTS = (2.0, 6.0, 12.0, 6.0, 12.0)
#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.80665


class PartMasses(NamedTuple):
    """Masses of the parts of Eq. 38 [kg] (arrays broadcast like the inputs)."""

    m0: np.ndarray | float  #: mobile platform
    m1: np.ndarray | float  #: amplifier output block (moves with d)
    m2: np.ndarray | float  #: one lever arm of the amplifier (pivots, tip moves with d)
    m3: np.ndarray | float  #: amplifier input block (moves with q)
    m4: np.ndarray | float  #: one R-R leg

    @property
    def effective(self) -> np.ndarray:
        """Effective mass M of Eq. 38 [kg]."""
        return effective_mass(self)


def part_masses_from_dimensions(rho, a, l1, l2, l3, w, leg_depth, platform_ratio) -> PartMasses:
    r"""Part masses from the geometry, broadcasting over designs.

    Every part is a rectangular solid of density ``rho`` (Fig. 6; the stage is a
    monolithic plate of thickness w):

    ======  =====================================  ===================================
    part    solid                                   dimensions
    ======  =====================================  ===================================
    m0      platform, a cube                        side ``platform_ratio * w``
    m1      amplifier output block, a bar           l3 x w x w
    m2      one lever arm, a bar                    l1 x w x w
    m3      amplifier input block, a bar            l2 x w x w
    m4      one R-R leg, a plate                    a x w x ``leg_depth``
    ======  =====================================  ===================================

    Parameters
    ----------
    rho : density [kg/m^3]
    a, l1, l2, l3, w : float or array_like
        lengths of Table 1 / Fig. 6 [m]
    leg_depth : float or array_like
        in-plane depth of an R-R leg [m] (identified)
    platform_ratio : float or array_like
        platform side over w [-] (identified)

    Returns
    -------
    PartMasses [kg]
    """
    rho = v.positive("rho (density)", rho, "kg/m^3")
    a, l1, l2, l3, w = (
        v.positive(n, x, "m") for n, x in zip(("a", "l1", "l2", "l3", "w"), (a, l1, l2, l3, w))
    )
    leg_depth = v.positive("leg_depth", leg_depth, "m")
    platform_ratio = v.positive("platform_ratio", platform_ratio, "")
    return PartMasses(*_kernels.part_masses(rho, a, l1, l2, l3, w, leg_depth, platform_ratio))


def mass_coefficients(amplification=2.0) -> tuple[float, float, float, float, float]:
    r"""Factors of m0..m4 in Eq. 38 for a lever ratio A_p [-] (docs/theory/dynamics.md).

    .. math:: M = A_p^2 m_0 + A_p^2 m_1 + \tfrac{2}{3}A_p^2 m_2 + m_3 + \tfrac{10}{3}A_p^2 m_4

    (platform and output block translate with d = A_p q; two lever arms pivot with
    their tips on d; the input block moves with q; four legs pivot and two translate
    with d).  For A_p = 2 these are the paper's 4, 4, 8/3, 1, 40/3.
    """
    ap_arr = v.positive("amplification (lever ratio A_p)", amplification, "")
    if ap_arr.ndim:
        from .errors import ParameterError

        raise ParameterError(f"amplification (lever ratio A_p) = {amplification!r} must be one number, not an array")
    ap = float(ap_arr)
    return tuple(float(c) for c in _kernels.mass_coefficients(ap))  # type: ignore[return-value]


def effective_mass(m: PartMasses, amplification=2.0) -> np.ndarray:
    """Effective mass M of Eq. 38 [kg] for the parts ``m`` [kg] and a lever ratio A_p [-]
    (4 m0 + 4 m1 + (8/3) m2 + m3 + (40/3) m4 for the paper's A_p = 2).  The design tool's
    effective mass of every body of the parametric solid, with no identified constant, is
    :func:`cpm3prc.solid.stage_effective_mass`."""
    ap = float(v.positive("amplification (lever ratio A_p)", amplification, ""))
    return _kernels.mass_sum(tuple(np.asarray(mi, dtype=float) for mi in m), ap)


def frequency(K, M):
    """Natural frequency sqrt(K/M) / (2 pi) [Hz] of Eq. 44; K [N/m], M [kg]."""
    return _kernels.frequency(v.positive("K (stiffness)", K, "N/m"), v.positive("M (mass)", M, "kg"))


# --- design-level functions ---------------------------------------------------------


def part_masses(params: CPMParameters) -> PartMasses:
    """Part masses m0..m4 of a design [kg] (see :func:`part_masses_from_dimensions`)."""
    m = part_masses_from_dimensions(
        params.rho, params.a, params.l1, params.l2, params.l3, params.w,
        params.leg_depth, params.platform_ratio,
    )
    return PartMasses(*(float(x) for x in m))


def mass_matrix(params: CPMParameters) -> np.ndarray:
    """Mass matrix M = diag(M, M, M) of Eqs. 37-38 [kg], shape (3, 3), for the design's A_p."""
    return float(effective_mass(part_masses(params), params.amplification)) * np.eye(3)


def stiffness_matrix(params: CPMParameters) -> np.ndarray:
    """Stiffness matrix K = diag(K, K, K) of Eqs. 37 and 39 [N/m], shape (3, 3)."""
    return statics.actuation_stiffness(params, "eq39") * np.eye(3)


def gravity_vector(params: CPMParameters, g: float = STANDARD_GRAVITY) -> np.ndarray:
    """Gravity term G = [0, G, 0] of Eqs. 37 and 40 [N]; ``g`` [m/s^2], y vertical."""
    g = float(v.positive("g (gravitational acceleration)", g, "m/s^2"))
    m = part_masses(params)
    return np.array([0.0, g * sum(c * mi for c, mi in zip(GRAVITY_COEFFICIENTS, m)), 0.0])


class ModalResult(NamedTuple):
    """Natural frequencies [Hz] (ascending), mass-normalised mode shapes (columns, on the PZT
    coordinates q [m], Eq. 37) and the platform's dominant motion of each mode."""

    frequencies: np.ndarray
    shapes: np.ndarray
    kinds: tuple[str, ...] = ()


def modal_analysis(params: CPMParameters) -> ModalResult:
    """Modal analysis of the design, Eqs. 41-43.

    Solves (K - lambda M) phi = 0 with :func:`scipy.linalg.eigh` on (K, M) of Eqs. 38-39;
    frequencies f_i = sqrt(lambda_i) / (2 pi) [Hz] (Eq. 44), shapes with phi^T M phi = I.
    The stage's six modes with the solid's masses: :func:`cpm3prc.compliance.stage.modes`.

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    """
    if not isinstance(params, CPMParameters):
        from .errors import ParameterError

        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    lam, phi = scipy.linalg.eigh(stiffness_matrix(params), mass_matrix(params))
    return ModalResult(frequencies=np.sqrt(lam) / (2.0 * np.pi), shapes=phi,
                       kinds=("u_x", "u_y", "u_z"))


def natural_frequencies(params: CPMParameters) -> np.ndarray:
    """The three natural frequencies of Eq. 44 [Hz], ascending, shape (3,).

    Examples
    --------
    Table 1 (the paper: 12.6 Hz; ANSYS: 12.4 Hz):

    >>> from cpm3prc import TABLE1
    >>> natural_frequencies(TABLE1).round(2)
    array([12.6, 12.6, 12.6])
    """
    return modal_analysis(params).frequencies


#: Default damping ratio of each translation mode [-] (see :func:`state_space`).
DEFAULT_DAMPING_RATIO = 0.02
#: Input kinds of :func:`state_space`.
STATE_SPACE_INPUTS = ("pzt_displacement", "pzt_force")


def state_space(
    params: CPMParameters,
    zeta: float = DEFAULT_DAMPING_RATIO,
    inputs: str = "pzt_displacement",
    *,
    stiffness=None,
    mass=None,
    output=None,
):
    r"""The stage as a linear control model: a python-control ``StateSpace`` (extra ``[control]``).

    Per axis, Eq. 37 with modal damping, :math:`M\ddot q + C\dot q + Kq = F`,
    :math:`C = 2\zeta\sqrt{KM}`; states ``[q1, q2, q3, dq1, dq2, dq3]`` [m, m/s]; three
    outputs, the platform position ``[x, y, z]`` [m].

    By default K is Eq. 39, M Eq. 38 and the platform moves by A_p q along each axis (Eq. 8
    with Sec. 4.2, signs as magnitudes).  :func:`cpm3prc.compliance.stage.network_state_space` passes
    the compliance network's matrices instead (``stiffness``, ``mass``, ``output``).

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    zeta : float
        Damping ratio of each translation mode [-], 0 <= zeta < 1.  Default 0.02: monolithic
        metal flexure stages are lightly damped (the structural loss factor of aluminium and
        titanium alloys is of order 1e-3, and the first-mode damping ratios measured on
        flexure-guided piezo nanopositioners are of order 0.01; Fleming & Leang, *Design,
        Modeling and Control of Nanopositioning Systems*, Springer 2014, ch. 1-2).  It is an
        assumption: identify it from a measured resonance peak of your stage.
    inputs : str
        ``"pzt_displacement"`` (default): the PZTs' commanded free strokes u [m], each stack a
        spring of ``params.k_pzt`` [N/m] in series, F = k_pzt (u - q); or ``"pzt_force"``:
        the PZT forces F [N].
    stiffness : array_like, optional
        Stiffness matrix on q [N/m], shape (3, 3), symmetric positive definite (default Eq. 39).
    mass : float, optional
        Effective mass of each axis [kg] (default Eq. 38).
    output : array_like, optional
        Platform translation per unit q [m/m], shape (3, 3) (default A_p I).

    Returns
    -------
    control.StateSpace
        Inputs ``u1..u3`` (m) or ``F1..F3`` (N); outputs ``x, y, z`` (m).
    """
    try:
        import control
    except ImportError:  # pragma: no cover - the [control] extra is in [test]
        from .errors import ParameterError

        raise ParameterError('state_space needs python-control: pip install "cpm3prc[control]"') from None
    from .errors import ParameterError

    if not isinstance(params, CPMParameters):
        raise ParameterError(f"params must be a CPMParameters, got {type(params).__name__}")
    zeta_arr = v.finite("zeta (damping ratio)", zeta, "")
    if zeta_arr.ndim:
        raise ParameterError(f"zeta (damping ratio) = {zeta!r} must be one number (the same for each mode)")
    zeta = float(zeta_arr)
    if not 0.0 <= zeta < 1.0:
        raise ParameterError(f"zeta (damping ratio) = {zeta!r} is invalid: allowed range is 0 <= zeta < 1")
    v.choice("inputs", inputs, STATE_SPACE_INPUTS)
    K = stiffness_matrix(params) if stiffness is None else _square3("stiffness", stiffness, "N/m")
    M = float(mass_matrix(params)[0, 0]) if mass is None else float(v.positive("mass", mass, "kg"))
    Cout = params.amplification * np.eye(3) if output is None else _square3("output", output, "m/m")
    Mm = M * np.eye(3)
    Kin = np.eye(3)
    if inputs == "pzt_displacement":
        K = K + params.k_pzt * np.eye(3)
        Kin = params.k_pzt * np.eye(3)
    Cd = 2.0 * zeta * np.sqrt(np.diag(K) * M)
    Minv = np.linalg.inv(Mm)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ np.diag(Cd)]])
    B = np.vstack([np.zeros((3, 3)), Minv @ Kin])
    C = np.hstack([Cout, np.zeros((3, 3))])
    D = np.zeros((3, 3))
    names_in = ["u1", "u2", "u3"] if inputs == "pzt_displacement" else ["F1", "F2", "F3"]
    return control.ss(A, B, C, D, inputs=names_in, outputs=["x", "y", "z"],
                      states=["q1", "q2", "q3", "dq1", "dq2", "dq3"], name="cpm3prc")


def _square3(name: str, value, unit: str) -> np.ndarray:
    """A finite (3, 3) matrix, or the library's error."""
    arr = v.finite(name, value, unit)
    if arr.shape != (3, 3):
        from .errors import ParameterError

        raise ParameterError(f"{name} has shape {arr.shape}; expected (3, 3) [{unit}]")
    return arr
