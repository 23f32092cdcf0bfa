r"""Small-displacement rigid-body motion: the one home of the six body coordinates.

A rigid body's motion is :math:`q = [\theta;\ u]` [rad, m] in the compliance network's
coordinates: its small rotation and the translation of the body's material point at the
global origin, so that a point :math:`x` moves by :math:`u + \theta \times x`
(:mod:`cpm3prc.compliance.network`).  The solid (:mod:`cpm3prc.solid`) and the network both
build on these three functions; this module imports nothing of the package.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MOTIONS", "skew", "point_transform", "rigid_mass_matrix"]

#: The six body coordinates, in order: every label of a six-motion vector reads this tuple.
MOTIONS = ("theta_x", "theta_y", "theta_z", "u_x", "u_y", "u_z")


def skew(c) -> np.ndarray:
    """Cross-product matrix [c]x with [c]x v = c x v (c [any length unit]), shape (3, 3)."""
    x, y, z = np.asarray(c, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def point_transform(c) -> np.ndarray:
    """T(c): body coordinates [theta; u] -> [rotation; translation of point c [m]], shape (6, 6)."""
    T = np.eye(6)
    T[3:, :3] = -skew(c)
    return T


def rigid_mass_matrix(m: float, c: np.ndarray, J: np.ndarray) -> np.ndarray:
    """6x6 rigid-body mass matrix on [theta; u]: M = T(c)^T diag(J_c, m I) T(c), for a mass
    ``m`` [kg] with centroid ``c`` [m] and inertia ``J`` [kg m^2] about the centroid
    (blocks in kg m^2, kg m, kg)."""
    T = point_transform(c)
    D = np.zeros((6, 6))
    D[:3, :3] = J
    D[3:, 3:] = m * np.eye(3)
    return T.T @ D @ T
