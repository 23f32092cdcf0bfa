"""3D finite elements (cpm3prc.fem.fe3d, extra [fe]): analytic checks at small sizes, the
hinge catalogue entry, the stage model at its coarsest level, bad input."""

import json
import warnings

import numpy as np
import pytest

import skfem  # in the "test" extra: a missing install must fail, not skip
from skfem.models.elasticity import lame_parameters, linear_elasticity

from cpm3prc.fem import fe3d
from cpm3prc.compliance import hinges
from cpm3prc.errors import ParameterError

E, NU = 70e9, 0.3


def _beam(L, b, h, n):
    mesh = fe3d.box_mesh(L, b, h, n)
    root = mesh.facets_satisfying(lambda x: np.isclose(x[0], 0.0))
    tip = mesh.facets_satisfying(lambda x: np.isclose(x[0], L))
    solid = fe3d.Solid(mesh, np.zeros(mesh.t.shape[1], int), ("beam",), {"root": root, "tip": tip},
                       np.array([E]), np.array([NU]), np.array([2700.0]))
    return mesh, solid


def test_block_assembly_equals_scikit_fem_forms():
    mesh = fe3d.box_mesh(0.02, 0.004, 0.005, (3, 1, 2))
    for m in (mesh, skfem.MeshTet2.from_mesh(mesh)):
        region = np.arange(m.t.shape[1]) % 2
        solid = fe3d.Solid(m, region, ("a", "b"), {}, np.array([70e9, 200e9]), np.array([0.3, 0.25]),
                           np.array([2700.0, 7800.0]))
        K, M = fe3d._assemble_p2(skfem, m, solid, 3, True, chunk=7)
        e = skfem.ElementVector(skfem.ElementTetP2())
        K_ref = M_ref = 0
        for k, (Ek, nuk, rho) in enumerate([(70e9, 0.3, 2700.0), (200e9, 0.25, 7800.0)]):
            b = skfem.Basis(m, e, elements=np.nonzero(region == k)[0], intorder=3)
            K_ref = K_ref + skfem.asm(linear_elasticity(*lame_parameters(Ek, nuk)), b)

            @skfem.BilinearForm
            def mass(u, v, w, rho=rho):
                return rho * skfem.helpers.dot(u, v)

            M_ref = M_ref + skfem.asm(mass, b)
        assert abs(K - K_ref).max() <= 1e-12 * abs(K_ref).max()
        assert abs(M - M_ref).max() <= 1e-12 * abs(M_ref).max()


def test_the_direct_solvers_agree_and_refuse_an_unheld_model():
    """PARDISO (Cholesky, the default when pypardiso is installed) and SuperLU give the same
    cantilever; a model free to move rigidly is refused by both with FESolveError."""
    import platform

    if platform.machine() not in ("x86_64", "AMD64"):  # [fe] installs MKL PARDISO on x86-64 only
        pytest.importorskip("pypardiso")
    import pypardiso  # noqa: F401  (in [test] on x86-64: a missing install must fail there)

    L, b, h = 0.02, 0.002, 0.003
    _mesh, solid = _beam(L, b, h, (10, 2, 2))
    model = fe3d.Model(solid, ["root"], [("tip", np.array([L, b / 2, h / 2]), np.zeros(6), np.eye(3))])
    F = model.master_load("tip", np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    assert model.solve(F).solver == "pardiso"  # "direct" prefers PARDISO
    sols = {s: model.solve(F, solver=s) for s in ("pardiso", "superlu")}
    assert {s.solver for s in sols.values()} == {"pardiso", "superlu"}
    np.testing.assert_allclose(sols["pardiso"].u, sols["superlu"].u, rtol=0, atol=1e-9 * np.abs(sols["superlu"].u).max())
    free = fe3d.Model(solid, [], [])
    for s in ("pardiso", "superlu"):
        with pytest.raises(fe3d.FESolveError, match="not held"):
            free.solve(np.ones(free.n_q), solver=s)
    # pinned off the origin: translations held, free to turn about the pin -- a rotation plus
    # a translation, in no single one of the six basis motions
    pin = np.array([0.0, b / 2, h / 2])
    pinned = fe3d.Model(solid, [], [("root", pin, np.array([np.inf] * 3 + [0.0] * 3), np.eye(3))])
    with pytest.raises(fe3d.FESolveError, match="not held"):
        pinned.solve(pinned.master_load("root", np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])))
    with pytest.raises(ParameterError, match="pardiso"):
        model.solve(F, solver="cholmod")


