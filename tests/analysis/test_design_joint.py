"""Joint multi-patch design, its slew-voltage estimate, and the thesis's 7-element study."""

import numpy as np
import pytest
from scipy.signal import lsim

from flexsim import config
from flexsim.fe import eigen
from flexsim import fe
from flexsim.run import maneuver
from flexsim.config import Patch
from flexsim.analysis.design import _newton, joint, maps, thesis

CFG = config.defaults()
TABLE_4_2 = ([0.21, 0.47, 0.73], [7500.0, 6000.0, 3000.0], [7500.0, 6000.0, 3000.0])


def test_slew_voltage_matches_an_independent_integration():
    # The per-eigenmode exact-exponential filter against scipy's lsim (matrix exponential with
    # linear interpolation of the input) on the same reduced closed loop and hub acceleration.
    # The two differ by the input hold (ZOH vs linear) over 2 ms steps of a 12 s profile: O(h/T)
    # ~ 2e-4 of the response; 1e-2 relative on the peak.
    c = CFG.with_patches([Patch(start_m=s, k_L=kl, k_A=ka) for s, kl, ka in zip(*TABLE_4_2)])
    mp = maps.modal_patches(fe.assemble(c), 12)
    k_L, k_A = np.array(TABLE_4_2[1]), np.array(TABLE_4_2[2])
    peak = joint.slew_peak_voltage(c, mp, k_L, k_A)
    A = maps.state_matrices(mp, k_L[None], k_A[None])[0]
    m = mp.m
    f = np.zeros((A.shape[0], 1))
    f[m:2 * m, 0] = -mp.hub
    C = np.zeros((3, A.shape[0]))
    C[:, 2 * m:] = -np.eye(3)                     # V = -s
    t = np.arange(0.0, CFG.sim.duration_s + 1e-3, 1e-3)
    # Drop the fast residual roots from lsim's exponential: they are quasi-static at this rate,
    # as slew_peak_voltage treats them; lsim integrates them exactly, which is the same here.
    _, y, _ = lsim((A, f, C, np.zeros((3, 1))), maneuver.build(c).accel(t), t)
    ref = np.abs(y).max(axis=0)
    np.testing.assert_allclose(peak, ref, rtol=1e-2)
    assert np.all(peak > 0) and np.all(peak < CFG.pzt.max_voltage_v)


def test_slew_voltage_steps_every_eigenmode_as_the_plain_recurrence_does():
    # The kernel steps one root of each conjugate pair, counted twice, in real arithmetic; the
    # plain recurrence y_j[n+1] = e_j y_j[n] + g_j u[n] over every root, complex, (roots, T), is
    # the same sum in another order: equal to round-off (1e-9 relative on the peak leaves 10^5
    # of margin over the ~1e-14 of 6000 steps). Small gains give real roots in the band too.
    for gains in (TABLE_4_2, ([0.21, 0.47, 0.73], [300.0] * 3, [300.0] * 3)):
        c = CFG.with_patches([Patch(start_m=s, k_L=kl, k_A=ka) for s, kl, ka in zip(*gains)])
        mp = maps.modal_patches(fe.assemble(c), 12)
        k_L, k_A = np.array(gains[1]), np.array(gains[2])
        A = maps.state_matrices(mp, k_L[None], k_A[None])[0]
        f = np.zeros(A.shape[0])
        f[mp.m:2 * mp.m] = -mp.hub
        lam, W = np.linalg.eig(A)
        beta = np.linalg.solve(W, f.astype(complex))
        h = joint.VOLTAGE_STEP_S
        u = maneuver.build(c).accel(np.arange(0.0, CFG.sim.duration_s + h, h))
        quasi = np.abs(lam) >= mp.omega_cut
        y = np.zeros((lam.size, u.size), complex)
        for n in range(u.size):
            y[quasi, n] = -beta[quasi] / lam[quasi] * u[n]
            if n + 1 < u.size:
                e = np.exp(lam[~quasi] * h)
                y[~quasi, n + 1] = e * y[~quasi, n] + beta[~quasi] * (e - 1.0) / lam[~quasi] * u[n]
        ref = np.abs((W[2 * mp.m:] @ y).real).max(axis=1)
        np.testing.assert_allclose(joint.slew_peak_voltage(c, mp, k_L, k_A), ref, rtol=1e-9)
        assert gains is TABLE_4_2 or np.any(lam[~quasi].imag == 0.0)   # a real root stepped


