"""The MuJoCo run loop: the chain of :mod:`flexsim.chain` under the hub PD and a PZT law.

Per step (``sim.timestep_s``, the chain's integrator, ``implicitfast`` by default):

- hub: ``ctrl[hub] = theta_d(t)``; the ``position`` actuator is the PD (2.39) with its velocity
  term integrated implicitly. In ``prescribed`` mode the hub follows the profile exactly instead:
  its actuator is switched off, its DOF gets an armature :data:`PRESCRIBED_ARMATURE_FACTOR` times
  the whole link's inertia, driven by ``armature * theta_d''``, and its angle and rate are reset
  to the profile before every step; the torque a real hub needs is recovered from the reaction
  ``armature * (theta_d'' - qacc_hub)``.
- PZT i: the A-type part is an actuator velocity term (``actuator_biasprm[i, 2] = -k_A,i / c``,
  so actuator force ``V_i = ctrl_i - k_A,i a_i``), treated implicitly by the integrator; MuJoCo
  drops that derivative when the force is clamped (checked: ``qDeriv`` is 0 then), so the
  saturated voltage is what acts.
- The L-type part is non-collocated (sensed along ``l``, applied along the tendon), so it cannot
  be an actuator velocity term; fed explicitly it chatters at h = 5e-4 s. It is applied by
  backward Euler on top of each step: MuJoCo's step is affine in the PZT controls while no force
  saturates, ``v+ = v_free + G V_L`` with ``G`` (nv, p) measured once at rest
  (:func:`_ctrl_sensitivity`), so ``V_L = -K_L l(v+)`` solves to ``V_L = -S v_free`` with
  ``S = (I + K_L L G)^-1 K_L L``; then ``qvel += G V_L`` and ``qpos += h G V_L``. The sum
  ``V_A + V_L`` is clipped to +-max_voltage_v, as :class:`controllers.PztFeedback` does, and the
  logged voltage is that sum.
- The L signal is the hub-frame relative transverse velocity of the patch ends with the lever
  arms of the undeformed chain (:func:`l_matrix`); its relative error is of the order of the
  squared hinge angles (1e-8 here), checked against the chain's sensors in the tests.

Logged per step: qpos, qvel, actuator forces (the voltages actually applied, V) and MuJoCo's
energies (``mjENBL_ENERGY``: kinetic, and spring potential = strain energy); shapes and the tip
are computed afterwards, exactly, from the planar kinematics of the chain (:func:`planar_nodes`).
"""

from __future__ import annotations

import functools
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from . import chain  # noqa: E402
from .maneuver import Profile  # noqa: E402

FRAME_RATE_HZ = 50.0
PRESCRIBED_ARMATURE_FACTOR = 1.0e4


def l_matrix(nodes_m: np.ndarray, patch_spans, n_hinges: int) -> np.ndarray:
    """(p, N) map from hinge rates to the L signals of the undeformed chain.

    The hub-frame y velocity of the centreline point at x (on the segment that holds it) is
    ``sum_j max(0, x - x_j) q'_j`` (hinge j at node x_j); the L signal of a patch [s, e] is that
    of its end point minus that of its start point. Patch edges need not be nodes."""
    x = np.asarray(nodes_m[:n_hinges], float)
    out = np.zeros((len(patch_spans), n_hinges))
    for i, (s, e) in enumerate(patch_spans):
        out[i] = np.maximum(0.0, e - x) - np.maximum(0.0, s - x)
    return out


def planar_nodes(nodes_m: np.ndarray, hinge_q: np.ndarray) -> np.ndarray:
    """(..., N+1, 2) node positions in the hub frame from hinge angles (..., N), exact.

    Segment k (length ``nodes_m[k+1] - nodes_m[k]``) points along the cumulative angle
    ``sum_{j<=k} q_j``."""
    seg = np.diff(nodes_m)
    phi = np.cumsum(hinge_q, axis=-1)
    steps = np.stack([seg * np.cos(phi), seg * np.sin(phi)], axis=-1)
    zero = np.zeros(hinge_q.shape[:-1] + (1, 2))
    return np.concatenate([zero, np.cumsum(steps, axis=-2)], axis=-2)


