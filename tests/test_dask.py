"""The optional [dask] extra: the same kernels block-wise, the same numbers."""

import numpy as np
import pytest

import dask.array as da  # in the "test" extra: a missing install must fail, not skip
import dask  # noqa: E402

from cpm3prc import TABLE2
from cpm3prc.design import sweep  # noqa: E402
from cpm3prc.design import tolerance as T  # noqa: E402


@pytest.mark.parametrize("scheduler", ["synchronous", "threads"])
def test_sweep_sample_dask_equals_numpy(scheduler, rng):
    t = 0.3e-3 + rng.random(5_000) * 1.7e-3
    r = 0.5e-3 + rng.random(5_000) * 5.5e-3  # some t >= 2r: invalid, NaN in both
    ref = sweep.sample({"t": t, "r": r, "w": 12e-3})
    lazy = sweep.sample({"t": da.from_array(t, chunks=700), "r": r, "w": 12e-3})
    assert isinstance(lazy["f_mech"], da.Array)
    with dask.config.set(scheduler=scheduler):
        got = lazy.compute()
    assert got.n_invalid == ref.n_invalid > 0
    np.testing.assert_array_equal(got.valid, ref.valid)
    for name in ref.names:
        np.testing.assert_allclose(got[name], ref[name], rtol=1e-12, atol=0, equal_nan=True, err_msg=name)


@pytest.mark.parametrize("scheduler", ["synchronous", "threads"])
def test_tolerance_dask_equals_numpy(scheduler):
    tol = {"t": T.plus_minus(0.01e-3), "w": T.Normal(0.02e-3)}
    ref = T.study(TABLE2, tol, samples=30_000, seed=0, chunk_size=4_000)
    with dask.config.set(scheduler=scheduler):
        got = T.study(TABLE2, tol, samples=30_000, seed=0, chunk_size=4_000, backend="dask")
    assert got.p_violation == ref.p_violation and got.n_valid == ref.n_valid
    for o, s in ref.stats.items():
        for attr in ("mean", "std", "min", "max"):
            assert getattr(got.stats[o], attr) == pytest.approx(getattr(s, attr), rel=1e-12, abs=1e-12 * abs(s.mean))
        assert got.stats[o].percentiles == pytest.approx(s.percentiles, rel=1e-12)
