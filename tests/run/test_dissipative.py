"""The dissipative law on both models (issue 12): its logged electrical power into the link,
``pzt_power_w``, is never positive beyond round-off, for random gains, patch layouts and
slews, saturated or not; on the MuJoCo model also the step's own work (the voltage held over
the step against the A signal at its end: ``c h V_n a_n+1``) and the Lyapunov function after
the slew never rises beyond the integrator's round-off; on the MuJoCo model it does at least as
well as A-type on the thesis's slew and on the issue's 2 s slew (stable there, exit 0), and
takes energy out after that fast slew where the composite law is held by the amplifier limit."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import PztFeedback
from flexsim import config
from flexsim.run.simulate import simulate


def _power_bound(r) -> float:
    """Round-off scale of c V a: the largest |c V a| term of the run, times 1e-12."""
    return 1e-12 * max(1.0, float(np.abs(r.pzt_power_w).max()))


@settings(max_examples=6, deadline=None)
@given(model=st.sampled_from(["mujoco", "fe"]),
       starts_cm=st.lists(st.integers(2, 17).map(lambda k: 5 * k), min_size=1, max_size=3,
                          unique=True),
       k_L=st.floats(0.0, 2e3), k_A=st.floats(0.0, 2e3),
       rise_s=st.floats(0.5, 4.0), angle_deg=st.floats(10.0, 90.0),
       vmax=st.sampled_from([5.0, 50.0, 200.0]))
def test_logged_power_is_never_positive(model, starts_cm, k_L, k_A, rise_s, angle_deg, vmax):
    starts = sorted(starts_cm)
    if any(b - a < 8 for a, b in zip(starts, starts[1:])):  # patches 7 cm long must not overlap
        starts = [starts[0]]
    sets = [f"maneuver.rise_time_s={rise_s}", f"maneuver.angle_deg={angle_deg}",
            f"sim.duration_s={rise_s + 0.5}", f"pzt.max_voltage_v={vmax}",
            "sim.timestep_s=0.0005",  # a patch at the root stiffens the chain: 1 ms is too long
            "patches=[" + ", ".join(f"{{start_m = {c / 100}, k_L = {k_L}, k_A = {k_A}}}"
                                     for c in starts) + "]"]
    if model == "fe":
        sets.append("sim.fe_modes=20")
    r = simulate(config.load(None, sets), "dissipative", model)
    assert r.pzt_power_w.max() <= _power_bound(r), r.message
    assert np.all(np.abs(r.voltage_v) <= vmax * (1 + 1e-12))
    if model == "mujoco":
        _assert_discrete_step_dissipative(r, rise_s)


def _assert_discrete_step_dissipative(r, rise_s):
    """MuJoCo holds the voltage over the step and moves the patch ends by h a_n+1, so the
    step's work is c h V_n a_n+1: never positive; and after the slew the link's Lyapunov
    function (kinetic + strain + hub spring) never rises by more than 1e-8 of its value at
    the slew's end in one step (the integrator's own energy error, not the law's work)."""
    step_work = np.sum(r.voltage_v[:-1] * r.a_signal_rad_s[1:], axis=1)
    assert step_work.max() <= 1e-12 * max(1.0, np.abs(step_work).max())
    e = r.kinetic_j + r.strain_j + r.hub_spring_j
    after = e[r.t_s >= rise_s]
    assert np.diff(after).max() <= 1e-8 * after[0]


def test_dissipative_does_at_least_as_well_as_a_type_on_the_thesis_slew():
    cfg = config.load()
    a = simulate(cfg, "A", "mujoco")
    d = simulate(cfg, "dissipative", "mujoco")
    comp = simulate(cfg, "composite", "mujoco")
    assert d.stable
    assert d.metrics.tip_rms_after_slew_m < a.metrics.tip_rms_after_slew_m
    # the composite law is not dissipative everywhere on this slew (it puts a little energy
    # in at times: that is what the dissipative law removes)
    assert comp.pzt_power_w.max() > 0.0 >= d.pzt_power_w.max() - _power_bound(d)


def test_dissipative_is_stable_on_the_issues_2_s_slew_and_beats_a_type(capsys):
    """`flexsim simulate --controller dissipative --set maneuver.rise_time_s=2 --set
    sim.duration_s=15` exits 0 on the MuJoCo model (the composite law is held at the limit
    there at the default step), with less post-slew vibration than A-type."""
    from flexsim.cli import main

    sets = ["--set", "maneuver.rise_time_s=2", "--set", "sim.duration_s=15"]
    assert main(["simulate", "--controller", "dissipative", *sets, "--json"]) == 0
    out = capsys.readouterr().out
    import json

    d = json.loads(out)
    cfg = config.load(None, ["maneuver.rise_time_s=2", "sim.duration_s=15"])
    a = simulate(cfg, "A", "mujoco")
    assert d["stable"] and d["tip_rms_after_slew_m"] < a.metrics.tip_rms_after_slew_m
    r = simulate(cfg, "dissipative", "mujoco")
    _assert_discrete_step_dissipative(r, cfg.maneuver.rise_time_s)


