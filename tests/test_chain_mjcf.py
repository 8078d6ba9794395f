"""The checked-in MJCF is what the builder makes today; the export command and the scene."""

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np

from flexsim import chain, config
from flexsim.commands import export_mjcf

ROOT = Path(__file__).resolve().parents[1]
MJCF = ROOT / "mjcf"


def test_checked_in_link_equals_the_builder_output():
    built = export_mjcf.link_xml(config.defaults())
    assert (MJCF / "flexible_link.xml").read_text() == built, \
        "mjcf/flexible_link.xml is stale: run .venv/bin/python scripts/make_mjcf.py"


def test_checked_in_scene_equals_the_generator_output_and_loads():
    assert (MJCF / "scene.xml").read_text() == export_mjcf.scene_xml("flexible_link.xml")
    scene = mujoco.MjModel.from_xml_path(str(MJCF / "scene.xml"))
    link = mujoco.MjModel.from_xml_path(str(MJCF / "flexible_link.xml"))
    # The scene adds only a floor geom (and a camera, a light) to the link.
    assert scene.nbody == link.nbody and scene.njnt == link.njnt and scene.nu == link.nu
    assert scene.ngeom == link.ngeom + 1 and scene.ncam == link.ncam + 1
    data = mujoco.MjData(scene)
    mujoco.mj_step(scene, data)
    assert data.ncon == 0  # the link's geoms never collide (contype = conaffinity = 0)


def test_checked_in_file_compiles_to_the_same_model_as_build_model():
    from_file = mujoco.MjModel.from_xml_path(str(MJCF / "flexible_link.xml"))
    built, _ = chain.build_model(config.defaults())
    for field in ("jnt_stiffness", "body_mass", "body_inertia", "actuator_gear", "tendon_length0",
                  "wrap_prm"):
        np.testing.assert_array_equal(getattr(from_file, field), getattr(built, field))


def _flexsim(*args):
    return subprocess.run([sys.executable, "-m", "flexsim", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def test_export_command_writes_link_and_scene(tmp_path):
    out = tmp_path / "link.xml"
    r = _flexsim("export-mjcf", "--set", "sim.bodies=30", "--out", str(out), "--scene")
    assert r.returncode == 0, r.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    assert sum(model.joint(j).name.startswith("hinge") for j in range(model.njnt)) == 30
    assert (tmp_path / "scene.xml").read_text() == export_mjcf.scene_xml("link.xml")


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
