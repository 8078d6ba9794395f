"""The saturated loop (issue 12, item 1): at the resolutions docs/saturation.md found
converged, both models agree on the issue's 2 s composite slew (same verdict, tip traces
within 5 % of the peak, RMS); at the defaults, where they disagree, each run says so."""

import numpy as np
import pytest

from flexsim import config
from flexsim.run.simulate import SATURATED_FE_MODES, SATURATED_H_OMEGA, simulate

FAST = ["maneuver.rise_time_s=2", "sim.duration_s=5"]


@pytest.fixture(scope="module")
def refined():
    mj = simulate(config.load(None, FAST + ["sim.timestep_s=2.5e-4"]), "composite", "mujoco")
    fe = simulate(config.load(None, FAST + [f"sim.fe_modes={SATURATED_FE_MODES}"]),
                  "composite", "fe")
    return mj, fe


def test_both_models_agree_on_the_saturated_fast_slew(refined):
    mj, fe = refined
    assert np.abs(mj.voltage_v).max() == pytest.approx(200.0)  # it does saturate
    assert mj.stable == fe.stable
    tip_fe = np.interp(mj.t_s, fe.t_s, fe.tip_deflection_m)
    diff = np.sqrt(np.mean((mj.tip_deflection_m - tip_fe) ** 2))
    assert diff < 0.05 * np.abs(mj.tip_deflection_m).max()
    assert mj.warnings == () and fe.warnings == ()


def test_a_saturated_run_at_an_unconverged_resolution_warns():
    cfg = config.load(None, FAST)
    mj = simulate(cfg, "composite", "mujoco")
    (line,) = mj.warnings
    h_omega = cfg.sim.timestep_s * mj.info["omega_max_rad_s"]
    assert h_omega > SATURATED_H_OMEGA and f"h omega_max = {h_omega:.2f}" in line
    assert "sim.timestep_s <=" in line and mj.to_json()["warnings"] == [line]
    fe = simulate(cfg, "composite", "fe")
    assert len(fe.warnings) == 1 and "sim.fe_modes <= 20" in fe.warnings[0]
    # an unsaturated run at the same settings does not warn
    assert simulate(config.load(), "composite", "mujoco").warnings == ()
