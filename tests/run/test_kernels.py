"""The one MuJoCo step and the FE run's step (flexsim.run._kernels), compiled, against the same
functions interpreted (FLEXSIM_JIT=0, in a subprocess: the switch is read at import), and the
kinetic energy computed after the run against MuJoCo's own (mj_energyVel)."""

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from controllers import PztFeedback
from flexsim.run import _kernels as _jit
from flexsim import config
from flexsim.run import maneuver
from flexsim.run import mujoco_run as mj_sim
from flexsim.run.simulate import simulate


@pytest.mark.skipif(os.environ.get("FLEXSIM_JIT") == "0", reason="FLEXSIM_JIT=0 turns it off")
def test_numba_loop_is_active():
    """numba is a dependency: the fast path is what users get (FLEXSIM_JIT=0 turns it off)."""
    assert _jit.COMPILED, _jit.REASON
    assert hasattr(_jit.step_range, "py_func") and hasattr(_jit.kinetic, "py_func")


def test_kinetic_energy_equals_mujoco():
    """The planar kinetic energy equals mj_energyVel at random, large deflections (hinges
    +-0.3 rad, so the chain's geometry matters) to round-off."""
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


# The FE run's loop (_kernels.fe_steps) on cases that switch saturation patterns (issue 11).
FE_CASES = {
    "fe_saturating": (["maneuver.rise_time_s=0.5", "sim.duration_s=1.0", "pzt.max_voltage_v=20"],
                      "composite"),
    "fe_dissipative": (["maneuver.rise_time_s=0.5", "sim.duration_s=1.0"], "dissipative"),
    "fe_prescribed": (["maneuver.rise_time_s=0.5", "sim.duration_s=1.0",
                       "maneuver.mode=prescribed", "pzt.max_voltage_v=20"], "composite"),
}
KEYS = ("tip_deflection_m", "hub_torque_nm", "voltage_v", "kinetic_j")

_INTERPRETED = """
import sys, numpy as np
from flexsim import config
from flexsim.run import _kernels
from flexsim.run.simulate import simulate
assert not _kernels.COMPILED and _kernels.REASON == "FLEXSIM_JIT=0"
cases = {cases!r}
out = {{}}
for name, sets in cases.items():
    r = simulate(config.load(None, sets), "composite", "mujoco")
    for key in {keys!r}:
        out[name + "/" + key] = getattr(r, key)
from threadpoolctl import threadpool_limits
for name, (sets, law) in {fe_cases!r}.items():
    with threadpool_limits(1):
        r = simulate(config.load(None, sets), law, "fe")
    out[name + "/patterns"] = r.info["saturation_patterns"]
    for key in {keys!r}:
        out[name + "/" + key] = getattr(r, key)
np.savez(sys.argv[1], **out)
"""


