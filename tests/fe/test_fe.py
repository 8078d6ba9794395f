"""FE model against answers known independently (closed-form beam theory)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from flexsim.link import analytic
from flexsim import config
from flexsim.fe import eigen
from flexsim import fe
from flexsim.link import bare_section, moment_constant, patch_section

BARE = config.load(overrides=["patches=[]"])
ONE_PATCH = config.load(overrides=["patches=[{start_m=0.30, k_L=0.0, k_A=0.0}]"])


def _bare_modes(n_elements, n_modes=4):
    model = fe.assemble(BARE, BARE.beam.length_m / n_elements)
    return eigen.natural_frequencies(model.M, model.K, n_modes)[0]


def _analytic(n_modes=4):
    s = bare_section(BARE)
    return analytic.clamped_free_omega(s.ei_nm2, s.rho_a_kg_m, BARE.beam.length_m, n_modes)


def test_beta_l_roots_are_the_textbook_values():
    # Printed values of beta_n L to 6 decimals (Blevins; errata); our roots are solved, not typed.
    np.testing.assert_allclose(analytic.clamped_free_beta_l(4),
                               [1.875104, 4.694091, 7.854757, 10.995541], atol=6e-7)


@pytest.mark.parametrize("n_elements", [20, 40, 80])
def test_bare_beam_modes_within_0_01_percent(n_elements):
    # Issue 2's bound: 1e-4 relative at >= 20 elements. At 20 elements the h^4 error of mode 4
    # is ~6e-5 (test below), so 1e-4 is met with margin, not by luck.
    np.testing.assert_allclose(_bare_modes(n_elements), _analytic(), rtol=1e-4)


def test_hermite_frequency_error_converges_as_h4():
    # Cubic Hermite elements for a 4th-order operator: eigenvalue error O(h^(2(p+1-m))) = O(h^4)
    # with p = 3, m = 2; the same for frequencies. Halving h must divide the error by ~16.
    # Modes 2-4 at 10 -> 20 elements are in the asymptotic range (mode 1's error at 20 elements is
    # near round-off and is excluded). Band [3.7, 4.3] allows the pre-asymptotic drift seen at
    # 5 -> 10 elements while excluding h^2 or h^6 behaviour.
    exact = _analytic()
    e10 = _bare_modes(10) / exact - 1
    e20 = _bare_modes(20) / exact - 1
    assert np.all(e10 > 0) and np.all(e20 > 0)  # Rayleigh-Ritz: from above
    rate = np.log2(e10[1:] / e20[1:])
    assert np.all((rate > 3.7) & (rate < 4.3)), rate


def test_static_tip_load_is_exact():
    # Hermite cubics contain the exact cubic deflection of a tip load: the FE answer is exact up to
    # round-off. With 10 elements cond(K) ~ 1e6, so 1e-9 relative leaves a wide round-off margin.
    model = fe.assemble(BARE, BARE.beam.length_m / 10)
    f = np.zeros(model.n_dof)
    f[model.tip_w] = 1.0
    d = model.static(f)
    s = bare_section(BARE)
    expected = analytic.tip_load_deflection(1.0, s.ei_nm2, BARE.beam.length_m)
    assert d[model.tip_w] == pytest.approx(expected, rel=1e-9)


def test_constant_voltage_bends_only_the_patch_at_cV_over_EI():
    # A patch at voltage V applies equal and opposite end moments cV: inside the patch the bending
    # moment is cV, so curvature cV / EI_patch; outside it is zero. Exact for Hermite elements
    # (piecewise-constant curvature is representable); 1e-9 relative is round-off.
    model = fe.assemble(ONE_PATCH)
    volts = 150.0
    d = model.static(model.patch_force_per_volt[0] * volts)
    x = np.linspace(0.0, 1.0, 2001)
    _, _, curvature = model.deflection(d, x)
    expected = moment_constant(ONE_PATCH) * volts / patch_section(ONE_PATCH).ei_nm2
    start, end = ONE_PATCH.patch_intervals()[0]
    inside = (x > start + 1e-6) & (x < end - 1e-6)
    outside = (x < start - 1e-6) | (x > end + 1e-6)
    np.testing.assert_allclose(curvature[inside], expected, rtol=1e-9)
    assert np.max(np.abs(curvature[outside])) < 1e-9 * expected


def test_mass_and_stiffness_symmetric_positive_definite():
    model = fe.assemble(config.load())
    for mat in (model.M, model.K):
        np.testing.assert_allclose(mat, mat.T, rtol=0, atol=1e-14 * np.abs(mat).max())
        np.linalg.cholesky(mat)  # raises unless positive definite


def test_mesh_conforms_to_patches_and_is_near_uniform():
    cfg = config.load()
    h = cfg.beam.length_m / cfg.sim.fe_elements
    mesh = fe.assemble(cfg).mesh
    for s, e in cfg.patch_intervals():
        mesh.node_index(s), mesh.node_index(e)  # raises if not a node
    assert mesh.lengths_m.max() <= h * (1 + 1e-12)
    # Between breakpoints elements are equal; a piece of length Lp gets ceil(Lp/h) elements, so
    # none is shorter than half of h unless its piece is (no piece here is shorter than 0.05 m).
    assert mesh.lengths_m.min() > 0.5 * h
    assert np.all(mesh.element_patch[(mesh.nodes_m[:-1] >= 0.21 - 1e-12)
                                     & (mesh.nodes_m[1:] <= 0.26 + 1e-12)] == 0)


def test_hub_coupling_mass_and_stiffness_on_a_quadratic_field():
    # w = x^2 (phi = 2x) is admissible (clamped root) and reproduced exactly by cubic Hermite
    # interpolation, so A^T d = int rhoA x^3, d^T M d = int rhoA x^4 and d^T K d = int EI (2)^2
    # hold exactly. rhoA and EI are piecewise constant (steel; steel + PZT on the patches), so
    # the integrals are closed-form sums over the pieces. D = int rhoA x^2 likewise.
    cfg = config.load()
    model = fe.assemble(cfg)
    bare, cov = bare_section(cfg), patch_section(cfg)
    L = cfg.beam.length_m

    def integral(prop_bare, prop_cov, power):
        total = prop_bare * L ** (power + 1) / (power + 1)
        for s, e in cfg.patch_intervals():
            total += (prop_cov - prop_bare) * (e ** (power + 1) - s ** (power + 1)) / (power + 1)
        return total

    x = model.mesh.nodes_m[1:]
    d = np.ravel(np.column_stack([x**2, 2 * x]))
    assert model.A @ d == pytest.approx(integral(bare.rho_a_kg_m, cov.rho_a_kg_m, 3), rel=1e-12)
    assert d @ model.M @ d == pytest.approx(integral(bare.rho_a_kg_m, cov.rho_a_kg_m, 4), rel=1e-12)
    # d^T K d cancels products of size EI/h^3 * x^2 ~ 1e5 down to ~0.16: round-off ~1e-9.
    assert d @ model.K @ d == pytest.approx(4 * integral(bare.ei_nm2, cov.ei_nm2, 0), rel=1e-8)
    assert model.D == pytest.approx(integral(bare.rho_a_kg_m, cov.rho_a_kg_m, 2), rel=1e-12)


def test_geometric_stiffness_gives_southwell_coefficient():
    # First-order perturbation: d(omega_1^2)/d(Omega^2) = int P phi'^2 / int rhoA phi^2 with the
    # exact mode shape phi and P = rhoA (L^2 - x^2) / 2: computed here by quadrature, independent
    # of the FE matrices. (Flapwise Southwell coefficient, ~1.193 for zero hub radius.) The FE
    # value at Omega = 0.1 rad/s includes O(Omega^2) curvature of omega^2(Omega^2), ~1e-4.
    s = bare_section(BARE)
    L = BARE.beam.length_m
    bl = analytic.clamped_free_beta_l(1)[0]
    sig = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))

    def phi(x, der=0):
        z = bl * x / L
        terms = {0: (math.cosh(z) - math.cos(z), math.sinh(z) - math.sin(z)),
                 1: (math.sinh(z) + math.sin(z), math.cosh(z) - math.cos(z))}[der]
        return (bl / L) ** der * (terms[0] - sig * terms[1])

    num = quad(lambda x: s.rho_a_kg_m * (L**2 - x**2) / 2 * phi(x, 1) ** 2, 0, L)[0]
    den = quad(lambda x: s.rho_a_kg_m * phi(x) ** 2, 0, L)[0]
    model = fe.assemble(BARE)
    w0 = eigen.natural_frequencies(model.M, model.K, 1)[0][0]
    rate = 0.1
    w = eigen.natural_frequencies(model.M, model.K + rate**2 * model.K_sigma, 1)[0][0]
    assert (w**2 - w0**2) / rate**2 == pytest.approx(num / den, rel=1e-3)


def test_feedback_damping_power_is_the_lyapunov_rate():
    # v^T C v must equal c k_A (b.v)^2 + c k_L (b.v)(l.v) summed over patches: the negative of
    # the PZT power in (2.44)/(2.46) with the dissipative sign (errata: (2.51) as printed is not).
    cfg = config.load()
    model = fe.assemble(cfg)
    rng = np.random.default_rng(0)
    k_L, k_A = rng.uniform(0, 1e4, 3), rng.uniform(0, 1e4, 3)
    C = model.feedback_damping(k_L, k_A)
    for _ in range(5):
        v = rng.normal(size=model.n_dof)
        sa, sl = model.b @ v, model.l @ v
        expected = model.c_nm_per_v * np.sum(k_A * sa**2 + k_L * sa * sl)
        assert v @ C @ v == pytest.approx(expected, rel=1e-10)
    assert not np.allclose(C, C.T)  # the L part makes it non-symmetric
    A_only = model.feedback_damping(np.zeros(3), k_A)
    assert np.linalg.eigvalsh(0.5 * (A_only + A_only.T)).min() > -1e-12 * np.abs(A_only).max()
