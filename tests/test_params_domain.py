"""Class 6 of issue 12: over the whole declared domain of every CPMParameters field
(cpm3prc.params.DOMAIN), every model function gives finite numbers or raises the
library's own error -- never ZeroDivisionError, OverflowError, LinAlgError, inf or nan."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cpm3prc import TABLE2, CPMValueError, dynamics, flexure, parasitic, statics, workspace
from cpm3prc.design import sweep
from cpm3prc.errors import ConvergenceError
from cpm3prc.params import DOMAIN, CPMParameters

FIELDS = tuple(CPMParameters.model_fields)


def _field_value(name):
    lo, hi, _ = DOMAIN[name]
    if name == "nu":
        return st.floats(min_value=lo, max_value=hi, exclude_min=True, exclude_max=True)
    # log-uniform over the domain, the bounds themselves included
    return st.one_of(st.sampled_from([lo, hi]),
                     st.floats(min_value=math.log(lo), max_value=math.log(hi)).map(
                         lambda x: min(max(math.exp(x), lo), hi)))


@st.composite
def designs(draw, n_changed=st.integers(1, len(FIELDS))):
    """TABLE2 with some fields (up to all) anywhere in their declared domain."""
    k = draw(n_changed)
    names = draw(st.permutations(FIELDS))[:k]
    return {n: draw(_field_value(n)) for n in names}


def _finite(x) -> bool:
    if isinstance(x, tuple):  # named tuples of results
        return all(_finite(v) for v in x)
    return bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


MODEL_FUNCTIONS = {
    "rotational_stiffness": flexure.rotational_stiffness,
    "stiffness_ratios": flexure.stiffness_ratios,
    "allowable_rotation": flexure.allowable_rotation,
    "buckling_load": flexure.buckling_load,
    "limb_stiffness": statics.limb_stiffness,
    "actuation_stiffness_eq39": lambda p: statics.actuation_stiffness(p, "eq39"),
    "actuation_stiffness_eq33": lambda p: statics.actuation_stiffness(p, "eq33"),
    "actuation_force": lambda p: statics.actuation_force(p, [0.0, 1.0, 0.0], [0.0, 0.5 * p.stroke, 0.0]),
    "workspace_edge": workspace.workspace_edge,
    "workspace_volume": workspace.workspace_volume,
    "output_resolution": workspace.output_resolution,
    "min_arm_length": workspace.min_arm_length,
    "elastic_stroke_limit": workspace.elastic_stroke_limit,
    "parasitic": lambda p: parasitic.translations(p, 0.5 * p.amplification * p.stroke),
    "natural_frequencies": dynamics.natural_frequencies,
    "modal_analysis": lambda p: dynamics.modal_analysis(p).frequencies,
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=designs())
def test_every_model_function_is_finite_or_raises_a_library_error(changes):
    try:
        design = TABLE2.replace(**changes)
    except CPMValueError:
        return  # e.g. t >= 2r or sigma_y >= E: a library error, as allowed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # validity warnings are allowed
        for name, fn in MODEL_FUNCTIONS.items():
            try:
                out = fn(design)
            except (CPMValueError, ConvergenceError):
                continue
            assert _finite(out), (name, changes, out)
        res = sweep.sample({k: [v] for k, v in design.model_dump().items()})
        for o in res.names:
            assert np.isfinite(res[o][0]) or not res.valid[0], (o, changes)


@pytest.mark.parametrize("changes", [{"l2": 1e-170}, {"w": 1e103}, {"E": 1e308}, {"t": 5e-324}])
def test_outside_the_domain_is_a_library_error(changes):
    with pytest.raises(CPMValueError, match="allowed range"):
        TABLE2.replace(**changes)


def test_every_field_describes_its_domain_and_why():
    for name, info in CPMParameters.model_fields.items():
        lo, hi, why = DOMAIN[name]
        assert f"{lo:g}" in info.description and why in info.description, name
