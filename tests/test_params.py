import math

import pytest

from cpm3prc.params import DOMAIN

import cpm3prc
from cpm3prc import TABLE1, TABLE2, CPMParameters, ParameterError


def test_presets_in_si():
    assert TABLE1.a == pytest.approx(0.129)
    assert TABLE1.E == pytest.approx(113.8e9)
    assert TABLE1.rho == pytest.approx(4430.0)
    assert TABLE2.t == pytest.approx(1.19e-3) and TABLE2.r == pytest.approx(2.97e-3)
    assert TABLE2.stroke == pytest.approx(80e-6)
    assert TABLE1.lever_ratio == pytest.approx(TABLE1.amplification)


def test_frozen():
    with pytest.raises(Exception):
        TABLE1.t = 1.0  # type: ignore[misc]


def test_replace_revalidates_and_returns_new_object():
    new = TABLE1.replace(w=12e-3)
    assert new.w == 12e-3 and TABLE1.w == 16e-3
    with pytest.raises(ParameterError):
        TABLE1.replace(w=-1.0)


@pytest.mark.parametrize("value", [-1e-3, 0.0, math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("name", ["a", "t", "r", "E", "rho", "stroke"])
def test_bad_dimension_is_a_clear_valueerror(name, value):
    with pytest.raises(ValueError) as exc:
        TABLE1.replace(**{name: value})
    assert isinstance(exc.value, ParameterError)
    msg = str(exc.value)
    assert name in msg and repr(value) in msg, msg  # the quantity and the value
    assert CPMParameters.field_unit(name) in msg, msg  # its unit
    lo, hi, _ = DOMAIN[name]
    assert "allowed range" in msg and f"{lo:g}" in msg and f"{hi:g}" in msg, msg  # the allowed range


def test_t_not_smaller_than_2r():
    with pytest.raises(ParameterError, match=r"t .* must be smaller than 2r.*allowed range 0 < t < 2r"):
        TABLE1.replace(t=10e-3, r=5e-3)


def test_unknown_field_lists_valid_fields():
    with pytest.raises(ParameterError, match=r"unknown field\(s\) 'thickness'.*valid fields: a, b, l"):
        TABLE1.replace(thickness=1e-3)
    with pytest.raises(ParameterError, match="unknown field"):
        CPMParameters.from_display_units(foo=1.0)


def test_missing_field():
    data = TABLE1.model_dump()
    del data["w"]
    with pytest.raises(ParameterError, match=r"w \(hinge width.*\) is missing: give a value in m"):
        CPMParameters(**data)


def test_display_units_round_trip():
    disp = TABLE1.to_display_units()
    assert disp["a"] == (pytest.approx(129.0), "mm")
    assert disp["E"] == (pytest.approx(113.8), "GPa")
    again = CPMParameters.from_display_units(**{k: val for k, (val, _) in disp.items()})
    for name in CPMParameters.model_fields:
        assert getattr(again, name) == pytest.approx(getattr(TABLE1, name), rel=1e-12)


def test_str_shows_units():
    text = str(TABLE2)
    assert "mm" in text and "GPa" in text and "120" in text


def test_exported():
    assert issubclass(cpm3prc.ParameterError, ValueError)
    assert issubclass(cpm3prc.UnreachablePositionError, ValueError)
    assert issubclass(cpm3prc.FormulaDomainError, ValueError)
    assert issubclass(cpm3prc.FormulaValidityWarning, UserWarning)


def test_rich_display_has_units():
    md = TABLE2._repr_markdown_()
    html = TABLE2._repr_html_()
    assert "| a | 120 | mm |" in md and "| E | 71.7 | GPa |" in md
    assert "<table>" in html and "<td>mm</td>" in html and "g/cm^3" in html


# --- the frozen-model base (cpm3prc._frozen), shared by every parameter class ---------------


def _frozen_models():
    from cpm3prc.design.optimize import PSOSettings
    from cpm3prc.design.problem import Problem
    from cpm3prc.solid.layout import Layout

    return {"CPMParameters": (TABLE2, "w"), "Problem": (Problem(), "f_ctrl"),
            "PSOSettings": (PSOSettings(), "max_iter"), "Layout": (Layout(), "clearance")}


@pytest.mark.parametrize("name", ["CPMParameters", "Problem", "PSOSettings", "Layout"])
def test_every_parameter_class_has_the_one_frozen_base(name):
    from pydantic import ValidationError

    from cpm3prc._frozen import FrozenModel

    model, field = _frozen_models()[name]
    cls = type(model)
    assert issubclass(cls, FrozenModel) and cls.model_config["frozen"] and cls.model_config["extra"] == "forbid"
    with pytest.raises(ValidationError):  # frozen
        setattr(model, field, getattr(model, field))
    with pytest.raises(ParameterError, match=rf"invalid {name}: unknown field\(s\) 'nope' for {name}; valid fields"):
        model.replace(nope=1.0)
    with pytest.raises(ParameterError, match=rf"invalid {name}: {field}( \(.*\))? = True is (a bool|not a length)"):
        model.replace(**{field: True})  # True is not a number (Layout's own check says so first)
    with pytest.raises(ParameterError, match=rf"invalid {name}: {field} \(.*\) = nan.* is invalid: allowed range"):
        model.replace(**{field: math.nan})
    with pytest.raises(ParameterError, match=rf"{name} takes keyword arguments only"):
        cls(1)
    again = model.replace()
    assert again == model and again is not model
