"""The saturated loop (issue 12, item 1): at the resolutions docs/saturation.md found
converged, both models agree on the issue's 2 s composite slew (same verdict, tip traces
within 5 % of the peak, RMS); the MuJoCo chain is converged there from the default step (its
step clips at the step's end, with the L part's sensitivity measured where the link is); an FE
run with too many modes says so. A run still saturated at the end is unstable only if the
link's energy is not falling there: a saturated, decaying run (the dissipative law on fast
slews at high gains) is stable with a warning."""

from dataclasses import replace

import numpy as np
import pytest

from controllers import PztFeedback
from flexsim import config
from flexsim.run.simulate import (DECAY_RATIO, SATURATED_FE_MODES, decaying, energy_balance,
                                  saturated_at_end, simulate)

FAST = ["maneuver.rise_time_s=2", "sim.duration_s=5"]


def _saturation_lines(res):
    """The resolution warnings of a saturated run (not the one of a decay at the limit)."""
    return [w for w in res.warnings if "voltage saturated" in w]


@pytest.fixture(scope="module")
def refined():
    mj = simulate(config.load(None, FAST + ["sim.timestep_s=2.5e-4"]), "composite", "mujoco")
    fe = simulate(config.load(None, FAST + [f"sim.fe_modes={SATURATED_FE_MODES}"]),
                  "composite", "fe")
    return mj, fe


def test_both_models_agree_on_the_saturated_fast_slew(refined):
    mj, fe = refined
    assert np.abs(mj.voltage_v).max() == pytest.approx(200.0)  # it does saturate
    assert mj.stable == fe.stable
    tip_fe = np.interp(mj.t_s, fe.t_s, fe.tip_deflection_m)
    diff = np.sqrt(np.mean((mj.tip_deflection_m - tip_fe) ** 2))
    assert diff < 0.05 * np.abs(mj.tip_deflection_m).max()
    # no resolution warning (the large-deflection one, 29 % of the length here, is separate)
    assert _saturation_lines(mj) == [] and _saturation_lines(fe) == []


def test_a_saturated_run_at_an_unconverged_resolution_warns():
    cfg = config.load(None, FAST)
    mj = simulate(cfg, "composite", "mujoco")
    assert np.abs(mj.voltage_v).max() == pytest.approx(200.0)
    # the chain is converged on saturated slews from the default step: no resolution warning
    assert _saturation_lines(mj) == []
    # the FE default (sim.fe_modes = 6 plus the static residual) is within the converged range
    assert _saturation_lines(simulate(cfg, "composite", "fe")) == []
    fe = simulate(config.load(None, FAST + ["sim.fe_modes=40"]), "composite", "fe")
    (line,) = _saturation_lines(fe)
    assert f"sim.fe_modes <= {SATURATED_FE_MODES}" in line and line in fe.to_json()["warnings"]
    # 20 modes is above the threshold now: the 1 s and 90 degree slews diverged there at 1 ms
    assert _saturation_lines(simulate(config.load(None, FAST + ["sim.fe_modes=20"]), "composite",
                                      "fe"))
    # an unsaturated run at the same settings does not warn
    assert simulate(config.load(), "composite", "mujoco").warnings == ()


def test_an_unstable_run_names_the_first_patch_to_saturate_and_the_growing_frequency():
    """Item 4, on a made-up trace: patch 2 reaches the limit first (at 0.5 s) and its A signal
    grows at 37 Hz; the message says both (the frequency within 2 %)."""
    from flexsim.run.simulate import _instability_detail

    t = np.arange(0.0, 4.0, 1e-3)
    a = np.zeros((len(t), 3))
    a[:, 1] = np.exp(0.8 * t) * np.sin(2 * np.pi * 37.0 * t)
    a[:, 0] = 0.1 * np.sin(2 * np.pi * 5.0 * t)
    volt = np.clip(-400.0 * a, -200.0, 200.0)
    volt[t < 0.5, 1] = 0.0
    volt[t < 0.9, 0] = np.clip(volt[t < 0.9, 0], -10, 10)
    text = _instability_detail(t, volt, a, 200.0)
    assert "patch 2 saturated first, at t = " in text
    t_sat = float(text.split("saturated first, at t = ")[1].split(" s")[0])
    assert 0.5 <= t_sat < 0.5 + 1 / 37.0  # the first crest of the limit after it is let loose
    f = float(text.split("grows at about ")[1].split(" Hz")[0])
    assert abs(f - 37.0) < 0.02 * 37.0


