"""Rerun recordings: read back with rerun.chunk.RrdReader and checked by 'rerun rrd verify'."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flexsim import config
from flexsim.output import rerun as rrd
from flexsim.run.simulate import simulate


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    cfg = config.load(None, ["maneuver.rise_time_s=1.0", "sim.duration_s=2.0"])
    runs = [simulate(cfg, "composite", "mujoco"), simulate(cfg, "composite", "fe")]
    path = tmp_path_factory.mktemp("rrd") / "runs.rrd"
    rrd.write_rrd(path, runs, cfg)
    return path, runs


def _rows_by_entity(path):
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    rows = {}
    for chunk in reader.store().stream():
        if chunk.is_static:
            continue
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return reader, rows


def test_entities_and_row_counts(recording):
    path, runs = recording
    reader, rows = _rows_by_entity(path)
    assert reader.blueprints(), "the default blueprint is stored in the file"
    for r in runs:
        frames = len(r.frame_t_s)
        base = f"/world/composite/{r.model}"
        for ent in ("beam", "patches", "hub", "tip_trail"):
            assert rows[f"{base}/{ent}"] == frames
        assert rows[f"/hub_frame_x{rrd.MAGNIFY:g}/composite/{r.model}/beam"] == frames
        n_series = len(range(0, len(r.t_s), round(1 / (rrd.SERIES_RATE_HZ * r.timestep_s))))
        name = rrd.run_name(r)
        for qty in ("tip_deflection_m", "voltage_pzt1_v", "voltage_pzt3_v", "hub_torque_nm",
                    "lyapunov_j", "lyapunov_rate_w", "force_pzt2_n"):
            assert rows[f"/series/{qty}/{name}"] == n_series


def test_rerun_rrd_verify_accepts_the_file(recording):
    path, _ = recording
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    out = subprocess.run([exe, "rrd", "verify", str(path)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr


def test_voltage_colours_span_blue_grey_red():
    c = rrd.voltage_colors(np.array([-200.0, 0.0, 200.0, 400.0]), 200.0)
    assert tuple(c[0][:3]) == (30, 60, 220)
    assert tuple(c[1][:3]) == (170, 170, 170)
    assert tuple(c[2][:3]) == (220, 30, 30) == tuple(c[3][:3])