def test_dissipative_takes_energy_out_after_a_fast_slew_on_mujoco():
    """The issue's 2 s slew: the link's energy (kinetic + strain + hub spring) at the end is a
    small fraction of what the slew left."""
    cfg = config.load(None, ["maneuver.rise_time_s=2", "sim.duration_s=15"])
    r = simulate(cfg, "dissipative", "mujoco")
    e = r.kinetic_j + r.strain_j + r.hub_spring_j
    after = r.t_s >= cfg.maneuver.rise_time_s
    assert e[after][-1] < 0.05 * e[after][0]
    assert r.pzt_power_w.max() <= _power_bound(r)


def _energy_never_rises_after(r, rise_s, rel=1e-7):
    e = r.kinetic_j + r.strain_j + r.hub_spring_j
    after = e[r.t_s >= rise_s]
    assert np.diff(after).max() <= rel * after[0]
    return after


def test_fe_dissipative_matches_mujoco_and_beats_a_type_on_the_thesis_slew():
    """The FE step checks the law at its end too (a channel whose composite voltage there would
    put energy in takes the step on its A part alone): without that check the FE law chattered
    at the step's rate and left the post-slew RMS within 2 % of hub-only (2.14 mm against
    MuJoCo's 1.50 mm). Now the two models agree within 1 %, both beat A-type, and the FE
    link's energy never rises after the slew."""
    cfg = config.load()
    fe_d = simulate(cfg, "dissipative", "fe")
    mj_d = simulate(cfg, "dissipative", "mujoco")
    fe_a = simulate(cfg, "A", "fe")
    rms = fe_d.metrics.tip_rms_after_slew_m
    assert fe_d.stable and rms < fe_a.metrics.tip_rms_after_slew_m
    assert abs(rms / mj_d.metrics.tip_rms_after_slew_m - 1.0) < 0.01
    assert fe_d.pzt_power_w.max() <= _power_bound(fe_d)
    _energy_never_rises_after(fe_d, cfg.maneuver.rise_time_s)


def test_fe_dissipative_is_stable_on_the_issues_2_s_slew(capsys):
    """`flexsim simulate --controller dissipative --model fe --set maneuver.rise_time_s=2 --set
    sim.duration_s=15` exits 0; the energy the slew left falls below 5 %."""
    from flexsim.cli import main

    sets = ["--set", "maneuver.rise_time_s=2", "--set", "sim.duration_s=15"]
    assert main(["simulate", "--controller", "dissipative", "--model", "fe", *sets,
                 "--json"]) == 0
    capsys.readouterr()
    cfg = config.load(None, ["maneuver.rise_time_s=2", "sim.duration_s=15"])
    r = simulate(cfg, "dissipative", "fe")
    assert r.pzt_power_w.max() <= _power_bound(r)
    after = _energy_never_rises_after(r, cfg.maneuver.rise_time_s)
    assert after[-1] < 0.05 * after[0]


@pytest.mark.parametrize("scale", [1.0, 3.0])
def test_fe_dissipative_matches_mujoco_on_a_fast_slew(scale):
    """The 1 s slew: where the composite demand would put energy in, or is beyond the limit,
    the FE step falls back to the A part alone (dissipative all through the step), as the
    MuJoCo step does, and holds a channel at the limit only where its A part ends the step
    beyond it. Held at 0 V or at the limit from the step's start instead, the FE law removed
    almost nothing there (post-slew RMS 0.99 of hub-only at x1, 1.00 at x3, against MuJoCo's
    0.93 and 0.91); now the two models are within 0.01 of hub-only of each other and the FE
    run logs no positive power."""
    cfg = config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=6"])
    base = PztFeedback.from_config(cfg, "dissipative")
    law = replace(base, k_L=scale * base.k_L, k_A=scale * base.k_A)
    fe, mj = simulate(cfg, law, "fe"), simulate(cfg, law, "mujoco")
    ratio_fe, ratio_mj = (r.metrics.tip_rms_after_slew_m
                          / simulate(cfg, "hub", model).metrics.tip_rms_after_slew_m
                          for r, model in ((fe, "fe"), (mj, "mujoco")))
    assert fe.stable and mj.stable
    assert abs(ratio_fe - ratio_mj) < 0.01, (ratio_fe, ratio_mj)
    assert ratio_fe < 0.97
    assert fe.pzt_power_w.max() <= _power_bound(fe)