@functools.lru_cache(maxsize=8)
def _params(cfg):
    """The chain's parameters (tuning takes about a second), cached per configuration."""
    return chain.chain_params(cfg)


def prepare(cfg, law):
    """Build the chain and wire ``law`` into it. Returns ``(model, data, signals, extras)``."""
    model, info = chain.build_model(cfg, params=_params(cfg))
    model.opt.timestep = cfg.sim.timestep_s
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    sig = chain.ChainSignals(model)
    c = info.moment_constant_nm_per_v
    for i, aid in enumerate(sig.pzt_actuator_ids):
        model.actuator_biasprm[aid, 2] = -float(law.k_A[i]) / c
        model.actuator_ctrllimited[aid] = 0
    hub_joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "hub")
    hub_dof = model.jnt_dofadr[hub_joint]
    armature = 0.0
    if cfg.maneuver.mode == "prescribed":
        d0 = mujoco.MjData(model)
        mujoco.mj_forward(model, d0)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, d0, full)
        armature = PRESCRIBED_ARMATURE_FACTOR * float(full[hub_dof, hub_dof])
        model.dof_armature[hub_dof] += armature
        model.actuator_gainprm[sig.hub_actuator_id, 0] = 0.0
        model.actuator_biasprm[sig.hub_actuator_id, :3] = 0.0
    data = mujoco.MjData(model)
    lmat = l_matrix(info.params.nodes_m, cfg.patch_intervals(), len(sig.hinge_qvel))
    gain = _ctrl_sensitivity(model, sig.pzt_actuator_ids)
    tendons = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"pzt{i + 1}")
               for i in range(len(cfg.patches))]
    return model, data, sig, {"info": info, "lmat": lmat, "c": c, "hub_dof": hub_dof,
                              "hub_qpos": model.jnt_qposadr[hub_joint], "armature": armature,
                              "tendon_w": _tendon_matrix(model, tendons), "gain": gain,
                              "dof_q": _dof_qpos(model)}


