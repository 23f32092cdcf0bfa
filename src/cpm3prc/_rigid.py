r"""Small-displacement rigid-body motion: the one home of the six body coordinates.

A rigid body's motion is :math:`q = [u;\ \theta]` [m, rad]: the translation of the body's
material point at the global origin and its small rotation, so that a point :math:`x` moves by
:math:`u + \theta \times x`.  Its generalised force is :math:`[F;\ M]` [N, N m] (force, moment
about the origin), so that :math:`q \cdot [F;\ M]` is the work.  :data:`MOTIONS` names the six
coordinates in this order, and every six-motion vector of the package follows it: the hinges'
compliance (:mod:`cpm3prc.compliance.hinges`), the compliance network
(:mod:`cpm3prc.compliance.network`), the stage's results and modes
(:mod:`cpm3prc.compliance.stage`), the screw theory's twists :math:`[v;\ \omega]`
(:mod:`cpm3prc.compliance.mobility`) and the 3D FE (:mod:`cpm3prc.fem`).  The solid
(:mod:`cpm3prc.solid`) and the network build on the functions below; this module imports
nothing of the package.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MOTIONS", "TRANSLATION", "ROTATION", "skew", "point_transform", "rigid_mass_matrix"]

#: The six body coordinates, in order: translations [m], then rotations [rad].
MOTIONS = ("u_x", "u_y", "u_z", "theta_x", "theta_y", "theta_z")
#: Where the translations and the rotations sit in a six-motion vector (as :data:`MOTIONS`).
TRANSLATION, ROTATION = slice(0, 3), slice(3, 6)


def skew(c) -> np.ndarray:
    """Cross-product matrix [c]x with [c]x v = c x v (c [any length unit]), shape (3, 3)."""
    x, y, z = np.asarray(c, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def point_transform(c) -> np.ndarray:
    """T(c): body coordinates [u; theta] -> [translation of point c [m]; rotation], shape (6, 6)."""
    T = np.eye(6)
    T[TRANSLATION, ROTATION] = -skew(c)
    return T


def rigid_mass_matrix(m: float, c: np.ndarray, J: np.ndarray) -> np.ndarray:
    """6x6 rigid-body mass matrix on [u; theta]: M = T(c)^T diag(m I, J_c) T(c), for a mass
    ``m`` [kg] with centroid ``c`` [m] and inertia ``J`` [kg m^2] about the centroid
    (blocks in kg, kg m, kg m^2)."""
    T = point_transform(c)
    D = np.zeros((6, 6))
    D[TRANSLATION, TRANSLATION] = m * np.eye(3)
    D[ROTATION, ROTATION] = J
    return T.T @ D @ T