def test_cantilever_tip_stiffness_against_timoshenko():
    """Uniform shear traction P/A on the tip face, deflection = work-conjugate mean of u_z;
    Timoshenko: P L^3 / (3 E I) + P L / (kappa G A), Cowper's kappa = 10(1+nu)/(12+11nu)."""
    L, b, h = 0.2, 0.01, 0.01
    mesh, solid = _beam(L, b, h, (40, 2, 2))
    model = fe3d.Model(solid, ["root"], mass=True)
    fb = skfem.FacetBasis(mesh, model.basis.elem, facets=solid.faces["tip"], intorder=3)

    @skfem.LinearForm
    def shear(v, w):
        return v[2] / (b * h)

    f = skfem.asm(shear, fb)
    u = model.solve(model.P.T @ f).u[:, 0]
    I, A, G = b * h**3 / 12, b * h, E / (2 * (1 + NU))
    kappa = 10 * (1 + NU) / (12 + 11 * NU)
    timoshenko = L**3 / (3 * E * I) + L / (kappa * G * A)
    assert abs(float(f @ u) / timoshenko - 1) < 0.01
    # and the first bending frequency against Euler-Bernoulli, 1.8751^2 sqrt(EI/(rho A L^4)) / 2 pi
    f1 = model.modes(2).frequencies[0]
    eb = 1.87510407**2 / (2 * np.pi) * np.sqrt(E * I / (2700.0 * A * L**4))
    assert abs(f1 / eb - 1) < 0.01


def test_rigid_fit_recovers_a_rigid_motion(rng):
    x = rng.random((3, 40))
    U, th = np.array([1e-6, -2e-6, 3e-6]), np.array([1e-4, 2e-4, -3e-4])
    c = np.array([0.5, 0.5, 0.5])
    u = U[:, None] + np.cross(th, (x - c[:, None]).T).T
    np.testing.assert_allclose(fe3d.rigid_fit(x, u, c), np.r_[U, th], rtol=1e-10, atol=1e-18)


def _k_rot_gap(t, r, w, modulus, level):
    res = fe3d.hinge(E, NU, t, r, w, level=level)
    C = hinges.compliance_matrix("exact_euler_bernoulli", modulus, NU, t, r, w, at="centre")
    return C[3, 3] / res.compliance[3, 3] - 1.0, res


def test_thin_narrow_hinge_against_exact_euler_bernoulli_with_E():
    """t/(2r) = 0.02, w = t: plane stress, E."""
    t, r = 0.04e-3, 1e-3
    gap, res = _k_rot_gap(t, r, t, E, level=2)
    assert abs(gap) < 0.03, gap
    C = res.compliance
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-12 * np.abs(C).max())
    assert np.all(np.linalg.eigvalsh(C / np.sqrt(np.outer(np.diag(C), np.diag(C)))) > 0)


def test_thin_wide_hinge_against_exact_euler_bernoulli_with_plane_strain_modulus():
    """t/(2r) = 0.02, w = 50 t: E / (1 - nu^2)."""
    t, r = 0.04e-3, 1e-3
    gap, _ = _k_rot_gap(t, r, 50 * t, E / (1 - NU**2), level=0)
    assert abs(gap) < 0.03, gap


@pytest.mark.xfail(strict=True, reason="measured: at t/(2r) = 0.05 the 3D FE (level 3) is 3.3 % softer than "
                   "the exact Euler-Bernoulli k_rot (2D plane stress FE converged: 3.7 %); plane sections "
                   "overestimate a notch's stiffness by ~0.75 t/(2r); the gap passes 3 % only for t/(2r) < 0.04")
def test_thin_narrow_hinge_at_beta_0_05_against_exact_euler_bernoulli():
    t, r = 0.1e-3, 1e-3
    gap, _ = _k_rot_gap(t, r, t, E, level=3)
    assert abs(gap) < 0.03, gap