def _trace_diff(r, ref) -> float:
    """RMS difference of r's tip trace from ref's, over ref's peak |tip|."""
    tip = np.interp(r.t_s, ref.t_s, ref.tip_deflection_m)
    return float(np.sqrt(np.mean((r.tip_deflection_m - tip) ** 2))
                 / np.abs(ref.tip_deflection_m).max())


def test_the_issues_fast_slew_is_stable_and_converged_at_the_default_step():
    """The issue's composite 2 s slew (``--set maneuver.rise_time_s=2 --set sim.duration_s=15``)
    on MuJoCo at the default 1 ms step: it clips (200 V) and is stable, as at a quarter of the
    step, whose trace it matches to 0.1 % of the peak. Clipped at the step's start, the 1 ms
    run was held at the limit by a relay cycle at the step's rate, 26 % of the peak off."""
    sets = ["maneuver.rise_time_s=2", "sim.duration_s=15"]
    r = simulate(config.load(None, sets), "composite", "mujoco")
    fine = simulate(config.load(None, sets + ["sim.timestep_s=2.5e-4"]), "composite", "mujoco")
    assert np.abs(r.voltage_v).max() == pytest.approx(200.0)
    assert r.stable and fine.stable, (r.message, fine.message)
    assert _trace_diff(r, fine) < 1e-3


def test_an_unclipped_fast_slew_converges_with_the_step():
    """Without the amplifier limit, the composite 2 s slew on MuJoCo: 1 ms against 0.125 ms
    within 0.06 % of the peak (2.8e-4 measured). With the L part's sensitivity G measured on
    the straight link only, the trace moved away with every halving (1.5e-3 here: at large
    deflections G's error enters with 1/h through the A part's stiff implicit damping)."""
    sets = ["maneuver.rise_time_s=2", "sim.duration_s=5", "pzt.max_voltage_v=1e6"]
    coarse = simulate(config.load(None, sets), "composite", "mujoco")
    fine = simulate(config.load(None, sets + ["sim.timestep_s=1.25e-4"]), "composite", "mujoco")
    assert _trace_diff(coarse, fine) < 6e-4


def test_the_l_part_sensitivity_is_measured_where_the_link_is():
    """LPart.refresh: beyond SENSITIVITY_REFRESH_RAD of hinge rotation since G was measured,
    G (and S) are measured again at the link's configuration, in place (the compiled step
    reads the same arrays); within it, not."""
    from flexsim.run import mujoco_run as mr

    cfg = config.load()
    law = PztFeedback.from_config(cfg, "composite")
    model, data, sig, ex = mr.prepare(cfg, law)
    lp = mr.LPart(model, sig, ex, law)
    rest, s_rest, gain_id = lp.gain.copy(), lp.s_full.copy(), id(lp.gain)
    qpos = data.qpos.copy()
    qpos[sig.hinge_qpos] = 0.5 * mr.SENSITIVITY_REFRESH_RAD
    assert not lp.refresh(qpos) and np.array_equal(lp.gain, rest)
    qpos[sig.hinge_qpos] = 0.1   # bent: 20 hinges at 0.1 rad
    assert lp.refresh(qpos) and id(lp.gain) == gain_id
    assert np.allclose(lp.gain, mr._ctrl_sensitivity(model, sig.pzt_actuator_ids, qpos),
                       rtol=0.0, atol=1e-12 * np.abs(rest).max())
    assert np.abs(lp.gain - rest).max() > 1e-3 * np.abs(rest).max()
    assert np.array_equal(lp.h_gain, model.opt.timestep * lp.gain)
    assert not np.allclose(lp.s_full, s_rest)


def test_a_step_that_clips_at_its_end_acts_within_the_limit():
    """The 1 s slew (composite) on MuJoCo at 0.5 ms: every logged voltage within +-200 V and the
    run stable, as at 0.125 ms (the trace within 0.1 % of the peak); clipped at the step's start
    it was held at the limit down to 0.25 ms."""
    sets = ["maneuver.rise_time_s=1", "sim.duration_s=4"]
    r = simulate(config.load(None, sets + ["sim.timestep_s=5e-4"]), "composite", "mujoco")
    fine = simulate(config.load(None, sets + ["sim.timestep_s=1.25e-4"]), "composite", "mujoco")
    assert np.abs(r.voltage_v).max() <= 200.0 + 1e-9
    assert r.stable and fine.stable
    assert _trace_diff(r, fine) < 1e-3


