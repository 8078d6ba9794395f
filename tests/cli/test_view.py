"""'flexsim view': without a display one clear line (exit 2), never a traceback; its loop is the
simulate loop; on a virtual display (Xvfb, where installed) it opens, runs, takes its keys and
closes."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flexsim.cli import main
from flexsim.cli.commands.view import has_display

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import _screen  # noqa: E402  (scripts/_screen.py: Xvfb, xwd capture)


def test_has_display():
    assert not has_display({})
    assert has_display({"DISPLAY": ":0"})
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"})


def test_view_with_a_display_naming_no_server_prints_one_line(monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":987")  # no X server listens there
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "DISPLAY=':987' names no display server" in err[0]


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
    from controllers import PztFeedback
    from flexsim import config
    from flexsim.run import maneuver
    from flexsim.run import mujoco_run as mj_sim

    cfg = config.load(None, ["maneuver.rise_time_s=0.5", "sim.duration_s=0.5"])
    law = PztFeedback.from_config(cfg, "composite")
    profile = maneuver.build(cfg)
    raw = mj_sim.run(cfg, law, profile)
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    for _ in range(len(raw.t_s) - 1):
        mj_sim.step_once(model, data, sig, ex, law, profile)
    nodes = mj_sim.planar_nodes(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos][None])[0]
    # to rounding: step_once takes theta_d at data.time (summed steps), the run at n h, and the
    # L part's sensitivity, measured again where the link is (0.18 m of tip deflection here),
    # carries that round-off on
    assert abs(nodes[-1, 1] - raw.tip_deflection_m[-1]) <= 1e-11 * abs(raw.tip_deflection_m).max()


def test_live_logging_writes_to_a_recording():
    import rerun as rr

    from controllers import PztFeedback
    from flexsim import config
    from flexsim.run import mujoco_run as mj_sim
    from flexsim.cli.commands.view import _nodes
    from flexsim.output.rerun import log_live

    cfg = config.load()
    model, data, sig, ex = mj_sim.prepare(cfg, PztFeedback.from_config(cfg, "hub"))
    rec = rr.RecordingStream("flexsim-test")
    mem = rec.memory_recording()
    log_live(rec, data.time, _nodes(ex, data, sig), data.qpos[ex["hub_qpos"]])
    rec.flush()
    assert len(mem.drain_as_bytes()) > 0


XVFB = shutil.which("Xvfb")
needs_xvfb = pytest.mark.skipif(XVFB is None, reason="needs Xvfb (apt-get install xvfb): a "
                                "virtual display for the MuJoCo viewer")


@pytest.fixture
def virtual_display():
    """A private Xvfb display; yields its DISPLAY string."""
    with _screen.xvfb(1280, 720) as display:
        yield display


@pytest.fixture
def view():
    """``view(display, *args)`` starts ``flexsim view`` there; whatever is left is killed."""
    procs = []

    def start(display, *args):
        env = dict(os.environ, DISPLAY=display)
        env.pop("WAYLAND_DISPLAY", None)
        procs.append(subprocess.Popen([sys.executable, "-m", "flexsim", "view", *args], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        return procs[-1]

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)


@needs_xvfb
def test_view_opens_runs_and_closes_on_a_display(virtual_display, view):
    """On a (virtual) display the viewer opens, runs the slew paced to real time, and with
    --seconds closes by itself, exit 0, reporting where it stopped."""
    proc = view(virtual_display, "--seconds", "1.5", "--set", "maneuver.rise_time_s=1.0")
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 0, err
    assert "controller composite" in err
    closed = [line for line in err.splitlines() if "closed at t = " in line]
    assert closed and float(closed[0].split("t = ")[1].split(" s")[0]) >= 1.5


@needs_xvfb
@pytest.mark.skipif(shutil.which("xdotool") is None, reason="needs xdotool to press keys")
def test_view_keys_switch_the_controller_and_flag_an_unstable_law(virtual_display, view):
    """F9 four times: composite -> dissipative -> a_priority -> hub -> L
    (controllers.CONTROLLERS, cycled);
    on the three default patches (--config) the L law is named unstable by the linearised
    check, and the run goes on (restarted if it diverges)."""
    proc = view(virtual_display, "--config", "three_patch", "--seconds", "8")
    env = dict(os.environ, DISPLAY=virtual_display)
    win = subprocess.run(["xdotool", "search", "--sync", "--name", "MuJoCo"], env=env,
                         capture_output=True, text=True, timeout=60).stdout.split()[0]
    for _ in range(4):
        subprocess.run(["xdotool", "key", "--window", win, "F9"], env=env, check=True)
        time.sleep(1.0)
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 0, err
    # (two presses may land in one frame on a loaded machine, so the names in between are not
    # asserted; where the cycle ends is)
    assert "controller L: UNSTABLE on this layout" in err
    assert "controller L, tip deflection" in err.splitlines()[-1]


def test_view_bad_seconds_is_a_usage_error(capsys):
    assert main(["view", "--seconds", "0"]) == 2
    assert "--seconds 0: must be > 0" in capsys.readouterr().err


needs_screen = pytest.mark.skipif(_screen.available() is not None,
                                  reason=f"needs a virtual screen: {_screen.available()}")


def _shoot_view(*args, wait_s: float = 2.5):
    """Start ``flexsim view`` on a private 1920x1080 Xvfb screen, wait until its loop runs
    (the 'controller' line) and ``wait_s`` more, capture the screen; returns (window image,
    stderr so far)."""
    with _screen.xvfb(1920, 1080) as display:
        env = dict(os.environ, DISPLAY=display)
        env.pop("WAYLAND_DISPLAY", None)
        proc = subprocess.Popen([sys.executable, "-m", "flexsim", "view", "--seconds", "60",
                                 *args], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)
        try:
            err = []
            t0 = time.monotonic()
            for line in proc.stderr:
                err.append(line)
                if "controller " in line or time.monotonic() - t0 > 120:
                    break
            assert proc.poll() is None, "".join(err)
            time.sleep(wait_s)
            img = _screen.capture(display)
        finally:
            proc.kill()
            proc.wait(timeout=10)
    top, left, bottom, right = _screen.window_box(img)
    return img[top:bottom, left:right], "".join(err)


def _orange(win):
    r, g, b = (win[..., k].astype(int) for k in range(3))
    return (r > 180) & (g > 80) & (g < 200) & (b < 100)


@needs_screen
def test_view_screenshot_has_the_overlay_and_the_link_in_frame():
    """Issue 13 item 6: the window shows the scene (the floor fills it: not black, no UI
    panels), the overlay text in the top-left corner (tens of glyph marks there, almost none in
    the bottom-right one), and the link's magnified ghost (orange) across most of the width."""
    win, err = _shoot_view("--set", "maneuver.rise_time_s=3.0")
    h, w = win.shape[:2]
    assert h >= 400 and w >= 700, (win.shape, err)
    r, g, b = (win[..., k].astype(int) for k in range(3))
    assert np.mean((b > r + 20) & (b > 60)) > 0.5, "the floor does not fill the window"
    text = _screen.text_marks(win, (0, 0, h // 3, w // 3))
    elsewhere = _screen.text_marks(win, (2 * h // 3, 2 * w // 3, h, w))
    assert text > 150 and text > 4 * elsewhere, f"no overlay text ({text} vs {elsewhere} marks)"
    cols = np.nonzero(_orange(win).any(axis=0))[0]
    assert len(cols) and cols.max() - cols.min() > 0.4 * w, "the ghost is not in frame"
    if shutil.which("tesseract"):  # where OCR is installed, read the overlay itself
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            _screen.save_png(win[: h // 3, : w // 2], f"{tmp}/overlay.png")
            text = subprocess.run(["tesseract", f"{tmp}/overlay.png", "-"], capture_output=True,
                                  text=True).stdout
        assert "controller" in text and "mm" in text, text


@needs_screen
def test_view_runs_a_bare_link(tmp_path):
    """``patches = []`` (a config file): the viewer runs, the overlay says there are none, and
    the ghost is drawn."""
    cfg = tmp_path / "bare.toml"
    cfg.write_text("patches = []\n")
    win, err = _shoot_view("--config", str(cfg), wait_s=1.5)
    assert "controller composite" in err, err
    assert np.any(_orange(win)), "no ghost"


def test_live_scene_ghost_magnifies_the_deflection():
    """The ghost's points: x as the link, y times the factor (the Rerun 3D view's rule), turned
    with the hub and lifted; the patches' colours follow the applied voltage on the law's own
    scale."""
    from controllers import PztFeedback
    from flexsim import config
    from flexsim.cli.commands.view import GHOST_LIFT_M, LiveScene, _nodes
    from flexsim.output.rerun import magnification_for, voltage_colors
    from flexsim.run import maneuver
    from flexsim.run import mujoco_run as mj_sim

    cfg = config.load(None, ["sim.duration_s=3.0"])
    law = PztFeedback.from_config(cfg, "composite")
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    scene = LiveScene(cfg, ex, sig)
    scene.set_law(cfg, law, maneuver.build(cfg))
    raw = mj_sim.run(cfg, law, maneuver.build(cfg))
    assert scene.factor == magnification_for(np.abs(raw.frame_nodes_hub_m[..., 1]).max(), 1.0)
    assert scene.factor > 1 and scene.v_max == pytest.approx(np.abs(raw.voltage_v).max())
    volts = np.zeros(len(cfg.patches))
    for _ in range(2500):
        mj_sim.step_once(model, data, sig, ex, law, maneuver.build(cfg), None, volts)
    nodes = _nodes(ex, data, sig)
    pts = scene.ghost_points(nodes, 0.0)
    np.testing.assert_allclose(pts[:, 1], scene.factor * nodes[:, 1])
    np.testing.assert_allclose(pts[:, 2], GHOST_LIFT_M)
    turned = scene.ghost_points(nodes, np.pi / 2)
    np.testing.assert_allclose(turned[:, 0], -pts[:, 1], atol=1e-15)
    assert np.abs(volts).max() > 0
    scene.sync(data, volts)
    hot = np.argmax(np.abs(volts))
    colour = scene.model.geom_rgba[scene.patch_geoms[hot][0]]
    grey = np.array([170, 170, 170]) / 255
    assert np.abs(colour[:3] - grey).max() > 0.1  # coloured, not the rest grey
    np.testing.assert_allclose(colour, voltage_colors(volts, scene.v_max)[hot] / 255, atol=1e-6)
    # the applied voltage is the run's logged one at the same step
    np.testing.assert_allclose(volts, raw.voltage_v[2499], rtol=1e-9, atol=1e-12)


def test_rerun_url_must_name_this_machine(capsys):
    assert main(["view", "--rerun-url", "rerun+http://192.0.2.7:9876/proxy"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "must be 127.0.0.1 or localhost" in err


def test_live_viewer_binds_loopback():
    """The viewer ``--rerun`` starts serves on 127.0.0.1 only (rerun's default is every
    interface)."""
    from flexsim.output.rerun import viewer_command

    cmd = viewer_command(9911)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "9911" in cmd


def test_overlay_names_the_growing_mode_of_an_unstable_law():
    """L-type on the three default patches destabilises the link: the overlay's stability line
    gives the growing mode's rate (the linearised system's largest real part); A-type cannot
    destabilise it."""
    from controllers import PztFeedback
    from flexsim import config
    from flexsim.analysis.stability import law_growth_rate
    from flexsim.cli.commands.view import stability_text

    cfg = config.load("three_patch")
    law = PztFeedback.from_config(cfg, "L")
    text = stability_text(cfg, law)
    assert text.startswith("UNSTABLE") and f"grows at {law_growth_rate(cfg, law):.3g} 1/s" in text
    assert stability_text(cfg, PztFeedback.from_config(cfg, "A")).startswith("stable")