@pytest.mark.parametrize("growth, ring", [(0.0, False), (0.0, True), (0.2, False)])
def test_slew_peaks_ending_the_scan_in_the_free_decay_changes_no_bit(growth, ring):
    # The kernel stops scanning the load-free tail once a bound says no later sample can reach
    # the peaks; the full scan (told the load never ends) must give the same floats exactly.
    # Decaying modes under a slow load (the peak inside it); a short pulse at the end of the
    # load (ring: the peaks come after it, in the free decay); a growing mode (the tail holds
    # the peak).
    rng = np.random.default_rng(3)
    lam = np.concatenate([-rng.uniform(0.01, 50.0, 7) + 1j * rng.uniform(5.0, 3e3, 7),
                          [growth + 20j, -90.0]])
    h = 2e-3
    e = np.exp(lam * h)
    g = (rng.standard_normal(lam.size) + 1j * rng.standard_normal(lam.size)) * h
    W = rng.standard_normal((3, lam.size)) + 1j * rng.standard_normal((3, lam.size))
    u = np.zeros(20001)
    if ring:
        u[5995:6000] = 1.0
    else:
        u[:6000] = np.sin(np.linspace(0.0, 2 * np.pi, 6000))
    static = rng.standard_normal(3) * 1e-3
    c = np.ascontiguousarray
    args = (c(e.real), c(e.imag), c(g.real), c(g.imag), static, u)
    early, full = np.empty(3), np.empty(3)
    _newton.slew_peaks(*args, 6000, c(W.real), c(W.imag), early)
    _newton.slew_peaks(*args, u.size, c(W.real), c(W.imag), full)
    assert early.tobytes() == full.tobytes()


def test_layout_violation_in_metres():
    assert joint._layout_violation(CFG, np.array([0.1, 0.3, 0.5])) == 0.0
    # 0.10 and 0.13: overlap by 0.05 - 0.03 = 0.02 m; 0.97 leaves the beam by 0.02 m.
    assert joint._layout_violation(CFG, np.array([0.10, 0.13, 0.97])) == pytest.approx(0.04)


def test_table_4_2_judged_and_the_optimiser_does_not_make_it_worse():
    d0 = joint.evaluate(CFG, *TABLE_4_2, chatter_tol=0.05)
    assert d0.stable and d0.within_voltage
    best, n = joint.optimise(CFG, [TABLE_4_2], chatter_tol=0.05, max_evals=40)
    assert n >= 40
    assert joint._penalised(best) <= joint._penalised(d0)
    # The returned design is re-judged from scratch: the same numbers up to the round-off of the
    # generalised eigh (its BLAS threading differs inside the optimiser; ~2e-7 seen, see
    # test_design_maps); 1e-6.
    again = joint.evaluate(CFG, best.starts_m, best.k_L, best.k_A, chatter_tol=0.05)
    np.testing.assert_allclose(again.a, best.a, rtol=1e-6)
    assert best.full_max_real is not None and best.full_roundoff is not None


def test_band_instability_counts_as_unstable():
    # L-type alone on a patch near the tip destabilises modes above the judged ten (stated by
    # the eigenvalues of the reduced model in its band): such a design is not "stable".
    d = joint.evaluate(CFG, [0.89], [7549.0], [0.0], n_modes=3)
    lam_ok = np.all(d.a < 0)
    assert lam_ok and d.band_max_real > 0 and not d.stable
    assert np.all(np.isinf(d.peak_voltage_v))


def test_seven_element_study_is_exact_on_its_14_dof_model():
    tc = thesis.thesis_config(CFG)
    model = fe.assemble(tc.with_patches([Patch(start_m=thesis.element_start(tc, 4))]))
    assert model.mesh.n_elements == 7 and model.n_dof == 14
    np.testing.assert_allclose(model.mesh.nodes_m, np.arange(8) / 7, atol=1e-15)
    rows = {(r["element"], r["controller"]): r for r in thesis.table_4_3(CFG)}
    assert len(rows) == 9
    r = rows[(4, "composite")]
    full = eigen.damped_modes(model.M, model.feedback_damping([6000.0], [6000.0]), model.K, 3)
    ours = r["seven_element"]
    # Every mode retained (no reduction): the same eigenvalues up to the round-off of two
    # different solvers on a 28-state problem; 1e-8 relative.
    for k in range(3):
        assert ours[f"a{k + 1}"] == pytest.approx(full.a[k], rel=1e-6, abs=1e-10)
        assert ours[f"b{k + 1}"] == pytest.approx(full.b[k], rel=1e-8)
    for (element, ctl), r in rows.items():
        if ctl == "A-type":
            assert r["seven_element"]["a1"] <= maps.ROUNDOFF_RAD_S


def test_full_check_finds_the_growing_mesh_mode_the_pencil_finds():
    # A layout the search met: large k_L near the hub makes a mode near 13 000 rad/s grow. The
    # full check (modal states, all modes) and the first-order pencil of eigen.state_matrices
    # are two solvers of the same problem; the pencil's round-off is ~1e-4 1/s (|lambda|max ~
    # 1e9), so they must agree to 1e-4 on a growth of 3e-3.
    import scipy.linalg

    s, kl, ka = [0.020, 0.590, 0.926], [9679.0, 10000.0, 8375.0], [10000.0, 1653.0, 718.0]
    d = joint.evaluate(CFG, s, kl, ka, full_check=True, voltage=False)
    assert d.full_grows and 1e4 < d.full_max_real_freq < 2e4
    model = fe.assemble(CFG.with_patches(d.patches()))
    K1, K2 = eigen.state_matrices(model.M, model.feedback_damping(kl, ka), model.K)
    lam = scipy.linalg.eigvals(K2, K1)
    assert lam[np.isfinite(lam)].real.max() == pytest.approx(d.full_max_real, abs=1e-4)
    assert not d.feasible
    # Table 4.2 has no growing mode; with k_L = 0 the exact answer is <= 0 (2.44).
    d0 = joint.evaluate(CFG, *TABLE_4_2, full_check=True, voltage=False)
    assert d0.full_grows is False and d0.full_roundoff < joint.FULL_NOISE_1_S


