"""The 3D solid FE of the whole stage: the paper's ANSYS check (Li & Xu 2009, Secs. 3.2, 5.2,
7.3) with gmsh and scikit-fem, SI throughout.

* :func:`solve_stage3d`: mesh the stage's solid (:func:`cpm3prc.fem.mesh.stage_mesh`),
  clamp the six fixing holes, tie each PZT's contact face to a master, and solve for the
  actuation stiffness, the platform's motion per unit input, the peak stress at full stroke
  and the lowest natural frequencies: a :class:`Stage3DResult`;
* :func:`check_many`: many designs, one after the other or on a dask cluster: a
  :class:`Stage3DChecks` (a sequence of results, with ``to_pandas``);
* :meth:`Stage3DResult.write_vtu`: the mesh, the load cases' displacement and stress and the
  mode shapes as a VTU file for ParaView (meshio);
* :func:`compare_network`: the compliance network of :mod:`cpm3prc.compliance.stage` against
  the 3D FE on the same geometry;
* :func:`reduced`: the network with every hinge's 6x6 from the 3D solid of one hinge
  (:func:`cpm3prc.fem.hinge3d.solve_hinge3d`), the superelement reduction at the hinges.

The platform's motion is its least-squares rigid motion :math:`\\min_{U,\\Theta} \\sum_i
|u_i - U - \\Theta \\times (x_i - c)|^2` over its nodes, ordered [u (m); theta (rad)].

Optional extra ``[fe]`` (scikit-fem, gmsh, pyamg; meshio for the VTU files); every import of
those happens inside the functions, so ``import cpm3prc.fem.stage3d`` works without them.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Sequence as _SequenceABC
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Sequence

import numpy as np

from .._optional import require
from .. import _validate as v
from .. import solid as _solid
from .._rigid import MOTIONS
from ..errors import ParameterError
from ..paper import SAFETY_FACTOR
from .elasticity import Model, Solid, rigid_fit, von_mises
from .hinge3d import solve_hinge3d
from .mesh import STAGE_ACROSS_T, STAGE_DEFAULT_LEVEL, STAGE_MAX_LEVEL, stage_mesh, stage_size
from .resources import require_fe, require_memory
from .reuse import StageReuse
from .solvers import SOLVERS

if TYPE_CHECKING:
    from ..compliance.hinges import PlaneState

__all__ = ["Stage3DResult", "Stage3DChecks", "solve_stage3d", "check_many", "compare_network", "reduced",
           "STAGE_STEPS", "VTU_POINT_DATA", "kept_fields", "field_arrays", "vtu_mesh"]

#: The steps of :func:`solve_stage3d`, in order, as reported to its ``progress`` callback.
STAGE_STEPS = ("mesh", "assembly", "static", "modes")
#: The regions of the stage's mesh whose modulus ``body_stiffness_factor`` may scale.
BODY_REGIONS = ("platform", "body", "ground")


@dataclass(frozen=True)
class Stage3DResult:
    """3D FE results of the whole stage (SI; frozen).  Build with :func:`solve_stage3d`.

    ``actuation_stiffness`` (3,) [N/m]: force over input displacement of each PZT, the
    other two PZTs springs of k_pzt; ``transmission`` (6, 3): the platform's rigid-fit
    [u (m); theta (rad)] per unit input of each PZT; ``frequencies`` (n,) [Hz] and
    ``mode_platform`` (6, n): the platform's rigid-fit motion in each mass-normalised mode;
    ``von_mises_max`` (3,) [Pa] at full stroke of each PZT, in the notch necks (hinge
    elements within r/2 of the thinnest section; the peak anywhere, at re-entrant corners
    and coupled-face edges, is in ``mesh["von_mises_max_anywhere_Pa"]``); ``mesh``: statistics.
    """

    design: dict[str, float]
    level: int
    across_t: float
    solver: str
    pzt_modes: str
    actuation_stiffness: np.ndarray
    transmission: np.ndarray
    frequencies: np.ndarray
    mode_platform: np.ndarray
    von_mises_max: np.ndarray
    sigma_allowed: float
    stroke: float
    pzt_resolution: float
    mesh: dict[str, Any]
    n_dofs: int
    wall_seconds: float
    peak_memory_bytes: int
    timings: dict[str, float]
    #: with ``solve_stage3d(..., keep_fields=True)``: the solid, the DOF locations and the mode shapes
    #: (not saved to JSON)
    fields: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    @property
    def amplification(self) -> np.ndarray:
        """Output translation along each limb's axis per unit input [-], (3,)."""
        return np.array([self.transmission[k, k] for k in range(3)])

    @property
    def workspace_edge(self) -> float:
        """Edge of the workspace cube at full stroke [m]: A Q (mean over the limbs)."""
        return float(np.mean(self.amplification) * self.stroke)

    @property
    def resolution(self) -> float:
        """Platform resolution [m]: A times the PZT resolution."""
        return float(np.mean(self.amplification) * self.pzt_resolution)

    def parasitic_at_full_stroke(self, limb: int = 1) -> dict[str, float]:
        """Platform motion when PZT ``limb`` (0, 1, 2; default 1, the y axis) moves by its
        full stroke: translations u_x, u_y, u_z [m], rotations theta_x.. [rad]."""
        limb = v.whole("limb", limb, 0, 2)
        q = self.transmission[:, limb] * self.stroke
        return dict(zip(MOTIONS, (float(x) for x in q)))

    @property
    def stress_ok(self) -> bool:
        """True when the largest von Mises stress at full stroke is below sigma_y / n_a."""
        return bool(np.max(self.von_mises_max) <= self.sigma_allowed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; keys carry their units."""
        return {
            "design": self.design, "level": self.level, "elements_across_t": self.across_t,
            "solver": self.solver, "pzt_in_modes": self.pzt_modes,
            "actuation_stiffness_N_per_m": self.actuation_stiffness.tolist(),
            "amplification": self.amplification.tolist(),
            "transmission_platform_u_m_theta_rad_per_m_input": self.transmission.tolist(),
            "workspace_edge_m": self.workspace_edge, "resolution_m": self.resolution,
            "parasitic_at_full_stroke": {f"limb{k}": {(n + ("_m" if n.startswith("u") else "_rad")): val
                                                      for n, val in self.parasitic_at_full_stroke(k).items()}
                                         for k in range(3)},
            "frequencies_Hz": self.frequencies.tolist(),
            "mode_platform_u_m_theta_rad": self.mode_platform.tolist(),
            "von_mises_max_at_full_stroke_Pa": self.von_mises_max.tolist(),
            "sigma_allowed_Pa": self.sigma_allowed, "stroke_m": self.stroke,
            "pzt_resolution_m": self.pzt_resolution, "mesh": self.mesh, "n_dofs": self.n_dofs,
            "wall_seconds": self.wall_seconds, "peak_memory_bytes": self.peak_memory_bytes,
            "timings_s": self.timings,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Stage3DResult":
        return cls(design=dict(d["design"]), level=int(d["level"]), across_t=float(d["elements_across_t"]),
                   solver=d["solver"], pzt_modes=d["pzt_in_modes"],
                   actuation_stiffness=np.array(d["actuation_stiffness_N_per_m"]),
                   transmission=np.array(d["transmission_platform_u_m_theta_rad_per_m_input"]),
                   frequencies=np.array(d["frequencies_Hz"]),
                   mode_platform=np.array(d["mode_platform_u_m_theta_rad"]),
                   von_mises_max=np.array(d["von_mises_max_at_full_stroke_Pa"]),
                   sigma_allowed=float(d["sigma_allowed_Pa"]), stroke=float(d["stroke_m"]),
                   pzt_resolution=float(d["pzt_resolution_m"]), mesh=dict(d["mesh"]),
                   n_dofs=int(d["n_dofs"]), wall_seconds=float(d["wall_seconds"]),
                   peak_memory_bytes=int(d["peak_memory_bytes"]), timings=dict(d["timings_s"]))

    def save(self, path) -> None:
        """Write :meth:`to_dict` as JSON to the file ``path`` atomically (no partial file on failure)."""
        from .._io import write_json_atomic

        write_json_atomic(path, self.to_dict())

    @classmethod
    def load(cls, path) -> "Stage3DResult":
        """Read a result written by :meth:`save` (ParameterError for any other file, naming the
        reason: a design field missing or not finite, a frequency, stress or stiffness not finite
        and > 0, a matrix of the wrong shape, a stroke other than the design's)."""
        from .._io import read_json_result

        def build(d: dict[str, Any]) -> "Stage3DResult":
            res = cls.from_dict(d)
            _check_result(res)
            return res

        return read_json_result(path, "a Stage3DResult written by save()", build)

    def to_pandas(self):
        """One row per limb (stiffness, amplification, parasitic motion at full stroke,
        peak stress) as a pandas DataFrame (needs pandas)."""
        pd = require("pandas", "pandas", "Stage3DResult.to_pandas()")

        rows = []
        for k in range(3):
            row = {"limb": k, "actuation_stiffness_N_per_m": self.actuation_stiffness[k],
                   "amplification": self.amplification[k], "von_mises_max_Pa": self.von_mises_max[k]}
            row.update({(n + ("_m" if n.startswith("u") else "_rad")): val
                        for n, val in self.parasitic_at_full_stroke(k).items()})
            rows.append(row)
        return pd.DataFrame(rows).set_index("limb")


    def write_vtu(self, path: str | os.PathLike) -> Path:
        """Write the fields kept by ``solve_stage3d(..., keep_fields=True)`` as one VTU file
        (VTK XML unstructured grid, for ParaView; written with meshio, atomically).

        The mesh: the vertices [m] and the corner tetrahedra of the quadratic mesh (the P2
        mid-edge values are left out: each tetrahedron is drawn linear between its vertices).
        Point data (:data:`VTU_POINT_DATA`): ``displacement_pzt<k>`` (3,) [m], the field when
        PZT k (1, 2, 3) moves by its full stroke, the other two springs of k_pzt;
        ``von_mises_pzt<k>`` [Pa] of that field, each vertex the mean over the elements that
        share it; ``mode<j>`` (3,) the j-th mode shape, mass-normalised [m kg^-1/2].  Cell
        data: ``region`` (the index into ``fields["solid"].region_names``: 0 platform, 1 hinge,
        2 body, 3 ground for the stage) and ``von_mises_max_pzt<k>`` [Pa], each element's largest vertex value.
        Field data: ``frequencies_Hz``.  The file is written whatever ``path``'s suffix.

        Parameters
        ----------
        path : str or path-like
            The file to write (its folder must exist).

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        ParameterError
            The result has no fields (it was not solved with ``keep_fields=True``, or it was
            read back from JSON).
        ImportError
            meshio is missing (``pip install "cpm3prc[fe]"``).
        """
        from .._io import publish, temp_beside

        if self.fields is None or "static" not in self.fields:
            raise ParameterError("result has no fields to write: run stage3d.solve_stage3d(..., keep_fields=True)")
        meshio = require("meshio", "fe", "VTU export (Stage3DResult.write_vtu)")
        target = Path(path)
        grid = vtu_mesh(self.fields, meshio)
        tmp = temp_beside(target, ".vtu")
        try:
            meshio.write(tmp, grid, file_format="vtu")
            _add_field_data(tmp, {"frequencies_Hz": self.frequencies})
            publish(tmp, target)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return target


#: The point-data arrays of :meth:`Stage3DResult.write_vtu`, for three PZTs and six modes.
VTU_POINT_DATA = tuple([f"displacement_pzt{k}" for k in (1, 2, 3)] + [f"von_mises_pzt{k}" for k in (1, 2, 3)]
                       + [f"mode{j}" for j in range(1, 7)])


def kept_fields(model: Model, mode_shapes: np.ndarray, full_stroke: np.ndarray, von_mises_vertices: np.ndarray
                ) -> dict[str, Any]:
    """The fields :func:`solve_stage3d` keeps with ``keep_fields=True`` (``Stage3DResult.fields``):
    ``solid`` (the mesh and its regions), ``doflocs`` (3, n_dofs) [m], ``comp`` (n_dofs,) the
    component of each DOF, ``vertex_dofs`` (3, n_vertices) the DOF of each vertex and component,
    ``mode_shapes`` (n_dofs, n_modes) mass-normalised, ``static`` (n_dofs, 3) [m] each PZT's
    load case at full stroke and ``von_mises`` (n_elements, 4, 3) [Pa] at each element's
    vertices per load case."""
    return {"solid": model.solid, "doflocs": model.doflocs, "comp": model.comp, "mode_shapes": mode_shapes,
            "vertex_dofs": model._dofs.nodal_dofs, "static": full_stroke, "von_mises": von_mises_vertices}


def vtu_mesh(fields: dict[str, Any], meshio: Any) -> Any:
    """The ``meshio.Mesh`` of :meth:`Stage3DResult.write_vtu` from :func:`kept_fields` (SI)."""
    points, tets, point_data, cell_data = field_arrays(fields)
    return meshio.Mesh(points, [("tetra", tets)], point_data=point_data,
                       cell_data={k: [val] for k, val in cell_data.items()})


def field_arrays(fields: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray],
                                                   dict[str, np.ndarray]]:
    """The arrays of :meth:`Stage3DResult.write_vtu` from :func:`kept_fields`: the vertices
    (n, 3) [m], the corner tetrahedra (m, 4), the point data and the cell data (SI)."""
    solid = fields["solid"]
    nd = np.asarray(fields["vertex_dofs"])
    nv = nd.shape[1]
    tets = np.asarray(solid.mesh.t[:4].T, dtype=np.int64)  # corner vertices (MeshTet2 holds mid-nodes too)
    points = np.asarray(solid.mesh.doflocs[:, :nv].T, dtype=float)
    static, shapes, vm = fields["static"], fields["mode_shapes"], fields["von_mises"]
    share = np.bincount(tets.ravel(), minlength=nv).astype(float)
    point_data: dict[str, np.ndarray] = {}
    for k in range(static.shape[1]):
        point_data[f"displacement_pzt{k + 1}"] = static[:, k][nd].T
    for k in range(static.shape[1]):
        summed = np.bincount(tets.ravel(), weights=vm[:, :, k].ravel(), minlength=nv)
        point_data[f"von_mises_pzt{k + 1}"] = summed / np.maximum(share, 1.0)
    for j in range(shapes.shape[1]):
        point_data[f"mode{j + 1}"] = shapes[:, j][nd].T
    cell_data = {"region": np.asarray(solid.region, dtype=np.int32)}
    for k in range(static.shape[1]):
        cell_data[f"von_mises_max_pzt{k + 1}"] = vm[:, :, k].max(axis=1)
    return points, tets, point_data, cell_data


def _add_field_data(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Add VTK ``FieldData`` arrays (whole-dataset values, ASCII) to a VTU file written by meshio,
    whose writer drops ``field_data`` (its reader, and ParaView's, read them)."""
    block = "".join(f'<DataArray type="Float64" Name="{name}" NumberOfTuples="{np.size(a)}" format="ascii">'
                    + " ".join(repr(float(x)) for x in np.ravel(a)) + "</DataArray>" for name, a in arrays.items())
    text = path.read_bytes()
    tag = b"<UnstructuredGrid>"
    if tag not in text:  # pragma: no cover - meshio's own layout
        raise OSError(f"unexpected VTU layout written by meshio in {str(path)!r}")
    path.write_bytes(text.replace(tag, tag + f"\n<FieldData>{block}</FieldData>".encode(), 1))


def _peak_rss() -> int:
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


_DESIGN_FIELDS = ("a", "b", "l", "l1", "l2", "l3", "t", "r", "w", "E", "nu", "rho", "k_pzt", "stroke", "amplification")


def _design_dict(p) -> dict[str, float]:
    return {k: float(getattr(p, k)) for k in _DESIGN_FIELDS}


def _check_result(res: Stage3DResult) -> None:
    """Refuse a loaded result that :func:`solve_stage3d` cannot have made (ParameterError, the reason)."""
    missing = [k for k in _DESIGN_FIELDS if k not in res.design]
    if missing:
        raise ParameterError(f"its design lacks the field(s) {', '.join(missing)}")
    for k in _DESIGN_FIELDS:
        x = res.design[k]
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x) or (k != "nu" and x <= 0):
            raise ParameterError(f"its design's {k} = {x!r} is not a finite positive number (SI)")
    n = len(res.frequencies) if res.frequencies.ndim == 1 else -1
    shapes = {"actuation_stiffness_N_per_m": (res.actuation_stiffness, (3,), True),
              "transmission_platform_u_m_theta_rad_per_m_input": (res.transmission, (6, 3), False),
              "frequencies_Hz": (res.frequencies, (n,), True),
              "mode_platform_u_m_theta_rad": (res.mode_platform, (6, n), False),
              "von_mises_max_at_full_stroke_Pa": (res.von_mises_max, (3,), True)}
    for key, (arr, shape, positive) in shapes.items():
        if n < 1 or arr.shape != shape or arr.dtype.kind not in "iuf":
            raise ParameterError(f"its {key} has shape {arr.shape} ({arr.dtype}), not {shape} numbers")
        bad = ~np.isfinite(arr) | ((arr <= 0) if positive else False)
        if bad.any():
            raise ParameterError(f"its {key} holds {float(arr[bad][0])!r}: every entry must be finite"
                                 + (" and > 0" if positive else ""))
    for key, x in (("sigma_allowed_Pa", res.sigma_allowed), ("stroke_m", res.stroke),
                   ("pzt_resolution_m", res.pzt_resolution)):
        if not (np.isfinite(x) and x > 0):
            raise ParameterError(f"its {key} = {x!r} is not finite and > 0")
    if not np.isclose(res.stroke, res.design["stroke"], rtol=1e-9, atol=0.0):
        raise ParameterError(f"its stroke_m = {res.stroke!r} is not its design's stroke {res.design['stroke']!r} m")


def _stage_model(geom, solid: Solid, *, mass: bool = True, pattern: Any = None, analysis: Any = None) -> Model:
    """The stage's boundary conditions on its mesh (:func:`solve_stage3d`, Notes): the six fixing holes'
    walls clamped; each PZT's contact face tied to a master at the contact point, its axes x
    along the PZT (free: the spring k_pzt is added by the caller), y out of the lever's plane
    and the rotations held, z across the axis in the plane free."""
    clamps = [f"hole:{h.name}" for h in geom.holes]
    couplings = [(f"pzt:{seat.limb}", seat.contact, np.array([0.0, np.inf, 0.0, np.inf, np.inf, np.inf]),
                  np.linalg.matrix_power(_solid.CYCLE, seat.limb)) for seat in geom.pzt]
    return Model(solid, clamps, couplings, mass=mass, pattern=pattern, analysis=analysis)


def solve_stage3d(params, level: int | None = None, layout=None, *, geometry=None, solver: str = "direct",
                  n_modes: int = 6, pzt_modes: str = "free", n_a: float = SAFETY_FACTOR,
                  memory_fraction: float = 0.8, keep_fields: bool = False,
                  body_stiffness_factor: float | dict[str, float] = 1.0,
                  progress: Callable[[str], None] | None = None, reuse: StageReuse | None = None) -> Stage3DResult:
    """3D FE analysis of the whole stage (the paper's ANSYS check, Secs. 3.2, 5.2, 7.3).

    Parameters
    ----------
    params : CPMParameters
        The design (SI); its solid is :func:`cpm3prc.solid.build` ``(params, layout)``.
    level : int, optional
        Mesh level 0 .. :data:`cpm3prc.fem.mesh.STAGE_MAX_LEVEL` (``STAGE_ACROSS_T[level]``
        elements across t); default :data:`cpm3prc.fem.mesh.STAGE_DEFAULT_LEVEL`.
    layout : Layout, optional
        The dimensions the paper does not give (:class:`cpm3prc.solid.Layout`; default its own).
    geometry : StageGeometry, optional
        The solid already built (instead of ``params`` and ``layout``).
    solver : str
        ``"direct"`` (default: PARDISO when ``pypardiso`` is installed, else SuperLU),
        ``"pardiso"``, ``"superlu"`` or ``"amg"``; the result records the one used.
    n_modes : int
        number of natural frequencies [-], 1 .. 20.
    pzt_modes : str
        ``"free"`` (the mechanism alone, as :func:`cpm3prc.compliance.stage.modes` and the
        paper's modal results) or ``"spring"`` (each PZT a spring of k_pzt).
    n_a : float
        safety factor of Eq. 24 [-] for the allowed stress sigma_y / n_a.
    memory_fraction : float
        refuse (before meshing) a model whose estimated memory exceeds this
        fraction of the available memory [-], 0 < memory_fraction <= 1.
    keep_fields : bool
        keep the mesh, each load case's displacement and von Mises stress at full stroke and
        the full mode shapes in ``result.fields`` (:func:`kept_fields`), for
        :meth:`Stage3DResult.write_vtu`, :func:`cpm3prc.plot.fe_mode_shapes` and
        :mod:`cpm3prc.plot.view3d`.
    body_stiffness_factor : float or dict
        multiply E of every body but the hinges [-] (a diagnostic: 100 makes the links nearly
        rigid, as the compliance network assumes), or of the regions named in a dict
        (``"platform"``, ``"body"``: links and blocks, ``"ground"``: the fixing blocks); default 1.
    progress : callable, optional
        Called with the name of each of the :data:`STAGE_STEPS` as it finishes (``"mesh"``,
        ``"assembly"``, ``"static"``, ``"modes"``): the CLI's progress bar.

    Returns
    -------
    Stage3DResult

    Raises
    ------
    ParameterError
        Invalid input, or a model estimated larger than ``memory_fraction`` of the available
        memory (before meshing).
    FESolveError
        The mesh or a solve failed.

    Notes
    -----
    Boundary conditions: the walls of the six fixing holes clamped; each PZT's contact
    face on its input block tied to a rigid master at the contact point: along the PZT
    axis a spring of k_pzt to ground (free for the PZT that is driven), held out of the
    lever's plane and in rotation, free across the axis in the lever's plane -- the
    stack's guide as in :mod:`cpm3prc.compliance.stage` (ASSUMPTIONS["PZT"]); the platform free.

    One factorisation serves everything: with K0 the stiffness with all PZTs free
    axially and B the three axial master DOFs, the response with springs k on the others
    is Phi (I + k C)^-1 e_i, Phi = K0^-1 B, C = B^T Phi (Woodbury identity).
    """
    t_start = time.perf_counter()
    require_fe(gmsh=True)
    level = STAGE_DEFAULT_LEVEL if level is None else level
    level = v.whole("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    v.choice("solver", solver, SOLVERS)
    v.choice("pzt_modes", pzt_modes, ("free", "spring"))
    n_modes = v.whole("n_modes", n_modes, 1, 20)
    n_a = float(v.positive("n_a (safety factor)", n_a, ""))
    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    p = geom.params
    est = stage_size(p, level, geometry=geom)
    require_memory("level (stage mesh level)", level, est["n_dofs"], est["memory_bytes"], fraction=memory_fraction,
                   detail=f" ({est['tetrahedra']} tetrahedra)")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    factors = (dict(body_stiffness_factor) if isinstance(body_stiffness_factor, dict)
               else {k: body_stiffness_factor for k in BODY_REGIONS})
    for k, f in factors.items():
        v.choice("body_stiffness_factor key", k, BODY_REGIONS)
        v.positive(f"body_stiffness_factor[{k}]", f, "")
    if reuse is not None and not isinstance(reuse, StageReuse):
        raise ParameterError(f"reuse must be a cpm3prc.fem.reuse.StageReuse, got {type(reuse).__name__}")
    solid, reuse_info = (None, {"reuse": "fresh"}) if reuse is None else reuse.solid_for(geom, level)
    morphed = solid is not None
    if solid is None:
        solid = stage_mesh(p, level, geometry=geom, record_nodes=reuse is not None)
    for k, f in factors.items():
        solid.E[solid.region_names.index(k)] *= float(f)
    timings["mesh"] = time.perf_counter() - t0
    if progress is not None:
        progress("mesh")
    t0 = time.perf_counter()
    base = reuse.base if (reuse is not None and morphed) else None
    model = _stage_model(geom, solid, mass=True, pattern=None if base is None else base.pattern,
                         analysis=None if base is None else base.solver)
    timings["assembly"] = time.perf_counter() - t0
    if progress is not None:
        progress("assembly")
    t0 = time.perf_counter()
    B = np.column_stack([model.master_load(f"pzt:{k}", np.r_[geom.pzt[k].axis, 0, 0, 0]) for k in range(3)])
    sol = model.solve(B, solver=solver)
    Phi = sol.u  # full fields for a unit force along each PZT axis, all PZTs free
    C = np.array([[float(geom.pzt[i].axis @ sol.master[f"pzt:{i}"][:3, j]) for j in range(3)] for i in range(3)])
    timings["static"] = time.perf_counter() - t0
    if progress is not None:
        progress("static")
    # platform nodes
    pdofs = model.region_dofs("platform")
    loc = model.doflocs
    comp_dofs = [pdofs[model.comp[pdofs] == c] for c in range(3)]
    order = [np.lexsort(np.round(loc[:, cd] * 1e9)) for cd in comp_dofs]
    cd = [c[o] for c, o in zip(comp_dofs, order)]
    xp = loc[:, cd[0]]

    def platform_motion(u):
        U = np.vstack([u[cd[0]], u[cd[1]], u[cd[2]]])
        return rigid_fit(xp, U, geom.reference_point)

    # the necks: hinge elements within r/2 of their hinge's centre along its link (the notch
    # root stress of Eq. 24); the peak over the whole mesh also sits at re-entrant corners
    # (blank meets block) and at the coupled PZT faces' edges, where it is mesh-dependent
    hinge_els = solid.elements_of("hinge")
    cent = solid.mesh.p[:, solid.mesh.t[:, hinge_els]].mean(axis=1)
    hc = np.array([h.centre for h in geom.hinges])
    near = np.argmin(((cent.T[:, None, :] - hc[None]) ** 2).sum(axis=2), axis=1)
    along = np.array([h.along for h in geom.hinges])[near]
    neck_els = hinge_els[np.abs(np.einsum("ij,ij->i", cent.T - hc[near], along)) < 0.5 * p.r]
    stiffness = np.empty(3)
    transmission = np.empty((6, 3))
    full_stroke = np.empty((model.n_dofs, 3))  # the field of each load case at full stroke [m]
    for i in range(3):
        k_springs = np.full(3, p.k_pzt)
        k_springs[i] = 0.0
        coef = np.linalg.solve(np.eye(3) + np.diag(k_springs) @ C, np.eye(3)[:, i])
        u = Phi @ coef
        delta = float(C[i] @ coef)
        stiffness[i] = 1.0 / delta
        transmission[:, i] = platform_motion(u) / delta
        full_stroke[:, i] = u * (p.stroke / delta)
    vm_fields = von_mises(model, full_stroke)  # (n_elements, 4, 3) at the vertices [Pa], all load cases at once
    vm = vm_fields[neck_els].max(axis=(0, 1))
    vm_all = vm_fields.max(axis=(0, 1))
    timings["post"] = time.perf_counter() - t0 - timings["static"]
    t0 = time.perf_counter()
    if pzt_modes == "spring":  # each PZT a spring of k_pzt along its axis (the master's local x)
        model.add_springs({f"pzt:{k}": [p.k_pzt, 0.0, 0.0, 0.0, 0.0, 0.0] for k in range(3)})
    start = (base.modal_start(model.n_q, n_modes) if base is not None and reuse is not None
             and reuse.modes_from_previous else None)
    modal = model.modes(n_modes, solver=solver, start=start)
    mode_platform = np.column_stack([platform_motion(modal.shapes[:, j]) for j in range(n_modes)])
    timings["modes"] = time.perf_counter() - t0
    if progress is not None:
        progress("modes")
    mesh_stats = {"tetrahedra": solid.n_elements, "vertices": int(solid.mesh.nvertices),
                  "tetrahedra_in_hinges": int(np.sum(solid.region == 1)),
                  "tetrahedra_in_platform": int(np.sum(solid.region == 0)),
                  "elements_across_t": STAGE_ACROSS_T[level], "body_size_m": solid.info["body_size_m"],
                  "curved": bool(solid.info["curved"]), "estimated_n_dofs": est["n_dofs"],
                  "estimated_memory_bytes": est["memory_bytes"],
                  "factor_bytes": model.factor_bytes,
                  "von_mises_max_anywhere_Pa": vm_all.tolist(), **reuse_info,
                  "modes_from_previous_design": start is not None,
                  "symbolic_factorisation_reused": bool(getattr(model._solvers.get("direct"), "reused_analysis",
                                                                False))}
    fields_kept = kept_fields(model, modal.shapes, full_stroke, vm_fields) if keep_fields else None
    if reuse is not None:  # the base for the next design: this fresh mesh, or this model's analysis
        if morphed:
            reuse.keep(model)
        else:
            reuse.remember(solid, level, geom, model)
    return Stage3DResult(design=_design_dict(p), level=level, across_t=STAGE_ACROSS_T[level], solver=modal.solver,
                      pzt_modes=pzt_modes, actuation_stiffness=stiffness, transmission=transmission,
                      frequencies=modal.frequencies, mode_platform=mode_platform, von_mises_max=vm,
                      sigma_allowed=p.sigma_y / n_a, stroke=p.stroke, pzt_resolution=p.pzt_resolution,
                      mesh=mesh_stats, n_dofs=model.n_dofs, wall_seconds=time.perf_counter() - t_start,
                      peak_memory_bytes=_peak_rss(), timings=timings, fields=fields_kept)


def _stage_summary(params, level: int, solver: str = "direct") -> Stage3DResult:
    """One design's FE result (without fields: what check_many returns per design)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the lever warning of designs with l1/l2 != A_p
        return solve_stage3d(params, level, solver=solver)


@dataclass(frozen=True)
class Stage3DChecks(_SequenceABC):
    """The 3D FE results of many designs (:func:`check_many`), in the order given (frozen).

    A sequence of :class:`Stage3DResult` (``checks[k]``, ``len``, iteration), with one table
    of them all (:meth:`to_pandas`), JSON files (:meth:`save` / :meth:`load`) and a Jupyter repr.
    """

    results: tuple[Stage3DResult, ...]

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, k):
        return self.results[k]

    def __iter__(self) -> Iterator[Stage3DResult]:
        return iter(self.results)

    def rows(self) -> list[dict[str, Any]]:
        """One dict per design (SI, keys carry their units): its hinge t, r, w [m], the mean
        actuation stiffness [N/m] and amplification [-], the workspace edge [m], the lowest
        frequency [Hz], the peak neck stress at full stroke [Pa] and whether it is allowed."""
        out = []
        for k, res in enumerate(self.results):
            row: dict[str, Any] = {"design": k, **{f"{n}_m": res.design[n] for n in ("a", "b", "l", "l1", "l3",
                                                                                     "t", "r", "w")}}
            row.update({"level": res.level, "actuation_stiffness_N_per_m": float(np.mean(res.actuation_stiffness)),
                        "amplification": float(np.mean(res.amplification)), "workspace_edge_m": res.workspace_edge,
                        "frequency_1_Hz": float(res.frequencies[0]),
                        "von_mises_max_Pa": float(np.max(res.von_mises_max)), "stress_ok": res.stress_ok,
                        "wall_seconds": res.wall_seconds})
            out.append(row)
        return out

    def to_pandas(self):
        """:meth:`rows` as a pandas DataFrame indexed by design (needs pandas)."""
        pd = require("pandas", "pandas", "Stage3DChecks.to_pandas()")

        return pd.DataFrame(self.rows()).set_index("design")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``{"results": [Stage3DResult.to_dict(), ...]}``."""
        return {"results": [r.to_dict() for r in self.results]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Stage3DChecks":
        return cls(tuple(Stage3DResult.from_dict(r) for r in d["results"]))

    def save(self, path) -> None:
        """Write :meth:`to_dict` as JSON to the file ``path`` atomically."""
        from .._io import write_json_atomic

        write_json_atomic(path, self.to_dict())

    @classmethod
    def load(cls, path) -> "Stage3DChecks":
        """Read checks written by :meth:`save` (ParameterError for any other file)."""
        from .._io import read_json_result

        return read_json_result(path, "Stage3DChecks written by save()", cls.from_dict)

    def __repr__(self) -> str:
        return f"Stage3DChecks({len(self.results)} designs)"

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("design", "t [mm]", "k [N/mm]", "A [-]", "f1 [Hz]",
                                                 "peak stress [MPa]", "stress ok"))
        body = "".join(
            f"<tr><td>{r['design']}</td><td>{r['t_m'] * 1e3:.3g}</td><td>{r['actuation_stiffness_N_per_m'] / 1e3:.4g}"
            f"</td><td>{r['amplification']:.4g}</td><td>{r['frequency_1_Hz']:.4g}</td>"
            f"<td>{r['von_mises_max_Pa'] / 1e6:.4g}</td><td>{'yes' if r['stress_ok'] else 'NO'}</td></tr>"
            for r in self.rows())
        return f"<b>Stage3DChecks</b>: 3D FE of {len(self)} designs<table><tr>{head}</tr>{body}</table>"


def check_many(designs: Sequence[Any], client=None, level: int = STAGE_DEFAULT_LEVEL,
               solver: str = "direct") -> Stage3DChecks:
    """3D FE check of many designs (e.g. an optimiser's output or a Pareto front).

    Parameters
    ----------
    designs : sequence of CPMParameters
    client : distributed.Client, optional
        When given, each design runs as one task on the cluster (``client.map``; results
        gathered in order); otherwise one after the other in this process.
    level : int
        mesh level of :func:`solve_stage3d` (checked before anything runs).
    solver : str
        one of :data:`cpm3prc.fem.solvers.SOLVERS` (as :func:`solve_stage3d`).

    Returns
    -------
    Stage3DChecks
        The :class:`Stage3DResult` of each design (without fields), in the order given;
        ``.to_pandas()`` tabulates them, one row per design.
    """
    from ..params import CPMParameters

    level = v.whole("level (stage mesh level)", level, 0, STAGE_MAX_LEVEL)
    v.choice("solver", solver, SOLVERS)
    designs = list(designs)
    for k, d in enumerate(designs):
        if not isinstance(d, CPMParameters):
            raise ParameterError(f"designs[{k}] must be a CPMParameters, got {type(d).__name__}")
    if client is None:
        return Stage3DChecks(tuple(_stage_summary(d, level, solver) for d in designs))
    futures = client.map(_stage_summary, designs, level=level, solver=solver, pure=False)
    return Stage3DChecks(tuple(client.gather(futures)))


def compare_network(params, level: int | None = None, *, hinge_state: PlaneState | None = None,
                    fe: Stage3DResult | None = None) -> dict[str, Any]:
    """Network (:func:`cpm3prc.compliance.stage.analyse`) against the 3D FE on the same geometry.

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    level : int, optional
        Mesh level of :func:`solve_stage3d` (default its own); unused when ``fe`` is given.
    hinge_state : str, optional
        The network's ``"plane_stress"`` or ``"plane_strain"`` (default: its own default,
        plane strain for the exact hinges).
    fe : Stage3DResult, optional
        The 3D FE result of ``params`` already computed (else it is computed).

    Returns
    -------
    dict
        Actuation stiffness [N/m] and amplification [-] of both (means over the three
        limbs) and their relative gaps network/FE - 1.
    """
    from ..compliance import stage as _stage

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = _stage.analyse(params, hinge_state=hinge_state)
        fe = solve_stage3d(params, level) if fe is None else fe
    k_n, k_f = float(np.mean(net.actuation_stiffness)), float(np.mean(fe.actuation_stiffness))
    a_n, a_f = float(np.mean(net.amplification)), float(np.mean(fe.amplification))
    return {"design": _design_dict(params), "level": fe.level, "hinge_state": net.hinge_state,
            "stiffness_network_N_per_m": k_n, "stiffness_fe3d_N_per_m": k_f, "stiffness_gap": k_n / k_f - 1.0,
            "amplification_network": a_n, "amplification_fe3d": a_f, "amplification_gap": a_n / a_f - 1.0}


def reduced(params, hinge_level: int = 1, layout=None, *, geometry=None, links: str | None = None):
    """Reduced model: the compliance network of :mod:`cpm3prc.compliance.stage` with every notch
    hinge's 6x6 stiffness taken from the 3D solid of one hinge instead of beam theory.

    All the stage's hinges share t, r, w, so one 3D hinge solve (<= 30 s) serves all 39.  This
    is the superelement reduction of the 3D model at the hinges (each hinge condensed to its
    two faces, the bodies to beam frames); docs/fe3d.md compares it with the full 3D model.

    Parameters
    ----------
    params : CPMParameters
        The design (SI).
    hinge_level : int
        Level [-] of :func:`cpm3prc.fem.hinge3d.solve_hinge3d`, 0 .. ``HINGE_MAX_LEVEL``.
    layout : Layout, optional
        The dimensions the paper does not give (:class:`cpm3prc.solid.Layout`).
    geometry : StageGeometry, optional
        The solid already built, instead of ``params`` and ``layout``.
    links : str, optional
        The network's bodies, one of :data:`cpm3prc.compliance.stage.LINKS` (default
        :data:`cpm3prc.compliance.stage.DEFAULT_LINKS`, as :func:`cpm3prc.compliance.stage.analyse`).

    Returns
    -------
    StageResult
        :class:`cpm3prc.compliance.stage.StageResult`, hinge_model ``"fe3d_level<k>"``.
    """
    from ..compliance import stage as _stage

    links = _stage.DEFAULT_LINKS if links is None else links
    v.choice("links", links, _stage.LINKS)
    geom = _solid.resolve(params, layout, geometry, stacklevel=3)
    p = geom.params
    h = solve_hinge3d(p.E, p.nu, p.t, p.r, p.w, level=hinge_level)
    Kh = np.linalg.inv(h.compliance)  # [u; theta], the network's order too (cpm3prc._rigid.MOTIONS)
    Kh = 0.5 * (Kh + Kh.T)
    stiffness, transmission, compliance = _stage.solve(geom, Kh, links)
    return _stage.StageResult(hinge_model=f"fe3d_level{hinge_level}", hinge_state="3d", links=links,
                              actuation_stiffness=stiffness, transmission=transmission,
                              platform_compliance=compliance, stroke=p.stroke)