def _energy(r):
    return r.kinetic_j + r.strain_j + r.hub_spring_j


def _scaled(cfg, law, scale):
    base = PztFeedback.from_config(cfg, law)
    return replace(base, k_L=scale * base.k_L, k_A=scale * base.k_A)


def test_energy_balance_tells_a_decay_from_a_cycle():
    """Made-up energies after a slew ending at 1 s, 1 ms samples over 20 s: a decay with a
    round-off wobble (1e-9 of the value) is decaying; a cycle (a 1 Hz exchange of 10 % about a
    constant) is not; nor is a decay with a relay's churn on top (+-1e-4 of the value every
    step, far more than the decay per step), though the energy falls over both windows."""
    t = np.arange(0.0, 20.0 + 5e-4, 1e-3)
    rng = np.random.default_rng(0)
    decay = np.exp(-0.02 * t)
    wobble = decay * (1.0 + 1e-9 * rng.standard_normal(len(t)))
    assert decaying(energy_balance(t, wobble, 1.0))
    fall, length, ratio = energy_balance(t, wobble, 1.0)[0]
    assert length == pytest.approx(2.0, abs=2e-3)
    assert fall == pytest.approx(1 - np.exp(-0.04), rel=1e-3)
    assert ratio > 1e3
    cycle = 1.0 + 0.1 * np.sin(2 * np.pi * 1.0 * t)
    assert not decaying(energy_balance(t, cycle, 1.0))
    relay = decay * (1.0 + 1e-4 * (-1.0) ** np.arange(len(t)))
    balance = energy_balance(t, relay, 1.0)
    assert all(f > 0 for f, _, _ in balance) and not decaying(balance)
    assert all(r < DECAY_RATIO for _, _, r in balance)
    # a run that ends before its slew does (or just after it) cannot show a decay
    assert energy_balance(t, wobble, 25.0) is None and not decaying(None)
    assert energy_balance(t[:1005], wobble[:1005], 1.0) is None


def test_the_last_sample_voltage_does_not_make_a_run_saturated():
    """The last sample's voltage would act over the step after the window: only the voltages
    of the run's own steps count."""
    t = np.arange(0.0, 1.0 + 5e-4, 1e-3)
    volt = np.zeros((len(t), 2))
    volt[-1, 1] = 200.0
    assert not saturated_at_end(t, volt, 200.0)
    volt[-2, 0] = -200.0
    assert saturated_at_end(t, volt, 200.0)


def test_a_dissipative_fast_slew_at_high_gain_is_stable_on_both_models():
    """The strategy map's fast, high-gain points of the dissipative law, at its resolutions
    (MuJoCo 0.25 ms, FE its defaults): on MuJoCo (1 s slew, gains x3) the voltage is still at
    the limit at the window's end while the link's energy falls at every step but for
    round-off: stable, with a warning that a longer window would show it settle; on the FE
    model (2 s slew, gains x2) no step of the window's end is at the limit. Both were 'held by
    the amplifier limit' before the verdict looked at the energy."""
    cfg = config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=11",
                             "sim.timestep_s=0.00025"])
    mj = simulate(cfg, _scaled(cfg, "dissipative", 3.0), "mujoco")
    assert saturated_at_end(mj.t_s, mj.voltage_v, 200.0)
    assert mj.stable, mj.message
    (line,) = [w for w in mj.warnings if "still falling" in w]
    assert "a longer sim.duration_s would show it settle" in line
    assert line in mj.to_json()["warnings"]
    balance = energy_balance(mj.t_s, _energy(mj), 1.0)
    assert all(f > 0 and r >= 100 * DECAY_RATIO for f, _, r in balance)

    cfg = config.load(None, ["maneuver.rise_time_s=2", "sim.duration_s=12"])
    fe = simulate(cfg, _scaled(cfg, "dissipative", 2.0), "fe")
    assert fe.stable, fe.message
    assert fe.pzt_power_w.max() <= 1e-12 * max(1.0, np.abs(fe.pzt_power_w).max())


def test_a_longer_window_shows_a_decaying_saturated_run_settle():
    """The warning's claim, on the map's one composite point that is still at the limit at the
    end of its window but decaying (FE model, 1 s slew, default gains, slew + 10 s): stable, with
    the warning; over 30 s the voltage leaves the limit and the run ends without the warning."""
    short = simulate(config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=11"]),
                     "composite", "fe")
    assert short.stable and saturated_at_end(short.t_s, short.voltage_v, 200.0)
    assert any("still falling" in w for w in short.warnings)
    long = simulate(config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=30"]),
                    "composite", "fe")
    assert long.stable and not saturated_at_end(long.t_s, long.voltage_v, 200.0)
    assert not any("still falling" in w for w in long.warnings)
    e = _energy(long)
    assert e[-1] < 0.5 * e[np.searchsorted(long.t_s, 11.0)]  # and it kept falling


