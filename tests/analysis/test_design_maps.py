"""Design maps (Chapter 3): the reduced, batched, mode-tracked eigenvalues against known answers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexsim import config
from flexsim import fe
from flexsim.analysis.design import _newton, maps
from flexsim.fe import eigen

CFG = config.defaults()


def _model(x):
    return fe.assemble(maps.single_patch_config(CFG, x))


def _hand(omega, beta, ell=0.0, rb=0.0, rl=0.0, c=1.0, residual=False):
    """A ModalPatches written by hand: one mode (or a few), one patch."""
    omega = np.atleast_1d(np.asarray(omega, float))
    B = np.atleast_1d(np.asarray(beta, float))[:, None]
    L = np.broadcast_to(np.atleast_1d(np.asarray(ell, float)), B[:, 0].shape)[:, None]
    cut = 1e6 if residual else np.inf
    return maps.ModalPatches(omega, B, np.array(L), c, np.array([[rb]]), np.array([[rl]]),
                             np.zeros((1, 1)), cut)


def test_one_mode_hand_checkable_underdamped_and_overdamped():
    # One mode, no residual: lambda^2 + c beta^2 k_A lambda + omega^2 = 0.
    # omega = 2, beta = 1, c = 1, k_A = 1: lambda = -1/2 +- i sqrt(4 - 1/4).
    mp = _hand(2.0, 1.0)
    t = maps.tracked_modes(mp, [[0.0]], [[1.0]], 1)
    assert t.a[0, 0] == pytest.approx(-0.5, rel=1e-12)
    assert t.b[0, 0] == pytest.approx(np.sqrt(4 - 0.25), rel=1e-12)
    # k_A = 10 with omega = 1: lambda^2 + 10 lambda + 1 = 0, real roots -5 +- sqrt(24); the slower
    # one governs the decay and b = 0.
    mp = _hand(1.0, 1.0)
    t = maps.tracked_modes(mp, [[0.0]], [[10.0]], 1)
    assert bool(t.overdamped[0, 0])
    assert t.a[0, 0] == pytest.approx(-5 + np.sqrt(24), rel=1e-10)
    assert t.b[0, 0] == 0.0


def test_one_mode_with_residual_matches_the_cubic():
    # With the static residual: (lambda^2 + omega^2)(1 + eps lambda) + r lambda = 0, eps = c k_A rb,
    # r = c beta^2 k_A; roots by numpy.roots (an independent companion solve). The cubic's complex
    # pair is mode 1; its real root is the residual's relaxation.
    omega, beta, rb, k_A = 3.0, 0.7, 0.2, 2.0
    mp = _hand(omega, beta, rb=rb, residual=True)
    eps, r = k_A * rb, beta**2 * k_A
    roots = np.roots([eps, 1.0, omega**2 * eps + r, omega**2])
    pair = roots[roots.imag > 0][0]
    t = maps.tracked_modes(mp, [[0.0]], [[k_A]], 1)
    # Both are LAPACK eigen-solves of 3x3 companions: agreement to 1e-12 relative.
    assert t.a[0, 0] == pytest.approx(pair.real, rel=1e-12)
    assert t.b[0, 0] == pytest.approx(pair.imag, rel=1e-12)
    # The map kernel's Newton on the secular function finds the same root (converged to a step
    # of 1e-13 |lambda|; the cubic's companion solve has ~1e-15 relative round-off here).
    rr, ee = maps.secular_coefficients(mp, np.array([0.0]), np.array([k_A]))
    lam, done = _newton._newton(1j * omega, 0, mp.omega**2, rr[0], ee[0])
    assert done and abs(lam - pair) < 1e-12 * abs(pair)


def test_zero_gains_give_natural_frequencies_and_no_decay():
    dm = maps.design_map(CFG, positions_m=[0.21, 0.6], grid=3, progress=False)
    for i, x in enumerate(dm.positions_m):
        model = _model(x)
        omega, _ = eigen.natural_frequencies(model.M, model.K, 10)
        # The same matrices through eigh with another subset size: round-off of the generalised
        # problem, ~eps omega_max^2 / omega_k^2 in omega_k^2 (omega_max ~ 1e5 rad/s on this mesh),
        # seen 1.5e-7 relative on mode 1; 1e-6.
        np.testing.assert_allclose(dm.omega[i], omega, rtol=1e-6)
        np.testing.assert_array_equal(dm.a[i, 0, 0], 0.0)
        np.testing.assert_array_equal(dm.b[i, 0, 0], dm.omega[i])
    assert not dm.stable[:, 0, 0].any()  # a = 0 is not "a_k < 0": zero gains are infeasible


def test_small_gains_follow_first_order_perturbation():
    # For small damping, a_k = -(phi_k^T C phi_k) / 2 + O(C^2): an answer computed from the full FE
    # matrices, independent of the reduction. At c k = 7e-6 N m s/rad the second-order term is
    # ~1e-4 of the first; 1e-3 relative leaves margin.
    x, k = 0.47, 0.1
    model = _model(x)
    omega, phi = eigen.natural_frequencies(model.M, model.K, 10)
    C = model.feedback_damping([k], [k])
    first = -0.5 * np.einsum("ik,ij,jk->k", phi, C, phi)
    mp = maps.modal_patches(model, 12)
    t = maps.tracked_modes(mp, [[k]], [[k]], 10)
    np.testing.assert_allclose(t.a[0], first, rtol=1e-3)


# Points where the full damped_modes is trustworthy and the reduction is tested. (At the tip
# position with pure A-type gains the full 160-DOF pencil has |lambda|max ~ 1e9, and
# eigen.damped_modes' real-root threshold 1e-9 |lambda|max then calls mode 1 (b = 1.77 rad/s) real;
# that is a limitation of the full solver, not of the map.)
SAMPLES = [(0.1, 7500.0, 7500.0), (0.1, 1e4, 0.0), (0.47, 0.0, 1e4), (0.47, 2000.0, 500.0),
           (0.73, 6000.0, 6000.0), (0.9, 3000.0, 3000.0), (0.21, 100.0, 100.0)]


@pytest.mark.parametrize("x,k_L,k_A", SAMPLES)
def test_truncated_map_agrees_with_full_damped_modes(x, k_L, k_A):
    model = _model(x)
    omega, phi = eigen.natural_frequencies(model.M, model.K)
    full = eigen.damped_modes(model.M, model.feedback_damping([k_L], [k_A]), model.K, 10,
                              omega, phi)
    mp = maps.modal_patches(model, 12)
    t = maps.tracked_modes(mp, [[k_L]], [[k_A]], 10)
    lam_full = full.a + 1j * full.b
    lam = t.a[0] + 1j * t.b[0]
    err = np.abs(lam - lam_full) / np.abs(lam_full)
    # Static correction of the 148 truncated modes: the error grows with the mode number (the
    # quasi-static assumption is best far below omega_13 ~ 720 rad/s). Measured on these points:
    # modes 1-3 <= 3e-5, modes 1-10 <= 7e-3 (1e-2 at the strongly coupled L-type point 0.9 m,
    # k_L = 1e4, not sampled here). Tolerances 1e-4 and 1.5e-2: about 2-3x the measured worst.
    assert err[:3].max() < 1e-4
    assert err.max() < 1.5e-2
    # The decay rates of modes 1-3 themselves (a << b): within 2% or 1e-6 1/s.
    np.testing.assert_allclose(t.a[0, :3], full.a[:3], rtol=2e-2, atol=1e-6)
    assert (np.sign(t.a[0]) == np.sign(full.a)).all()


@pytest.fixture(scope="module")
def small_map():
    return maps.design_map(CFG, positions_m=[0.05, 0.06, 0.47, 0.48, 0.9], grid=41,
                           progress=False, workers=2)


# The compiled map against the batched eigvals reference (numpy.linalg.eigvals + track) at every
# point. Both find roots of the same characteristic function, Newton/Aberth converged to steps of
# 1e-13 |lambda|, LAPACK with a backward error ~1e-16 |A| amplified by the eigenvalue's condition
# number. Largest difference measured over the full default map (96 x 101^2 x 10, see
# scripts/check_design_map.py): 1.7e-10 relative, at small L-type gains where mode 1 is nearly
# undamped (|a| ~ 6e-4 1/s, b ~ 1.9 rad/s); 1e-8 relative leaves 60x margin and is the
# product's promise (issue 16).
MAP_RTOL = 1e-8


def _reference(mp, kl, ka, n_modes=10):
    KL, KA = (g.reshape(-1, 1) for g in np.meshgrid(kl, ka, indexing="ij"))
    return maps.tracked_modes(mp, KL, KA, n_modes)


def test_compiled_map_equals_batched_eigvals(small_map):
    assert small_map.eig_fraction < 1.0   # the compiled path was used
    shape = small_map.a.shape[1:]
    for i, x in enumerate(small_map.positions_m):
        t = _reference(maps.modal_patches(_model(x), 12), small_map.k_L, small_map.k_A)
        ref = (t.a + 1j * t.b).reshape(shape)
        got = small_map.a[i] + 1j * small_map.b[i]
        assert np.max(np.abs(got - ref) / np.abs(ref)) < MAP_RTOL
        np.testing.assert_array_equal(small_map.overdamped[i], t.overdamped.reshape(shape))
        # the masks the design is read from: (3.3) per mode and (3.4) at the report's 5 %
        stable = t.a.reshape(shape) < -maps.ROUNDOFF_RAD_S
        np.testing.assert_array_equal(small_map.stable[i], stable)
        chat = t.b.reshape(shape) >= 1.05 * small_map.omega[i]
        np.testing.assert_array_equal(small_map.with_chatter_tol(0.05).chatter[i], chat)


def _kernel(mp, kl, ka, K):
    N = kl.size * ka.size
    a, b, ovl = np.empty((N, K)), np.empty((N, K)), np.empty((N, K))
    over, status = np.empty((N, K), dtype=bool), np.empty(N, dtype=np.int8)
    _newton.map_position(mp.omega, mp.B[:, 0].copy(), mp.L[:, 0].copy(), mp.c, mp.Rl[0, 0],
                         mp.Rb[0, 0], mp.Mu[0, 0], mp.omega_cut, maps.ACCEPT_OVERLAP, kl, ka, K,
                         a, b, over, ovl, status)
    return a, b, over, ovl, status


def _check_paths(mp, kl, ka, K, least):
    # Each path of the kernel on its own points against the batched eigvals reference:
    # Newton where its roots are vouched for, else every root (by Newton per pair, or by
    # Aberth-Ehrlich) + greedy tracking, LAPACK (the reference itself) only where neither
    # certifies its roots. ``least``: points each path must have solved (not a vacuous check).
    a, b, over, ovl, status = _kernel(mp, kl, ka, K)
    t = _reference(mp, kl, ka, K)
    for path, need in zip((_newton.NEWTON, _newton.PAIRS, _newton.ABERTH), least):
        sel = status == path
        assert sel.sum() >= need
        if not sel.any():
            continue
        ref = t.a[sel] + 1j * t.b[sel]
        assert np.max(np.abs(a[sel] + 1j * b[sel] - ref) / np.abs(ref)) < MAP_RTOL
        np.testing.assert_array_equal(over[sel], t.overdamped[sel])
        # the same single-precision arithmetic on roots equal to ~1e-10: a few float32 ulps
        np.testing.assert_allclose(ovl[sel], t.overlap[sel], rtol=1e-5)
    assert (status == _newton.LAPACK).mean() < 0.01
    return over, status


@pytest.mark.parametrize("x", [0.0, 0.9])
def test_kernel_paths_each_match_the_reference(x):
    # With the patch at the hub modes 8-10 are mixed (overlap 0.74-0.87 in their own mode), so
    # Newton's roots are not vouched for at most points and every root is found; at 0.9 m
    # mostly Newton.
    _check_paths(maps.modal_patches(_model(x), 12), np.linspace(0.0, 1e4, 41),
                 np.linspace(0.0, 1e4, 41), 10, least=(9, 9, 0))


def test_kernel_overdamped_split_matches_the_reference():
    # Three hand-made modes with a residual and strong A-type damping of mode 1 (r_1 = k_A
    # against 2 omega_1 = 2): its pair splits into two real roots for k_A above ~2, and the
    # slower one (the overdamped twin rule of track) must be reported with b = 0.
    mp = _hand([1.0, 3.0, 6.0], [1.0, 0.5, 0.3], ell=[0.2, 0.1, -0.1], rb=0.01, rl=0.005,
               residual=True)
    over, status = _check_paths(mp, np.linspace(0.0, 0.5, 6), np.linspace(0.0, 10.0, 41), 3,
                                least=(10, 0, 10))
    assert over[status == _newton.ABERTH].any()


def test_pure_A_type_column_is_stable_everywhere(small_map):
    assert not small_map.pure_A_unstable.any()
    col = small_map.a[:, 0, :, :]   # k_L = 0 is index i_L = 0
    assert np.nanmax(col) <= maps.ROUNDOFF_RAD_S


def test_tracking_is_continuous_across_the_grid(small_map):
    # Between neighbouring grid points each mode's eigenvalue must move less than the distance to
    # any other tracked mode's eigenvalue at the neighbour: a swap would violate this.
    lam = small_map.a + 1j * small_map.b                                 # (P, GL, GA, K)
    for axis in (1, 2):
        here = np.moveaxis(lam, axis, 0)[:-1]
        there = np.moveaxis(lam, axis, 0)[1:]
        d = np.abs(here[..., :, None] - there[..., None, :])             # (..., K, K)
        K = d.shape[-1]
        own = d[..., np.arange(K), np.arange(K)]
        other = np.where(np.eye(K, dtype=bool), np.inf, d).min(axis=-1)
        over = np.moveaxis(small_map.overdamped, axis, 0)
        skip = over[:-1] | over[1:]                                      # real-root switches
        # Mode identity means something only where the eigenvectors are mostly one mode: strong
        # pure L-type feedback mixes modes 7-9 near the tip (overlaps 0.2-0.5), and there the
        # eigenvalues move by ~50 rad/s per grid step (k_L = 6500, k_A 0 -> 250 at 0.9 m moves
        # mode 9 from 365 to 413 rad/s, overlap 0.51 -> 0.85, a real move, not a swap). Judge the
        # points whose every tracked mode has overlap >= 0.6 at both neighbours.
        pure = np.moveaxis(small_map.overlap_min, axis, 0) >= 0.6
        skip |= ~(pure[:-1] & pure[1:])[..., None]
        assert (~skip).mean() > 0.9                                       # not a vacuous check
        assert np.all((own < other) | skip)


def test_l_type_can_destabilise_and_chatter_criterion_bites(small_map):
    # The thesis's premise (2.46): L-type feedback alone is not guaranteed stable. Pure L-type at
    # 5 cm from the hub: some mode unstable at some gain.
    assert small_map.unstable[0, :, 0, :].any()
    strict = small_map.with_chatter_tol(0.0)
    loose = small_map.with_chatter_tol(0.5)
    assert strict.feasible.sum() <= loose.feasible.sum()
    np.testing.assert_array_equal(loose.feasible, loose.all_stable & ~loose.chatter.any(-1))


@settings(max_examples=25, deadline=None)
@given(x=st.integers(0, 95), k_A=st.floats(1.0, 1e4), retained=st.integers(10, 14))
def test_a_type_feedback_never_destabilises(x, k_A, retained):
    # Lyapunov (2.44) in the reduced model: with k_L = 0 the storage |Omega q|^2/2 + |q'|^2/2
    # + c eps s^2 / (2 k_A) decays at rate c s^2 / k_A, so no eigenvalue may have a > 0.
    mp = maps.modal_patches(_model(x / 100), retained)
    t = maps.tracked_modes(mp, [[0.0]], [[k_A]], 10)
    assert np.nanmax(t.a) <= maps.ROUNDOFF_RAD_S
