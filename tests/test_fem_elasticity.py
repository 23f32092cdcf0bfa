"""3D linear elasticity on P2 tetrahedra (cpm3prc.fem.elasticity, its solvers and checks;
extra [fe]): analytic checks at small sizes, the solvers behind one interface, the springs."""

import numpy as np
import pytest

import skfem  # in the "test" extra: a missing install must fail, not skip
from skfem.models.elasticity import lame_parameters, linear_elasticity

from cpm3prc.errors import ParameterError
from cpm3prc.fem import elasticity, mesh, solvers
from cpm3prc.fem.checks import FESolveError

E, NU = 70e9, 0.3


def _beam(L, b, h, n):
    box = mesh.box_mesh(L, b, h, n)
    root = box.facets_satisfying(lambda x: np.isclose(x[0], 0.0))
    tip = box.facets_satisfying(lambda x: np.isclose(x[0], L))
    solid = elasticity.Solid(box, np.zeros(box.t.shape[1], int), ("beam",), {"root": root, "tip": tip},
                       np.array([E]), np.array([NU]), np.array([2700.0]))
    return box, solid


def test_block_assembly_equals_scikit_fem_forms():
    box = mesh.box_mesh(0.02, 0.004, 0.005, (3, 1, 2))
    for m in (box, skfem.MeshTet2.from_mesh(box)):
        region = np.arange(m.t.shape[1]) % 2
        solid = elasticity.Solid(m, region, ("a", "b"), {}, np.array([70e9, 200e9]), np.array([0.3, 0.25]),
                           np.array([2700.0, 7800.0]))
        K, M = elasticity._assemble_p2(skfem, m, solid, 3, True, chunk=7)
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
    model = elasticity.Model(solid, ["root"], [("tip", np.array([L, b / 2, h / 2]), np.zeros(6), np.eye(3))])
    F = model.master_load("tip", np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    assert model.solve(F).solver == "pardiso"  # "direct" prefers PARDISO
    sols = {s: model.solve(F, solver=s) for s in ("pardiso", "superlu")}
    assert {s.solver for s in sols.values()} == {"pardiso", "superlu"}
    np.testing.assert_allclose(sols["pardiso"].u, sols["superlu"].u, rtol=0, atol=1e-9 * np.abs(sols["superlu"].u).max())
    free = elasticity.Model(solid, [], [])
    for s in ("pardiso", "superlu"):
        with pytest.raises(FESolveError, match="not held"):
            free.solve(np.ones(free.n_q), solver=s)
    # pinned off the origin: translations held, free to turn about the pin -- a rotation plus
    # a translation, in no single one of the six basis motions
    pin = np.array([0.0, b / 2, h / 2])
    pinned = elasticity.Model(solid, [], [("root", pin, np.array([np.inf] * 3 + [0.0] * 3), np.eye(3))])
    with pytest.raises(FESolveError, match="not held"):
        pinned.solve(pinned.master_load("root", np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])))
    with pytest.raises(ParameterError, match="pardiso"):
        model.solve(F, solver="cholmod")


def test_cantilever_tip_stiffness_against_timoshenko():
    """Uniform shear traction P/A on the tip face, deflection = work-conjugate mean of u_z;
    Timoshenko: P L^3 / (3 E I) + P L / (kappa G A), Cowper's kappa = 10(1+nu)/(12+11nu)."""
    L, b, h = 0.2, 0.01, 0.01
    box, solid = _beam(L, b, h, (40, 2, 2))
    model = elasticity.Model(solid, ["root"], mass=True)
    fb = skfem.FacetBasis(box, model.basis.elem, facets=solid.faces["tip"], intorder=3)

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
    np.testing.assert_allclose(elasticity.rigid_fit(x, u, c), np.r_[U, th], rtol=1e-10, atol=1e-18)


def test_springs_added_later_equal_springs_built_in():
    """Model.add_springs (the public way to change the stiffness after building) gives the
    reduced stiffness, the solution and the modes of a model built with the same springs,
    and drops the solvers made on the old stiffness."""
    L, b, h = 0.02, 0.002, 0.003
    _box, solid = _beam(L, b, h, (6, 2, 2))
    tip = np.array([L, b / 2, h / 2])
    springs = np.array([2e5, 0.0, 3e5, 0.0, 40.0, 0.0])
    built = elasticity.Model(solid, ["root"], [("tip", tip, springs, np.eye(3))], mass=True)
    later = elasticity.Model(solid, ["root"], [("tip", tip, np.zeros(6), np.eye(3))], mass=True)
    F = later.master_load("tip", np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    soft = later.solve(F, solver="superlu").master["tip"]
    assert later.factor_bytes > 0
    later.add_springs({"tip": springs})
    assert later.factor_bytes == 0  # the factorisation of the old stiffness is gone
    assert abs(later.Kq - built.Kq).max() == 0.0
    stiff = later.solve(F, solver="superlu").master["tip"]
    np.testing.assert_array_equal(stiff, built.solve(F, solver="superlu").master["tip"])
    assert abs(stiff[0, 0]) < abs(soft[0, 0])
    np.testing.assert_allclose(later.modes(2, solver="superlu").frequencies,
                               built.modes(2, solver="superlu").frequencies, rtol=1e-10)
    with pytest.raises(ParameterError, match="no master named"):
        later.add_springs({"root": springs})
    with pytest.raises(ParameterError, match="springs"):
        later.add_springs({"tip": -springs})
    held = elasticity.Model(solid, ["root"], [("tip", tip, np.array([np.inf] + [0.0] * 5), np.eye(3))])
    with pytest.raises(ParameterError, match="held DOF"):
        held.add_springs({"tip": [1e5, 0, 0, 0, 0, 0]})


@pytest.mark.filterwarnings("ignore:Exited:UserWarning")  # LOBPCG's residuals on this tiny, slender beam
def test_every_solver_behind_one_interface_gives_the_same_cantilever():
    """make_solver by name: SuperLU and AMG-CG (and PARDISO where installed) solve the same
    loads and find the same lowest frequencies; a name outside SOLVERS is refused."""
    L, b, h = 0.02, 0.002, 0.003
    _box, solid = _beam(L, b, h, (10, 2, 2))
    model = elasticity.Model(solid, ["root"], [("tip", np.array([L, b / 2, h / 2]), np.zeros(6), np.eye(3))],
                             mass=True)
    F = np.column_stack([model.master_load("tip", e) for e in np.eye(6)[[1, 2]]])
    names = ["superlu", "amg"] + (["pardiso"] if solvers.have_pardiso() else [])
    sols = {s: model.solve(F, solver=s) for s in names}
    ref = sols["superlu"].u
    for s, sol in sols.items():
        assert sol.solver == s
        np.testing.assert_allclose(sol.u, ref, rtol=0, atol=1e-7 * np.abs(ref).max())
    assert len(sols["amg"].iterations) == 2 and all(k > 0 for k in sols["amg"].iterations)
    f = {s: model.modes(2, solver=s).frequencies for s in ("superlu", "amg")}
    np.testing.assert_allclose(f["amg"], f["superlu"], rtol=1e-4)
    with pytest.raises(ParameterError, match="'amg'"):
        solvers.make_solver("cg", model.Kq, model.near_null_space)