def test_the_reduced_model_is_gain_free_and_reused_per_layout():
    # fe.assemble and maps.modal_patches see only the patch positions, so a cached reduced model
    # (reused by the optimiser while it moves the gains on one 1 mm layout) must give exactly
    # the judgement of a fresh assembly.
    cache = {}
    fresh = joint.evaluate(CFG, *TABLE_4_2, full_check=True)
    first = joint.evaluate(CFG, TABLE_4_2[0], [1.0, 2.0, 3.0], [4.0, 5.0, 6.0], cache=cache)
    again = joint.evaluate(CFG, *TABLE_4_2, full_check=True, cache=cache)
    assert len([k for k in cache if k[1] == "model"]) == 1        # one layout, one assembly
    assert first.a[0] != again.a[0]
    for field in ("a", "b", "omega", "peak_voltage_v"):
        np.testing.assert_array_equal(getattr(again, field), getattr(fresh, field))
    assert (again.band_max_real, again.full_max_real, again.full_roundoff) == (
        fresh.band_max_real, fresh.full_max_real, fresh.full_roundoff)


GROWING = ([0.020, 0.590, 0.926], [9679.0, 10000.0, 8375.0], [10000.0, 1653.0, 718.0])


def test_the_search_screen_sees_the_growing_mesh_mode():
    # The search's screen (SCREEN_MODES modes + residual, a 131-state eigen solve instead of
    # 328) must find the mode near 13 000 rad/s that the full check finds, and its growth.
    full = joint.evaluate(CFG, *GROWING, full_check=True, voltage=False, roundoff=False)
    screen = joint.evaluate(CFG, *GROWING, full_check=True, voltage=False, roundoff=False,
                            full_modes=joint.SCREEN_MODES)
    assert screen.full_grows and not screen.feasible
    assert screen.full_max_real_freq == pytest.approx(full.full_max_real_freq, rel=1e-6)
    # Its rate is the reduced model's (the residual stands in for modes 65..164): 0.0039 1/s
    # against 0.0032, converging slowly with the modes kept (+3 % at 80, +1 % at 112); the
    # screen only steers the search, and the design returned is judged on every mode.
    assert screen.full_max_real == pytest.approx(full.full_max_real, rel=0.25)
    # 12 modes do not see it: their band ends far below.
    low = joint.evaluate(CFG, *GROWING, full_check=True, voltage=False, roundoff=False,
                         full_modes=12)
    assert not low.full_grows


def _starts():
    return [TABLE_4_2, ([0.05, 0.4, 0.8], [5000.0, 5000.0, 5000.0], [5000.0, 3000.0, 1000.0])]


def test_a_screen_that_misses_the_growth_makes_the_search_run_again_on_every_mode():
    # From the growing layout, a 12-mode screen passes designs whose mode near 13 000 rad/s
    # grows: the design it ends with fails the full check, and optimise searches again with
    # the full check (twice the evaluations), ending where the unscreened search ends. The
    # default screen sees the growth and needs no second search.
    kw = dict(gain_max=1e4, n_modes=10, retained=12, chatter_tol=0.05, max_evals=40)
    full, n_full = joint.optimise(CFG, [GROWING], screen=None, **kw)
    blind, n_blind = joint.optimise(CFG, [GROWING], screen=12, **kw)
    screened, n_screened = joint.optimise(CFG, [GROWING], **kw)
    assert n_full == n_screened == 40 and n_blind == 80
    for d in (blind, screened):
        assert d.full_max_real is not None        # judged on every mode
        for field in ("starts_m", "k_L", "k_A", "a"):
            np.testing.assert_array_equal(getattr(d, field), getattr(full, field))


def test_the_first_start_searched_in_another_process_gives_the_same_design():
    kw = dict(gain_max=1e4, n_modes=10, retained=12, chatter_tol=0.05, max_evals=40)
    serial, n = joint.optimise(CFG, _starts(), **kw)
    handle = joint.search_first(CFG, _starts()[0], **kw)
    if handle is None:
        pytest.skip("no fork on this platform")
    state = handle.result()
    assert state.done == 1 and state.count > 0 and state.cache == {}
    piped, n2 = joint.optimise(CFG, _starts(), first=state, **kw)
    assert n2 == n
    for field in ("starts_m", "k_L", "k_A", "a", "b", "peak_voltage_v"):
        np.testing.assert_array_equal(getattr(piped, field), getattr(serial, field))
    with pytest.raises(ValueError, match="other settings"):
        joint.optimise(CFG, _starts(), first=state, **{**kw, "max_evals": 41})
