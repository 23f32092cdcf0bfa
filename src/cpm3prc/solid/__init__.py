"""The stage as a solid: the parametric geometry of the whole stage, its CAD export (STEP,
DXF) and its OpenCASCADE model.

The package's face re-exports the solid's public API, so that one import reaches it::

    from cpm3prc import TABLE2_LEVER, solid

    g = solid.build(TABLE2_LEVER)           # a StageGeometry: bodies, 39 hinges, 6 fixing holes
    g.check(raise_on_error=False)           # [] (build has checked it already)
    solid.stage_effective_mass(TABLE2_LEVER)  # [kg], Eq. 38 completed

Its modules, each importing only those listed before it:

* :mod:`cpm3prc.solid.layout`: :class:`Layout`, every dimension the paper does not give, the
  rules behind its defaults (:data:`LAYOUT_SOURCES`) and :func:`resolved_dimensions`;
* :mod:`cpm3prc.solid.parts`: :class:`Box`, :class:`Body`, :class:`Hinge`, :class:`Hole`,
  :class:`PZTSeat`, :class:`Profile`, with their exact mass properties;
* :mod:`cpm3prc.solid.checks`: :class:`Finding` and the geometry checks;
* :mod:`cpm3prc.solid.construction`: :func:`build`, :func:`resolve`, :class:`StageGeometry`,
  the limbs (:data:`CYCLE` maps limb 1 onto limbs 2 and 3);
* :mod:`cpm3prc.solid.mass`: :func:`stage_effective_mass`, vectorised over designs;
* :mod:`cpm3prc.solid.cad` (not re-exported; needs gmsh and ezdxf): STEP and DXF files;
* :mod:`cpm3prc.solid.occ` (not re-exported; needs gmsh): the solid in OpenCASCADE, which the
  CAD export and the 3D FE mesh (:mod:`cpm3prc.fem.mesh`) build on.

The second layer of the design tool: it imports only the paper's models and the parameters
above it (``cpm3prc.params``, ``cpm3prc.units`` ...), never the compliance network, the FE or
the design problem (tests/test_layers.py checks it).
"""

from .checks import Finding
from .construction import CYCLE, StageGeometry, build, is_lever_arm, resolve
from .layout import LAYOUT_SOURCES, Layout, resolved_dimensions
from .mass import stage_effective_mass
from .parts import Body, Box, Hinge, Hole, Profile, PZTSeat

__all__ = [
    "Layout",
    "LAYOUT_SOURCES",
    "resolved_dimensions",
    "Box",
    "Body",
    "Hinge",
    "Hole",
    "PZTSeat",
    "Profile",
    "Finding",
    "StageGeometry",
    "build",
    "resolve",
    "is_lever_arm",
    "CYCLE",
    "stage_effective_mass",
]