def test_hinge_catalogue_entry_and_bad_input():
    C = fe3d.hinge_compliance("fe3d_level0", 71.7e9, 0.33, 1.19e-3, 2.97e-3, 10e-3)
    eb = hinges.compliance_matrix("exact_euler_bernoulli", 71.7e9, 0.33, 1.19e-3, 2.97e-3, 10e-3, at="centre")
    assert C.shape == (6, 6)
    # the working axis and the axial entry within 10 % of beam theory; torsion much stiffer
    # than the thin-strip formula (the short, wide neck's warping is restrained by its blocks)
    assert abs(C[3, 3] / eb[3, 3] - 1) < 0.10
    assert abs(C[2, 2] / eb[2, 2] - 1) < 0.10
    assert C[5, 5] < 0.5 * eb[5, 5]
    with pytest.raises(ParameterError, match="level"):
        fe3d.hinge(E, NU, 1e-3, 3e-3, 1e-2, level=fe3d.HINGE_MAX_LEVEL + 1)
    with pytest.raises(ParameterError, match="unknown"):
        fe3d.hinge_compliance("fe3d_fine", E, NU, 1e-3, 3e-3, 1e-2)
    with pytest.raises(ParameterError, match="t "):
        fe3d.hinge(E, NU, 7e-3, 3e-3, 1e-2)


def test_stage_refuses_bad_levels_and_too_large_models_before_meshing(monkeypatch):
    from cpm3prc import TABLE2

    with pytest.raises(ParameterError, match="level"):
        fe3d.stage(TABLE2, level=fe3d.STAGE_MAX_LEVEL + 1)
    with pytest.raises(ParameterError, match="level"):
        fe3d.stage(TABLE2, level=-1)

    def no_mesh(*a, **k):  # pragma: no cover - must not be reached
        raise AssertionError("meshed before refusing")

    monkeypatch.setattr(fe3d, "stage_mesh", no_mesh)
    monkeypatch.setattr(fe3d, "available_memory", lambda: 2**28)  # 256 MiB
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ParameterError, match=r"unknowns .* GiB estimated"):
            fe3d.stage(TABLE2, level=0)


# --- the whole stage at the coarsest level (check_many: a small design, thick hinges) ---

def _small(a=60e-3):
    from cpm3prc import TABLE2

    return TABLE2.replace(t=2e-3, r=2e-3, w=10e-3, a=a, l1=a, l2=a / 2)


def _table2():
    from cpm3prc import TABLE2

    return TABLE2.replace(l2=TABLE2.l1 / 2)


STEPS_SEEN: list = []


@pytest.fixture(scope="module")
def small_stage():
    """Table 2 (l2 = l1/2) at the coarsest level (~1 min); records the progress steps."""
    return fe3d.stage(_table2(), level=0, progress=STEPS_SEEN.append)


def test_stage_reports_each_step_to_its_progress_callback(small_stage):
    assert STEPS_SEEN == list(fe3d.STAGE_STEPS)


def test_symmetric_stage_has_three_equal_pzt_stiffnesses(small_stage):
    k = small_stage.actuation_stiffness
    assert np.all(k > 0)
    assert np.ptp(k) / np.mean(k) < 0.01, k
    A = small_stage.amplification
    assert np.ptp(A) / np.mean(A) < 0.01, A
    f = small_stage.frequencies
    assert f.shape == (6,) and np.all(np.diff(f) >= 0) and f[0] > 1.0
    # the parasitic motion of the driven axis is its output; the rest is small beside it
    par = small_stage.parasitic_at_full_stroke(1)
    assert abs(par["u_y"]) == pytest.approx(A[1] * small_stage.stroke, rel=1e-9)
    assert abs(par["u_x"]) < 0.2 * abs(par["u_y"]) and abs(par["u_z"]) < 0.2 * abs(par["u_y"])
    assert small_stage.n_dofs > 0 and small_stage.mesh["tetrahedra_in_hinges"] > 0
    assert small_stage.wall_seconds > 0 and small_stage.peak_memory_bytes > 2**20


