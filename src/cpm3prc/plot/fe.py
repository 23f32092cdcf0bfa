"""The 3D finite-element model's figures.

* :func:`fe_mode_shapes` -- the lowest mode shapes of the whole stage from
  :func:`cpm3prc.fem.stage3d.solve_stage3d` (``keep_fields=True``), in mm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _validate
from ..errors import ParameterError
from ..units import TO_DISPLAY
from ._common import new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..fem.stage3d import Stage3DResult

__all__ = ["fe_mode_shapes"]

_MM = TO_DISPLAY["mm"]  # the figure's unit: m -> mm


def fe_mode_shapes(result: "Stage3DResult", n: int = 3) -> "Figure":
    """The lowest ``n`` mode shapes of a 3D FE result of the whole stage, side by side.

    Parameters
    ----------
    result : Stage3DResult
        Made by :func:`cpm3prc.fem.stage3d.solve_stage3d` with ``keep_fields=True`` (its
        mesh and mode shapes).
    n : int
        Number of modes [-], 1 .. 20 (at most the modes the result holds).

    Returns
    -------
    matplotlib.figure.Figure
        One isometric panel per mode: the mesh's boundary vertices [mm] displaced by the
        mode (scaled to 8 % of the stage's span), coloured by the displacement magnitude
        over its largest value.  Save with ``fig.savefig(path)``.

    Raises
    ------
    ParameterError
        The result has no fields, or ``n`` is not a whole number 1 .. 20.
    """
    n = _validate.whole("n (modes)", n, 1, 20)
    if result.fields is None:
        raise ParameterError("result has no fields: run stage3d.solve_stage3d(..., keep_fields=True)")
    f = result.fields
    mesh = f["solid"].mesh
    nd = f["vertex_dofs"]  # (3, n_vertices)
    x = mesh.doflocs[:, : nd.shape[1]]  # the vertices come first (MeshTet2 also holds mid-nodes)
    bnd = np.unique(mesh.facets[:, mesh.boundary_facets()])
    n = int(min(n, result.frequencies.size))
    fig = new_figure(figsize=(4.2 * n, 4.6))
    span = float(np.max(np.ptp(x, axis=1)))
    for j in range(n):
        ax = fig.add_subplot(1, n, j + 1, projection="3d")
        u = f["mode_shapes"][:, j][nd]  # (3, n_vertices)
        mag = np.linalg.norm(u, axis=0)
        u = u * (0.08 * span / max(float(mag.max()), 1e-300))
        y = (x + u)[:, bnd] * _MM
        sc = ax.scatter(y[0], y[1], y[2], c=mag[bnd] / mag.max(), s=0.4, cmap="viridis", vmin=0, vmax=1)
        ax.set_title(f"mode {j + 1}: {result.frequencies[j]:.1f} Hz", fontsize=10)
        ax.set_xlabel("x [mm]", fontsize=8)
        ax.set_ylabel("y [mm]", fontsize=8)
        ax.set_zlabel("z [mm]", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=25, azim=45)
        ax.set_box_aspect((1, 1, 1))
    fig.colorbar(sc, ax=fig.axes, shrink=0.6, label="|mode| / max [-]")
    return fig
