"""The compiled run loop (flexsim._jit) against the Python loop, and the kinetic energy computed
after the run against MuJoCo's own (mj_energyVel)."""

import os

import mujoco
import numpy as np
import pytest

from controllers import PztFeedback
from flexsim.run import _kernels as _jit
from flexsim import config
from flexsim.run import mujoco_run as mj_sim
from flexsim.run.simulate import simulate


@pytest.mark.skipif(os.environ.get("FLEXSIM_JIT") == "0", reason="FLEXSIM_JIT=0 turns it off")
def test_numba_loop_is_active():
    """numba is a dependency: the fast path is what users get (FLEXSIM_JIT=0 turns it off)."""
    assert _jit.step_range is not None, _jit.REASON
    assert _jit.kinetic is not None, _jit.REASON


@pytest.mark.parametrize("use_jit", [True, False])
def test_kinetic_energy_equals_mujoco(use_jit, monkeypatch):
    """The vectorised planar kinetic energy equals mj_energyVel at random, large deflections
    (hinges +-0.3 rad, so the chain's geometry matters) to round-off."""
    if not use_jit:
        monkeypatch.setattr(_jit, "kinetic", None)
    cfg = config.defaults()
    model, data, _, ex = mj_sim.prepare(cfg, PztFeedback.from_config(cfg, "composite"))
    model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    rng = np.random.default_rng(1)
    q = rng.normal(0.0, 0.3, (20, model.nq))
    v = rng.normal(0.0, 2.0, (20, model.nv))
    ref = []
    for qk, vk in zip(q, v):
        data.qpos[:], data.qvel[:] = qk, vk
        mujoco.mj_forward(model, data)
        ref.append(data.energy[1])
    np.testing.assert_allclose(ex["kinetic"](q, v), ref, rtol=1e-12)


def test_kinetic_energy_rejects_a_non_chain():
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="serial chain"):
        mj_sim.planar_kinetic_energy(model)


CASES = {
    "composite": ["maneuver.rise_time_s=3.0", "sim.duration_s=5.0"],
    "prescribed": ["maneuver.rise_time_s=1.0", "sim.duration_s=2.0", "maneuver.mode=prescribed"],
    "saturating": ["maneuver.rise_time_s=0.5", "sim.duration_s=2.0", "pzt.max_voltage_v=20"],
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_loop_equals_python_loop(case, monkeypatch):
    """Same steps, same run: tip to 1e-12 m, voltages to 1e-6 of the limit (the L part sums in
    another order, and a voltage a round-off from the limit may clip on one side only)."""
    cfg = config.load(None, CASES[case])
    fast = simulate(cfg, "composite", "mujoco")
    monkeypatch.setattr(_jit, "step_range", None)
    slow = simulate(cfg, "composite", "mujoco")
    assert fast.stable == slow.stable and len(fast.t_s) == len(slow.t_s)
    np.testing.assert_allclose(fast.tip_deflection_m, slow.tip_deflection_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.hub_torque_nm, slow.hub_torque_nm, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.voltage_v, slow.voltage_v, rtol=0,
                               atol=1e-6 * cfg.pzt.max_voltage_v)
    if case == "saturating":
        assert np.abs(fast.voltage_v).max() == pytest.approx(cfg.pzt.max_voltage_v)


def test_planar_tip_deflection_is_the_last_node():
    rng = np.random.default_rng(2)
    nodes = np.cumsum(rng.uniform(0.02, 0.08, 21)) - 0.05
    q = rng.normal(0.0, 0.2, (7, 20))
    np.testing.assert_allclose(mj_sim.planar_tip_deflection(nodes, q),
                               mj_sim.planar_nodes(nodes, q)[:, -1, 1], rtol=0, atol=1e-15)
