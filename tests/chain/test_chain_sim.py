"""The MuJoCo chain in time: stepping without warnings, bit-identical reruns, energy of the
undamped chain, release from the FE static shape, A-type feedback as an implicit velocity term."""

import mujoco
import numpy as np
import pytest
import scipy.linalg

from flexsim import chain
from flexsim import config
from flexsim.analysis import crosscheck
from flexsim.fe import eigen
from flexsim import fe
from flexsim.link import moment_constant

DEFAULT = config.load()


def _random_run(seconds: float, seed: int = 7):
    """Default model, free hub under its PD, deterministic random inputs: a hub set-point and
    patch voltages (beyond the limits, to exercise saturation) held for 50 ms each."""
    model, _ = chain.build_model(DEFAULT)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    vmax = DEFAULT.pzt.max_voltage_v
    n = int(round(seconds / model.opt.timestep))
    hold = int(round(0.05 / model.opt.timestep))
    qpos = np.empty((n, model.nq))
    for k in range(n):
        if k % hold == 0:
            data.ctrl[0] = rng.uniform(-0.6, 0.6)
            data.ctrl[1:] = rng.uniform(-1.5 * vmax, 1.5 * vmax, model.nu - 1)
        mujoco.mj_step(model, data)
        qpos[k] = data.qpos
    return model, data, qpos


@pytest.fixture(scope="module")
def five_seconds():
    return _random_run(5.0)


def test_steps_five_seconds_under_random_inputs_without_warnings(five_seconds):
    model, data, qpos = five_seconds
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(qpos))
    assert np.max(np.abs(qpos[:, 0])) > 0.05  # the hub really moved
    assert np.all(np.abs(data.actuator_force[1:]) <= DEFAULT.pzt.max_voltage_v)


def test_reruns_are_bit_identical(five_seconds):
    _, _, first = five_seconds
    _, _, again = _random_run(5.0)
    assert np.array_equal(first, again)


def test_undamped_unactuated_chain_conserves_energy_over_20_s():
    # Free hub, actuators disabled, no damping: only the joint springs act. implicitfast treats
    # springs explicitly; for the undamped chain one step is the symplectic (semi-implicit)
    # Euler map, which conserves a modified energy exactly, and the true energy of mode k then
    # oscillates about it with relative amplitude h omega_k / 2. Bound: the energy-weighted sum
    # of h omega_k over the linearised free-hub modes of the initial shape (no secular drift).
    model, info = chain.build_model(DEFAULT)
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    data = mujoco.MjData(model)
    x = info.params.nodes_m[:-1]
    sig = chain.ChainSignals(model)
    # Static shape of the chain under a tip load, tip deflection 2 cm.
    q0 = (DEFAULT.beam.length_m - x) / info.params.stiffness_nm_per_rad
    data.qpos[sig.hinge_qpos] = q0 * 0.02 / np.sum(q0 * (DEFAULT.beam.length_m - x))
    mujoco.mj_forward(model, data)
    e0 = data.energy.sum()
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    w2, phi = scipy.linalg.eigh(np.diag(model.jnt_stiffness), full)
    share = 0.5 * w2 * (phi.T @ full @ data.qpos) ** 2
    share /= share.sum()
    h = model.opt.timestep
    bound = np.sum(share * h * np.sqrt(np.clip(w2, 0, None)))
    n = int(round(20.0 / h))
    energy = np.empty(n)
    for k in range(n):
        mujoco.mj_step(model, data)
        energy[k] = data.energy.sum()
    rel = np.abs(energy - e0) / e0
    assert rel.max() <= bound, (rel.max(), bound)
    # No drift: the mean over the last 2 s is within the oscillation of that over the first 2 s.
    w = int(round(2.0 / h))
    assert abs(energy[-w:].mean() - energy[:w].mean()) / e0 < bound / 2


