"""Reuse between the 3D FE checks of nearby designs (cpm3prc.fem.reuse, the reduced stiffness of
cpm3prc.fem.elasticity, the PARDISO analysis and the subspace iteration of cpm3prc.fem.solvers;
extra [fe]): the pieces on small models, and a morphed stage mesh against a fresh one at level 0."""

import json
from pathlib import Path

import numpy as np
import pytest

import skfem  # noqa: F401  (in the "test" extra: a missing install must fail, not skip)

from cpm3prc.errors import ParameterError
from cpm3prc.fem import elasticity, mesh, solvers
from cpm3prc.fem.reuse import StageReuse

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "fe3d_results"


def _beam_model(n=(8, 2, 2)):
    L, b, h = 0.02, 0.002, 0.003
    box = mesh.box_mesh(L, b, h, n)
    root = box.facets_satisfying(lambda x: np.isclose(x[0], 0.0))
    tip = box.facets_satisfying(lambda x: np.isclose(x[0], L))
    solid = elasticity.Solid(box, np.zeros(box.t.shape[1], int), ("beam",), {"root": root, "tip": tip},
                             np.array([70e9]), np.array([0.3]), np.array([2700.0]))
    return elasticity.Model(solid, ["root"], [("tip", np.array([L, 0.0, 0.0]), np.array([0, 0, 0, 0, 0, 1e3]),
                                               np.eye(3))], mass=True)


def test_the_reduced_matrices_are_p_transpose_a_p_on_a_fixed_pattern():
    """Kq and Mq (with the masters' block stored whole) equal P^T K P (+ the spring) and P^T M P."""
    model = _beam_model()
    P = model.P
    Kref = (P.T @ model.K @ P).toarray()
    col = model.master_cols["tip"][5]
    Kref[col, col] += 1e3
    assert np.abs(model.Kq.toarray() - Kref).max() <= 1e-12 * np.abs(Kref).max()
    Mref = (P.T @ model.M @ P).toarray()
    assert np.abs(model.Mq.toarray() - Mref).max() <= 1e-12 * np.abs(Mref).max()


def test_subspace_iteration_gives_arpacks_modes():
    """From a perturbed start (as a nearby design's modes are), the block subspace iteration
    finds ARPACK's six lowest eigenvalues to its tolerance."""
    model = _beam_model()
    ref = model.modes(6)
    rng = np.random.default_rng(1)
    start = model.last_subspace + 0.05 * np.abs(model.last_subspace).max() * rng.standard_normal(
        model.last_subspace.shape)
    start = np.column_stack([start, rng.standard_normal((model.n_q, 6))])
    got = model.modes(6, start=start)
    assert np.allclose(got.frequencies, ref.frequencies, rtol=1e-8, atol=0.0)
    with pytest.raises(solvers.FESolveError):
        solvers.subspace_modes(lambda b: b, model.Kq, model.Mq, 6, start[:, :3], tol=1e-8)


def test_pardiso_keeps_the_analysis_of_the_same_pattern_only():
    pytest.importorskip("pypardiso")
    K = _beam_model().Kq
    first = solvers.PardisoSolver(K)
    K2 = K.copy()
    K2.data = K2.data * 1.5
    second = solvers.PardisoSolver(K2, reuse=first)
    assert second.reused_analysis
    F = np.ones((K.shape[0], 1))
    x = second.solve(F)[0]
    assert np.linalg.norm(K2 @ x - F) <= 1e-9 * np.linalg.norm(F)
    other = solvers.PardisoSolver(_beam_model((9, 2, 2)).Kq, reuse=second)
    assert not other.reused_analysis


def test_stage_reuse_refuses_bad_settings():
    with pytest.raises(ParameterError):
        StageReuse(min_quality_ratio=0.0)
    with pytest.raises(ParameterError):
        StageReuse(max_division_change=3)
    assert StageReuse().solid_for(None, 0)[1]["reuse"] == "fresh"  # no base yet: a fresh mesh


def _gap(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a, float) / np.asarray(b, float) - 1.0)))


@pytest.mark.tier2
def test_a_morphed_mesh_answers_as_a_fresh_mesh_within_the_discretisation_error():
    """Level 0: Table 2, then a nearby design (t + 2 %, r - 2 %, a + 1 mm) morphed from its mesh,
    against a fresh mesh of the nearby design.  Each quantity's gap is within level 0's
    discretisation error (level 0 against level 1, the saved Table 2 results)."""
    from cpm3prc import solid
    from cpm3prc.fem.stage3d import solve_stage3d
    from cpm3prc.presets import TABLE2_LEVER as p

    near = p.model_copy(update={"t": p.t * 1.02, "r": p.r * 0.98, "a": p.a + 1e-3})
    cache = StageReuse()
    first = solve_stage3d(p, 0, reuse=cache)
    morphed = solve_stage3d(near, 0, reuse=cache)
    fresh = solve_stage3d(near, 0)
    assert first.mesh["reuse"] == "fresh" and fresh.mesh["reuse"] == "fresh"
    assert morphed.mesh["reuse"] == "morphed", morphed.mesh.get("reuse_reason")
    assert morphed.mesh["symbolic_factorisation_reused"] and not morphed.mesh["modes_from_previous_design"]
    assert morphed.n_dofs == first.n_dofs  # the base's mesh, moved
    l0, l1 = (json.loads((RESULTS / f"stage_table2_level{k}.json").read_text()) for k in (0, 1))
    pairs = {"frequencies": ("frequencies_Hz", 6), "actuation_stiffness": ("actuation_stiffness_N_per_m", 3),
             "amplification": ("amplification", 3), "von_mises_max": ("von_mises_max_at_full_stroke_Pa", 3)}
    for name, (key, n) in pairs.items():
        disc = _gap(l0[key][:n], l1[key][:n])
        gap = _gap(getattr(morphed, name)[:n], getattr(fresh, name)[:n])
        assert gap <= disc, f"{name}: morphed vs fresh {gap:.2e} > level-0 discretisation error {disc:.2e}"
    # far designs and other levels get a fresh mesh, with the reason
    far = p.model_copy(update={"w": 2.0 * p.w})
    assert cache.solid_for(solid.build(far), 0)[0] is None
    assert "divisions" in cache.solid_for(solid.build(far), 0)[1]["reuse_reason"]
    assert "level" in cache.solid_for(solid.build(near), 1)[1]["reuse_reason"]
