"""What an FE model needs from its machine: the optional ``[fe]`` packages and the memory.

Every model of :mod:`cpm3prc.fem` checks both before it meshes:

* :func:`require_fe` imports scikit-fem (and gmsh, to mesh a solid) or raises an
  ImportError that says how to install the ``[fe]`` extra;
* :func:`require_memory` refuses, with the numbers, a model whose estimated peak memory
  exceeds a fraction of :func:`available_memory` (``cpm3prc tolerance`` reads
  :func:`available_memory` too, for its blocks).
"""

from __future__ import annotations

from .. import _validate as v
from .._optional import require
from ..errors import ParameterError

__all__ = ["require_fe", "available_memory", "require_memory"]


def require_fe(gmsh: bool = False):
    """Import and return scikit-fem (and check gmsh when ``gmsh``), or raise an ImportError
    that says how to install the ``[fe]`` extra."""
    needs = "scikit-fem (and gmsh to mesh a solid, pyamg for solver='amg')"
    skfem = require("skfem", "fe", "cpm3prc.fem", package=needs)
    require("skfem.models.elasticity", "fe", "cpm3prc.fem", package=needs)  # linear_elasticity
    if gmsh:
        require("gmsh", "fe", "cpm3prc.fem", package=needs)
    return skfem


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os

        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def require_memory(name: str, level: int, n_dofs: int, need: float, *, fraction: float = 0.8,
                   detail: str = "") -> None:
    """Refuse a model too large for this machine, before it is meshed.

    Parameters
    ----------
    name : str
        The refinement argument as the message names it, e.g. ``"level (stage mesh level)"``.
    level : int
        Its value [-].
    n_dofs : int
        Estimated displacement unknowns [-].
    need : float
        Estimated peak memory [B].
    fraction : float
        Largest share of :func:`available_memory` allowed [-], 0 < fraction <= 1.
    detail : str
        Said after the unknowns (e.g. the tetrahedra).

    Raises
    ------
    ParameterError
        ``need`` exceeds ``fraction`` of the available memory (nothing is raised when the
        available memory is unknown).
    """
    fraction = float(v.in_range("fraction (of the available memory)", fraction, 0.0, 1.0, low_open=True))
    avail = available_memory()
    if avail is not None and need > fraction * avail:
        raise ParameterError(
            f"{name} = {level} is too large for this machine: about {n_dofs} unknowns{detail}, "
            f"~{need / 2**30:.3g} GiB estimated, {avail / 2**30:.3g} GiB available "
            f"(allowed: <= {fraction:.0%} of it); use a lower level")