def run(cfg, law, profile: Profile, *, duration_s: float | None = None,
        timestep_s: float | None = None, progress=None, sampled=None) -> dict:
    """Simulate ``cfg``'s chain under the PZT ``law`` and the hub ``profile``.

    ``law``: a :class:`controllers.PztFeedback`. ``progress``: ``progress(n_steps_done)`` or None.
    ``sampled``: None, or the sampled experiment loop (:class:`flexsim.sensing.loop.ExperimentLoop`,
    issue 6), which then sets the hub ``ctrl`` and the PZT voltages at every step from its sensed
    signals (the model gets its zero-gain ``internal_law``); its series come back as ``sensed``.
    Returns a dict of series (see :mod:`flexsim.simulate`), plus ``stable`` and ``message``.
    """
    if timestep_s is not None:
        from dataclasses import replace

        cfg = replace(cfg, sim=replace(cfg.sim, timestep_s=timestep_s))
    h = cfg.sim.timestep_s
    T = cfg.sim.duration_s if duration_s is None else duration_s
    n_steps = int(round(T / h))
    model, data, sig, ex = prepare(cfg, law if sampled is None else sampled.internal_law)
    if sampled is not None:
        sampled.attach(model, sig, ex["hub_qpos"])
        law = sampled.internal_law
    lmat, c, hub_dof, arm = ex["lmat"], ex["c"], ex["hub_dof"], ex["armature"]
    hub_q = ex["hub_qpos"]
    hq, hv = sig.hinge_qpos, sig.hinge_qvel
    pz = sig.pzt_actuator_ids
    hub_act = sig.hub_actuator_id
    prescribed = cfg.maneuver.mode == "prescribed"
    k_L = np.asarray(law.k_L, float)
    use_l = bool(np.any(k_L != 0.0))
    l_part = LPart(model, sig, ex, law)
    t_all = np.arange(n_steps + 1) * h
    th_d, th_d1, th_d2 = profile.angle(t_all), profile.rate(t_all), profile.accel(t_all)

    qpos = np.zeros((n_steps + 1, model.nq))
    qvel = np.zeros((n_steps + 1, model.nv))
    force = np.zeros((n_steps + 1, model.nu))
    energy = np.zeros((n_steps + 1, 2))
    qacc_hub = np.zeros(n_steps + 1)
    stable, message, last = True, "", n_steps
    length = cfg.beam.length_m
    for n in range(n_steps + 1):
        if prescribed:
            data.qpos[hub_q] = th_d[n]
            data.qvel[hub_dof] = th_d1[n]
            data.qfrc_applied[hub_dof] = arm * th_d2[n]
        else:
            data.ctrl[hub_act] = th_d[n]
        if sampled is not None:
            hub_ctrl, data.ctrl[pz] = sampled.control(t_all[n], data)
            if not prescribed:
                data.ctrl[hub_act] = hub_ctrl
        qpos[n] = data.qpos
        qvel[n] = data.qvel
        mujoco.mj_step(model, data)
        force[n] = data.actuator_force
        if use_l:
            force[n, pz] += l_part(data, force[n, pz])
        energy[n] = data.energy
        qacc_hub[n] = data.qacc[hub_dof]
        if n % 200 == 199 or n == n_steps:
            if not np.all(np.isfinite(data.qvel)) or np.max(np.abs(data.qpos[hq])) > 1.0:
                stable, last = False, n
                message = (f"MuJoCo run diverged at t = {t_all[n]:.4g} s: a hinge angle exceeds "
                           f"1 rad or the state is not finite; series kept up to there"
                           + _step_hint(model, h))
                break
            if progress is not None and n % 1000 == 999:
                progress(1000)
    sl = slice(0, last + 1)
    qpos, qvel, force, energy = qpos[sl], qvel[sl], force[sl], energy[sl]
    t = t_all[sl]
    nodes = ex["info"].params.nodes_m
    hinge_q = qpos[:, hq]
    volt = force[:, pz]
    a_sig = qvel @ ex["tendon_w"].T
    l_sig = qvel[:, hv] @ lmat.T
    th, thd = qpos[:, hub_q], qvel[:, hub_dof]
    kp = cfg.hub.kp_nm_per_rad
    if prescribed:
        torque = arm * (th_d2[sl] - qacc_hub[sl])
        kin = energy[:, 1] - 0.5 * arm * thd**2
    else:
        torque = force[:, hub_act]
        kin = energy[:, 1]
    dth = th - th_d[sl]
    tip = planar_nodes(nodes, hinge_q)[:, -1, :]
    frame_every = max(1, int(round(1.0 / (FRAME_RATE_HZ * h))))
    fi = np.arange(0, len(t), frame_every)
    out = {
        "t_s": t, "hub_angle_rad": th, "hub_rate_rad_s": thd, "hub_ref_rad": th_d[sl],
        "hub_torque_nm": torque, "tip_deflection_m": tip[:, 1],
        "voltage_v": volt, "a_signal_rad_s": a_sig, "l_signal_m_s": l_sig,
        "kinetic_j": kin, "strain_j": energy[:, 0], "hub_spring_j": 0.5 * kp * dth**2,
        "hub_power_w": thd * torque, "pzt_power_w": c * np.sum(volt * a_sig, axis=1),
        "hub_spring_rate_w": kp * dth * (thd - th_d1[sl]),
        "frame_t_s": t[fi], "frame_nodes_hub_m": planar_nodes(nodes, hinge_q[fi]),
        "stable": stable, "message": message, "patch_spans_m": cfg.patch_intervals(),
        "info": {"bodies": ex["info"].n_bodies, "tuned": bool(ex["info"].tuned),
                 "integrator": cfg.chain.integrator},
    }
    if sampled is not None:
        out["sensed"] = sampled.series()
    return out


def omega_max(model) -> float:
    """Highest natural frequency (rad/s) of the chain's joint springs at rest (hub included)."""
    import scipy.linalg

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    k = np.diag(model.jnt_stiffness[model.dof_jntid])
    return float(np.sqrt(np.abs(scipy.linalg.eigh(k, full, eigvals_only=True)).max()))


