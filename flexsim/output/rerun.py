"""Rerun recordings of slew runs: one ``.rrd`` holding one or more runs, logged in columns.

Every run ``r`` (named ``{model}_{label}``, e.g. ``mujoco_composite``; the label is the
controller unless the run has a ``case`` name) contributes, on the
timeline ``t`` (a duration, s):

- ``world/{label}/{model}/beam``: the link's centreline in the world frame (LineStrips3D,
  one strip per frame at the runs' 50 Hz frame rate; the hub axis is world z, the link starts
  along +x). MuJoCo is drawn grey, the FE model blue, so the FE shape overlays the chain's;
- ``world/{label}/{model}/patches``: one thick strip per patch over its span, coloured by
  its voltage (blue -V_max .. grey 0 .. red +V_max);
- ``world/{label}/{model}/hub``: a spoke showing the hub angle; ``.../tip_trail``: the tip's
  path over the last :data:`TRAIL_S` s;
- cases (labels) are stacked :data:`CASE_SPACING_M` apart along the hub axis (z); the models
  of one case overlay each other;
- ``hub_frame_x{M}/{label}/{model}/beam``: the same shape in the hub frame with the
  deflection magnified :data:`MAGNIFY` times (deflections are about 1 % of the length);
- ``series/{quantity}/{run}``: Scalars at :data:`SERIES_RATE_HZ` for every quantity of
  :meth:`flexsim.run.Result.columns` (voltages, forces and signals per patch as
  ``series/voltage_pzt1_v/{run}`` ...), so one time-series view per quantity compares runs.

All data go through ``send_columns`` (never one log call per step). The default blueprint
(3D world view, magnified hub-frame view, tip deflection, voltages, hub angle and torque,
Lyapunov function) is stored in the file. Play it with ``rerun FILE.rrd``.
"""

from __future__ import annotations

import numpy as np

MAGNIFY = 20.0
CASE_SPACING_M = 0.15  # cases stacked along the hub axis; a case's models overlay each other
SERIES_RATE_HZ = 200.0
TRAIL_S = 2.0
MODEL_RGBA = {"mujoco": (150, 150, 160, 255), "fe": (60, 120, 230, 255)}
APP_ID = "flexsim"


def run_name(res) -> str:
    return f"{res.model}_{res.label}"


def voltage_colors(v: np.ndarray, v_max: float) -> np.ndarray:
    """(..., 4) uint8 RGBA for voltages: blue at -v_max, grey at 0, red at +v_max."""
    s = np.clip(np.asarray(v, float) / v_max, -1.0, 1.0)[..., None]
    grey = np.array([170, 170, 170, 255], float)
    red = np.array([220, 30, 30, 255], float)
    blue = np.array([30, 60, 220, 255], float)
    return np.where(s >= 0, grey + s * (red - grey), grey - s * (blue - grey)).astype(np.uint8)


