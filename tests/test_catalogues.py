"""Material and actuator catalogues, and CPMParameters.with_material / with_actuator."""

from __future__ import annotations

import math
import re

import pytest

from cpm3prc import TABLE1, TABLE2, ParameterError, actuators, materials
from cpm3prc.paper import ACTUATOR

REQUIRED_MATERIALS = ["Al 7075-T6", "Al 6061-T6", "Ti-6Al-4V", "spring steel", "17-4PH", "BeCu"]


@pytest.mark.parametrize("name", REQUIRED_MATERIALS)
def test_required_materials_exist_with_physical_values(name: str) -> None:
    m = materials.get(name)
    assert 40e9 < m.E < 250e9
    assert 0.2 < m.nu < 0.45
    assert 2000 < m.rho < 9500
    assert 100e6 < m.sigma_y < 2000e6
    # every entry cites a source that prints its values
    assert len(m.source) > 40 and re.search(r"\d", m.source)
    assert m.basis


def test_every_material_source_prints_its_yield_value() -> None:
    """The stored sigma_y appears in the cited source text (MPa or ksi)."""
    for m in materials.MATERIALS.values():
        mpa = round(m.sigma_y / 1e6)
        ksi = round(m.sigma_y / 6.894757e6)
        assert f"{mpa} MPa" in m.source or f"{ksi} ksi" in m.source or f">= {mpa}" in m.source, m.key


def test_paper_materials_match_the_presets() -> None:
    """Table 1 (Ti-6Al-4V) and Table 2 (Al 7075-T6) use the catalogue's data-sheet values."""
    for preset, name in ((TABLE1, "ti6al4v"), (TABLE2, "al7075_t6")):
        for field, value in materials.get(name).as_fields().items():
            assert math.isclose(getattr(preset, field), value, rel_tol=1e-12), (name, field)


def test_names_ignore_case_and_punctuation() -> None:
    assert materials.get("TI_6AL_4V") is materials.get("ti6al4v") is materials.get("Ti-6Al-4V")
    assert materials.get("17-4 PH") is materials.get("ss17_4ph_h900")
    assert actuators.get("P-178.50") is actuators.get("p178_50")


@pytest.mark.parametrize("module, kind", [(materials, "material"), (actuators, "actuator")])
def test_unknown_name_lists_the_catalogue(module, kind: str) -> None:
    with pytest.raises(ParameterError) as err:
        module.get("unobtainium")
    msg = str(err.value)
    assert f"unknown {kind} 'unobtainium'" in msg
    for key in module.names():
        assert key in msg
    with pytest.raises(ValueError):  # the library's errors are ValueErrors
        module.get(3)


def test_actuators_paper_and_three_more() -> None:
    assert len(actuators.ACTUATORS) >= 4
    p = actuators.get("p178_50")
    assert math.isclose(p.stroke, ACTUATOR["stroke"] * 1e-6)
    assert math.isclose(p.stiffness, ACTUATOR["k_pzt"] * 1e6)
    assert math.isclose(p.resolution, ACTUATOR["pzt_resolution"] * 1e-9)
    for a in actuators.ACTUATORS.values():
        assert 1e-6 < a.stroke < 1e-3 and 1e6 < a.stiffness < 1e9
        assert a.resolution is None or 0 < a.resolution < 100e-9
        assert a.blocking_force is None or 10 < a.blocking_force < 1e5
        if a.resolution is None or a.blocking_force is None:
            assert a.notes, f"{a.key}: a missing value needs its reason"
        um = f"{a.stroke * 1e6:g} um"
        assert um in a.source, (a.key, um)
    with_force = [a for a in actuators.ACTUATORS.values() if a.blocking_force is not None]
    assert len(with_force) >= 3


def test_with_material_changes_only_the_material() -> None:
    d = TABLE2.with_material("ti6al4v")
    assert (d.E, d.nu, d.rho, d.sigma_y) == (TABLE1.E, TABLE1.nu, TABLE1.rho, TABLE1.sigma_y)
    same = {k for k in type(TABLE2).model_fields if getattr(d, k) == getattr(TABLE2, k)}
    assert same == set(type(TABLE2).model_fields) - {"E", "nu", "rho", "sigma_y"}
    with pytest.raises(ParameterError, match="catalogue has"):
        TABLE2.with_material("wood")


def test_with_actuator_sets_stroke_stiffness_and_keeps_unspecified_resolution() -> None:
    d = TABLE2.with_actuator("sa050536")
    assert math.isclose(d.stroke, 56e-6) and math.isclose(d.k_pzt, 28e6)
    assert d.pzt_resolution == TABLE2.pzt_resolution  # PiezoDrive gives none
    assert d.a == TABLE2.a and d.E == TABLE2.E
    back = d.with_actuator("P-178.50")
    assert back == TABLE2
    with pytest.raises(ParameterError, match="unknown actuator"):
        TABLE2.with_actuator("p-999")
