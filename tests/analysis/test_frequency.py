"""The sine sweep of the nonlinear MuJoCo run against the chain's linearised plant, and
``flexsim bode`` writing its figures."""

import json

import numpy as np

from flexsim import config
from flexsim.analysis.frequency import sine_sweep
from flexsim.cli import main
from flexsim.linear import oscillatory_modes, plant


def test_sine_sweep_of_the_nonlinear_chain_matches_the_plant_below_mode_3():
    cfg = config.load()
    mode3_hz = oscillatory_modes(plant(cfg, "mujoco"), 4)[3]["frequency_hz"]  # pole 0: the hub
    s = sine_sweep(cfg, "v_pzt1", frequency_hz=(0.8, 1.4, 2.6, 4.1), duration_s=5.0)
    assert np.all(s.frequency_hz < mode3_hz)
    assert np.all(np.abs(np.abs(s.gain) / np.abs(s.linear_gain) - 1) < 0.02)
    assert s.fit_residual_m < 1e-3 * np.max(np.abs(s.gain)) * 20.0   # fit of a 20 V drive


def test_bode_writes_a_figure_per_input(tmp_path, capsys):
    assert main(["bode", "--out", str(tmp_path), "--no-sweep", "--json",
                 "--set", "sim.fe_modes=20"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = ["hub_ref_rad", "v_pzt1", "v_pzt2", "v_pzt3"]
    assert [p.rsplit("bode_", 1)[1] for p in data["figures"]] == [f"{n}.png" for n in names]
    for p in data["figures"]:
        assert (tmp_path / p.rsplit("/", 1)[1]).stat().st_size > 10_000
    assert main(["bode", "--out", str(tmp_path), "--model", "fe,nope"]) == 2