def _world(nodes_hub: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(F, n, 3) world positions from hub-frame (F, n, 2) nodes and hub angles (F,)."""
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    x, y = nodes_hub[..., 0], nodes_hub[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, np.zeros_like(x)], axis=-1)


def _patch_strips(nodes_hub: np.ndarray, spans) -> list[np.ndarray]:
    """Per patch, the indices of the nodes from its start to its end."""
    x0 = nodes_hub[0, :, 0]
    return [np.nonzero((x0 >= s - 1e-9) & (x0 <= e + 1e-9))[0] for s, e in spans]


def log_run(rec, res, v_max: float, z_m: float = 0.0) -> None:
    """Log one :class:`flexsim.run.Result` into the recording ``rec``; its 3D drawings are
    lifted by ``z_m`` along the hub axis (so that several cases stack instead of overlapping)."""
    import rerun as rr

    name = run_name(res)
    ft = np.asarray(res.frame_t_s, float)
    if len(ft) == 0:
        return
    nodes = np.asarray(res.frame_nodes_hub_m, float)
    theta = np.interp(ft, res.t_s, res.hub_angle_rad)
    world = _world(nodes, theta)
    world[..., 2] += z_m
    times = [rr.TimeColumn("t", duration=ft)]
    base = f"world/{res.label}/{res.model}"
    color = MODEL_RGBA.get(res.model, (200, 200, 200, 255))
    rr.send_columns(f"{base}/beam", indexes=times, recording=rec,
                    columns=rr.LineStrips3D.columns(strips=list(world), radii=[0.002] * len(ft),
                                                    colors=[color] * len(ft)))
    idx = _patch_strips(nodes, res.patch_spans_m)
    if idx:
        volt = np.stack([np.interp(ft, res.t_s, res.voltage_v[:, i]) for i in range(len(idx))], 1)
        strips = [world[f, k] for f in range(len(ft)) for k in idx]
        cols = voltage_colors(volt, v_max).reshape(-1, 4)
        rr.send_columns(f"{base}/patches", indexes=times, recording=rec,
                        columns=rr.LineStrips3D.columns(
                            strips=strips, radii=[0.006] * len(strips), colors=cols
                        ).partition([len(idx)] * len(ft)))
    spoke = np.stack([np.stack([0 * theta, 0 * theta, 0 * theta + z_m], 1),
                      np.stack([0.06 * np.cos(theta), 0.06 * np.sin(theta), 0 * theta + z_m], 1)],
                     1)
    rr.send_columns(f"{base}/hub", indexes=times, recording=rec,
                    columns=rr.LineStrips3D.columns(strips=list(spoke), radii=[0.01] * len(ft),
                                                    colors=[(60, 70, 90, 255)] * len(ft)))
    tip = world[:, -1]
    k = max(2, int(round(TRAIL_S / max(ft[1] - ft[0], 1e-9)))) if len(ft) > 1 else 2
    trail = [tip[max(0, f - k + 1): f + 1] if f > 0 else tip[:1].repeat(2, 0)
             for f in range(len(ft))]
    rr.send_columns(f"{base}/tip_trail", indexes=times, recording=rec,
                    columns=rr.LineStrips3D.columns(strips=trail, radii=[0.001] * len(ft),
                                                    colors=[(230, 60, 60, 255)] * len(ft)))
    mag = nodes.copy()
    mag[..., 1] *= MAGNIFY
    mag3 = np.concatenate([mag, np.full(mag.shape[:-1] + (1,), z_m)], axis=-1)
    rr.send_columns(f"hub_frame_x{MAGNIFY:g}/{res.label}/{res.model}/beam", indexes=times,
                    recording=rec,
                    columns=rr.LineStrips3D.columns(strips=list(mag3), radii=[0.002] * len(ft),
                                                    colors=[color] * len(ft)))
    h = res.t_s[1] - res.t_s[0] if len(res.t_s) > 1 else 1.0
    every = max(1, int(round(1.0 / (SERIES_RATE_HZ * h))))
    sel = np.arange(0, len(res.t_s), every)
    st = [rr.TimeColumn("t", duration=res.t_s[sel])]
    for qty, values in res.columns().items():
        if qty == "t_s":
            continue
        rr.send_columns(f"series/{qty}/{name}", indexes=st, recording=rec,
                        columns=rr.Scalars.columns(scalars=np.asarray(values, float)[sel]))
    if res.sensed:
        log_sensed(rec, res, name)


def log_sensed(rec, res, name: str) -> None:
    """Experiment runs (issue 6): the sensed signals at the loop's sample instants, each beside
    its true counterpart in the same series view: ``series/tip_deflection_m/{run}_sensed``
    (ShapeTape rebuild), ``series/hub_angle_rad/{run}_encoder``,
    ``series/a_signal_pzt{i}_rad_s/{run}_sensed``, ``series/l_signal_pzt{i}_m_s/{run}_sensed``,
    ``series/voltage_pzt{i}_v/{run}_command`` (before the amplifier), and per ShapeTape zone k
    ``series/curvature_zone{k}_per_m/{run}_sensed`` and ``.../{run}_true``."""
    import rerun as rr

    s = res.sensed
    st = [rr.TimeColumn("t", duration=np.asarray(s["t_s"], float))]

    def send(path, values):
        rr.send_columns(path, indexes=st, recording=rec,
                        columns=rr.Scalars.columns(scalars=np.asarray(values, float)))

    send(f"series/tip_deflection_m/{name}_sensed", s["tip_w_m"])
    send(f"series/hub_angle_rad/{name}_encoder", s["hub_angle_rad"])
    for i in range(s["a_rad_s"].shape[1]):
        send(f"series/a_signal_pzt{i + 1}_rad_s/{name}_sensed", s["a_rad_s"][:, i])
        send(f"series/l_signal_pzt{i + 1}_m_s/{name}_sensed", s["l_m_s"][:, i])
        send(f"series/voltage_pzt{i + 1}_v/{name}_command", s["command_v"][:, i])
    for k in range(s["curvature_per_m"].shape[1]):
        send(f"series/curvature_zone{k + 1}_per_m/{name}_sensed", s["curvature_per_m"][:, k])
        send(f"series/curvature_zone{k + 1}_per_m/{name}_true", s["true_curvature_per_m"][:, k])


def blueprint(results):
    """The default layout: 3D views on the left, time series on the right."""
    import rerun.blueprint as rrb

    p = max((r.n_patches for r in results), default=0)
    series = [rrb.TimeSeriesView(origin="series/tip_deflection_m", name="tip deflection (m)")]
    series += [rrb.TimeSeriesView(origin=f"series/voltage_pzt{i + 1}_v", name=f"PZT {i + 1} voltage (V)")
               for i in range(p)]
    if any(r.sensed for r in results):  # experiment runs: sensed beside true
        series += [rrb.TimeSeriesView(origin=f"series/a_signal_pzt{i + 1}_rad_s",
                                      name=f"PZT {i + 1} A signal, true and sensed (rad/s)")
                   for i in range(p)]
        series.append(rrb.TimeSeriesView(origin="series/curvature_zone1_per_m",
                                         name="ShapeTape zone 1 curvature, true and sensed (1/m)"))
    series += [rrb.TimeSeriesView(origin="series/hub_angle_rad", name="hub angle (rad)"),
               rrb.TimeSeriesView(origin="series/hub_torque_nm", name="hub torque (N m)"),
               rrb.TimeSeriesView(origin="series/lyapunov_j", name="Lyapunov V (J)")]
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Vertical(rrb.Spatial3DView(origin="world", name="world (true scale)"),
                     rrb.Spatial3DView(origin=f"hub_frame_x{MAGNIFY:g}",
                                       name=f"hub frame, deflection x{MAGNIFY:g}")),
        rrb.Vertical(*series), column_shares=[1, 1]), collapse_panels=True)


def write_rrd(path, results, cfg, recording_id: str | None = None) -> None:
    """Write every run of ``results`` into one recording saved at ``path``."""
    import rerun as rr

    rec = rr.RecordingStream(APP_ID, recording_id=recording_id or f"flexsim-{len(results)}-runs",
                             send_properties=False)
    rec.save(str(path), default_blueprint=blueprint(results))
    rr.log("description", rr.TextDocument(_description(results, cfg), media_type="text/markdown"),
           static=True, recording=rec)
    levels = {label: k for k, label in enumerate(dict.fromkeys(r.label for r in results))}
    for res in results:
        log_run(rec, res, cfg.pzt.max_voltage_v, z_m=CASE_SPACING_M * levels[res.label])
    rec.flush()
    rec.disconnect()


def _description(results, cfg) -> str:
    lines = ["# flexsim runs", "", f"Slew {cfg.maneuver.angle_deg:g} deg, profile "
             f"{cfg.maneuver.profile}, rise {cfg.maneuver.rise_time_s:g} s, mode {cfg.maneuver.mode}.",
             "", "| run | tip RMS after slew (mm) | stable |", "|---|---|---|"]
    for r in results:
        lines.append(f"| {run_name(r)} | {1e3 * r.metrics.tip_rms_after_slew_m:.3f} | {r.stable} |")
    return "\n".join(lines)


def live_stream(url: str | None = None):
    """A recording streamed live: to the viewer at ``url`` (gRPC), else to a viewer it spawns."""
    import rerun as rr

    rec = rr.RecordingStream("flexsim-view")
    if url:
        rec.connect_grpc(url)
    else:
        rec.spawn()
    return rec


def log_live(rec, t_s: float, nodes_hub_m: np.ndarray, hub_angle_rad: float) -> None:
    """Log one live frame: the link's centreline in the world frame from its hub-frame nodes
    (N+1, 2) and the hub angle, and the tip deflection series, at time ``t_s``."""
    import rerun as rr

    world = _world(nodes_hub_m[None], np.array([hub_angle_rad]))[0]
    rec.set_time("t", duration=float(t_s))
    rec.log("world/beam", rr.LineStrips3D([world], radii=0.002))
    rec.log("series/tip_deflection_m", rr.Scalars(float(nodes_hub_m[-1, 1])))
