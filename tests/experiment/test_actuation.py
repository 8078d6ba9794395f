"""Amplifier, hub motor and encoder models (issue 6, section 5.2)."""

import math

import numpy as np
import pytest

from flexsim.experiment.actuation import Amplifier, HubMotor, encoder


def test_amplifier_saturates_and_lags_with_its_bandwidth():
    """A 500 V step command: the output rises to the 200 V limit as 200 (1 - exp(-t/tau)),
    tau = 1/(2 pi f); the exact held-input update makes this true at every step to rounding."""
    amp = Amplifier(200.0, 100.0, 2)
    tau = 1 / (2 * math.pi * 100.0)
    dt = 5e-4
    out = np.array([amp.step([500.0, -50.0], dt) for _ in range(40)])
    t = dt * np.arange(1, 41)
    np.testing.assert_allclose(out[:, 0], 200.0 * (1 - np.exp(-t / tau)), rtol=1e-12)
    np.testing.assert_allclose(out[:, 1], -50.0 * (1 - np.exp(-t / tau)), rtol=1e-12)
    assert np.all(np.abs(out) <= 200.0)


def test_amplifier_with_infinite_bandwidth_is_a_pure_clip():
    amp = Amplifier(200.0, math.inf, 3)
    np.testing.assert_array_equal(amp.step([250.0, -10.0, -300.0], 1e-3), [200.0, -10.0, -200.0])


def test_hub_motor_torque_limit_lag_and_drag():
    """The Pittman data of section 5.2 with a 20:1 gearhead and a 5 A limit: the largest hub torque
    is N k_t I_max; the current follows the command with tau_E; drag is N^2 K_D theta'."""
    m = HubMotor(32.7e-3, 2.61e-5, 1.58e-3, 1.28e-5, 20.0, 5.0)
    assert m.torque_limit_nm == pytest.approx(20 * 32.7e-3 * 5.0, rel=1e-15)
    assert m.reflected_inertia_kg_m2 == pytest.approx(400 * 2.61e-5, rel=1e-15)
    dt = 1e-4
    torques = [m.step(100.0, 0.0, dt) for _ in range(200)]
    t = dt * np.arange(1, 201)
    np.testing.assert_allclose(torques, m.torque_limit_nm * (1 - np.exp(-t / 1.58e-3)), rtol=1e-12)
    m = HubMotor(32.7e-3, 2.61e-5, 1.58e-3, 1.28e-5, 20.0, 5.0)
    assert m.step(0.0, 2.0, dt) == pytest.approx(-400 * 1.28e-5 * 2.0, rel=1e-15)


def test_encoder_counts_whole_lines():
    q = math.radians(0.036)
    angles = np.array([0.0, 0.5 * q, q, 2.7 * q, -0.2 * q])
    np.testing.assert_allclose(encoder(angles, q), q * np.array([0, 0, 1, 2, -1]), rtol=1e-12)
    err = np.linspace(0, 1, 1001) - encoder(np.linspace(0, 1, 1001), q)
    assert np.all((err >= 0) & (err < q))
