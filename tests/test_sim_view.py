"""'flexsim view' without a display stops with one clear line (exit 2), never a traceback."""

from flexsim.cli import main
from flexsim.commands.view import has_display


def test_has_display():
    assert not has_display({})
    assert has_display({"DISPLAY": ":0"})
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"})


def test_view_without_display_prints_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "no display" in err and "flexsim simulate --rrd" in err


def test_view_loop_is_the_simulate_loop():
    """'flexsim view' steps with mj_sim.step_once; N of them reproduce mj_sim.run's state
    after N steps (composite law, so the L-type correction is exercised) to rounding."""
    import numpy as np

    from controllers import PztFeedback
    from flexsim import config, maneuver, mj_sim

    cfg = config.load(None, ["maneuver.rise_time_s=0.5", "sim.duration_s=0.5"])
    law = PztFeedback.from_config(cfg, "composite")
    profile = maneuver.build(cfg)
    raw = mj_sim.run(cfg, law, profile)
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    for _ in range(len(raw["t_s"]) - 1):
        mj_sim.step_once(model, data, sig, ex, law, profile)
    nodes = mj_sim.planar_nodes(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos][None])[0]
    assert abs(nodes[-1, 1] - raw["tip_deflection_m"][-1]) <= 1e-12 * abs(raw["tip_deflection_m"]).max()


def test_live_logging_writes_to_a_recording():
    import rerun as rr

    from controllers import PztFeedback
    from flexsim import config, mj_sim
    from flexsim.commands.view import _log_live

    cfg = config.load()
    model, data, sig, ex = mj_sim.prepare(cfg, PztFeedback.from_config(cfg, "hub"))
    rec = rr.RecordingStream("flexsim-test")
    mem = rec.memory_recording()
    _log_live(rec, ex, data, sig)
    rec.flush()
    assert len(mem.drain_as_bytes()) > 0
