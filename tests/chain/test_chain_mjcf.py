"""The export command: the link and the scene it writes (the checked-in model folder: test_model_folder.py)."""

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np

from flexsim import chain
from flexsim import config

ROOT = Path(__file__).resolve().parents[2]


def _flexsim(*args):
    return subprocess.run([sys.executable, "-m", "flexsim", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def test_export_command_writes_link_and_scene(tmp_path):
    out = tmp_path / "link.xml"
    r = _flexsim("export-mjcf", "--set", "sim.bodies=30", "--out", str(out), "--scene")
    assert r.returncode == 0, r.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    assert sum(model.joint(j).name.startswith("hinge") for j in range(model.njnt)) == 30
    assert (tmp_path / "scene.xml").read_text() == chain.scene_xml("link.xml")


def test_export_command_bad_folder_is_one_line_error(tmp_path):
    r = _flexsim("export-mjcf", "--out", str(tmp_path / "missing" / "link.xml"))
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "GLFW" not in ln
             and "warnings.warn" not in ln]
    assert len(lines) == 1 and lines[0].startswith("flexsim export-mjcf: error: ")


def test_chain_tables_in_readme_and_docs_are_current():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "chain_table.py"), "--check"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr


def test_modes_both_json_shows_the_done_when():
    # Issue 3, done-when: default configuration and bodies, tuned chain's first 3 frequencies
    # within 0.2% of the converged FE model (fe_elements >= 80), shown by this command.
    import json

    r = _flexsim("modes", "--model", "both", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["fe"]["elements"] >= 80 and out["mujoco"]["tuned"] is True
    assert out["mujoco"]["bodies"] == config.defaults().sim.bodies
    assert set(out["mujoco"]) >= {"omega_rad_s", "bodies", "tuned"}
    assert all(abs(p) < 0.2 for p in out["mujoco_vs_fe_percent"][:3])
    mj, fd = np.array(out["mujoco"]["omega_rad_s"]), np.array(out["mujoco"]["fd_omega_rad_s"])
    np.testing.assert_allclose(fd, mj, rtol=1e-8)  # see test_chain.py for the tolerance
    r = _flexsim("modes", "--model", "mujoco", "--untuned", "--json")
    out = json.loads(r.stdout)
    assert out["mujoco"]["tuned"] is False and "fe" not in out