def test_both_models_give_the_90_degree_slew_the_same_verdict():
    """The 2 s, 90 degree composite slew (the tip reaches 73 % of the length on the chain): both
    models clip at the step's end and both are stable, at their defaults; clipped at the step's
    start both were held at the limit by a relay at the step's rate (docs/saturation.md)."""
    sets = ["maneuver.rise_time_s=2", "maneuver.angle_deg=90", "sim.duration_s=15"]
    mj = simulate(config.load(None, sets), "composite", "mujoco")
    fe = simulate(config.load(None, sets), "composite", "fe")
    for r in (mj, fe):
        assert np.abs(r.voltage_v).max() == pytest.approx(200.0)
        assert r.stable, r.message


def _step_rate_reversals(r, after_s: float) -> int:
    """Steps after ``after_s`` at which some patch's A signal reverses its change of more than
    0.2 rad/s per step: the signature of a relay at the step's rate."""
    keep = r.t_s >= after_s
    d = np.diff(r.a_signal_rad_s[keep], axis=0)
    return int(np.sum((d[1:] * d[:-1] < 0.0) & (np.abs(d[1:]) > 0.2)))


@pytest.mark.parametrize("model, law, scale, window_s, sets", [
    # clipped at the step's start (leaving the limit decided there) MuJoCo entered a relay at
    # the step's rate at t = 1.12 s here (37k reversals over 11 s), the FE model at 1.63 s (x3);
    # with A-priority clipping at x1 at 1.88 s (MuJoCo) and 1.33 s (FE)
    ("mujoco", "composite", 2.0, 2.5, ["sim.timestep_s=2.5e-4"]),
    ("fe", "composite", 3.0, 4.0, []),
    ("mujoco", "a_priority", 1.0, 3.0, ["sim.timestep_s=2.5e-4"]),
    ("fe", "a_priority", 1.0, 3.0, []),
])
def test_a_held_channel_leaves_the_limit_without_a_step_rate_relay(model, law, scale, window_s,
                                                                    sets):
    """The 1 s slew at high gain: the channels' pattern (free or held; A-priority clipping's
    A part) is checked at the step's end both ways, so no channel alternates between the limit
    and the law from one step to the next (docs/saturation.md)."""
    cfg = config.load(None, ["maneuver.rise_time_s=1", f"sim.duration_s={window_s}"] + sets)
    r = simulate(cfg, _scaled(cfg, law, scale), model)
    assert np.abs(r.voltage_v).max() == pytest.approx(200.0)   # it does saturate
    assert r.stable, r.message
    assert _step_rate_reversals(r, 1.0) == 0


def test_plain_check_finds_the_channel_whose_pattern_the_step_end_contradicts():
    """``_kernels.plain_check`` on a made-up two-channel step (no L part, one DOF per channel,
    the A signal its velocity): free and inside holds; free and beyond gets held at that
    limit's sign; held and back inside (or beyond the other limit) gets freed; the worst
    first."""
    from flexsim.run import _kernels

    def check(qvel, pattern, k_a=(100.0, 100.0)):
        v_l = np.zeros(2)
        z = np.zeros((2, 2))
        return _kernels.plain_check(np.asarray(qvel, float), np.zeros(2),
                                    np.asarray(pattern, np.int64), z, z, z, np.eye(2),
                                    np.asarray(k_a, float), 200.0, v_l)

    assert check([1.0, -1.5], [0, 0]) == (-1, 0)          # -100 V, 150 V: inside
    assert check([3.0, 0.0], [0, 0]) == (0, -1)           # -300 V: held at -200 V
    assert check([0.0, -2.5], [0, 0]) == (1, 1)           # 250 V: held at +200 V
    assert check([-2.5, -3.0], [1, 1]) == (-1, 0)         # 250 V, 300 V held at +200 V: holds
    assert check([-2.5, -1.0], [1, 1]) == (1, 0)          # 100 V held at +200: freed
    assert check([-2.5, 1.0], [1, 1]) == (1, 0)           # -100 V held at +200: freed
    assert check([3.0, 2.5], [1, -1]) == (0, 0)           # -300 V held at +200 is the worst