def test_release_from_the_fe_static_shape_follows_fe_and_tuning_buys_accuracy():
    # Tip released from 5 mm, hub locked, 10 s. The tuned chain's modes 1-6 equal FE's, so the
    # period agrees to the estimator's accuracy (1e-5, below the untuned error of 1.2e-3). The
    # RMS difference is set by how the chain's mode shapes differ from FE's, O((l/L)^2) =
    # 0.25% at 20 bodies: bound 2 (L/N / L)^2. The untuned chain must be worse by 3x or more.
    tuned = crosscheck.release_test(DEFAULT, tuned=True)
    untuned = crosscheck.release_test(DEFAULT, tuned=False)
    assert abs(tuned.period_rel) < 1e-5
    assert tuned.rms_rel < 2 * (1 / DEFAULT.sim.bodies) ** 2
    assert untuned.rms_rel > 3 * tuned.rms_rel
    assert abs(untuned.period_rel) > 1e-3
    np.testing.assert_allclose(tuned.fe_tip_m[0], 0.005, rtol=1e-12)
    # The chain's segments take the FE chords, whose length is the segment length, so the tip's y
    # falls short by ~ slope^2 / 2 (slope ~ 1.5 * 5 mm / 1 m): below 3e-5; bound 5e-5.
    np.testing.assert_allclose(tuned.chain_tip_m[0], 0.005, rtol=5e-5)


def _a_type_model(locked_hub=True):
    """Table 4.2's A-type gains as actuator velocity terms: biasprm[2] = -k_A / c."""
    model, info = chain.build_model(DEFAULT, locked_hub=locked_hub)
    c = moment_constant(DEFAULT)
    ids = chain.ChainSignals(model).pzt_actuator_ids
    model.actuator_biasprm[ids, 2] = [-p.k_A / c for p in DEFAULT.patches]
    return model, info


def _fe_a_type():
    m = fe.assemble(DEFAULT)
    C = m.feedback_damping([0.0] * len(DEFAULT.patches), [p.k_A for p in DEFAULT.patches])
    return eigen.damped_modes(m.M, C, m.K, 3)


def test_a_type_damping_of_the_chain_matches_fe_damped_modes():
    # Frequency domain: eigenvalues of MuJoCo's one-step map (mjd_transitionFD) with the A-type
    # actuator velocity terms, lambda = log(mu) / h, beside the FE damped modes (2.49)-(2.51,
    # dissipative sign). With every patch edge mid-segment (chain.layout = "midpoints", the
    # default) the chain measured -0.07%, +2.4%, +3.5% on the decay rates of modes 1-3: bounds
    # 1%, 5%, 7% (about twice that; the chain's shape error grows with the mode). With nodes on the
    # patch edges ("nodes") it is off by +23%, +437%, +1229%: the layout matters.
    mid = chain.chain_params(DEFAULT, layout="midpoints")
    chain_a, fe_a = crosscheck.a_type_comparison(DEFAULT, params=mid)
    assert np.all(np.abs(chain_a / fe_a - 1) < [0.01, 0.05, 0.07]), chain_a / fe_a - 1
    old = chain.chain_params(DEFAULT, layout="nodes")
    old_a, _ = crosscheck.a_type_comparison(DEFAULT, params=old)
    assert np.all(np.abs(old_a / fe_a - 1) > 0.2)


def test_a_type_feedback_as_actuator_velocity_term_is_stable_in_time():
    # Time domain, 10 s from a 2 cm tip deflection, Table 4.2's k_A: c k_A ~ 0.55 N m s/rad on
    # 5 cm segments chatters if fed back explicitly (errata); as an actuator velocity term,
    # implicitfast integrates it implicitly: no warnings, voltages within the limit, and the
    # energy falls no slower than the slowest FE mode allows: E(t)/E(0) <= exp(2 a_1 t), with
    # 1% for the symplectic step's energy oscillation (h omega_1 / 2 ~ 5e-4).
    model, info = _a_type_model()
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    data = mujoco.MjData(model)
    x = info.params.nodes_m[:-1]
    q0 = (DEFAULT.beam.length_m - x) / info.params.stiffness_nm_per_rad
    data.qpos[:] = q0 * 0.02 / np.sum(q0 * (DEFAULT.beam.length_m - x))
    mujoco.mj_forward(model, data)
    e0 = data.energy.sum()
    vmax = 0.0
    duration = 10.0
    for _ in range(int(round(duration / model.opt.timestep))):
        mujoco.mj_step(model, data)
        vmax = max(vmax, np.max(np.abs(data.actuator_force)))
    mujoco.mj_forward(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert 1.0 < vmax <= DEFAULT.pzt.max_voltage_v
    a1 = _fe_a_type().a[0]
    assert data.energy.sum() / e0 <= np.exp(2 * a1 * duration) * 1.01
