"""Metrics against signals whose answers are known in closed form."""

import numpy as np
import pytest

from flexsim.run import metrics


def test_rms_of_a_sine_over_whole_periods():
    """RMS of sin over whole periods is 1/sqrt(2); trapezoid error ~ (2 pi / 2000)^2 / 12."""
    t = np.linspace(0.0, 3.0, 6001)
    assert metrics.rms(t, np.sin(2 * np.pi * t)) == pytest.approx(2**-0.5, rel=1e-6)


def test_settling_time_of_an_exponential():
    """|exp(-t)| leaves a 0.1 band for the last time at t = ln 10; the settling time is the
    next sample (grid 1e-3 s)."""
    t = np.linspace(0.0, 5.0, 5001)
    ts = metrics.settling_time(t, np.exp(-t), 0.1)
    assert ts == pytest.approx(np.log(10.0), abs=1.5e-3)
    assert metrics.settling_time(t, 0.01 * np.ones_like(t), 0.1) == 0.0
    assert metrics.settling_time(t, np.ones_like(t), 0.1) is None


def test_compute_effort_and_saturation():
    """Constant 2 V on one patch for 3 s: effort 12 V^2 s; saturation fraction at 2 V limit 1."""
    t = np.linspace(0.0, 3.0, 301)
    v = np.column_stack([2.0 * np.ones_like(t), np.zeros_like(t)])
    m = metrics.compute(t, np.zeros_like(t), v, slew_end_s=1.0, band_m=1e-3, v_max=2.0)
    assert m.pzt_effort_v2s == pytest.approx([12.0, 0.0], abs=1e-12)
    assert m.saturated_fraction == [1.0, 0.0]
    assert m.max_voltage_v == [2.0, 0.0]
    assert m.tip_peak_m == 0.0 and m.tip_rms_after_slew_m == 0.0


def test_voltage_metrics_equal_their_numpy_form():
    """The one-pass voltage metrics (flexsim.run._kernels.voltage_metrics) against the NumPy
    reductions they replace, on random voltages with samples at the limit, an uneven time grid
    and a NaN in one channel (max |V| NaN there, as np.max; NaN samples not counted)."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 5000))
    v = np.clip(rng.normal(0.0, 150.0, (t.size, 3)), -200.0, 200.0)
    v[1234, 2] = np.nan
    m = metrics.compute(t, np.zeros_like(t), v, slew_end_s=1.0, band_m=1e-3, v_max=200.0)
    a = np.abs(v)
    assert m.max_voltage_v[:2] == a[:, :2].max(axis=0).tolist() and np.isnan(m.max_voltage_v[2])
    assert m.saturated_fraction == (np.count_nonzero(a >= 200.0 * (1 - 1e-9), axis=0)
                                    / t.size).tolist()
    assert 0.0 < m.saturated_fraction[0] < 1.0
    effort = 0.5 * ((a[1:] ** 2 + a[:-1] ** 2) * np.diff(t)[:, None]).sum(axis=0)
    np.testing.assert_allclose(m.pzt_effort_v2s[:2], effort[:2], rtol=1e-12)
    assert np.isnan(m.pzt_effort_v2s[2])
    # one sample: no interval
    one = metrics.compute(t[:1], t[:1], v[:1], slew_end_s=1.0, band_m=1e-3, v_max=200.0)
    assert one.max_voltage_v == a[0].tolist() and one.pzt_effort_v2s == [0.0] * 3
