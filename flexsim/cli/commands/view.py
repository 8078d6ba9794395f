"""``flexsim view``: an interactive slew in MuJoCo's viewer, optionally streamed live to Rerun.

Keys (in the viewer window): F9 cycles the PZT controller hub -> L -> A -> composite; F10
restarts the slew from rest. The run is the same loop as ``flexsim simulate --model mujoco``
(:mod:`flexsim.run.mujoco_run`), paced to real time. ``--rerun`` spawns a Rerun viewer (or, with
``--rerun-url``, connects to one) and streams the beam shape and tip deflection live.
Without a display (no ``DISPLAY`` or ``WAYLAND_DISPLAY``) it stops with one clear message.

As ``flexsim simulate``, ``--controller L`` without ``--config`` runs the thesis's L-type case
(the tip patch). Whenever the law changes, the linearised slewing system is checked
(:func:`flexsim.fe.slewing.slewing_eigenvalues`) and a law that destabilises the link on this
layout (L-type on the three default patches) is named on stderr; a run that diverges is
restarted with a message. ``--seconds S`` closes the viewer after S simulated seconds in all (restarts included).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from controllers import CONTROLLERS, PztFeedback

from ...analysis.stability import law_growth_rate
from ...output.rerun import live_stream, log_live
from ..args import UsageError, config_from_args

HELP = "interactive slew in the MuJoCo viewer (F9: next PZT controller, F10: restart)"
KEY_NEXT_CONTROLLER = 298  # GLFW_KEY_F9
KEY_RESTART = 299          # GLFW_KEY_F10
LIVE_RATE_HZ = 30.0


def add_arguments(p) -> None:
    p.add_argument("--controller", choices=CONTROLLERS, default="composite",
                   help="PZT law to start with")
    p.add_argument("--rerun", action="store_true", help="stream live to a Rerun viewer")
    p.add_argument("--rerun-url", metavar="URL", help="connect to this Rerun viewer (gRPC URL) "
                   "instead of spawning one")
    p.add_argument("--seconds", type=float, metavar="S",
                   help="close the viewer after S simulated seconds in all, restarts included "
                        "(default: when closed)")


def has_display(env=None) -> bool:
    env = os.environ if env is None else env
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def unreachable_display(env=None) -> str | None:
    """Why the display named in ``env`` cannot be reached, or None if it answers (or cannot be
    checked: a remote X display over TCP is tried for one second). A ``DISPLAY`` naming no X
    server made GLFW print warnings and the viewer exit 1; this says so in one line first."""
    import socket

    env = os.environ if env is None else env
    wayland = env.get("WAYLAND_DISPLAY")
    if wayland:
        path = wayland if wayland.startswith("/") else os.path.join(
            env.get("XDG_RUNTIME_DIR", "/run/user/%d" % os.getuid()), wayland)
        targets = [(socket.AF_UNIX, path)]
    else:
        display = env.get("DISPLAY", "")
        host, _, rest = display.rpartition(":")
        number = rest.split(".")[0]
        if not number.isdigit():
            return f"DISPLAY={display!r} is not of the form [host]:N"
        if host in ("", "unix") or host.startswith("/"):
            sock = f"/tmp/.X11-unix/X{number}"
            targets = [(socket.AF_UNIX, "\0" + sock), (socket.AF_UNIX, sock)]
        else:
            targets = [(socket.AF_INET, (host, 6000 + int(number)))]
    for family, address in targets:
        try:
            with socket.socket(family, socket.SOCK_STREAM) as s:
                s.settimeout(1.0)
                s.connect(address)
            return None
        except OSError:
            continue
    name = f"WAYLAND_DISPLAY={wayland!r}" if wayland else f"DISPLAY={env.get('DISPLAY')!r}"
    return f"{name} names no display server that answers"


def run(args) -> int:
    cfg = config_from_args(args, args.controller)
    if args.seconds is not None and not args.seconds > 0:
        raise UsageError(f"--seconds {args.seconds:g}: must be > 0")
    if not has_display():
        raise UsageError("no display found (DISPLAY and WAYLAND_DISPLAY are unset): the MuJoCo "
                         "viewer needs one; run 'flexsim simulate --rrd run.rrd' and play it with "
                         "'rerun run.rrd' instead")
    why = unreachable_display()
    if why is not None:
        raise UsageError(f"{why}: the MuJoCo viewer needs a display; run 'flexsim simulate "
                         f"--rrd run.rrd' and play it with 'rerun --bind 127.0.0.1 run.rrd' instead")
    import mujoco.viewer  # noqa: F401  (the submodule; MuJoCo itself through flexsim._mujoco)

    from ..._mujoco import mujoco

    from ...run import maneuver
    from ...run import mujoco_run as mj_sim

    profile = maneuver.build(cfg)
    state = {"controller": args.controller, "restart": True, "rebuild": True}

    def on_key(key):
        if key == KEY_NEXT_CONTROLLER:
            i = CONTROLLERS.index(state["controller"])
            state["controller"] = CONTROLLERS[(i + 1) % len(CONTROLLERS)]
            state["rebuild"] = state["restart"] = True
        elif key == KEY_RESTART:
            state["restart"] = True

    rec = live_stream(args.rerun_url) if args.rerun else None
    law = PztFeedback.from_config(cfg, state["controller"])
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    mj_sim.check_step(model, cfg)
    l_part = mj_sim.LPart(model, sig, ex, law)
    print(f"flexsim view: F9 next controller, F10 restart; slew of {cfg.maneuver.angle_deg:g} deg "
          f"over {cfg.maneuver.rise_time_s:g} s", file=sys.stderr)
    # One step before the window opens loads the compiled step (Numba's cache: about a second),
    # so the first frames neither stall nor swallow key presses; the run restarts from rest.
    mj_sim.step_once(model, data, sig, ex, law, profile, l_part)
    mujoco.mj_resetData(model, data)
    with mujoco.viewer.launch_passive(model, data, key_callback=on_key,
                                      show_right_ui=False) as viewer:
        _top_view(viewer, cfg)
        t0 = time.perf_counter()
        last_live = -1.0
        earlier = 0.0  # simulated seconds of the runs before the last restart
        while viewer.is_running():
            if state["rebuild"]:
                law = PztFeedback.from_config(cfg, state["controller"])
                l_part = mj_sim.wire_law(model, sig, ex, law)
                state["rebuild"] = False
                print(f"flexsim view: controller {state['controller']}{_stability_note(cfg, law)}",
                      file=sys.stderr)
            if state["restart"]:
                earlier += data.time
                mujoco.mj_resetData(model, data)
                t0 = time.perf_counter()
                last_live = -1.0
                state["restart"] = False
            reset = False  # MuJoCo put the state back itself (its auto-reset on a blow-up)
            while data.time < time.perf_counter() - t0 and not reset:
                before = data.time
                mj_sim.step_once(model, data, sig, ex, law, profile, l_part)
                reset = data.time < before
            if (reset or not np.all(np.isfinite(data.qvel))
                    or np.max(np.abs(data.qpos[sig.hinge_qpos])) > 1):
                print(f"flexsim view: the run diverged at t = {data.time:.2f} s (a hinge angle "
                      f"exceeds 1 rad); restarting", file=sys.stderr)
                state["restart"] = True
            if rec is not None and data.time - last_live >= 1.0 / LIVE_RATE_HZ:
                log_live(rec, data.time, _nodes(ex, data, sig), data.qpos[ex["hub_qpos"]])
                last_live = data.time
            viewer.sync()
            if args.seconds is not None and earlier + data.time >= args.seconds:
                # Closing the passive viewer from code can crash or hang in GLFW's teardown
                # (google-deepmind/mujoco#790; seen here under Xvfb): report, flush, and leave
                # without tearing the window down. Closing the window by hand is unaffected.
                _report(state, ex, data, sig)
                if rec is not None:
                    rec.flush(timeout_sec=5.0)
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(0)
            time.sleep(0.002)
    _report(state, ex, data, sig)
    return 0


def _report(state, ex, data, sig) -> None:
    tip = planar_tip(ex, data, sig)
    print(f"flexsim view: closed at t = {data.time:.2f} s, controller {state['controller']}, "
          f"tip deflection {1e3 * tip:+.2f} mm", file=sys.stderr)


def _stability_note(cfg, law) -> str:
    """'' or a warning when ``law`` destabilises the linearised slewing system of ``cfg``."""
    growth = law_growth_rate(cfg, law)
    if growth <= 0:
        return ""
    return (f": UNSTABLE on this layout (a mode grows at {growth:.3g} 1/s; L-type feedback has "
            f"no Lyapunov guarantee, (2.46)); the thesis's L-type case is "
            f"'flexsim view --controller L' without --config (the preset ltype_tip)")


def _top_view(viewer, cfg) -> None:
    """Face the link's broad side at mid-slew, a little from above: the whole link and its sweep
    in view (from straight above the 0.4 mm thick link is a hairline)."""
    length = cfg.beam.length_m
    half = 0.5 * np.radians(cfg.maneuver.angle_deg)
    with viewer.lock():
        viewer.cam.lookat[:] = [0.5 * length * np.cos(half), 0.5 * length * np.sin(half), 0.0]
        viewer.cam.distance = 1.5 * length
        viewer.cam.azimuth = 90.0 + np.degrees(half)
        viewer.cam.elevation = -25.0


def planar_tip(ex, data, sig) -> float:
    """Tip deflection in the hub frame (m) of the state in ``data``."""
    from ...run.mujoco_run import planar_tip_deflection

    return float(planar_tip_deflection(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos]))


def _nodes(ex, data, sig) -> np.ndarray:
    """(N+1, 2) node positions in the hub frame (m) of the state in ``data``."""
    from ...run.mujoco_run import planar_nodes

    return planar_nodes(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos][None])[0]
