"""scripts/studies/robustness.py --quick (a few gentle short runs): it writes its page and its
four figures, and the page's numbers are those of the sweeps' own tables."""

import math
import subprocess
import sys
from pathlib import Path

import pytest

from flexsim.analysis.sweep import table as tbl

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_robustness_study_quick(tmp_path):
    doc, figs, runs = tmp_path / "robustness.md", tmp_path / "fig", tmp_path / "runs"
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "studies" / "robustness.py"),
                        "--quick", "--samples", "4", "--mujoco", "1", "--workers", "1",
                        "--runs", str(runs), "--doc", str(doc), "--figures", str(figs)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    text = doc.read_text()
    assert "NOT the published numbers" in text
    for name in ("reduction_histogram", "sensitivity", "fe_vs_mujoco", "slew_gain_grid"):
        assert (figs / f"{name}.png").stat().st_size > 0
        assert f"fig/{name}.png" in text
    rows = tbl.read(runs / "monte_carlo").to_pylist()
    laws = {"hub", "A", "composite", "dissipative"}  # every PZT law the study knows, and hub-only
    assert len(rows) == 4 * len(laws) and {r["controller"] for r in rows} == laws
    hub = {r["hub.inertia_kg_m2"]: r["tip_rms_after_slew_m"] for r in rows
           if r["controller"] == "hub"}
    red = sorted(1 - r["tip_rms_after_slew_m"] / hub[r["hub.inertia_kg_m2"]] for r in rows
                 if r["controller"] == "composite")
    median = 0.5 * (red[1] + red[2])
    assert math.isfinite(median)
    assert f"| composite | 100.0% | {median:.1%} |" in text