@pytest.fixture(scope="module")
def interpreted(tmp_path_factory):
    """The CASES run with FLEXSIM_JIT=0: the same step functions, interpreted."""
    path = tmp_path_factory.mktemp("jit") / "interpreted.npz"
    env = dict(os.environ, FLEXSIM_JIT="0")
    script = _INTERPRETED.format(cases=CASES, fe_cases=FE_CASES, keys=KEYS)
    subprocess.run([sys.executable, "-c", script, str(path)], env=env, check=True, timeout=600)
    return np.load(path)


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_step_equals_interpreted_step(case, interpreted):
    """One implementation, two ways of running it: the same run to round-off (tip to 1e-10 m,
    voltages to 1e-6 of the limit: a voltage a round-off from the limit may clip on one side
    only). Why not 1e-12: the chain is built in two processes, and its tuning's eigen-solutions
    move by about 1e-11 relative with the BLAS thread count other tests leave behind."""
    cfg = config.load(None, CASES[case])
    fast = simulate(cfg, "composite", "mujoco")
    slow = {k: interpreted[f"{case}/{k}"] for k in KEYS}
    assert len(fast.t_s) == len(slow["tip_deflection_m"])
    np.testing.assert_allclose(fast.tip_deflection_m, slow["tip_deflection_m"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.hub_torque_nm, slow["hub_torque_nm"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(fast.voltage_v, slow["voltage_v"], rtol=0,
                               atol=1e-6 * cfg.pzt.max_voltage_v)
    np.testing.assert_allclose(fast.kinetic_j, slow["kinetic_j"], rtol=1e-8, atol=1e-15)
    if case == "saturating":
        assert np.abs(fast.voltage_v).max() == pytest.approx(cfg.pzt.max_voltage_v)


@pytest.mark.parametrize("case", sorted(FE_CASES))
def test_compiled_fe_loop_equals_interpreted(case, interpreted):
    """The FE loop the same way: compiled and interpreted give the same run through the same
    saturation patterns, each series to 1e-7 of its peak, both sides on one BLAS thread. Why
    not round-off: the step matrices come from LAPACK in two processes, whose last bits (1e-7
    relative in the residual shapes' top frequency) the switching laws amplify to ~2e-9 of the
    peak over a saturated second; a wrong step is off by O(1)."""
    sets, law = FE_CASES[case]
    with threadpool_limits(1):
        fast = simulate(config.load(None, sets), law, "fe")
    assert fast.info["saturation_patterns"] == int(interpreted[f"{case}/patterns"]) > 1
    for key in KEYS:
        slow = interpreted[f"{case}/{key}"]
        np.testing.assert_allclose(getattr(fast, key), slow, rtol=0, atol=1e-7 * np.abs(slow).max())


def test_the_experiment_loop_and_the_viewer_step_like_the_run():
    """The sampled experiment path (one step per call, controls set in between) and
    ``step_once`` (the viewer) use the run's step: with the sampled loop's zero-gain law and no
    sensing in between, and with step_once under the composite law, both reproduce ``run``."""
    cfg = config.load(None, ["maneuver.rise_time_s=0.5", "sim.duration_s=0.6"])
    law = PztFeedback.from_config(cfg, "composite")
    profile = maneuver.build(cfg)
    ref = mj_sim.run(cfg, law, profile)

    class Passive:  # a sampled loop that only applies the hub reference and no voltage
        internal_law = PztFeedback("hub", np.zeros(law.n_patches), np.zeros(law.n_patches),
                                   law.v_max)

        def attach(self, *a):
            pass

        def control(self, t, data):
            return float(profile.angle(t)), np.zeros(law.n_patches)

        def series(self):
            return {}

    hub = mj_sim.run(cfg, Passive.internal_law, profile)
    sampled = mj_sim.run(cfg, law, profile, sampled=Passive())
    # (the hook evaluates the profile one instant at a time, the run all at once: round-off)
    np.testing.assert_allclose(sampled.tip_deflection_m, hub.tip_deflection_m, rtol=0, atol=1e-14)
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    for _ in range(len(ref.t_s) - 1):
        mj_sim.step_once(model, data, sig, ex, law, profile)
    tip = mj_sim.planar_tip_deflection(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos])
    assert abs(tip - ref.tip_deflection_m[-1]) < 1e-12
    assert abs(ref.tip_deflection_m[-1] - hub.tip_deflection_m[-1]) > 1e-6  # the law acts


def test_planar_tip_deflection_is_the_last_node():
    rng = np.random.default_rng(2)
    nodes = np.cumsum(rng.uniform(0.02, 0.08, 21)) - 0.05
    q = rng.normal(0.0, 0.2, (7, 20))
    np.testing.assert_allclose(mj_sim.planar_tip_deflection(nodes, q),
                               mj_sim.planar_nodes(nodes, q)[:, -1, 1], rtol=0, atol=1e-15)


def test_a_law_wired_in_starts_with_every_channel_free():
    """``flexsim view`` switches laws with ``wire_law``: the clip pattern the old law left (here
    A-priority's doubled A part on patch 1, a state plain clipping does not have) must not carry
    over; the new law's first step then runs its own A part, not a doubled one."""
    cfg = config.load(None, ["maneuver.rise_time_s=1", "sim.duration_s=0.01"])
    a_prio = PztFeedback.from_config(cfg, "a_priority")
    comp = PztFeedback.from_config(cfg, "composite")
    model, data, sig, ex = mj_sim.prepare(cfg, a_prio)
    mj_sim.LPart(model, sig, ex, a_prio).pattern[:] = [2, 0, 0]
    l_part = mj_sim.wire_law(model, sig, ex, comp)
    assert np.array_equal(l_part.pattern, np.zeros(3))
    profile = maneuver.build(cfg)
    mj_sim.step_once(model, data, sig, ex, comp, profile, l_part)
    np.testing.assert_array_equal(model.actuator_biasprm[sig.pzt_actuator_ids, 2],
                                  -comp.k_A / ex["c"])
    assert np.array_equal(l_part.pattern, np.zeros(3))   # nothing clips on this first step
