"""The sensing chain's pieces against answers known independently (issue 6)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexsim.experiment import shapetape
from flexsim.experiment.delay import TransportDelay
from flexsim.experiment.differentiator import FIRDifferentiator, ls_coefficients
from flexsim.experiment.filters import ButterworthLowPass

# Tolerances. The rebuild of a constant-curvature arc is closed-form (rotations and the sinc
# chord), so only rounding remains: 1e-12 of the length. The FIR fit is a small least-squares
# solve (condition number of a 5x3 Vandermonde ~ 1e2): 1e-9 relative.
ROUND = 1e-12


@given(kappa=st.floats(-8.0, 8.0), n_zones=st.integers(1, 12))
@settings(max_examples=60, deadline=None)
def test_constant_curvature_is_rebuilt_as_the_exact_circle(kappa, n_zones):
    """Every zone reads kappa: the rebuilt centreline is the circle of radius 1/kappa tangent to
    the hub axis at the root, x = sin(k s)/k, w = (1 - cos(k s))/k, phi = k s (B.3)-(B.5)."""
    length = 1.0
    edges = shapetape.equal_zones(length, n_zones)
    s = np.linspace(0.0, length, 41)
    psi_edges = kappa * edges                       # tangent angle of the circle at the edges
    k_read = shapetape.zone_curvature(edges, psi_edges)
    shape = shapetape.rebuild(edges, k_read, s)
    # x = sin(k s)/k and w = (1 - cos(k s))/k, written with sinc so that they keep their digits
    # (and their limits s, 0) for tiny k.
    x = s * np.sinc(kappa * s / np.pi)
    w = s * np.sin(kappa * s / 2) * np.sinc(kappa * s / (2 * np.pi))
    np.testing.assert_allclose(shape.x_m, x, atol=ROUND * 10)
    np.testing.assert_allclose(shape.w_m, w, atol=ROUND * 10)
    np.testing.assert_allclose(shape.phi_rad, kappa * s, atol=ROUND * 10)


def test_piecewise_arcs_join_with_continuous_tangent_and_unit_speed():
    """Different curvature per zone of unequal length: the rebuilt curve has |dr/ds| = 1 and the
    tangent angle at every edge equals the true one (zone means of psi are exact by construction).
    Finite differences on a 1e-6 m step: the chord/arc ratio differs from 1 by ~(k h)^2/24."""
    edges = np.array([0.0, 0.1, 0.35, 0.4, 0.8, 1.0])
    psi_true = np.array([0.0, 0.05, -0.1, -0.02, 0.3, 0.25])
    k = shapetape.zone_curvature(edges, psi_true)
    shape = shapetape.rebuild(edges, k, edges)
    np.testing.assert_allclose(shape.phi_rad, psi_true, atol=ROUND)
    h = 1e-6
    s = np.linspace(0.0, 1.0 - h, 97)
    a, b = shapetape.rebuild(edges, k, s), shapetape.rebuild(edges, k, s + h)
    speed = np.hypot(b.x_m - a.x_m, b.w_m - a.w_m) / h
    np.testing.assert_allclose(speed, 1.0, atol=1e-8)


def test_small_deflection_matches_the_cantilever_shape():
    """A tip-loaded cantilever (EI w'' = P (L - x)): curvature linear in s. Read by 50 zones,
    the rebuilt tip w is P L^3 / 3EI up to the zone-mean discretisation (second order in the zone
    length, ~1/(4 n^2) relative: 1e-4 for n = 50) and the large-angle term (~(w/L)^2 = 1e-6)."""
    L, tip = 1.0, 1e-3
    edges = shapetape.equal_zones(L, 50)
    c = 3 * tip / L**3                              # w'' = c (L - x) gives w(L) = c L^3 / 3
    psi = c * (L * edges - edges**2 / 2)
    shape = shapetape.rebuild(edges, shapetape.zone_curvature(edges, psi), [L])
    assert shape.w_m[0] == pytest.approx(tip, rel=2e-4)


def test_tape_bias_is_fixed_noise_is_white_and_quantisation_rounds():
    edges = shapetape.equal_zones(1.0, 7)
    psi = 0.2 * edges
    tape = shapetape.ShapeTape(edges, bias_std_per_m=0.05, seed=3)
    first, second = tape.read(psi), tape.read(psi)
    np.testing.assert_array_equal(first, second)            # bias only: the same every frame
    np.testing.assert_allclose(first - 0.2, tape.bias_per_m, atol=ROUND)
    noisy = shapetape.ShapeTape(edges, noise_std_per_m=0.01, seed=4)
    reads = np.array([noisy.read(psi) for _ in range(4000)]) - 0.2
    # std of a 28000-sample std estimate: 0.01 / sqrt(2 * 28000) ~ 4e-5; allow 5 sigma.
    assert reads.std() == pytest.approx(0.01, abs=2e-4)
    assert abs(reads.mean()) < 5 * 0.01 / math.sqrt(reads.size)
    q = shapetape.ShapeTape(edges, quantum_per_m=0.03)
    np.testing.assert_allclose(q.read(psi), 0.03 * np.round(0.2 / 0.03), atol=ROUND)
    with pytest.raises(ValueError, match="noise_std_per_m"):
        shapetape.ShapeTape(edges, noise_std_per_m=-1.0)


@pytest.mark.parametrize("n_taps,order", [(2, 1), (5, 1), (5, 2), (7, 3)])
def test_fir_differentiator_is_exact_on_a_polynomial_of_its_order(n_taps, order):
    """Sampled p(t) of degree ``order`` (random coefficients): after n_taps samples the output is
    p'(t_k) to the least-squares solve's rounding. One degree more is not exact (the order is
    tight), so this test fails if the fit were of lower order."""
    T = 0.01
    rng = np.random.default_rng(n_taps * 10 + order)
    coef = rng.normal(size=order + 1)
    t = T * np.arange(40)
    p = np.polynomial.Polynomial(coef)
    diff = FIRDifferentiator(n_taps, order, T)
    out = np.array([diff.step(v)[0] for v in p(t)])
    ref = p.deriv()(t)
    np.testing.assert_allclose(out[n_taps - 1:], ref[n_taps - 1:], rtol=1e-9, atol=1e-9)
    higher = np.polynomial.Polynomial(np.append(coef, 1.0))
    diff = FIRDifferentiator(n_taps, order, T)
    out = np.array([diff.step(v)[0] for v in higher(t)])
    assert np.max(np.abs(out[n_taps:] - higher.deriv()(t)[n_taps:])) > 1e-6


def test_fir_differentiator_taps_sum_to_zero_and_reject_bad_sizes():
    h = ls_coefficients(5, 1, 0.01)
    assert abs(h.sum()) < 1e-9                     # a constant has zero rate
    np.testing.assert_allclose(h, np.array([2, 1, 0, -1, -2]) / 10 / 0.01, rtol=0, atol=1e-10)
    with pytest.raises(ValueError, match="n_taps"):
        ls_coefficients(2, 2, 0.01)


@pytest.mark.parametrize("order", [1, 2, 4])
def test_butterworth_is_minus_3_db_at_its_cutoff(order):
    """A 30 Hz sine sampled at 100 Hz, run sample by sample: after the start-up transient has
    decayed (poles inside |z| <= 0.6 here, so 200 samples leave < 1e-40 of it) the output's
    amplitude, fitted by least squares at the known frequency, is 1/sqrt(2) of the input's. The
    fit of a pure sinusoid is exact to rounding: 1e-9."""
    fs, fc = 100.0, 30.0
    lp = ButterworthLowPass(fc, fs, order)
    k = np.arange(1200)
    x = np.sin(2 * np.pi * fc * k / fs + 0.3)
    y = np.array([lp.step(v)[0] for v in x])[200:]
    basis = np.stack([np.sin(2 * np.pi * fc * k[200:] / fs), np.cos(2 * np.pi * fc * k[200:] / fs)], 1)
    amp = np.hypot(*np.linalg.lstsq(basis, y, rcond=None)[0])
    assert 20 * math.log10(amp) == pytest.approx(-10 * math.log10(2), abs=1e-9)
    # Well inside the pass band (1 Hz) the gain is 1 to within order * (1/30)^(2 order): 1e-2.
    lp = ButterworthLowPass(fc, fs, order)
    x = np.sin(2 * np.pi * 1.0 * k / fs)
    y = np.array([lp.step(v)[0] for v in x])[200:]
    basis = np.stack([np.sin(2 * np.pi * k[200:] / fs), np.cos(2 * np.pi * k[200:] / fs)], 1)
    assert np.hypot(*np.linalg.lstsq(basis, y, rcond=None)[0]) == pytest.approx(1.0, abs=1e-2)


def test_butterworth_passes_a_constant_from_the_first_sample_and_rejects_bad_cutoff():
    lp = ButterworthLowPass(30.0, 100.0, 2, n_channels=3)
    for _ in range(5):
        np.testing.assert_allclose(lp.step([1.0, -2.0, 0.5]), [1.0, -2.0, 0.5], rtol=1e-12)
    with pytest.raises(ValueError, match="Nyquist"):
        ButterworthLowPass(60.0, 100.0)


@pytest.mark.parametrize("delay_s", [0.0, 0.01, 0.03, 0.015])
def test_transport_delay_shifts_a_ramp_by_the_delay(delay_s):
    """A ramp delayed by tau reads t - tau; linear interpolation is exact on a ramp."""
    T = 0.01
    d = TransportDelay(delay_s, T)
    t = T * np.arange(30)
    out = np.array([d.step(v)[0] for v in t])
    n0 = math.ceil(delay_s / T) + 1
    np.testing.assert_allclose(out[n0:], t[n0:] - delay_s, atol=1e-12)