def test_stage_hinges_are_structured_blocks_of_exactly_counted_tetrahedra(small_stage):
    """Every notch hinge is a transfinite block of n_arc x n_t x n_w cells, 6 tetrahedra each:
    the count stage_size predicts is the mesh's, exactly; the whole estimate is within 5 %."""
    P = _table2()
    div = fe3d.hinge_divisions(P.t, P.r, P.w, fe3d.STAGE_ACROSS_T[0])
    assert div["tetrahedra"] == 6 * div["n_arc"] * div["n_t"] * div["n_w"]
    est = fe3d.stage_size(P, 0)
    assert small_stage.mesh["tetrahedra_in_hinges"] == est["tetrahedra_in_hinges"] == 39 * div["tetrahedra"]
    assert abs(est["n_dofs"] / small_stage.n_dofs - 1) < 0.05, (est["n_dofs"], small_stage.n_dofs)


def test_stage_hinge_mesh_agrees_with_the_structured_hinge_solver():
    """Table 2's hinge meshed as in the stage (hinge_block: the transfinite block and the graded
    unstructured end blocks) at the default stage level against fe3d.hinge at its finest level,
    both with end blocks of modulus E: the working-axis stiffness within 2 %."""
    from cpm3prc import TABLE2

    P = TABLE2
    block = fe3d.hinge_block(P.E, P.nu, P.t, P.r, P.w, level=fe3d.STAGE_DEFAULT_LEVEL)
    ref = fe3d.hinge(P.E, P.nu, P.t, P.r, P.w, level=fe3d.HINGE_MAX_LEVEL, block_stiffness_factor=1.0)
    assert abs(block.k_rot / ref.k_rot - 1) < 0.02, (block.k_rot, ref.k_rot)
    assert block.ny == fe3d.STAGE_ACROSS_T[fe3d.STAGE_DEFAULT_LEVEL]


def test_stage_result_round_trips_json_and_pandas(small_stage, tmp_path):
    path = tmp_path / "fe.json"
    small_stage.save(path)
    back = fe3d.FE3DResult.load(path)
    np.testing.assert_array_equal(back.actuation_stiffness, small_stage.actuation_stiffness)
    np.testing.assert_array_equal(back.frequencies, small_stage.frequencies)
    assert back.parasitic_at_full_stroke(2) == small_stage.parasitic_at_full_stroke(2)
    data = json.loads(path.read_text())
    assert {"actuation_stiffness_N_per_m", "frequencies_Hz", "parasitic_at_full_stroke"} <= set(data)
    df = small_stage.to_pandas()
    assert list(df.index) == [0, 1, 2] and "actuation_stiffness_N_per_m" in df


def test_network_and_3d_fe_on_the_same_geometry(small_stage):
    """Self-consistency on the small design: report the gaps (docs/fe3d.md tabulates them)."""
    cmp = fe3d.compare_network(_table2(), fe=small_stage)
    assert abs(cmp["amplification_gap"]) < 0.10, cmp
    assert np.isfinite(cmp["stiffness_gap"])


def test_reduced_model_matches_the_full_3d_model_at_the_coarsest_level(small_stage):
    """The reduction at the hinges (network frames + each hinge's 6x6 from the 3D solid of one
    hinge) against the full 3D model of Table 2 at level 0: measured +4.4 % in stiffness,
    -0.6 % in amplification (docs/fe3d.md); the issue asks for a match at a coarse level."""
    red = fe3d.reduced(_table2())
    assert red.links == "frames" and red.hinge_model == "fe3d_level1"
    k_gap = np.mean(red.actuation_stiffness) / np.mean(small_stage.actuation_stiffness) - 1.0
    a_gap = np.mean(red.amplification) / np.mean(small_stage.amplification) - 1.0
    assert abs(k_gap) < 0.10 and abs(a_gap) < 0.03, (k_gap, a_gap)
    with pytest.raises(ParameterError, match="links"):
        fe3d.reduced(_table2(), links="beams")


@pytest.mark.xfail(
    strict=True,
    reason="measured at level 0 on Table 2 (l2 = l1/2) with the structured-hinge mesh: network (links='frames', "
    "plane strain) 126.7 N/mm against the 3D FE's 114.85 N/mm, +10.3 % (plane stress +0.7 %); over seven designs "
    "the plane-strain gap is +4.5 % to +22.3 %, within 10 % for three (docs/fe3d.md)",
)
def test_network_actuation_stiffness_within_10_percent_of_the_3d_fe(small_stage):
    cmp = fe3d.compare_network(_table2(), fe=small_stage)
    assert abs(cmp["stiffness_gap"]) <= 0.10, cmp


