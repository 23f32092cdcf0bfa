"""What every figure module of :mod:`cpm3prc.plot` shares: a Figure without pyplot."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._optional import require

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


def new_figure(**kwargs) -> "Figure":
    """A new Figure, or an ImportError saying how to install matplotlib."""
    return require("matplotlib.figure", "plot", "cpm3prc.plot").Figure(layout="constrained", **kwargs)
