"""What every figure module of :mod:`cpm3prc.plot` shares: a Figure without pyplot."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


def new_figure(**kwargs) -> "Figure":
    """A new Figure, or an ImportError saying how to install matplotlib."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            "cpm3prc.plot needs matplotlib, which is not installed: "
            'run `pip install "cpm3prc[plot]"` (or `pip install matplotlib`)'
        ) from exc
    return Figure(layout="constrained", **kwargs)