def test_table1_stage_fits_this_machine():
    """With structured hinge blocks Table 1 (hinges 32 t wide, t = 0.5 mm) fits: level 0 is
    about 0.73 M unknowns (the isotropic mesh needed 3.7 M, ~131 GiB)."""
    from cpm3prc import TABLE1

    need = fe3d.stage_size(TABLE1, 0)["memory_bytes"]
    budget = 24 * 2**30  # this project's machines: 24 GiB (a fixed budget, not the host's free memory)
    assert need <= 0.8 * budget, need


def test_cli_fe_refuses_bad_level_and_leaves_no_file_when_the_solve_fails(monkeypatch, tmp_path, capsys):
    from cpm3prc.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["fe", "--design", "table2", "--level", str(fe3d.STAGE_MAX_LEVEL + 1)])
    assert exc.value.code == 2

    def fail(*a, **k):
        raise fe3d.FESolveError("meshing the stage at level 0 failed: test")

    monkeypatch.setattr(fe3d, "stage", fail)
    out = tmp_path / "fe.json"
    assert main(["fe", "--design", "table2", "--out", str(out), "--quiet"]) == 3
    assert not out.exists()
    assert "failed" in capsys.readouterr().err


def test_check_many_on_a_local_cluster_of_two_workers():
    from distributed import Client, LocalCluster

    designs = [_small(), _small(70e-3)]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        out = fe3d.check_many(designs, client=client, level=0)
    assert len(out) == 2
    assert [d["design"]["a"] for d in out] == pytest.approx([60e-3, 70e-3])
    for d in out:
        k = np.array(d["actuation_stiffness_N_per_m"])
        assert np.all(k > 0) and np.ptp(k) / np.mean(k) < 0.05
        assert len(d["frequencies_Hz"]) == 6
    with pytest.raises(ParameterError, match="level"):
        fe3d.check_many(designs, level=fe3d.STAGE_MAX_LEVEL + 1)


def test_reproduce_rows_carry_ids_units_and_paper_values(small_stage, monkeypatch):
    """The rows' plumbing, with the Table 2 result of the fixture (the real run is the
    lead's `cpm3prc reproduce --fe3d`); Table 1 refused here, as a machine too small for it would."""
    from cpm3prc.paper import PUBLISHED

    def fake(params, level=None, **k):
        if params.t < 1e-3:  # Table 1's 0.5 mm hinges
            raise ParameterError("level (stage mesh level) = 0 is too large for this machine")
        return small_stage

    monkeypatch.setattr(fe3d, "stage", fake)
    rows = {r["id"]: r for r in fe3d.reproduce_rows(level=0)}
    assert set(rows) == {"fe3d_table1_actuation_stiffness", "fe3d_table1_natural_frequency",
                         "fe3d_table2_actuation_stiffness", "fe3d_table2_natural_frequency",
                         "fe3d_table2_workspace_edge", "fe3d_table2_parasitic_ux", "fe3d_table2_parasitic_uz"}
    assert rows["fe3d_table1_actuation_stiffness"]["value"] is None
    assert "too large" in rows["fe3d_table1_natural_frequency"]["note"]
    k = rows["fe3d_table2_actuation_stiffness"]
    assert k["unit"] == "N/mm" and k["paper"] == PUBLISHED["fea_table2_actuation_stiffness"].value
    assert k["value"] == pytest.approx(np.mean(small_stage.actuation_stiffness) / 1e3)
    assert rows["fe3d_table2_workspace_edge"]["value"] == pytest.approx(small_stage.workspace_edge * 1e6)
    assert rows["fe3d_table2_parasitic_uz"]["unit"] == "um"
    assert all(r["kind"] == "fe3d" for r in rows.values())


def test_the_safety_factor_has_one_value():
    """fe3d's default n_a is the design problem's (Sec. 7, Eq. 24): one value, two layers."""
    from cpm3prc.design.problem import Problem

    assert fe3d.N_A == Problem.model_fields["n_a"].default
