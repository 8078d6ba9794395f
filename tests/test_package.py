"""The installed package stands alone: the wheel holds the defaults and the presets, and a
non-editable install finds them without the repository (issue 10: ``--controller L`` once
looked for ``configs/`` beside the source tree)."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from flexsim import config

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(out), str(ROOT)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    (path,) = out.glob("flexsim-*.whl")
    return path


def _run_unpacked(wheel, tmp_path, code: str) -> str:
    """Run ``code`` with the wheel unpacked alone on sys.path, away from the repository;
    returns its stdout (asserting exit 0)."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path, env={"PYTHONPATH": str(site), "PATH": ""}, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_wheel_holds_the_defaults_and_every_preset(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "flexsim/config/defaults.toml" in names
    presets = {n for n in names if n.startswith("flexsim/config/presets/") and n.endswith(".toml")}
    assert presets == {f"flexsim/config/presets/{p}.toml" for p in config.presets()}
    assert {"ltype_tip", "three_patch", "kane_spinup"} <= set(config.presets())
    assert "flexsim/config/presets/kane_spinup.csv" in names  # the preset's hub-angle table


def test_installed_wheel_runs_the_l_preset_outside_the_repository(wheel, tmp_path):
    """The wheel unpacked alone on sys.path (no repository beside it) loads the L-type preset
    by name, as `flexsim simulate --controller L` does."""
    out = _run_unpacked(wheel, tmp_path, (
        "import flexsim.config as c; import pathlib; "
        "assert 'site' in pathlib.Path(c.__file__).parts, c.__file__; "
        "cfg = c.load('ltype_tip'); print(len(cfg.patches), cfg.patches[0].start_m)"))
    assert out.split() == ["1", "0.95"]


def test_installed_wheel_reads_a_presets_table_beside_it(wheel, tmp_path):
    """A preset's relative ``maneuver.file`` is read from the preset's own folder (package data),
    so the Kane spin-up's table loads from the unpacked wheel, whatever the working directory."""
    out = _run_unpacked(wheel, tmp_path, (
        "import flexsim.config as c; from flexsim.run import maneuver; "
        "cfg = c.load('kane_spinup'); p = maneuver.build(cfg); "
        "assert 'site' in cfg.maneuver.file, cfg.maneuver.file; print(float(p.rate(20.0)))"))
    assert abs(float(out) - 6.0) < 1e-6


def test_a_relative_table_in_a_user_file_is_read_beside_that_file(tmp_path, monkeypatch):
    (tmp_path / "cfg").mkdir()
    (tmp_path / "cfg" / "t.csv").write_text("t_s,theta_rad\n0,0\n1,0.5\n")
    (tmp_path / "cfg" / "run.toml").write_text('[maneuver]\nprofile = "table"\nfile = "t.csv"\n')
    monkeypatch.chdir(tmp_path)
    cfg = config.load("cfg/run.toml")
    assert Path(cfg.maneuver.file).is_absolute()
    assert Path(cfg.maneuver.file).samefile(tmp_path / "cfg" / "t.csv")
    cfg = config.load("cfg/run.toml", ["maneuver.file='cfg/t.csv'"])  # --set: working directory
    assert cfg.maneuver.file == "cfg/t.csv"


def test_config_accepts_a_preset_by_bare_name_and_lists_them_on_a_miss():
    assert config.load("three_patch") == config.defaults()
    with pytest.raises(config.ConfigError, match="presets: kane_spinup, ltype_tip, three_patch"):
        config.load("no_such_preset")


def test_every_schema_field_has_its_one_default_in_defaults_toml():
    """Defaults live in one place: defaults.toml sets every field of every section, and the
    schema gives no field a default of its own except a patch's gains."""
    import dataclasses
    import tomllib

    data = tomllib.loads(config.DEFAULTS.read_text())
    for name, cls in config.SECTIONS.items():
        fields = {f.name for f in dataclasses.fields(cls)}
        assert set(data[name]) == fields, name
        own = [f.name for f in dataclasses.fields(cls)
               if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING]
        assert own == [], f"[{name}] has schema defaults {own}: put them in defaults.toml"
