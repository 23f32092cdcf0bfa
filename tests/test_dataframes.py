"""Results convert to pandas and display briefly (issue 13): sweeps and tolerance studies."""

import numpy as np
import pandas as pd
import pytest

from cpm3prc import TABLE2, ParameterError
from cpm3prc.design import sweep, tolerance


def test_grid_becomes_a_long_frame_with_one_column_per_axis():
    a, t = np.linspace(0.1, 0.13, 3), np.linspace(1e-3, 1.2e-3, 4)
    res = sweep.grid({"a": a, "t": t})
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 12
    assert list(df.columns[:2]) == ["a", "t"] and "valid" in df.columns
    # row order is C order over the grid: the value at (i, j) is at row i * 4 + j
    i, j = 2, 1
    row = df.iloc[i * 4 + j]
    assert row["a"] == a[i] and row["t"] == t[j]
    assert row["f_mech"] == pytest.approx(res["f_mech"][i, j])
    assert df.attrs["units"]["f_mech"] == "Hz"
    assert "grid a x t, 3 x 4 designs" in repr(res) and len(repr(res)) < 400
    assert "<table>" in res._repr_html_()


def test_sample_frame_and_tolerance_frames():
    res = sweep.sample({"a": np.linspace(0.1, 0.13, 5)})
    assert res.to_pandas().shape[0] == 5
    study = tolerance.study(TABLE2, {"t": tolerance.plus_minus(1e-5)}, samples=2000, seed=0)
    stats = study.to_pandas()
    assert stats.loc["f_mech", "mean"] == pytest.approx(study.stats["f_mech"].mean)
    assert stats.loc["f_mech", "unit"] == "Hz"
    p = study.to_pandas("p_violation")
    assert p.loc["freq_low", "p_violation"] == pytest.approx(study.p_violation["freq_low"])
    assert study.to_pandas("sensitivities").shape[0] == len(study.sensitivities)
    assert len(repr(study)) < 200 and "P(any violation)" in repr(study)
    assert "P(g &gt; 0)" in study._repr_html_()
    with pytest.raises(ParameterError, match="what = 'all' is invalid: allowed values are 'stats'"):
        study.to_pandas("all")
