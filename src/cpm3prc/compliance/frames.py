"""The bodies of the stage as frames of beams (``links="frames"`` and ``"lever_beams"`` of
:mod:`cpm3prc.compliance.stage`).

Each box of a body is a uniform beam along its long axis (:func:`beam_stiffness`:
Euler-Bernoulli bending, Timoshenko shear, Roark torsion); its nodes sit at the projections of
the body's attachments (hinges, fixing holes, the PZT contact) and at the junctions with its
other boxes (:func:`body_frame`); :class:`BodyFrame` gives the beams as network joints, the
clamps of the fixing holes and the box masses shared among the nodes.  Six-motion vectors are
[u; theta] (:data:`cpm3prc._rigid.MOTIONS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .. import _validate as v
from .. import solid
from .._rigid import rigid_mass_matrix
from ..errors import GeometryError, ParameterError
from ..solid.checks import TOUCH_TOLERANCE
from .network import RIGID, Joint

__all__ = ["BodyFrame", "beam_stiffness", "body_frame", "point_box", "hinge_box"]


def beam_stiffness(E: float, nu: float, length: float, width: float, depth: float) -> np.ndarray:
    """6x6 stiffness of a uniform rectangular beam between its two ends, referred to its centre.

    Frame and order as the hinges': [translation x, y, z; rotation x, y, z] with x along
    ``width`` [m], y along ``depth`` [m], z along the beam of ``length`` [m]; E [Pa], nu [-].
    Euler-Bernoulli bending, Timoshenko shear (kappa = 5/6, the rectangle's shear coefficient;
    Timoshenko & Gere, *Mechanics of Materials*), torsion with Roark's J = (b c^3 / 3)(1 -
    0.63 c/b), b >= c (Young & Budynas, *Roark's Formulas for Stress and Strain*, 7th ed.,
    solid rectangular section; 12 % below the exact value for a square).  The two ends are
    clamped to the bodies they join (the network's nodes), so the 6x6 compliance at the
    centre is diagonal: translations L^3/(12 E I) + L/(kappa G A) across, L/(E A) along;
    rotations L/(E I), L/(G J).  Raises :class:`~cpm3prc.errors.ParameterError` unless every
    length, E and 1 + nu are finite and > 0.
    """
    for name, value, unit in (("E", E, "Pa"), ("length", length, "m"), ("width", width, "m"),
                              ("depth", depth, "m"), ("1 + nu", 1.0 + nu, "")):
        v.positive(f"beam {name}", value, unit)
    G = E / (2.0 * (1.0 + nu))
    A = width * depth
    Ix = width * depth**3 / 12.0  # bending about x, across the depth
    Iy = depth * width**3 / 12.0
    c, b = min(width, depth), max(width, depth)
    J = b * c**3 / 3.0 * (1.0 - 0.63 * c / b)
    kappa = 5.0 / 6.0
    C = np.diag([
        length**3 / (12.0 * E * Iy) + length / (kappa * G * A),
        length**3 / (12.0 * E * Ix) + length / (kappa * G * A),
        length / (E * A),
        length / (E * Ix),
        length / (E * Iy),
        length / (G * J),
    ])
    return np.linalg.inv(C)


def _box_distance(box, point: np.ndarray) -> float:
    """Distance [m] from ``point`` [m] to an axis-aligned box (0 inside)."""
    gap = np.maximum(np.maximum(box.lo - point, point - box.hi), 0.0)
    return float(np.linalg.norm(gap))


def point_box(body, point: np.ndarray) -> int:
    """Index of the box of ``body`` (a :class:`cpm3prc.solid.Body`) that holds ``point`` [m],
    else the nearest one."""
    return int(np.argmin([_box_distance(bx, point) for bx in body.boxes]))


def hinge_box(body, hinge) -> int:
    """Index of the box of ``body`` (a :class:`cpm3prc.solid.Body`) whose face carries the blank of
    ``hinge`` (a :class:`cpm3prc.solid.Hinge`, lengths in m): the largest contact
    area, as :meth:`cpm3prc.solid.StageGeometry.check` measures a notch's fit; else the box
    nearest to the hinge's centre."""
    blank = hinge.blank
    along = np.abs(hinge.along)
    cross = along < 0.5
    best, area = None, 0.0
    for i, bx in enumerate(body.boxes):
        ov = bx.overlap(blank)
        if abs(float(along @ ov)) > TOUCH_TOLERANCE:  # not touching the blank's end face
            continue
        a = float(np.prod(np.maximum(ov[cross], 0.0)))
        if a > area:
            best, area = i, a
    return point_box(body, hinge.centre) if best is None else best


def _beam_axis(box, points: list[np.ndarray]) -> int:
    """Global axis (0, 1, 2) of a box's beam: its longest edge; between edges of equal length,
    the one along which the box's attachment points ``points`` [m] spread most (the load path)."""
    size = box.size
    longest = np.flatnonzero(size >= size.max() * (1.0 - 1e-9))
    if len(longest) == 1 or not points:
        return int(longest[0])
    spread = [float(np.ptp([p[k] for p in points])) for k in longest]
    return int(longest[int(np.argmax(spread))])


def _beam_axes(k: int) -> np.ndarray:
    """Right-handed beam frame as columns: local x, y across the beam, z along global axis k."""
    return np.eye(3)[:, [(k + 1) % 3, (k + 2) % 3, k]]


@dataclass(frozen=True)
class BodyFrame:
    """One body of the geometry as a frame of beams (``links="frames"`` / ``"lever_beams"``).

    Each box of the body is a uniform beam along its long axis (``axes[i]``, a global axis
    index).  Its nodes sit on that axis at ``stations[i]`` [m] (coordinates along the axis):
    the projections of the body's attachment points on that box (hinge centres, fixing holes,
    the PZT contact), clipped to the box, and of the faces it shares with the body's other
    boxes.  Each node is a rigid 6-DOF network body (``nodes[i]``): a hinge off the axis acts on
    it through a rigid offset, and the boxes meeting at a junction share one node.
    ``attach`` maps each attachment (``"hinge:<name>"``, ``"hole:<name>"``, ``"pzt:<limb>"``)
    to its node.
    """

    body: str
    boxes: tuple  #: the body's boxes (cpm3prc.solid.Box)
    axes: tuple[int, ...]
    stations: tuple[tuple[float, ...], ...]
    nodes: tuple[tuple[int, ...], ...]
    attach: Mapping[str, int]
    box_of: Mapping[str, int]  #: attachment -> index of the box it sits on

    @property
    def node_ids(self) -> tuple[int, ...]:
        """Every node of the frame, once, ascending."""
        return tuple(sorted({n for ns in self.nodes for n in ns}))

    def point(self, i: int, s: float) -> np.ndarray:
        """The point [m] at station ``s`` [m] on box ``i``'s axis."""
        c = np.array(self.boxes[i].centre, dtype=float)
        c[self.axes[i]] = s
        return c

    def beams(self, E: float, nu: float) -> list[Joint]:
        """The beams between consecutive nodes of each box (:func:`beam_stiffness` of the box's
        section and the stations' distance, E [Pa], nu [-]), as network joints at their centres."""
        out = []
        for i, (bx, k) in enumerate(zip(self.boxes, self.axes)):
            R = _beam_axes(k)
            size = bx.size
            width, depth = float(size[(k + 1) % 3]), float(size[(k + 2) % 3])
            st, ns = self.stations[i], self.nodes[i]
            for j in range(len(st) - 1):
                if ns[j] == ns[j + 1]:
                    continue  # a closed loop through one junction node: nothing to bend
                length = st[j + 1] - st[j]
                out.append(Joint(ns[j], ns[j + 1], self.point(i, 0.5 * (st[j] + st[j + 1])), R,
                                 beam_stiffness(E, nu, length, width, depth),
                                 f"{self.body} beam {i}.{j}-{j + 1}"))
        return out

    def tie(self, key: str, point: np.ndarray, E: float, nu: float) -> Joint:
        """A clamp of attachment ``key`` at ``point`` [m] to the ground (node 0): :data:`~cpm3prc.compliance.network.RIGID`
        times the stiffness of its whole box as one beam (E [Pa], nu [-]), so it is rigid on
        the scale of every beam of that box."""
        i = self.box_of[key]
        k = self.axes[i]
        size = self.boxes[i].size
        K = RIGID * beam_stiffness(E, nu, float(size[k]), float(size[(k + 1) % 3]), float(size[(k + 2) % 3]))
        return Joint(0, self.attach[key], point, _beam_axes(k), K, f"{self.body} {key} clamp")

    def masses(self, rho: float) -> list[tuple[int, np.ndarray]]:
        """Each box's mass shared among its nodes, as (node, 6x6 rigid-body mass matrix) pairs
        on the network coordinates [kg, kg m, kg m^2]: each piece of the box between two
        stations gives half of its rigid mass matrix to each end node; the overhangs beyond the
        end stations go whole to the nearest node.  Density ``rho`` [kg/m^3]; the body's holes
        are the caller's (they sit on nodes)."""
        if not (np.isfinite(rho) and rho > 0):
            raise ParameterError(f"rho = {rho!r} kg/m^3 is invalid: allowed range is finite and > 0 kg/m^3")
        out = []
        for i, (bx, k) in enumerate(zip(self.boxes, self.axes)):
            st, ns = self.stations[i], self.nodes[i]
            cuts = [float(bx.lo[k]), *st, float(bx.hi[k])]
            owners: list[tuple[int, ...]] = [(ns[0],)]
            owners += [(ns[j], ns[j + 1]) for j in range(len(st) - 1)]
            owners.append((ns[-1],))
            for (s0, s1), who in zip(zip(cuts[:-1], cuts[1:]), owners):
                if s1 - s0 <= TOUCH_TOLERANCE:
                    continue
                lo, hi = np.array(bx.lo, dtype=float), np.array(bx.hi, dtype=float)
                lo[k], hi[k] = s0, s1
                piece = solid.Box(lo, hi)
                m = rho * piece.volume
                Mb = rigid_mass_matrix(m, piece.centre, piece.inertia(m))
                for n in who:
                    out.append((n, Mb / len(who)))
        return out


def body_frame(body, attachments: list[tuple[str, int, np.ndarray]], first: int) -> BodyFrame:
    """The frame of ``body`` (a :class:`cpm3prc.solid.Body`): ``attachments`` are (key, box index,
    point [m]); its nodes are numbered from ``first`` (a network body index).  Boxes that share a
    face meet at one node.  Raises :class:`~cpm3prc.errors.GeometryError` for a box that carries
    nothing and touches no other box, or boxes that do not form one body."""
    boxes = body.boxes
    n_box = len(boxes)
    # the faces two boxes share: (i, j, the shared face's centre)
    junctions = []
    for i in range(n_box):
        for j in range(i + 1, n_box):
            ov = boxes[i].overlap(boxes[j])
            touch = np.abs(ov) <= TOUCH_TOLERANCE
            if touch.sum() == 1 and np.all(ov[~touch] > TOUCH_TOLERANCE):
                c = 0.5 * (np.maximum(boxes[i].lo, boxes[j].lo) + np.minimum(boxes[i].hi, boxes[j].hi))
                junctions.append((i, j, c))
    points: list[list[np.ndarray]] = [[] for _ in range(n_box)]
    for _, i, p in attachments:
        points[i].append(np.asarray(p, dtype=float))
    for i, j, c in junctions:
        points[i].append(c)
        points[j].append(c)
    axes = tuple(_beam_axis(bx, pts) for bx, pts in zip(boxes, points))

    def station(i: int, p: np.ndarray) -> float:
        k = axes[i]
        return float(np.clip(p[k], boxes[i].lo[k], boxes[i].hi[k]))

    # distinct stations per box, then one node per station, junction stations merged (union-find)
    stations: list[list[float]] = []
    for i in range(n_box):
        raw = sorted(station(i, p) for p in points[i])
        if not raw:
            raise GeometryError(f"{body.name}: box {i} carries no hinge and touches no other box of the body")
        uniq = [raw[0]]
        for s in raw[1:]:
            if s - uniq[-1] > TOUCH_TOLERANCE:
                uniq.append(s)
        stations.append(uniq)

    def index(i: int, p: np.ndarray) -> tuple[int, int]:
        s = station(i, p)
        return i, int(np.argmin([abs(s - x) for x in stations[i]]))

    parent = {(i, j): (i, j) for i in range(n_box) for j in range(len(stations[i]))}

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j, c in junctions:
        ra, rb = root(index(i, c)), root(index(j, c))
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    numbers: dict[tuple[int, int], int] = {}
    for key in sorted(parent):
        r = root(key)
        if r not in numbers:
            numbers[r] = first + len(numbers)
    nodes = tuple(tuple(numbers[root((i, j))] for j in range(len(stations[i]))) for i in range(n_box))
    if _components(n_box, junctions) > 1:
        raise GeometryError(f"{body.name}: its boxes do not form one connected body")
    attach = {key: nodes[i][index(i, p)[1]] for key, i, p in attachments}
    return BodyFrame(body.name, boxes, axes, tuple(tuple(s) for s in stations), nodes,
                     MappingProxyType(attach), MappingProxyType({key: i for key, i, _ in attachments}))


def _components(n: int, junctions) -> int:
    """Number of connected groups of ``n`` boxes joined by ``junctions`` (i, j, ...)."""
    group = list(range(n))
    for i, j, _ in junctions:
        gi, gj = group[i], group[j]
        group = [gi if g == gj else g for g in group]
    return len(set(group))
