"""A-priority clipping on both models (issue 12 item 3): at every logged step the applied
voltage keeps the A part, saturated alone, whole and gives the L part at most the rest of the
budget, ``|V - V_A| <= v_max - |V_A|`` with ``V_A = sat(-k_A a)`` of the logged A signal; on a
slew that never clips it is the composite run."""

import numpy as np
import pytest

from flexsim import config
from flexsim.run.simulate import simulate

FAST = ["maneuver.rise_time_s=1", "sim.duration_s=2.5", "pzt.max_voltage_v=40"]


@pytest.mark.parametrize("model", ["mujoco", "fe"])
def test_logged_voltage_keeps_the_a_part_first(model):
    # FE at its defaults: with 20 modes at 1 ms its undamped high modes run away under the
    # clipped channels (docs/saturation.md), A signals ~1e3 times MuJoCo's
    cfg = config.load(None, FAST)
    r = simulate(cfg, "a_priority", model)
    comp = simulate(cfg, "composite", model)
    vmax = cfg.pzt.max_voltage_v
    k_A = np.array([p.k_A for p in cfg.patches])
    raw = -k_A * r.a_signal_rad_s
    v_a = np.clip(raw, -vmax, vmax)
    tol = 1e-9 * vmax
    outside = np.abs(r.voltage_v - v_a) > vmax - np.abs(v_a) + tol
    # within the budget the A part leaves at the step's start, but where the A part enters the
    # limit: its clip is backward Euler, held over a step whose A part at its end (the next
    # logged state's) is beyond the limit
    k, i = np.nonzero(outside)
    v = r.voltage_v[k, i]
    assert len(k) < 0.01 * outside.size
    np.testing.assert_allclose(np.abs(v), vmax, rtol=1e-12)
    assert np.all(np.sign(v) * raw[k + 1, i] >= vmax)
    # the slew clips, and where the A part alone saturates the two laws differ
    assert np.any(np.abs(k_A * r.a_signal_rad_s) > vmax)
    assert np.abs(r.voltage_v - comp.voltage_v[: len(r.t_s)]).max() > 1.0


@pytest.mark.parametrize("model", ["mujoco", "fe"])
def test_a_priority_is_composite_where_nothing_clips(model):
    sets = ["maneuver.rise_time_s=4", "sim.duration_s=1.5"] + (
        ["sim.fe_modes=20"] if model == "fe" else [])
    cfg = config.load(None, sets)
    r, comp = simulate(cfg, "a_priority", model), simulate(cfg, "composite", model)
    assert np.abs(comp.voltage_v).max() < 0.5 * cfg.pzt.max_voltage_v
    np.testing.assert_allclose(r.tip_deflection_m, comp.tip_deflection_m, rtol=0, atol=1e-12)
