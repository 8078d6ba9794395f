"""'flexsim compare' on a short slew: the table, the PNG figures and one .rrd that
'rerun rrd verify' accepts, holding every run."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

from flexsim.cli import main


def test_compare_writes_table_figures_and_one_rrd(tmp_path, capsys):
    out = tmp_path / "cmp"
    rc = main(["compare", "--out", str(out), "--json", "--jobs", "2",
               "--set", "sim.duration_s=1.0", "--set", "maneuver.rise_time_s=0.5"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    cases = {(r["case"], r["model"]) for r in data["runs"]}
    assert cases == {(c, m) for c in ("hub", "hub_ltype", "L", "A", "composite")
                     for m in ("mujoco", "fe")}
    for name in ("tip_deflections.png", "voltages_A.png", "voltages_composite.png",
                 "voltages_L.png", "mujoco_vs_fe_hub.png", "compare.rrd"):
        assert (out / name).stat().st_size > 0
    assert data["hub_rms_diff_rel"] < 0.05
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    ok = subprocess.run([exe, "rrd", "verify", str(out / "compare.rrd")], capture_output=True,
                        text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    from rerun.chunk import RrdReader

    ents = {c.entity_path for c in RrdReader(str(out / "compare.rrd")).store().stream()}
    for case in ("hub", "hub_ltype", "L", "A", "composite"):
        for model in ("mujoco", "fe"):
            assert f"/world/{case}/{model}/beam" in ents
