"""'flexsim compare' on a short slew: the table, the PNG figures and one .rrd that
'rerun rrd verify' accepts, holding every run; and the size of the default comparison's .rrd."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from flexsim.cli import main


def _rerun():
    return shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def test_compare_writes_table_figures_and_one_rrd(tmp_path, capsys):
    out = tmp_path / "cmp"
    rc = main(["compare", "--out", str(out), "--json", "--jobs", "2",
               "--set", "sim.duration_s=1.0", "--set", "maneuver.rise_time_s=0.5",
               "--recording-id", "flexsim-test-merge"])
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    # exit 1 when a run of the table is not stable (here the 1 s window ends with composite
    # still saturated), with one line naming it; everything is written either way
    unstable = [f"{r['case']} ({r['model']})" for r in data["runs"] if not r["stable"]]
    assert rc == (1 if unstable else 0)
    if unstable:
        assert f"not stable: {', '.join(unstable)}" in captured.err
    cases = {(r["case"], r["model"]) for r in data["runs"]}
    assert cases == {(c, m) for c in ("hub", "hub_ltype", "L", "A", "composite")
                     for m in ("mujoco", "fe")}
    for name in ("tip_deflections.png", "voltages_A.png", "voltages_composite.png",
                 "voltages_L.png", "mujoco_vs_fe_hub.png", "compare.rrd"):
        assert (out / name).stat().st_size > 0
    assert data["hub_rms_diff_rel"] < 0.05
    ok = subprocess.run([_rerun(), "rrd", "verify", str(out / "compare.rrd")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    from rerun.chunk import RrdReader

    reader = RrdReader(str(out / "compare.rrd"))
    assert [s.recording_id for s in reader.recordings()] == ["flexsim-test-merge"]
    ents = {c.entity_path for c in reader.store().stream()}
    for case in ("hub", "hub_ltype", "L", "A", "composite"):
        for model in ("mujoco", "fe"):
            assert f"/world/{case}/{model}/beam" in ents
            assert f"/series/tip_deflection_mm/{case}/{model}" in ents
    # patches named by position: the three default ones and the L case's tip patch
    for start in ("0.21", "0.47", "0.73", "0.95"):
        assert any(e.startswith(f"/series/voltage_v/pzt\\@{start}m/") for e in ents)


@pytest.mark.slow
def test_default_compare_rrd_fits_15_mb_and_verifies(tmp_path, capsys):
    """`make run`'s file at the defaults (10 runs x 40 s): at most 15 MB (issue 13; it was
    59 MB), and 'rerun rrd verify' accepts it. How long verify takes is measured by
    scripts/bench_rrd.py, not here (a timed test flakes on a loaded machine)."""
    out = tmp_path / "cmp"
    assert main(["compare", "--out", str(out), "--json", "--jobs", "2"]) == 0
    capsys.readouterr()
    size = (out / "compare.rrd").stat().st_size
    assert size <= 15e6, f"{size / 1e6:.1f} MB"
    ok = subprocess.run([_rerun(), "rrd", "verify", str(out / "compare.rrd")],
                        capture_output=True, text=True, timeout=600)
    assert ok.returncode == 0, ok.stderr
