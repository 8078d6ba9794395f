"""A-priority clipping on both models (issue 12 item 3): at every logged step the applied
voltage keeps the A part, saturated alone, whole and gives the L part at most the rest of the
budget, ``|V - V_A| <= v_max - |V_A|`` with ``V_A = sat(-k_A a)`` of the logged A signal at the
step's start or end (the clip is backward Euler); on a slew that never clips it is the
composite run; on a fast slew at high gain the two models agree."""

from dataclasses import replace

import numpy as np
import pytest

from controllers import PztFeedback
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
    v = r.voltage_v[:-1]
    at_start = np.abs(v - v_a[:-1]) <= vmax - np.abs(v_a[:-1]) + tol
    at_end = np.abs(v - v_a[1:]) <= vmax - np.abs(v_a[1:]) + tol
    # within the budget the A part leaves at the step's start or at its end (the next logged
    # state): the clip is backward Euler, the channel's state (the sum, held, or the A part
    # doubled against an L part beyond the budget) is the one the law asks for at the end
    assert np.all(at_start | at_end)
    assert np.mean(at_start) > 0.95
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


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_both_models_agree_on_a_fast_slew_at_high_gain(scale):
    """The 1 s slew, where A-priority clipping is mostly not the sum: backward Euler in the
    whole law (the sum, held, or the A part doubled with the limit held on top, whichever the
    law asks for at the step's end) on both models. With the L part clipped into the budget
    that the A part left at the step's start (MuJoCo) or held over the step with it (FE), the
    models were 0.016 of hub-only apart at x2 over this window (0.0155: 0.940 against 0.955);
    now within 0.003 at x1 and x2."""
    cfg = config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=6"])
    base = PztFeedback.from_config(cfg, "a_priority")
    law = replace(base, k_L=scale * base.k_L, k_A=scale * base.k_A)
    ratios = []
    for model in ("mujoco", "fe"):
        r = simulate(cfg, law, model)
        assert r.stable, r.message
        assert np.abs(r.voltage_v).max() == pytest.approx(cfg.pzt.max_voltage_v)
        ratios.append(r.metrics.tip_rms_after_slew_m
                      / simulate(cfg, "hub", model).metrics.tip_rms_after_slew_m)
    assert abs(ratios[0] - ratios[1]) < 0.01, ratios
