"""The paper's two designs, in the units of its tables.

These presets *are* the paper's Tables 1 and 2: their values are typed here, as printed,
except the numbers :mod:`cpm3prc.paper` holds because a result is compared with them or
another module reads them: Table 2's optimum a, l1, t, r, w
(:data:`cpm3prc.paper.TABLE2_OPTIMUM`, the optimiser's target) and Section 7's actuator
(:data:`cpm3prc.paper.ACTUATOR`, also the catalogue's ``p178_50``).

* :data:`TABLE1` -- the prototype of Table 1 (Ti alloy), used in Sections 3--6.
* :data:`TABLE2` -- the optimised design of Table 2 (Al 7075, Section 7).

Values the paper does not give for a design are stated here with their source:

* Table 1 names no actuator; the P-178.50 PZT of Section 7 (80 um stroke,
  1.6 nm resolution, 17.6 N/um) is assumed, so that the workspace and
  resolution formulas have an input.
* Table 2 gives only the optimised variables a, l1, t, r, w.  The paper says
  l "can be determined with an offset from a" and that "other parameters have
  little effects"; the non-optimised lengths b, l, l2 and l3 are held at their
  Table 1 values (docs/parameters.md explains why this reading, and not
  l2 = l1/A_p, is the one that reproduces the paper's optimum).  The kinematic
  amplification stays A_p = 2 as stated in Section 4.2.
* The mass model's ``leg_depth`` and ``platform_ratio`` are identified from the
  paper's published results (:mod:`cpm3prc.design.identify`, docs/mass_model.md).
"""

from __future__ import annotations

from . import _kernels
from .paper import ACTUATOR, TABLE2_OPTIMUM
from .params import CPMParameters

__all__ = ["TABLE1", "TABLE2", "TABLE2_LEVER", "MASS_MODEL"]

#: Mass-model constants identified by :func:`cpm3prc.design.identify.identify_mass_model`
#: (tests/test_dynamics.py::test_identification_reruns_to_the_presets reruns it).
MASS_MODEL = {
    "leg_depth_mm": 123.18770407684998,
    "platform_ratio_table1": 3.2563951702588274,
    "platform_ratio_table2": 5.121041508438432,
}

_TABLE1_GEOMETRY = {"a": 129.0, "b": 66.0, "l": 103.0, "l1": 48.0, "l2": 24.0, "l3": 92.0}

#: Table 1: prototype CPM (Ti alloy).  Lengths in the table are in mm.
TABLE1 = CPMParameters.from_display_units(
    **_TABLE1_GEOMETRY,
    amplification=2.0,
    r=5.0,
    t=0.5,
    w=16.0,
    E=113.8,
    sigma_y=880.0,
    nu=0.342,
    rho=4.43,
    **ACTUATOR,
    leg_depth=MASS_MODEL["leg_depth_mm"],
    platform_ratio=MASS_MODEL["platform_ratio_table1"],
)

#: Table 2 and Section 7: optimised CPM (Al 7075); non-optimised lengths from Table 1.
TABLE2 = CPMParameters.from_display_units(
    **{**_TABLE1_GEOMETRY, **TABLE2_OPTIMUM},
    amplification=2.0,
    E=71.7,
    sigma_y=503.0,
    nu=0.33,
    rho=2.81,
    **ACTUATOR,
    leg_depth=MASS_MODEL["leg_depth_mm"],
    platform_ratio=MASS_MODEL["platform_ratio_table2"],
)

#: Table 2 with the lever the paper's FEA model evidently had: l2 = l1/A_p = 60 mm (its 141 um
#: workspace over the 80 um stroke is ~2), the consistent reading the parametric geometry builds.
TABLE2_LEVER = TABLE2.replace(l2=_kernels.l2_rule(TABLE2.l1, TABLE2.amplification, TABLE2.l2, True))
