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
  be an actuator velocity term; fed explicitly it chatters (at h = 5e-4 s already). It is applied by
  backward Euler on top of each step: MuJoCo's step is affine in the PZT controls while no force
  saturates, ``v+ = v_free + G V_L`` with ``G`` (nv, p) measured at rest and again wherever a
  hinge has turned by more than :data:`SENSITIVITY_REFRESH_RAD` since (:func:`_ctrl_sensitivity`,
  :meth:`LPart.refresh`: where the A part is stiff, ``G``'s error on a bent link enters with
  ``1/h``), so ``V_L = -K_L l(v+)`` solves to ``V_L = -S v_free`` with
  ``S = (I + K_L L G)^-1 K_L L``; then ``qvel += G V_L`` and ``qpos += h G V_L``.
- Plain clipping (composite, A-type, L-type) is backward Euler in the clipped law
  ``V = clip(law)``: each channel is free (its force limit off, so its A part is implicit
  whatever its voltage at the step's start, and its L part the backward-Euler correction) or
  held at +-max_voltage_v by the force limit (ctrl set past it, no L correction), a pattern
  carried from step to step and checked at the step's end
  (:func:`flexsim.run._kernels.plain_check`): a free channel whose law there, ``-k_A a+ +
  V_L``, is beyond the limit, or a held one whose law is back inside, takes the step again
  with its pattern changed. For one channel exactly one pattern passes. The logged voltage is
  the law at the step's start, ``V_A + V_L``, clipped. (Decided at the step's start, a channel
  near the limit alternated between the limit and the law from one step to the next, a relay at
  the step's rate: docs/saturation.md.) A-priority clipping is backward Euler in its law too
  (:func:`flexsim.run._kernels.ap_check`): a channel takes each step as the sum, held at the
  limit, or with its A part doubled and the limit held on top (the L part beyond the budget
  against the A part: ``V = 2 V_A +- V_max``), whichever the law asks for at the step's end.
- The dissipative law is made exact for the discrete step instead
  (:func:`flexsim.run._kernels.dissipative_step`): the voltage that acts over a step is
  ``-k_A a+ + u`` (the A part implicit, at the step's end), and the correction ``u`` is chosen
  per patch (composite at the step's end, its A part alone, or a held voltage) so that this
  voltage keeps ``V a <= 0`` at both ends of the step: the step's work ``c h V a+`` is never
  positive. Its PZT actuators have no force limit (the correction clips), and the logged
  voltage is the one that acted.
- The L signal is the hub-frame relative transverse velocity of the patch ends with the lever
  arms of the undeformed chain (:func:`flexsim.chain.lever_arms`); its relative error is of the order of the
  squared hinge angles (1e-8 here), checked against the chain's sensors in the tests.

Every step is :func:`flexsim.run._kernels.step_range`, the one copy of the step (compiled with Numba;
interpreted under ``FLEXSIM_JIT=0``, tested equal): in chunks of :data:`CHECK_EVERY` steps, or one
step per call when the sampled experiment loop sets the controls in between.

Logged per step: qpos, qvel and actuator forces (the voltages actually applied, V; for the hub,
the torque the step applied, with its implicit ``-kv v+``: :func:`hub_velocity_gain`). Shapes, the
tip, the kinetic energy (:func:`planar_kinetic_energy`, equal to MuJoCo's ``mj_energyVel``) and
the strain energy (the hinge springs' ``1/2 k q^2``) are computed afterwards, exactly, from the
planar kinematics of the chain (:func:`planar_nodes`).
"""

from __future__ import annotations

import copy

import numpy as np

from .. import chain
from .._mujoco import mujoco
from . import _kernels, interrupt
from .maneuver import Profile
from .result import Trajectory

FRAME_RATE_HZ = 50.0
CHECK_EVERY = 200  # steps between divergence checks (and sensitivity refreshes: LPart.refresh)
# A hinge turned by more than this since the L part's sensitivity G was measured: measure it
# again (LPart.refresh). The thesis's slew bends a hinge by ~1e-4 rad: it never refreshes.
SENSITIVITY_REFRESH_RAD = 2e-3
PROGRESS_EVERY = 1000  # steps between progress reports
PRESCRIBED_ARMATURE_FACTOR = 1.0e4


def planar_nodes(nodes_m: np.ndarray, hinge_q: np.ndarray) -> np.ndarray:
    """(..., N+1, 2) node positions in the hub frame from hinge angles (..., N), exact.

    Segment k (length ``nodes_m[k+1] - nodes_m[k]``) points along the cumulative angle
    ``sum_{j<=k} q_j``; node 0, the root hinge, is fixed at ``(nodes_m[0], 0)`` (the stub
    before it is rigid with the hub)."""
    seg = np.diff(nodes_m)
    phi = np.cumsum(hinge_q, axis=-1)
    steps = np.stack([seg * np.cos(phi), seg * np.sin(phi)], axis=-1)
    root = np.zeros(hinge_q.shape[:-1] + (1, 2))
    root[..., 0] = nodes_m[0]
    return np.concatenate([root, root + np.cumsum(steps, axis=-2)], axis=-2)


def planar_tip_deflection(nodes_m: np.ndarray, hinge_q: np.ndarray) -> np.ndarray:
    """(...,) the tip's y in the hub frame, the last node of :func:`planar_nodes`, without the
    other nodes: ``sum_k seg_k sin(sum_{j<=k} q_j)``."""
    return np.sin(np.cumsum(hinge_q, axis=-1)) @ np.diff(nodes_m)


_COMPILED: dict = {}
_COMPILED_MAX = 8


def _compiled(cfg):
    """The compiled chain of ``cfg`` (tuning ~1 s, building the MJCF ~50 ms), cached on
    :func:`flexsim.chain.model_key` (what the model depends on: never the gains, the maneuver
    or the window); callers copy it before editing."""
    key = chain.model_key(cfg)
    if key not in _COMPILED:
        if len(_COMPILED) >= _COMPILED_MAX:
            _COMPILED.pop(next(iter(_COMPILED)))
        _COMPILED[key] = chain.build_model(cfg)
    return _COMPILED[key]


def prepare(cfg, law):
    """Build the chain and wire ``law`` into it. Returns ``(model, data, signals, extras)``."""
    model, info = _compiled(cfg)
    model = copy.copy(model)  # a deep copy of the mjModel: prepare edits it below
    model.opt.timestep = cfg.sim.timestep_s
    _skip_unused_stages(model)
    # MuJoCo's auto-reset puts a blown-up state back to the initial one, after which the run
    # looks sane: off, so that a divergence shows in the state (first_bad_state).
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    sig = chain.ChainSignals(model)
    c = info.moment_constant_nm_per_v
    _set_a_part(model, sig, c, law)
    for aid in sig.pzt_actuator_ids:
        model.actuator_ctrllimited[aid] = 0
    hub_joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "hub")
    hub_dof = model.jnt_dofadr[hub_joint]
    armature = 0.0
    kinetic = planar_kinetic_energy(model)  # before the prescribed mode's armature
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
    lmat = chain.lever_arms(info.params.nodes_m, cfg.patch_intervals())
    gain = _ctrl_sensitivity(model, sig.pzt_actuator_ids)
    tendons = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"pzt{i + 1}")
               for i in range(len(cfg.patches))]
    return model, data, sig, {"info": info, "lmat": lmat, "c": c, "hub_dof": hub_dof,
                              "hub_qpos": model.jnt_qposadr[hub_joint], "armature": armature,
                              "tendon_w": _tendon_matrix(model, tendons), "gain": gain,
                              "dof_q": _dof_qpos(model), "kinetic": kinetic,
                              "stiffness": model.jnt_stiffness[model.dof_jntid[sig.hinge_qvel]],
                              "hub_dfdv": hub_velocity_gain(model, sig.hub_actuator_id)}


# Integrators that treat actuator velocity terms implicitly (Euler only the joints' damping;
# RK4 evaluates forces at its stages, so its log keeps the force at the step's start).
IMPLICIT_INTEGRATORS = (mujoco.mjtIntegrator.mjINT_IMPLICIT,
                        mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                        mujoco.mjtIntegrator.mjINT_DISCRETE)


def hub_velocity_gain(model, hub_act: int) -> float:
    """d(hub actuator force)/d(hub rate) as the integrator applies it implicitly: ``-kv``
    (``actuator_biasprm[hub, 2]`` times the gear squared) with an implicit integrator, else 0.
    The step logs ``actuator_force + this * (v+ - v)``, the torque it applied (issue 13 item 4:
    ``actuator_force`` alone is ``-kv v`` at the step's start, about 1 mN m off during the
    slew, twice the FE torque). 0 in the prescribed mode (the actuator is off)."""
    if model.opt.integrator not in IMPLICIT_INTEGRATORS:
        return 0.0
    gear = float(model.actuator_gear[hub_act, 0])
    return float(model.actuator_biasprm[hub_act, 2]) * gear * gear


def run(cfg, law, profile: Profile, *, duration_s: float | None = None,
        timestep_s: float | None = None, progress=None, sampled=None) -> Trajectory:
    """Simulate ``cfg``'s chain under the PZT ``law`` and the hub ``profile``.

    ``law``: a :class:`controllers.PztFeedback`. ``progress``: ``progress(n_steps_done)`` or None.
    ``sampled``: None, or the sampled experiment loop (:class:`flexsim.run.experiment_loop.ExperimentLoop`,
    issue 6), which then sets the hub ``ctrl`` and the PZT voltages at every step from its sensed
    signals (the model gets its zero-gain ``internal_law``); its series come back as ``sensed``.
    Returns the run's :class:`flexsim.run.Trajectory`.
    """
    if timestep_s is not None:
        from dataclasses import replace

        cfg = replace(cfg, sim=replace(cfg.sim, timestep_s=timestep_s))
    h = cfg.sim.timestep_s
    T = cfg.sim.duration_s if duration_s is None else duration_s
    n_steps = int(round(T / h))
    model, data, sig, ex = prepare(cfg, law if sampled is None else sampled.internal_law)
    w_max = check_step(model, cfg, law)
    if sampled is not None:
        sampled.attach(model, sig, ex["hub_qpos"])
        law = sampled.internal_law
    lmat, c, hub_dof, arm = ex["lmat"], ex["c"], ex["hub_dof"], ex["armature"]
    hub_q = ex["hub_qpos"]
    hq, hv = sig.hinge_qpos, sig.hinge_qvel
    pz = sig.pzt_actuator_ids
    hub_act = sig.hub_actuator_id
    prescribed = cfg.maneuver.mode == "prescribed"
    l_part = LPart(model, sig, ex, law)
    use_l = l_part.active
    t_all = np.arange(n_steps + 1) * h
    th_d, th_d1, th_d2 = profile.angle(t_all), profile.rate(t_all), profile.accel(t_all)

    qpos = np.zeros((n_steps + 1, model.nq))
    qvel = np.zeros((n_steps + 1, model.nv))
    force = np.zeros((n_steps + 1, model.nu))
    v_l = np.zeros((n_steps + 1, len(pz)))
    qacc_hub = np.zeros(n_steps + 1)
    stable, message, last, interrupted = True, "", n_steps, False
    # The loop is the run's hot path (scripts/bench.py): the one step of flexsim.run._kernels,
    # compiled. Nothing is done in it that can be done afterwards (energies, shapes, signals come
    # from the states).
    kernel = _kernels.step_range
    args = kernel_args(data, sig, ex, l_part, prescribed, (th_d, th_d1, th_d2),
                       (qpos, qvel, force, v_l, qacc_hub), use_l=use_l,
                       external=sampled is not None)
    m_addr, d_addr = model._address, data._address
    d_qpos, d_qvel, d_ctrl = data.qpos, data.qvel, data.ctrl
    n = 0
    while n <= n_steps:
        end = min(n_steps + 1, (n // CHECK_EVERY + 1) * CHECK_EVERY)
        if sampled is None:
            data.time -= kernel(m_addr, d_addr, n, end, *args) * h
        else:  # the sampled loop sets the controls between steps, from the state it senses
            for k in range(n, end):
                _kernels.set_reference(k, *args[REFERENCE_ARGS])
                hub_ctrl, d_ctrl[pz] = sampled.control(t_all[k], data)
                if not prescribed:
                    d_ctrl[hub_act] = hub_ctrl
                data.time -= kernel(m_addr, d_addr, k, k + 1, *args) * h
        n0, n = n, end
        bad = first_bad_state(qpos[n0:end], qvel[n0:end], d_qpos, d_qvel,
                              qvel[n0 - 1] if n0 else None, hq, h, data.warning)
        if bad is not None:
            stable, last = False, max(n0 + bad[0] - 1, 0)
            message = (f"MuJoCo run diverged at t = {last * h:.4g} s: {bad[1]}; series kept up "
                       f"to there")
            break
        if interrupt.requested() is not None:
            interrupted, last = True, end - 1
            message = f"interrupted at t = {last * h:.4g} s; series kept up to there"
            break
        if progress is not None and end % PROGRESS_EVERY == 0:
            progress(PROGRESS_EVERY)
        l_part.refresh(d_qpos)
    sl = slice(0, last + 1)
    qpos, qvel, force = qpos[sl], qvel[sl], force[sl]
    force[:, pz] += v_l[sl]
    t = t_all[sl]
    nodes = ex["info"].params.nodes_m
    hinge_q = qpos[:, hq]
    volt = force[:, pz]
    a_sig = qvel @ ex["tendon_w"].T
    l_sig = qvel[:, hv] @ lmat.T
    th, thd = qpos[:, hub_q], qvel[:, hub_dof]
    kp = cfg.hub.kp_nm_per_rad
    kin = ex["kinetic"](qpos, qvel)  # the link's own: without the prescribed mode's armature
    strain = 0.5 * np.sum(ex["stiffness"] * hinge_q**2, axis=1)
    if prescribed:
        torque = arm * (th_d2[sl] - qacc_hub[sl])
    else:
        torque = force[:, hub_act]
    dth = th - th_d[sl]
    tip_w = planar_tip_deflection(nodes, hinge_q)
    frame_every = max(1, int(round(1.0 / (FRAME_RATE_HZ * h))))
    fi = np.arange(0, len(t), frame_every)
    out = {
        "t_s": t, "hub_angle_rad": th, "hub_rate_rad_s": thd, "hub_ref_rad": th_d[sl],
        "hub_torque_nm": torque, "tip_deflection_m": tip_w,
        "voltage_v": volt, "a_signal_rad_s": a_sig, "l_signal_m_s": l_sig,
        "kinetic_j": kin, "strain_j": strain, "hub_spring_j": 0.5 * kp * dth**2,
        "hub_power_w": thd * torque, "pzt_power_w": c * np.sum(volt * a_sig, axis=1),
        "hub_spring_rate_w": kp * dth * (thd - th_d1[sl]),
        "frame_t_s": t[fi], "frame_nodes_hub_m": planar_nodes(nodes, hinge_q[fi]),
        "stable": stable, "message": message, "interrupted": interrupted,
        "patch_spans_m": cfg.patch_intervals(),
        "info": {"bodies": ex["info"].n_bodies, "tuned": bool(ex["info"].tuned),
                 "integrator": cfg.chain.integrator, "omega_max_rad_s": w_max},
    }
    if sampled is not None:
        out["sensed"] = sampled.series()
    return Trajectory(**out)


MAX_HINGE_RAD = 1.0  # a hinge bent further than this: the chain has left its model (diverged)
# MuJoCo's warnings that the state went bad (its auto-reset is off: prepare)
BAD_STATE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                      mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADCTRL)


def first_bad_state(log_q, log_v, q_now, v_now, v_before, hinge_q, h, warnings):
    """The first state of a chunk that is not sane, as ``(index, reason)``, or None.

    The chunk's states are the logged ``log_q`` (k, nq), ``log_v`` (k, nv), then the current
    ``q_now``, ``v_now`` (index k); ``v_before`` is the velocity logged before the chunk (None at
    t = 0). A state is not sane when it is not finite, bends a hinge (``hinge_q`` indices) more
    than :data:`MAX_HINGE_RAD`, or was reached by an acceleration MuJoCo calls bad (above
    ``mujoco.mjMAXVAL``: ``|dv| > h mjMAXVAL``; with the auto-reset off MuJoCo integrates it, so
    it shows in the next state). MuJoCo's bad-state ``warnings`` counters (``data.warning``)
    mark the current state where the logs show nothing. The run's divergence time is the start
    of the step that led to the first such state."""
    q = np.vstack([log_q, q_now])
    v = np.vstack([log_v, v_now])
    with np.errstate(all="ignore"):
        jump = np.abs(np.diff(v if v_before is None else np.vstack([v_before, v]), axis=0))
        if v_before is None:
            jump = np.vstack([np.zeros((1, v.shape[1])), jump])
        reasons = ((~(np.isfinite(q).all(axis=1) & np.isfinite(v).all(axis=1)),
                    "the state is not finite"),
                   ((jump > h * mujoco.mjMAXVAL).any(axis=1),
                    f"an acceleration exceeds MuJoCo's limit {mujoco.mjMAXVAL:g}"),
                   ((np.abs(q[:, hinge_q]) > MAX_HINGE_RAD).any(axis=1),
                    f"a hinge angle exceeds {MAX_HINGE_RAD:g} rad"))
    firsts = [(int(np.argmax(mask)), why) for mask, why in reasons if mask.any()]
    if firsts:
        return min(firsts, key=lambda f: f[0])
    if any(warnings[w].number for w in BAD_STATE_WARNINGS):
        return len(q) - 1, "MuJoCo warned of a bad state"
    return None


def _skip_unused_stages(model) -> None:
    """Switch off what the run never reads, for speed (about 1 us of a 7 us step): sensors (the
    loop reads the state, the signals are computed from it afterwards) and, where the model has
    nothing they could act on, collisions and the constraint solver. No physics changes."""
    off = mujoco.mjtDisableBit
    model.opt.disableflags |= int(off.mjDSBL_SENSOR)
    if not (model.geom_contype.any() or model.geom_conaffinity.any()):
        model.opt.disableflags |= int(off.mjDSBL_CONTACT)
    if (model.neq == 0 and not model.jnt_limited.any() and not model.tendon_limited.any()
            and not model.dof_frictionloss.any() and not model.tendon_frictionloss.any()):
        model.opt.disableflags |= int(off.mjDSBL_CONSTRAINT)


def planar_kinetic_energy(model):
    """``kinetic(qpos, qvel)``: the kinetic energy (J) of every state of a run, (T, nq), (T, nv)
    -> (T,), exactly as MuJoCo's ``mj_energyVel`` gives it (tests), but vectorised over time.

    The chain is a serial planar linkage: body k >= 1 carries one hinge about z at its origin, so
    its angle is phi_k = sum_{i<=k} q_i, its rate Omega_k = sum_{i<=k} q_i', and its centre of
    mass c_k moves at z x (Omega_k c_k - sum_{i<=k} q_i' o_i) (o_i: hinge i's position): two
    cumulative sums instead of a mass matrix per state. Raises ValueError on any other tree."""
    nb = model.nbody
    ok = (model.njnt == nb - 1 and model.nv == model.nq == nb - 1
          and np.all(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
          and np.array_equal(model.jnt_bodyid, np.arange(1, nb))
          and np.array_equal(model.body_parentid[1:], np.arange(nb - 1))
          and np.allclose(model.jnt_axis, [0, 0, 1]) and np.allclose(model.jnt_pos, 0)
          and np.allclose(model.body_quat[1:], [1, 0, 0, 0]) and np.allclose(model.body_pos[:, 2], 0))
    if not ok:
        raise ValueError("planar_kinetic_energy: the model is not a serial chain of z hinges")
    pos = model.body_pos[1:, :2].copy()       # o_k - o_{k-1} in body k-1's frame
    com = model.body_ipos[1:, :2].copy()      # c_k - o_k in body k's frame
    mass = model.body_mass[1:].copy()
    izz = np.empty(nb - 1)
    for k in range(1, nb):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.body_iquat[k])
        rot = rot.reshape(3, 3)
        izz[k - 1] = (rot @ np.diag(model.body_inertia[k]) @ rot.T)[2, 2]
    armature = model.dof_armature.copy()

    def kinetic(qpos, qvel):
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(qpos, float)))
        w = np.ascontiguousarray(np.atleast_2d(np.asarray(qvel, float)))
        out = np.empty(len(q))
        _kernels.kinetic(q, w, pos, com, mass, izz, armature, out)
        return out

    return kinetic


REFERENCE_ARGS = slice(1, 13)  # the part of kernel_args that _kernels.set_reference takes


def kernel_args(data, sig, ex, l_part: "LPart", prescribed: bool, reference, logs, *,
                use_l: bool, log: bool = True, external: bool = False) -> tuple:
    """The arguments of the step (:func:`flexsim.run._kernels.step_range`) after its model and
    data addresses and step range: ``reference`` = (theta_d, theta_d', theta_d'') per step,
    ``logs`` = (qpos, qvel, force, V_L, hub qacc) arrays it fills. ``use_l``/``log`` off leave
    out the L part / the logging (``scripts/bench.py`` times the parts so); ``external``: the
    caller sets the reference and controls of each step (the sampled experiment loop)."""
    th_d, th_d1, th_d2 = reference
    return (bool(external), bool(prescribed), th_d, th_d1, th_d2, float(ex["armature"]),
            int(ex["hub_qpos"]), int(ex["hub_dof"]), int(sig.hub_actuator_id), data.qpos,
            data.qvel, data.ctrl, data.qfrc_applied, data.actuator_force, data.qacc, *logs,
            l_part.s_full, l_part.gain, l_part.h_gain, l_part.dof_q, l_part.pz, l_part.v_max,
            l_part.clip_mode, l_part.tendon_w, bool(use_l), bool(log),
            float(ex.get("hub_dfdv", 0.0)), l_part.kl_full, l_part.k_A, l_part.flim,
            l_part.pattern, l_part.bias, l_part.bias0)


def omega_max(model) -> float:
    """Highest natural frequency (rad/s) of the chain's joint springs at rest (hub included)."""
    import scipy.linalg

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    k = np.diag(model.jnt_stiffness[model.dof_jntid])
    return float(np.sqrt(np.abs(scipy.linalg.eigh(k, full, eigvals_only=True)).max()))


STEP_GUARD_REFERENCE_S = 1e-4   # the step whose growth rates stand for the continuous loop's
STEP_GUARD_MARGIN_1_S = 1.0     # a step may add at most this growth rate (1/s), plus 10 %


def step_map(cfg, law, h: float) -> np.ndarray:
    """The one-step map of the linearised closed loop at rest at step ``h``, (2 nv, 2 nv) on
    (dq, dv): MuJoCo's step with ``cfg``'s integrator and the law's A part (implicit where the
    integrator makes it so; :func:`mujoco.mjd_transitionFD`, centred), then the L part's
    backward-Euler correction ``v <- (I - G S) v``, ``q <- q - h G S v`` (:class:`LPart`)."""
    from dataclasses import replace

    c = replace(cfg, sim=replace(cfg.sim, timestep_s=float(h)))
    model, data, sig, ex = prepare(c, law)
    mujoco.mj_forward(model, data)
    nv = model.nv
    a = np.zeros((2 * nv + model.na, 2 * nv + model.na))
    mujoco.mjd_transitionFD(model, data, 1e-6, 1, a, None, None, None)
    a = a[:2 * nv, :2 * nv]
    l_part = LPart(model, sig, ex, law)
    if np.any(l_part.s_full):
        gs = ex["gain"] @ l_part.s_full
        corr = np.eye(2 * nv)
        corr[:nv, nv:] -= h * gs
        corr[nv:, nv:] -= gs
        a = corr @ a
    return a


def growth_rate(cfg, law, h: float) -> float:
    """The largest growth rate (1/s) of the linearised closed loop stepped at ``h``:
    ``log(spectral radius of step_map) / h``."""
    rho = float(np.abs(np.linalg.eigvals(step_map(cfg, law, h))).max())
    return float(np.log(max(rho, 1e-300)) / h)


_GUARD: dict = {}


def _step_holds(cfg, law, h: float, reference: float) -> bool:
    g = growth_rate(cfg, law, h)
    return bool(np.isfinite(g) and g <= max(reference, 0.0) * 1.1 + STEP_GUARD_MARGIN_1_S)


def _largest_step(cfg, law, h: float) -> float | None:
    """None if step ``h`` holds for ``law`` (:func:`check_step`), else the largest that does."""
    from dataclasses import replace

    ref_cfg = replace(cfg, chain=replace(cfg.chain, integrator="implicitfast"))
    reference = growth_rate(ref_cfg, law, STEP_GUARD_REFERENCE_S)
    if _step_holds(cfg, law, h, reference):
        return None
    lo = h
    while lo > 1e-8 and not _step_holds(cfg, law, lo, reference):
        lo /= 2.0
    hi = 2.0 * lo
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _step_holds(cfg, law, mid, reference) else (lo, mid)
    return lo


def check_step(model, cfg, law=None) -> float:
    """Raise :class:`flexsim.config.ConfigError` before a run whose step will diverge. The
    closed loop linearised at rest (:func:`step_map`: the chain with its integrator and the law
    wired in) must grow no faster at this step than the same loop does at
    :data:`STEP_GUARD_REFERENCE_S` with ``implicitfast`` (the continuous loop's own rates: a law
    that is unstable in fact, L-type on three patches, still runs and shows it), within
    :data:`STEP_GUARD_MARGIN_1_S` 1/s and 10 %. That must hold for ``law`` and for the loop with
    every PZT channel clipped (the hub-only loop: a clipped channel loses the implicit damping
    its A part gives, so a saturating slew runs on it; docs/saturation.md). The message names
    the largest step that holds (bisection). Without ``law``, the hub-only loop alone. Cached on
    the model's key, the gains, the integrator and the step. Returns omega_max (rad/s), the
    chain's highest spring frequency."""
    from ..config import ConfigError

    laws = _guard_laws(cfg, law)
    h, w = float(model.opt.timestep), omega_max(model)
    for lw in laws:
        key = (chain.model_key(cfg), cfg.chain.integrator, cfg.maneuver.mode, h,
               tuple(np.asarray(lw.k_L, float)), tuple(np.asarray(lw.k_A, float)))
        if key not in _GUARD:
            _GUARD[key] = _largest_step(cfg, lw, h)
        largest = _GUARD[key]
        if largest is not None:
            which = ("every PZT channel clipped (as when the amplifier saturates)"
                     if len(laws) == 2 and lw is laws[-1] else f"the {laws[0].name} law")
            raise ConfigError(
                f"sim.timestep_s = {h:g}: with chain.integrator = {cfg.chain.integrator} and "
                f"{which}, the linearised closed loop grows faster at this step than the loop "
                f"itself does (the run would diverge); the largest step that holds is "
                f"{largest:.3g} s: use sim.timestep_s <= "
                f"{_round_down(STEP_ACCURACY_SHARE * largest):g}")
    return w


STEP_ACCURACY_SHARE = 0.9   # a chosen step is at most this share of the largest that holds


def _guard_laws(cfg, law) -> list:
    """The loops the step guard checks for ``law``: the law itself (for the dissipative law its
    A part alone: its L part acts only where it takes energy out, so only the A part's implicit
    damping can make the step grow) and the loop with every channel clipped (hub only)."""
    from dataclasses import replace

    from controllers import PztFeedback

    n = len(cfg.patches)
    hub = PztFeedback("hub", np.zeros(n), np.zeros(n), float(cfg.pzt.max_voltage_v))
    if law is None or not (np.any(law.k_L) or np.any(law.k_A)):
        return [hub]
    if getattr(law, "dissipative", False):
        law = replace(law, k_L=np.zeros(n))
        if not np.any(law.k_A):
            return [hub]
    return [law, hub]


def _round_down(x: float) -> float:
    """x rounded down to 2 significant digits."""
    e = 10.0 ** np.floor(np.log10(x) - 1)
    return float(np.floor(x / e) * e)


def _round_125(x: float) -> float:
    """The largest of 1, 2, 5 x 10^k that is <= x."""
    e = 10.0 ** np.floor(np.log10(x))
    return float(max(k for k in (1.0, 2.0, 5.0) if k * e <= x * (1.0 + 1e-12)) * e)


def suggest_step(cfg, law=None) -> float:
    """The step the rule of :func:`check_step` chooses for ``cfg``'s chain and ``law`` (None:
    hub only): the largest of 1, 2, 5 x 10^k s at most :data:`STEP_ACCURACY_SHARE` of the
    largest step that holds for the law and for the loop with every channel clipped. On the
    defaults it is the default 1 ms (0.9 x 1.17 ms, the springs' limit), whose accuracy margin
    against a 0.25 ms reference (<= 0.05 % post-slew RMS) ``tests/run/test_step_guard.py``
    checks; a chain with more bodies or a stiffer integrator limit gets its own."""
    from dataclasses import replace

    laws = _guard_laws(cfg, law)
    start = 0.01   # above any limit of the default chain (the springs': ~1 ms)
    c = replace(cfg, sim=replace(cfg.sim, timestep_s=start))
    largest = min(_largest_step(c, lw, start) or start for lw in laws)
    return _round_125(STEP_ACCURACY_SHARE * largest)


def _dof_qpos(model) -> np.ndarray:
    """qpos index of every DOF (all joints are hinges)."""
    return np.array([model.jnt_qposadr[model.dof_jntid[k]] for k in range(model.nv)])


def _ctrl_sensitivity(model, actuator_ids, qpos=None, data=None,
                      out: np.ndarray | None = None) -> np.ndarray:
    """(nv, p) change of the next velocity per unit ctrl of each PZT actuator over one step, at
    the configuration ``qpos`` (None: at rest) with the chain at rest there (no velocity: no
    force is clamped). The step is affine in ctrl while no force saturates, so this is exact
    there; it varies with the configuration through the mass matrix (second order in the
    deflection about the straight link, first order about a bent one). ``data``: a scratch
    MjData to step (made here if None); ``out``: written in place if given."""
    data = mujoco.MjData(model) if data is None else data
    out = np.zeros((model.nv, len(actuator_ids))) if out is None else out

    def step(aid):
        mujoco.mj_resetData(model, data)
        if qpos is not None:
            data.qpos[:] = qpos
        if aid is not None:
            data.ctrl[aid] = 1.0
        mujoco.mj_step(model, data)
        return data.qvel.copy()

    v0 = step(None)
    for i, aid in enumerate(actuator_ids):
        out[:, i] = step(aid) - v0
    return out


def _tendon_matrix(model, tendon_ids) -> np.ndarray:
    """(p, nv) coefficients of the fixed patch tendons: A signal = ``W @ qvel`` (rad/s)."""
    w = np.zeros((len(tendon_ids), model.nv))
    for i, tid in enumerate(tendon_ids):
        adr, num = model.tendon_adr[tid], model.tendon_num[tid]
        for k in range(adr, adr + num):
            w[i, model.jnt_dofadr[model.wrap_objid[k]]] = model.wrap_prm[k]
    return w


def _set_a_part(model, sig, c: float, law) -> None:
    """The A-type part of ``law`` as the PZT actuators' velocity terms:
    ``actuator_biasprm[i, 2] = -k_A,i / c`` (implicit in the integrator)."""
    for i, aid in enumerate(sig.pzt_actuator_ids):
        model.actuator_biasprm[aid, 2] = -float(law.k_A[i]) / c
        # the dissipative law clips the voltage that acts itself (_kernels.dissipative_step):
        # MuJoCo's force limit would drop the implicit A part the correction relies on
        model.actuator_forcelimited[aid] = 0 if getattr(law, "dissipative", False) else 1


def wire_law(model, sig, ex, law) -> "LPart":
    """Wire another PZT ``law`` into a model :func:`prepare` made (``flexsim view`` switches
    laws so): its A-type part as the actuators' velocity terms, the step's control sensitivity
    measured again (it depends on them: ``ex["gain"]`` is updated), and its L-type part as the
    :class:`LPart` returned. Every channel starts the new law free: a clip pattern carried over
    from the old one could be a state the new law does not have (A-priority's doubled A part
    under plain clipping)."""
    _set_a_part(model, sig, ex["c"], law)
    ex["gain"] = _ctrl_sensitivity(model, sig.pzt_actuator_ids)   # at rest: measured again
    ex["gain_q"] = np.zeros(len(sig.hinge_qpos))                   # where the link is
    ex.pop("pattern", None)
    return LPart(model, sig, ex, law)


class LPart:
    """The matrices of the backward-Euler L-type part applied after each ``mj_step`` (module
    docstring), for :func:`flexsim.run._kernels.l_correction`, the one copy of it; with the
    dissipative law (``dissipative``) also the A signal's coefficients ``tendon_w`` (p, nv),
    whose sign at each step's start sets the voltage interval
    (:func:`flexsim.run._kernels.dissipative_bounds`). ``active``: the step needs the
    correction (an L part, or the dissipative clip). ``clip_mode``: the kernel's interval
    (0 +-v_max, 1 dissipative, 2 A-priority: :func:`flexsim.run._kernels.step_range`)."""

    def __init__(self, model, sig, ex, law):
        k_L = np.asarray(law.k_L, float)
        p = len(k_L)
        hv = sig.hinge_qvel
        self.s_full = np.zeros((p, model.nv))
        self.dof_q = np.asarray(ex["dof_q"], np.int64)
        self.pz = np.asarray(sig.pzt_actuator_ids, np.int64)
        self.v_max = float(law.v_max)
        self.dissipative = bool(getattr(law, "dissipative", False)) and p > 0
        self.tendon_w = np.ascontiguousarray(ex["tendon_w"], float)
        self.active = bool(np.any(k_L != 0.0)) or self.dissipative
        self.clip_mode = np.int64(_kernels.clip_mode(law) if p > 0 else _kernels.CLIP_NONE)
        self.kl_full = np.zeros((p, model.nv))   # K_L L on qvel (the dissipative step's)
        self.kl_full[:, hv] = k_L[:, None] * ex["lmat"]
        self.k_A = np.asarray(law.k_A, float).copy()
        self._k_L, self._lmat, self._hv = k_L, ex["lmat"], hv
        self._model = model
        self._hq = np.asarray(sig.hinge_qpos)
        # G and the hinge angles it was measured at live in ``ex`` (the run's, from prepare):
        # refresh() rewrites them in place, so that an LPart made again (step_once) goes on
        # from them
        self.gain = ex["gain"]
        self._q_measured = ex.setdefault("gain_q", np.zeros(len(self._hq)))
        self.h_gain = model.opt.timestep * self.gain
        self._ex = ex
        # plain clipping's per-channel pattern (free / held), carried from step to step and
        # from one LPart of the run to the next (step_once), and the force-limit flags it sets
        pattern = ex.get("pattern")
        if pattern is None or len(pattern) != p:
            pattern = ex["pattern"] = np.zeros(p, np.int64)
        self.pattern = pattern
        self.flim = model.actuator_forcelimited
        # and the A parts' velocity terms, which A-priority clipping doubles in one state
        self.bias = model.actuator_biasprm
        self.bias0 = model.actuator_biasprm[self.pz, 2].copy()
        self._solve_s()

    def _solve_s(self) -> None:
        """``S = (I + K_L L G)^-1 K_L L`` on the hinge velocities, into ``s_full`` (in place)."""
        p = len(self._k_L)
        if p:
            self.s_full[:, self._hv] = np.linalg.solve(
                np.eye(p) + self._k_L[:, None] * (self._lmat @ self.gain[self._hv]),
                self._k_L[:, None] * self._lmat)

    def refresh(self, qpos) -> bool:
        """Measure ``G`` again at the configuration ``qpos`` when a hinge has turned by more
        than :data:`SENSITIVITY_REFRESH_RAD` since it was measured, and with it ``S``; the
        arrays the compiled step reads are rewritten in place. Returns whether it did.

        Why. The correction ``qvel += G u`` stands for MuJoCo's own response to the control,
        ``h (M + h D)^-1 B`` (``D`` the implicit damping, the A part's among it). Where
        ``h D >> M`` (the A part is stiff: its damping rate on the patch's local motion is
        ~4e5 1/s) that response is ``D^-1 B - D^-1 M D^-1 B / h + ...``, so an error in ``M``
        (``G`` measured on the straight link, used on a bent one) enters with ``1/h``: on the
        2 s slew (tip 28 % of the length) the composite run moved away from its own limit with
        every halving of the step (post-slew RMS 162.8, 162.9, 163.3, 164.0, 165.3, 168.2 mm from
        1 ms to 31 us, unsaturated); measured where the link is, the halvings converge
        (162.62 to 162.57 mm) and the saturated runs with them (docs/saturation.md)."""
        if not self.active or not len(self.pz):
            return False
        q = np.asarray(qpos)[self._hq]
        if np.abs(q - self._q_measured).max() <= SENSITIVITY_REFRESH_RAD:
            return False
        scratch = self._ex.get("scratch")
        if scratch is None:
            scratch = self._ex["scratch"] = mujoco.MjData(self._model)
        _ctrl_sensitivity(self._model, self.pz, qpos, scratch, self.gain)
        self.h_gain[:] = self._model.opt.timestep * self.gain
        self._solve_s()
        self._q_measured[:] = q
        return True


def step_once(model, data, sig, ex, law, profile, l_part: LPart | None = None,
              voltages: np.ndarray | None = None) -> None:
    """One step of the loop of :func:`run` (pd mode, no logging), for interactive use
    (``flexsim view``): the same compiled step at ``theta_d(data.time)``. ``l_part``: the
    :class:`LPart` of ``law`` (built here if None). ``voltages``: a (p,) array that receives
    the PZT voltages the step applied (A part plus L part, as :func:`run` logs them)."""
    l_part = l_part or LPart(model, sig, ex, law)
    ref = (np.array([float(profile.angle(data.time))]), np.zeros(1), np.zeros(1))
    logs = _NO_LOGS if voltages is None else (
        np.empty((1, model.nq)), np.empty((1, model.nv)), np.empty((1, model.nu)),
        np.zeros((1, len(l_part.pz))), np.zeros(1))
    args = kernel_args(data, sig, ex, l_part, False, ref, logs, use_l=l_part.active,
                       log=voltages is not None)
    h = model.opt.timestep
    if int(round(data.time / h)) % CHECK_EVERY == 0:   # where run() refreshes, between chunks
        l_part.refresh(data.qpos)
    again = _kernels.step_range(model._address, data._address, 0, 1, *args)
    data.time -= again * h
    if voltages is not None:
        voltages[:] = logs[2][0, l_part.pz] + logs[3][0]


# Logging arrays for a step that logs nothing (right types and ranks, never written).
_NO_LOGS = (np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1))