def _step_hint(model, h: float) -> str:
    """A hint for the divergence message when h breaks the explicit spring limit 2/omega_max."""
    w = omega_max(model)
    if w * h < 2.0:
        return ""
    return (f"; the chain's stiffest spring mode (omega_max = {w:.0f} rad/s) needs "
            f"sim.timestep_s < 2/omega_max = {2.0 / w:.3g} s (joint springs are explicit)")


def _dof_qpos(model) -> np.ndarray:
    """qpos index of every DOF (all joints are hinges)."""
    return np.array([model.jnt_qposadr[model.dof_jntid[k]] for k in range(model.nv)])


def _ctrl_sensitivity(model, actuator_ids) -> np.ndarray:
    """(nv, p) change of the next velocity per unit ctrl of each PZT actuator over one step, at
    rest. The step is affine in ctrl while no force saturates, so this is exact there; it
    varies with the configuration only through the mass matrix (second order in deflection)."""
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    v0 = data.qvel.copy()
    out = np.zeros((model.nv, len(actuator_ids)))
    for i, aid in enumerate(actuator_ids):
        mujoco.mj_resetData(model, data)
        data.ctrl[aid] = 1.0
        mujoco.mj_step(model, data)
        out[:, i] = data.qvel - v0
    return out


def _tendon_matrix(model, tendon_ids) -> np.ndarray:
    """(p, nv) coefficients of the fixed patch tendons: A signal = ``W @ qvel`` (rad/s)."""
    w = np.zeros((len(tendon_ids), model.nv))
    for i, tid in enumerate(tendon_ids):
        adr, num = model.tendon_adr[tid], model.tendon_num[tid]
        for k in range(adr, adr + num):
            w[i, model.jnt_dofadr[model.wrap_objid[k]]] = model.wrap_prm[k]
    return w


class LPart:
    """The backward-Euler L-type correction applied after each ``mj_step`` (module docstring).

    ``l_part(data, v_a)`` takes the A-part voltages MuJoCo just applied (p,), corrects
    ``data.qvel`` and ``data.qpos`` and returns the L-part voltages V_L (p,) with the sum
    ``v_a + V_L`` clipped to +-v_max."""

    def __init__(self, model, sig, ex, law):
        k_L = np.asarray(law.k_L, float)
        p = len(k_L)
        hv = sig.hinge_qvel
        s_mat = np.linalg.solve(np.eye(p) + k_L[:, None] * (ex["lmat"] @ ex["gain"][hv]),
                                k_L[:, None] * ex["lmat"]) if p else np.zeros((0, len(hv)))
        self.s_full = np.zeros((p, model.nv))
        self.s_full[:, hv] = s_mat
        self.gain = ex["gain"]
        self.h_gain = model.opt.timestep * ex["gain"]
        self.dof_q = ex["dof_q"]
        self.qpos_is_dof = model.nq == model.nv and np.array_equal(self.dof_q, np.arange(model.nv))
        self.v_max = float(law.v_max)

    def __call__(self, data, v_a: np.ndarray) -> np.ndarray:
        v_l = -(self.s_full @ data.qvel)
        total = v_a + v_l
        if np.abs(total).max() > self.v_max:
            v_l = np.clip(total, -self.v_max, self.v_max) - v_a
        data.qvel += self.gain @ v_l
        if self.qpos_is_dof:
            data.qpos += self.h_gain @ v_l
        else:
            data.qpos[self.dof_q] += self.h_gain @ v_l
        return v_l


def step_once(model, data, sig, ex, law, profile, l_part: LPart | None = None) -> None:
    """One step of the loop of :func:`run` (pd mode), for interactive use (``flexsim view``).
    ``l_part``: an :class:`LPart` for ``law`` (built here if None and the law has k_L)."""
    data.ctrl[sig.hub_actuator_id] = float(profile.angle(data.time))
    mujoco.mj_step(model, data)
    if np.any(np.asarray(law.k_L) != 0.0):
        (l_part or LPart(model, sig, ex, law))(data, data.actuator_force[sig.pzt_actuator_ids])
