import numpy as np
import pytest

import cpm3prc


def printed_tolerance(printed: str) -> float:
    """Half a unit of the last printed digit: '27.55' -> 0.005, '468' -> 0.5."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


@pytest.fixture(params=["TABLE1", "TABLE2"])
def design(request):
    return getattr(cpm3prc, request.param)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
