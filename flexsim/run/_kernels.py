"""The one copy of the MuJoCo run step, compiled with Numba (and, at the end, the FE run's
step, :func:`fe_steps`, under the same switch).

Every MuJoCo run steps here: :func:`flexsim.run.mujoco_run.run` (whole chunks of steps, or one
step at a time when the sampled experiment loop sets the controls in between), the viewer
(:func:`flexsim.run.mujoco_run.step_once`) and ``scripts/bench.py``. The step is made of small
helpers that each caller can also use alone:

- :func:`set_reference`: the hub reference of step ``n`` (``ctrl`` of the PD actuator, or in the
  prescribed mode the hub's angle, rate and drive);
- :func:`l_correction`: the backward-Euler L-type part applied after ``mj_step``
  (:class:`flexsim.run.mujoco_run.LPart` holds its matrices; the module docstring of
  :mod:`flexsim.run.mujoco_run` derives it), with the voltage interval of
  :func:`dissipative_bounds` for the dissipative law and of :func:`a_priority_bounds` for
  A-priority clipping;
- :func:`step_range`: steps ``n0 .. n1-1``: reference, log, ``mj_step``, L part, log.

At the default step the Python loop this replaced spent more time around ``mj_step`` (the hub
reference, logging the state, the L part: about 10 us) than in it (about 6 us); compiled, that
overhead is a few hundred nanoseconds (``scripts/bench.py``). ``mj_step`` is called through
MuJoCo's C library (``libmujoco``, shipped in the ``mujoco`` wheel) with the addresses of the
``mjModel`` and ``mjData`` that the Python bindings own; the arrays passed in are views of that
``mjData``, so both sides see one state.

There is one implementation. Numba compiles it once per machine (a few seconds) and caches it on
disk. ``FLEXSIM_JIT=0`` in the environment (a debugging switch: breakpoints and prints work) runs
the same functions interpreted, calling the same C ``mj_step`` through ctypes; it is slow (pure
Python loops) and gives the same run (tested). :data:`COMPILED` says which is in use and
:data:`REASON` why not compiled.
"""

from __future__ import annotations

import ctypes
import glob
import os

import numpy as np

from .._mujoco import mujoco

COMPILED = False
REASON = ""


def _library() -> str | None:
    """MuJoCo's C library in the installed wheel, or None."""
    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco.so*"))
                  + glob.glob(os.path.join(here, "libmujoco*.dylib")))
    return libs[0] if libs else None


_LIB = _library()
if _LIB is None:  # pragma: no cover - every mujoco wheel ships it
    raise ImportError(f"flexsim: no libmujoco next to the mujoco package in "
                      f"{os.path.dirname(mujoco.__file__)}; reinstall mujoco")

try:
    import llvmlite.binding as llvm
    import numba
    from numba import types
except ImportError as exc:  # pragma: no cover - numba is a dependency
    numba = None
    REASON = f"numba is not importable ({exc})"
if os.environ.get("FLEXSIM_JIT", "1") == "0":
    numba = None
    REASON = "FLEXSIM_JIT=0"

if numba is not None:
    # The kernels are module-level functions (not closures) so that Numba's on-disk cache
    # recognises them in the next process: a closure's cell contents are part of its cache key.
    llvm.load_library_permanently(_LIB)
    # void mj_step(const mjModel*, mjData*): the pointers travel as machine-word integers
    _mj_step = types.ExternalFunction("mj_step", types.void(types.intp, types.intp))

    def _compile(fn):
        return numba.njit(cache=True, nogil=True)(fn)

    def _inline(fn):
        # inlined into its callers by Numba itself: a call per sweep, with a 3-d array's
        # fields passed, cost the FE loop about a quarter of its time
        return numba.njit(cache=True, nogil=True, inline="always")(fn)

    COMPILED = True
else:
    _c_step = ctypes.CDLL(_LIB).mj_step
    _c_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    _c_step.restype = None

    def _mj_step(m_addr, d_addr):
        _c_step(m_addr, d_addr)

    def _compile(fn):
        return fn

    _inline = _compile


@_compile
def set_reference(n, prescribed, th_d, th_d1, th_d2, arm, hub_q, hub_dof, hub_act, qpos, qvel,
                  ctrl, qfrc):
    """The hub reference of step ``n``: in the ``pd`` mode ``ctrl[hub] = theta_d``; in the
    prescribed mode the hub's angle and rate are set to the profile and its DOF is driven by
    ``armature * theta_d''`` (:mod:`flexsim.run.mujoco_run`)."""
    if prescribed:
        qpos[hub_q] = th_d[n]
        qvel[hub_dof] = th_d1[n]
        qfrc[hub_dof] = arm * th_d2[n]
    else:
        ctrl[hub_act] = th_d[n]


@_compile
def add_correction(qvel, qpos, gain, h_gain, dof_q, u):
    """``qvel += G u`` and ``qpos += h G u``: a PZT control ``u`` (p,) added to a step already
    taken, MuJoCo's step being affine in it (:mod:`flexsim.run.mujoco_run`)."""
    for j in range(len(qvel)):
        dv = 0.0
        dq = 0.0
        for i in range(len(u)):
            dv += gain[j, i] * u[i]
            dq += h_gain[j, i] * u[i]
        qvel[j] += dv
        qpos[dof_q[j]] += dq


@_compile
def l_correction(qvel, qpos, force, pz, s_full, gain, h_gain, dof_q, lo, hi, v_l):
    """The L-type part after one ``mj_step``: ``V_L = -S qvel``; where ``V_A + V_L`` leaves its
    interval ``[lo_i, hi_i]`` (+-v_max, or A-priority clipping's budget; V_A: the PZT actuator
    forces MuJoCo just applied, ``force[pz]``) the sum is clipped to it; then ``qvel += G V_L``
    and ``qpos += h G V_L``. Writes V_L into ``v_l`` (p,)."""
    p = len(pz)
    nv = len(qvel)
    clip = False
    for i in range(p):
        acc = 0.0
        for j in range(nv):
            acc += s_full[i, j] * qvel[j]
        v_l[i] = -acc
        total = force[pz[i]] - acc
        if total > hi[i] or total < lo[i]:
            clip = True
    if clip:
        for i in range(p):
            v_a = force[pz[i]]
            v_l[i] = min(max(v_a + v_l[i], lo[i]), hi[i]) - v_a
    add_correction(qvel, qpos, gain, h_gain, dof_q, v_l)


# A PZT ctrl beyond any voltage: the actuator's force limit then clamps the channel (held at the
# limit over the step, MuJoCo dropping its implicit A part): a held channel of :func:`step_range`.
HOLD_CTRL = 1.0e9   # below mujoco.mjMAXVAL (1e10), which MuJoCo would warn of as a bad ctrl


@_inline
def _free_l_part(qvel, pattern, s_full, gain, kl_full, v_l):
    """The backward-Euler L part of the channels free in ``pattern`` (0) after one ``mj_step``,
    the others' fixed: ``V_L = -S qvel`` when every channel is free, else
    ``(I + K_L L G)_ff V_L,f = -(K_L L qvel)_f``; 0 on the others. Writes ``v_l`` (p,)."""
    p = len(pattern)
    nv = len(qvel)
    n_free = 0
    for i in range(p):
        if pattern[i] == 0:
            n_free += 1
    for i in range(p):
        v_l[i] = 0.0
    if n_free == p:
        for i in range(p):
            acc = 0.0
            for j in range(nv):
                acc += s_full[i, j] * qvel[j]
            v_l[i] = -acc
    elif n_free > 0:
        # the free channels' backward-Euler L part with the held ones fixed:
        # (I + K_L L G)_ff V_L,f = -(K_L L qvel)_f
        idx = np.zeros(n_free, np.int64)
        k = 0
        for i in range(p):
            if pattern[i] == 0:
                idx[k] = i
                k += 1
        mat = np.eye(n_free)
        rhs = np.zeros(n_free)
        for r in range(n_free):
            i = idx[r]
            acc = 0.0
            for j in range(nv):
                acc += kl_full[i, j] * qvel[j]
            rhs[r] = -acc
            for q in range(n_free):
                g = 0.0
                for j in range(nv):
                    g += kl_full[i, j] * gain[j, idx[q]]
                mat[r, q] += g
        if np.all(np.isfinite(rhs)):
            sol = np.linalg.solve(mat, rhs)
            for r in range(n_free):
                v_l[idx[r]] = sol[r]


@_inline
def _end_parts(i, qvel, pattern, s_full, gain, tendon_w, v_l):
    """Channel i's A signal at the step's end, ``a+ = W_i (qvel + G V_L)``, and its L part
    there: ``v_l[i]`` where it is free, ``-S_i qvel`` (what its law would ask) elsewhere."""
    nv = len(qvel)
    p = len(pattern)
    a_end = 0.0
    for j in range(nv):
        dv = 0.0
        for k in range(p):
            dv += gain[j, k] * v_l[k]
        a_end += tendon_w[i, j] * (qvel[j] + dv)
    vl_i = v_l[i]
    if pattern[i] != 0:
        vl_i = 0.0
        for j in range(nv):
            vl_i -= s_full[i, j] * qvel[j]
    return a_end, vl_i


@_compile
def plain_check(qvel, ctrl0, pattern, s_full, gain, kl_full, tendon_w, k_A, v_max, v_l):
    """After one ``mj_step`` of a law under plain clipping taken with the channels' ``pattern``
    (0 free: no force limit, its A part implicit; +-1 held at +-v_max by the force limit): the
    backward-Euler L part of the free channels, written into ``v_l`` (0 on held channels), and
    the channel whose pattern the step's end contradicts most. Returns ``(i, new)``, ``(-1, 0)``
    when the pattern holds.

    The law at the step's end is ``V_i = ctrl0_i - k_A,i a_i+ + V_L,i`` (``a+ = W (qvel + G
    V_L)``, ``V_L,i = -S_i qvel`` for a held channel: what its law would ask). The pattern holds
    when every free channel's ``V_i`` lies in +-v_max and every channel held at ``s v_max`` has
    ``s V_i >= v_max``: backward Euler in the clipped law ``V = clip(law)``. For one channel
    exactly one pattern holds (``V_i`` falls as the voltage that acts rises), so a channel no
    longer chatters between the limit and the law: decided at the step's start, a held channel
    overshot over its step and came back held at the other limit, a relay at the step's rate
    whose trace moved with every halving of the step (docs/saturation.md). A free channel that
    ends beyond the limit gets held (``new`` = the limit's sign), a held one that ends inside
    it, or beyond the other limit, is freed (``new`` = 0)."""
    p = len(pattern)
    _free_l_part(qvel, pattern, s_full, gain, kl_full, v_l)
    worst, new = -1, 0
    excess = 0.0
    for i in range(p):
        a_end, vl_i = _end_parts(i, qvel, pattern, s_full, gain, tendon_w, v_l)
        volt = ctrl0[i] - k_A[i] * a_end + vl_i
        if pattern[i] == 0:
            e = abs(volt) - v_max
            to = 1 if volt > 0.0 else -1
        else:
            e = v_max - pattern[i] * volt
            to = 0
        if e > excess:
            worst, new, excess = i, to, e
    return worst, new


@_inline
def _ap_region(v_a, v_l, v_max):
    """A-priority clipping's law ``V = clip(V_A) + clip(V_L, +-(v_max - |clip(V_A)|))`` at the
    A and L parts ``v_a``, ``v_l``: ``(state, V)`` with the state the channel takes a step in
    (backward Euler): 0 the sum (inside the budget), +-1 held at +-v_max (the A part alone
    beyond it, or the L part beyond the budget on the A part's side), +-2 the L part beyond the
    budget against the A part, ``V = 2 V_A + sign(V_L) v_max``: the A part doubled plus a held
    voltage."""
    if v_a >= v_max:
        return 1, v_max
    if v_a <= -v_max:
        return -1, -v_max
    budget = v_max - abs(v_a)
    if abs(v_l) <= budget:
        return 0, v_a + v_l
    sig = 1 if v_l > 0.0 else -1
    if v_a == 0.0 or (v_a > 0.0) == (sig > 0):
        return sig, sig * v_max
    return 2 * sig, 2.0 * v_a + sig * v_max


@_compile
def ap_check(qvel, pattern, s_full, gain, kl_full, tendon_w, k_A, v_max, v_l):
    """:func:`plain_check` for A-priority clipping: after one ``mj_step`` taken with the
    channels' ``pattern`` (0 the sum, free; +-1 held at +-v_max; +-2 the A part doubled, free,
    with +-v_max held on top: :func:`_ap_region`), the backward-Euler L part of the free
    channels into ``v_l`` (0 on the others), and the channel whose state the law at the step's
    end (its A part ``-k_A a+``, its L part ``V_L``, ``-S_i qvel`` where it is not free) puts
    in another state, the one whose voltage then differs most. Returns ``(i, new)``,
    ``(-1, 0)`` when every channel's state holds."""
    p = len(pattern)
    _free_l_part(qvel, pattern, s_full, gain, kl_full, v_l)
    worst, new = -1, 0
    excess = 0.0
    for i in range(p):
        a_end, vl_i = _end_parts(i, qvel, pattern, s_full, gain, tendon_w, v_l)
        v_a = -k_A[i] * a_end
        state, law = _ap_region(v_a, vl_i, v_max)
        if state == pattern[i]:
            continue
        if pattern[i] == 0:
            acting = v_a + vl_i
        elif abs(pattern[i]) == 1:
            acting = pattern[i] * v_max
        else:
            acting = 2.0 * v_a + (pattern[i] // 2) * v_max
        e = abs(acting - law)
        if e >= excess:
            worst, new, excess = i, state, e
    return worst, new


# The kernels' clip mode: each channel's voltage interval is +-v_max, the dissipative law's or
# A-priority clipping's (controllers.PztFeedback.bounds).
CLIP_NONE, CLIP_DISSIPATIVE, CLIP_A_PRIORITY = 0, 1, 2


def clip_mode(law) -> int:
    """The clip mode of ``law`` (a :class:`controllers.PztFeedback` or a law without the flags)."""
    if getattr(law, "dissipative", False):
        return CLIP_DISSIPATIVE
    return CLIP_A_PRIORITY if getattr(law, "a_priority", False) else CLIP_NONE


@_compile
def dissipative_bounds(qvel, tendon_w, v_max, lo, hi):
    """The dissipative law's voltage interval per patch (:meth:`controllers.PztFeedback.bounds`)
    at the state ``qvel``: a_i = W_i qvel; [-v_max, 0] where a_i > 0, [0, v_max] where
    a_i < 0, +-v_max where a_i = 0. Writes ``lo`` and ``hi`` (p,)."""
    for i in range(tendon_w.shape[0]):
        a = 0.0
        for j in range(len(qvel)):
            a += tendon_w[i, j] * qvel[j]
        lo[i] = 0.0 if a < 0.0 else -v_max
        hi[i] = 0.0 if a > 0.0 else v_max


@_compile
def dissipative_step(qvel, qpos, force, pz, gain, h_gain, dof_q, tendon_w, kl_full, k_A, lo, hi,
                     v_l):
    """The dissipative law's correction after one ``mj_step``, exact for the discrete step.

    Over a step MuJoCo holds the PZT force and advances ``qpos += h qvel+``, so a patch's work
    is ``c V_i h a_i+`` with ``a_i+`` its A signal at the step's end; with the A part an
    implicit velocity term (no force limit: this law clips here) the voltage that acts is
    ``V_i = -k_A,i a_i+ + u_i``, ``u`` the correction (ctrl) added through ``qvel += G u``. The
    step is affine in ``u``, so ``u`` solves one p x p system per choice of each channel's
    state: ``free`` the composite law at the step's end (``u_i = -k_L,i l_i+``, the
    backward-Euler L part), ``A`` its A part alone (``u_i = 0``: ``V_i a_i+ = -k_A,i a_i+^2``),
    ``held`` a voltage ``b_i`` (``u_i - k_A,i a_i+ = b_i``). The allowed interval is
    +-v_max, the half of the A signal's sign at the step's start (``lo``, ``hi``:
    :func:`dissipative_bounds`) and the half of ``a_i+``'s; a channel outside it moves on
    (free -> A -> held at the nearest allowed voltage, which only moves towards 0, allowed
    everywhere) and the system is solved again, at most 3p + 1 times. So ``V_i a_i <= 0`` at
    both ends of the step and the step's work ``c h V_i a_i+ <= 0``. Writes
    ``v_l = V - force[pz]`` (the logged voltage is then the one that acted)."""
    p = len(pz)
    wg = tendon_w @ gain
    lg = kl_full @ gain
    a_free = tendon_w @ qvel
    kl_free = kl_full @ qvel
    for i in range(p):
        if not (np.isfinite(a_free[i]) and np.isfinite(kl_free[i])):
            # the step blew up: no correction (the run's divergence check reports it; solving
            # with it would raise inside the compiled loop)
            for k in range(p):
                v_l[k] = 0.0
            return
    state = np.zeros(p, np.int64)   # 0 free, 1 A part alone, 2 held at target
    target = np.zeros(p)
    u = np.zeros(p)
    volt = np.zeros(p)
    for _ in range(3 * p + 2):
        mat = np.eye(p)
        rhs = np.zeros(p)
        for i in range(p):
            if state[i] == 2:    # u_i - k_A,i a_i+ = b_i
                mat[i, :] -= k_A[i] * wg[i, :]
                rhs[i] = target[i] + k_A[i] * a_free[i]
            elif state[i] == 0:  # u_i + k_L,i l_i+ = 0
                mat[i, :] += lg[i, :]
                rhs[i] = -kl_free[i]
        u = np.linalg.solve(mat, rhs)
        a_end = a_free + wg @ u
        changed = False
        for i in range(p):
            volt[i] = target[i] if state[i] == 2 else u[i] - k_A[i] * a_end[i]
            lo_i, hi_i = lo[i], hi[i]
            if a_end[i] > 0.0:
                hi_i = min(hi_i, 0.0)
            elif a_end[i] < 0.0:
                lo_i = max(lo_i, 0.0)
            if volt[i] > hi_i or volt[i] < lo_i:
                changed = True
                if state[i] == 0:
                    state[i] = 1
                else:
                    state[i] = 2
                    target[i] = min(max(volt[i], lo_i), hi_i)
        if not changed:
            break
    for i in range(p):
        v_l[i] = volt[i] - force[pz[i]]
    add_correction(qvel, qpos, gain, h_gain, dof_q, u)


@_compile
def a_priority_bounds(force, pz, v_max, lo, hi):
    """A-priority clipping's voltage interval per patch (:meth:`controllers.PztFeedback.bounds`)
    from the A part MuJoCo applied, ``V_A = force[pz]`` (already clamped to +-v_max):
    ``[2 max(V_A, 0) - v_max, v_max + 2 min(V_A, 0)]``. Writes ``lo`` and ``hi`` (p,)."""
    for i in range(len(pz)):
        v_a = force[pz[i]]
        lo[i] = 2.0 * max(v_a, 0.0) - v_max
        hi[i] = v_max + 2.0 * min(v_a, 0.0)


@_compile
def step_range(m_addr, d_addr, n0, n1, external, prescribed, th_d, th_d1, th_d2, arm, hub_q,
               hub_dof, hub_act, qpos, qvel, ctrl, qfrc, force, qacc, log_qpos, log_qvel,
               log_force, log_vl, log_qacc, s_full, gain, h_gain, dof_q, pz, v_max, dissip,
               tendon_w, use_l, log, hub_dfdv, kl_full, k_A, flim, pattern, bias, bias0):
    """Steps ``n0 .. n1-1`` of a run (the arguments after ``n1``:
    :func:`flexsim.run.mujoco_run.kernel_args`; those from ``prescribed`` to ``qfrc`` are
    :func:`set_reference`'s). ``external``: the caller has set the step's reference and
    controls itself (the sampled experiment loop, one step per call). ``dissip``: 0 the voltage
    interval is +-v_max; 1 it is the dissipative law's at the step's start (``tendon_w``: the A
    signal's coefficients, :func:`dissipative_bounds`) and at its end, the correction being
    :func:`dissipative_step` (``kl_full``: ``K_L L`` on qvel, ``k_A``: the A gains), so the
    logged ``V_i a_i <= 0`` and the step's work is <= 0; 2 A-priority clipping.
    Plain and A-priority clipping (``dissip`` 0 or 2, a law with gains, not ``external``) take
    each step with the channels' ``pattern`` (p,), carried from step to step: free (0: the PZT
    actuator's force limit off, ``flim`` = the model's ``actuator_forcelimited``, so its A part
    is implicit whatever its voltage at the step's start, and its L part the backward-Euler
    correction), held at ``+-v_max`` (+-1: the force limit on, ``ctrl`` = +-:data:`HOLD_CTRL`)
    or, A-priority only, its A part doubled with +-v_max held on top (+-2: ``bias`` = the
    model's ``actuator_biasprm``, whose velocity terms ``bias0`` are doubled for the step;
    :func:`_ap_region`); where the step's end contradicts the pattern (:func:`plain_check`,
    :func:`ap_check`) that channel's pattern changes and the step is taken again, at most
    ``2 p + 1`` times. (Outside these, A-priority clipping's interval comes from the A part the
    step applied: :func:`a_priority_bounds`.)
    ``hub_dfdv``: d(hub actuator force)/d(hub rate) that the integrator treats implicitly
    (``-kv``; 0 where it does not): the logged hub force is the one the step applied,
    ``actuator_force + hub_dfdv (v+ - v)`` (``actuator_force`` is evaluated at the step's start,
    ``-kv v``; the step applies ``-kv v+``). Only the log changes, never the state.
    Returns the number of steps taken again: each advanced MuJoCo's ``time`` by one more step,
    which the caller takes back."""
    p = len(pz)
    v_l = np.zeros(max(p, 1))
    lo = np.full(max(p, 1), -v_max)
    hi = np.full(max(p, 1), v_max)
    held_ctrl = np.zeros(max(p, 1))
    save_q = np.zeros(len(qpos))
    save_v = np.zeros(len(qvel))
    resteps = 0
    # plain and A-priority clipping take each step on the channels' carried pattern
    patterned = (dissip == CLIP_NONE or dissip == CLIP_A_PRIORITY) and p > 0 and not external
    gains = use_l
    for i in range(p):
        gains = gains or k_A[i] != 0.0
    patterned = patterned and gains
    plain = patterned and dissip == CLIP_NONE
    for n in range(n0, n1):
        if not external:
            set_reference(n, prescribed, th_d, th_d1, th_d2, arm, hub_q, hub_dof, hub_act, qpos,
                          qvel, ctrl, qfrc)
        if log:
            log_qpos[n, :] = qpos
            log_qvel[n, :] = qvel
        elif patterned:
            save_q[:] = qpos
            save_v[:] = qvel
        if dissip == CLIP_DISSIPATIVE:
            dissipative_bounds(qvel, tendon_w, v_max, lo, hi)
        if patterned:
            for i in range(p):
                held_ctrl[i] = ctrl[pz[i]]
            for attempt in range(2 * p + 2):
                for i in range(p):
                    st_i = pattern[i]
                    flim[pz[i]] = 1 if st_i == 1 or st_i == -1 else 0
                    bias[pz[i], 2] = 2.0 * bias0[i] if st_i == 2 or st_i == -2 else bias0[i]
                    if st_i == 0:
                        ctrl[pz[i]] = held_ctrl[i]
                    elif st_i == 1 or st_i == -1:
                        ctrl[pz[i]] = st_i * HOLD_CTRL
                    else:     # A-priority: the A part doubled, +-v_max held on top
                        ctrl[pz[i]] = held_ctrl[i] + (st_i // 2) * v_max
                _mj_step(m_addr, d_addr)
                if plain:
                    k, new = plain_check(qvel, held_ctrl, pattern, s_full, gain, kl_full,
                                         tendon_w, k_A, v_max, v_l)
                else:
                    k, new = ap_check(qvel, pattern, s_full, gain, kl_full, tendon_w, k_A,
                                      v_max, v_l)
                if k < 0 or attempt == 2 * p + 1:
                    break
                pattern[k] = new
                qpos[:] = log_qpos[n, :] if log else save_q
                qvel[:] = log_qvel[n, :] if log else save_v
                if not external:
                    set_reference(n, prescribed, th_d, th_d1, th_d2, arm, hub_q, hub_dof,
                                  hub_act, qpos, qvel, ctrl, qfrc)
                resteps += 1
        else:
            _mj_step(m_addr, d_addr)
        if dissip == CLIP_A_PRIORITY and not patterned:
            a_priority_bounds(force, pz, v_max, lo, hi)
        if log:
            log_force[n, :] = force
            if hub_dfdv != 0.0:  # v+ of mj_step itself, before the L part moves it
                log_force[n, hub_act] += hub_dfdv * (qvel[hub_dof] - log_qvel[n, hub_dof])
        if use_l and dissip == CLIP_DISSIPATIVE:
            dissipative_step(qvel, qpos, force, pz, gain, h_gain, dof_q, tendon_w, kl_full, k_A,
                             lo, hi, v_l)
            if log:
                log_vl[n, :] = v_l[:p]
        elif patterned:
            if use_l:
                add_correction(qvel, qpos, gain, h_gain, dof_q, v_l[:p])
            for i in range(p):
                ctrl[pz[i]] = held_ctrl[i]
                bias[pz[i], 2] = bias0[i]
                # logged: the law at the step's start, clipped (the amplifier's output there)
                total = force[pz[i]] + v_l[i]
                v_l[i] = min(max(total, -v_max), v_max) - force[pz[i]]
            if log:
                log_vl[n, :] = v_l[:p]
        elif use_l:
            l_correction(qvel, qpos, force, pz, s_full, gain, h_gain, dof_q, lo, hi, v_l)
            if log:
                log_vl[n, :] = v_l[:p]
        if prescribed and log:
            log_qacc[n] = qacc[hub_dof]
    return resteps


@_compile
def kinetic(qpos, qvel, pos, com, mass, izz, armature, out):
    """The chain's kinetic energy at every state (:func:`flexsim.run.mujoco_run.planar_kinetic_energy`
    derives it), one state at a time, in the hub's frame; writes ``out`` (T,)."""
    for t in range(qpos.shape[0]):
        phi = 0.0
        omega = 0.0
        ox = pos[0, 0]
        oy = pos[0, 1]
        mx = 0.0
        my = 0.0
        e = 0.0
        for k in range(qpos.shape[1]):
            if k > 0:
                c, s = np.cos(phi), np.sin(phi)
                ox += c * pos[k, 0] - s * pos[k, 1]
                oy += s * pos[k, 0] + c * pos[k, 1]
                phi += qpos[t, k]
            w = qvel[t, k]
            omega += w
            mx += w * ox
            my += w * oy
            c, s = np.cos(phi), np.sin(phi)
            vx = omega * (ox + c * com[k, 0] - s * com[k, 1]) - mx
            vy = omega * (oy + s * com[k, 0] + c * com[k, 1]) - my
            e += mass[k] * (vx * vx + vy * vy) + izz[k] * omega * omega + armature[k] * w * w
        out[t] = 0.5 * e


@_compile
def voltage_metrics(t, volt, v_sat, peak, effort, count):
    """Per patch of ``volt`` (T, p): ``peak[i]`` = max |V| (NaN if a sample is, as ``np.max``),
    ``effort[i]`` = int V^2 dt (trapezoidal on ``t`` (T,)), ``count[i]`` = the samples with
    |V| >= ``v_sat`` (:func:`flexsim.run.metrics.compute`). One pass over the samples: the NumPy
    form made (p, T) temporaries of |V|, V^2 and the trapezoid's halves, 1-2 ms of the FE run's
    17 ms at the default 40 000 steps (their pages faulted in afresh by every run)."""
    n, p = volt.shape
    for i in range(p):
        peak[i] = -1.0
        effort[i] = 0.0
        count[i] = 0
    for k in range(n):
        for i in range(p):
            a = abs(volt[k, i])
            if (a > peak[i] or a != a) and peak[i] == peak[i]:   # a NaN stays
                peak[i] = a
            if a >= v_sat:
                count[i] += 1
            if k > 0:
                b = volt[k - 1, i]
                effort[i] += 0.5 * (a * a + b * b) * (t[k] - t[k - 1])


# --- The FE model's step (flexsim.run.fe_run) --------------------------------------------------
# Return codes of fe_steps.
FE_CHUNK_END, FE_DONE, FE_NEW_PATTERN, FE_DIVERGED = 0, 1, 2, 3
# Rows of fe_steps' per-step series ``S`` (the logged state's, those of a Trajectory of the
# same names): tip deflection, hub angle, rate and torque, kinetic and strain energy, hub spring
# energy, hub power, PZT power and the hub spring's rate term.
(S_TIP, S_TH, S_THD, S_TORQUE, S_KINETIC, S_STRAIN, S_HUB_SPRING, S_HUB_POWER, S_PZT_POWER,
 S_SPRING_RATE) = range(10)
N_SERIES = 10
# Rows of the step matrices are padded to a multiple of this (zeros) so that the sweeps
# vectorise without a scalar remainder.
ROW_PAD = 4


@_inline
def _sweep(y, A, k, u, scale, j0, j1, n_rows):
    """``y[:n_rows] += scale * A[k][j0:j1, :n_rows]^T u[j0:j1]`` as column sweeps: ``A[k, j]``
    is column j of the product's matrix (stored transposed). Four columns per pass, each row's
    sum still taken in column order (``((y + a0 u0) + a1 u1) + ...``, the plain sweep's
    rounding to the bit), the rows independent so that the compiler vectorises them."""
    j = j0
    while j + 4 <= j1:
        v0 = scale * u[j]
        v1 = scale * u[j + 1]
        v2 = scale * u[j + 2]
        v3 = scale * u[j + 3]
        for i in range(n_rows):
            y[i] = (y[i] + A[k, j, i] * v0 + A[k, j + 1, i] * v1 + A[k, j + 2, i] * v2
                    + A[k, j + 3, i] * v3)
        j += 4
    while j < j1:
        v0 = scale * u[j]
        for i in range(n_rows):
            y[i] = y[i] + A[k, j, i] * v0
        j += 1


@_compile
def _patch_signals(b, l, v, off, i):
    """Patch i's A and L signals ``(b_i . w, l_i . w)`` of the modal rates ``w = v[off:]``."""
    a = 0.0
    s = 0.0
    for j in range(b.shape[1]):
        a += b[i, j] * v[off + j]
        s += l[i, j] * v[off + j]
    return a, s


def _slot_hash(mask, size):
    """The home position of ``mask`` in a table of ``size`` (a power of two) entries: shifts and
    exclusive ors only, so the same in the compiled and the interpreted step."""
    return (mask ^ (mask >> 11) ^ (mask >> 23) ^ (mask >> 37)) & (size - 1)


_slot_hash_jit = _inline(_slot_hash)


@_inline
def slot_of(slot, mask):
    """The index of pattern ``mask`` in the FE run's stacked matrices, -1 if it has none yet:
    ``slot`` (2, size) an open-addressing hash table (keys, values; key -1 empty)."""
    size = slot.shape[1]
    h = _slot_hash_jit(mask, size)
    while True:
        key = slot[0, h]
        if key == mask:
            return slot[1, h]
        if key == -1:
            return -1
        h = (h + 1) & (size - 1)


def slot_insert(slot, mask: int, value: int) -> None:
    """Put ``mask -> value`` into the hash table ``slot`` of :func:`slot_of` (Python side)."""
    size = slot.shape[1]
    h = _slot_hash(mask, size)
    while slot[0, h] != -1 and slot[0, h] != mask:
        h = (h + 1) & (size - 1)
    slot[0, h] = mask
    slot[1, h] = value


@_compile
def _ap_start(i, a_i, l_i, k_A, k_L, v_max, asked, ap_ovr, ap_cur, volt, vs):
    """A-priority clipping's channel i at the FE step's start (:func:`fe_steps`): the region
    of its law there (:func:`_ap_region`), or ``ap_ovr[i]`` where the step's end ``asked`` for
    it, into ``ap_cur[i]``; its logged voltage and held voltage into ``volt[i]``, ``vs[i]``.
    Returns its pattern bits: ``1 << i`` the sum in the damping matrix, with ``p + i`` (L gain
    out) and ``2 p + i`` (A gain doubled) the A part doubled, +-v_max held on top; none held."""
    p = len(k_A)
    v_a0 = -k_A[i] * a_i
    v_l0 = -k_L[i] * l_i
    st_i = ap_ovr[i] if asked else _ap_region(v_a0, v_l0, v_max)[0]
    ap_cur[i] = st_i
    if st_i == 0:
        volt[i] = min(max(v_a0 + v_l0, -v_max), v_max)
        vs[i] = 0.0
        return 1 << i
    if st_i == 1 or st_i == -1:
        volt[i] = st_i * v_max
        vs[i] = volt[i]
        return 0
    vs[i] = (st_i // 2) * v_max
    volt[i] = min(max(2.0 * v_a0 + vs[i], -v_max), v_max)
    return (1 << i) | (1 << (i + p)) | (1 << (i + 2 * p))


@_compile
def _ap_worst(sig_e, k_A, k_L, v_max, ap_cur, ap_ovr):
    """A-priority clipping at the FE step's end (:func:`fe_steps`): the channel whose law there
    (A and L signals ``sig_e``) asks for another region than ``ap_cur``, the one whose voltage
    then differs most, with that region written into ``ap_ovr``; -1 when none."""
    p = len(k_A)
    worst = -1
    excess = 0.0
    to_st = 0
    for i in range(p):
        v_ae = -k_A[i] * sig_e[i]
        v_le = -k_L[i] * sig_e[p + i]
        st_e, law_e = _ap_region(v_ae, v_le, v_max)
        cur = ap_cur[i]
        if st_e == cur:
            continue
        if cur == 0:
            acting = v_ae + v_le
        elif cur == 1 or cur == -1:
            acting = cur * v_max
        else:
            acting = 2.0 * v_ae + (cur // 2) * v_max
        e = abs(acting - law_e)
        if e >= excess:
            worst, excess, to_st = i, e, st_e
    if worst >= 0:
        ap_ovr[worst] = to_st
    return worst


@_compile
def fe_steps(n0, n1, n_last, prescribed, dissip, hooked, every, x, st, X, V, AS, LS, S, th_d,
             th_d1, th_d2, kp, kv, b, l, blT, k_L, k_A, v_max, c, msT, tip, a_hub, kdiag, length,
             J, rrow, rk, rsat, slot, BIG, GE1, RC, NNORM):
    """Log and advance the FE run's states ``n0 .. n1-1`` (:func:`flexsim.run.fe_run.run`, whose
    module docstring derives the step); the state ``n_last`` is logged, not advanced.

    ``x`` (2 nq,) the state, advanced in place; ``st`` = [theta'' (pd), theta'_(n-1),
    nl_hub_(n-1), has_previous] carried between calls. The logs of state n: ``V[n]`` the
    voltages, ``AS[n]``, ``LS[n]`` the A and L signals (p,), ``S[:, n]`` the series named by
    ``S_*`` (:mod:`flexsim.run.simulate` defines them; ``kv`` the hub's rate gain, ``c`` the PZT
    moment per volt), and ``X[n // every] = x`` where ``every`` divides n (``every`` = 1: the
    whole modal state). Per saturation pattern k (``slot_of(slot, mask)``, mask bit i set where
    channel i is unsaturated) the step's matrices, stored transposed (``[k, j, i]`` = row i,
    column j) with the rows padded by zeros to a multiple of :data:`ROW_PAD`: ``BIG[k]`` (2 + 2
    nq + m + p columns) the exact step's, applied to ``[h0, h1, x, theta'^2 eta, held
    voltages]``: the hub forcing's two columns (first-order hold), ``Phi``, the rotating-frame
    forcing Ms eta at the step's start through Gamma_a, and the held saturated voltages;
    ``GE1[k]`` (m columns) the rotating-frame forcing at the step's end through Gamma_1; ``msT``
    = Ms^T as (1, m, rows), ``RC[k]`` the hub row's damping (``rrow @ Cq``; ``rrow``: the hub
    row of Mq^-1 in "pd" mode, the coupling ``a`` in the prescribed mode, with ``rk = rrow @
    Kq``, ``rsat = rrow[:m] @ c b^T``), ``NNORM[k]`` the 2-norm of Gamma_1[:m, :m] Ms; ``b``,
    ``l`` (p, m) the A and L signals' rows, ``blT`` [b; l]^T as (1, m, rows); ``a_hub`` the
    coupling ``a``, ``kdiag`` diag(K). Columns whose input is exactly zero (theta' = 0, no
    channel held) are skipped: adding their zeros would not change a bit. ``hooked``: the
    voltages ``V[n]`` were set by the caller (all channels held). ``dissip``: the clip mode, 0
    +-v_max (each channel's pattern checked at the step's end both ways), 1 the dissipative law
    (its half of the interval at the step's start, a channel outside it on its A part alone,
    pattern bit ``p + i``; and its end-of-step check: a failing channel takes the step on its A
    part alone, one whose A part alone ends beyond v_max held at the limit, a held one at 0 V),
    2 A-priority clipping (each channel in the region of its law, :func:`_ap_region`, checked at
    the step's end: :func:`_ap_start`, :func:`_ap_worst`; pattern bits ``p + i`` and ``2 p + i``
    the A part doubled). Returns ``(n, code, mask)``: ``code`` FE_CHUNK_END (``n = n1``),
    FE_DONE (``n = n_last`` logged), FE_NEW_PATTERN (state n needs pattern ``mask``: nothing of
    step n done; call again), FE_DIVERGED (state n is not finite or beyond the link's length)."""
    p, m = b.shape
    nq = x.size // 2
    nx = 2 * nq
    rows = BIG.shape[2]                    # nx padded
    m_rows = min(rows, -(-m // ROW_PAD) * ROW_PAD)   # m padded (rows past m: ignored)
    c_eta = 2 + nx                         # BIG's columns: [h0, h1 | x | s0 eta | vs]
    c_vs = c_eta + m
    n_cols = c_vs + p
    volt = np.zeros(max(p, 1))
    vs = np.zeros(max(p, 1))
    sig = np.zeros(blT.shape[2])          # [A signals | L signals] (2p padded)
    sig_e = np.zeros(blT.shape[2])        # the same at the step's end (plain clip's check)
    sig_next = False                      # sig_e holds the next step's start signals
    ms_eta = np.zeros(m_rows)
    u = np.zeros(n_cols)
    y = np.zeros(rows)
    eta1 = np.zeros(m)
    term = np.zeros(m)
    nxt = np.zeros(m_rows)
    st_save = np.zeros(4)
    held_excess = np.zeros(max(p, 1))   # plain clip: how far a freed channel's held step missed
    a_end_d = np.zeros(max(p, 1))       # dissip: an a_held channel's A demand at the step's end
    ap_ovr = np.zeros(max(p, 1), np.int64)   # A-priority: the region the step's end asked for
    ap_cur = np.zeros(max(p, 1), np.int64)   # A-priority: the region the step is taken in
    aa = 0.0   # prescribed: a . a
    for i in range(m):
        aa += rrow[i] * rrow[i]
    end_clip = False   # a law with gains: its pattern checked at the step's end
    for i in range(p):
        end_clip = end_clip or k_L[i] != 0.0 or k_A[i] != 0.0
    for n in range(n0, n1):
        for j in range(4):
            st_save[j] = st[j]
        a_only = 0   # dissip: channels on their A part alone (composite out, or failed at the end)
        a_held = 0   # dissip: of those, channels whose A part ended beyond v_max (held there)
        zero = 0     # dissip: held channels whose held voltage failed there (held at 0 V)
        hold_p = 0   # plain clip: free channels whose voltage at the step's end was beyond
        hold_n = 0   # +v_max (hold_p) or -v_max (hold_n): the step again, held there
        freed = 0    # plain clip: held channels whose law at the step's end was back inside
        ap_set = 0   # A-priority: channels whose region the step's end set (ap_ovr)
        fixed = 0    # plain clip: channels that contradicted both (held; changed no more)
        if sig_next:   # the end check's signals of the state this step starts from
            for i in range(sig.size):
                sig[i] = sig_e[i]
        else:
            for i in range(sig.size):
                sig[i] = 0.0
            _sweep(sig, blT, 0, x[nq:], 1.0, 0, m, sig.size)
        sig_next = False
        for _attempt in range(3 * p + 2):   # each channel: held, freed, held for good
            for j in range(4):
                st[j] = st_save[j]
            # the law's voltages at the step's start
            mask = 0
            held = False
            for i in range(p):
                a_i, l_i = sig[i], sig[p + i]
                lo, hi = -v_max, v_max
                if dissip == CLIP_DISSIPATIVE:   # the dissipative law: the half that takes energy out
                    if a_i > 0.0:
                        hi = 0.0
                    elif a_i < 0.0:
                        lo = 0.0
                if hooked:
                    volt[i] = V[n, i]
                    vs[i] = volt[i]
                    mask |= 1 << i
                elif dissip == CLIP_A_PRIORITY:
                    # the region of the law at the step's start, or the one the step's end
                    # asked for (backward Euler, as the MuJoCo step's ap_check)
                    mask |= _ap_start(i, a_i, l_i, k_A, k_L, v_max, (ap_set >> i) & 1, ap_ovr,
                                      ap_cur, volt, vs)
                else:
                    kl_i = 0.0 if (a_only >> i) & 1 else k_L[i]
                    d = -kl_i * l_i - k_A[i] * a_i
                    if (zero >> i) & 1:
                        volt[i] = 0.0
                        vs[i] = 0.0
                    elif (hold_p >> i) & 1 or (hold_n >> i) & 1:
                        volt[i] = v_max if (hold_p >> i) & 1 else -v_max
                        vs[i] = volt[i]
                    elif (freed >> i) & 1:   # the law from the start, logged clipped
                        volt[i] = min(max(d, lo), hi)
                        vs[i] = 0.0
                        mask |= 1 << i
                    elif (a_held >> i) & 1:   # dissip: its A part alone ended beyond v_max
                        volt[i] = min(max(a_end_d[i], lo), hi)
                        vs[i] = volt[i]
                    elif dissip == CLIP_DISSIPATIVE and (
                            (a_only >> i) & 1 or not lo <= d <= hi):
                        # the dissipative law: where its composite demand leaves the interval
                        # (or failed at the step's end) its A part alone, dissipative all
                        # through the step whatever its size at the start (logged clipped),
                        # as the MuJoCo step's first fallback; held only if the A part ends
                        # the step beyond v_max (a_held)
                        a_only |= 1 << i
                        volt[i] = min(max(-k_A[i] * a_i, lo), hi)
                        vs[i] = 0.0
                        mask |= (1 << i) | (1 << (i + p))
                    elif lo <= d <= hi:
                        volt[i] = d
                        vs[i] = 0.0
                        mask |= 1 << i
                    else:
                        volt[i] = min(max(d, lo), hi)
                        vs[i] = volt[i]
                held = held or vs[i] != 0.0
            k = slot_of(slot, mask)
            if k < 0:
                for j in range(4):
                    st[j] = st_save[j]
                return n, FE_NEW_PATTERN, mask
            thd = th_d1[n] if prescribed else x[nq + m]
            for i in range(m_rows):
                ms_eta[i] = 0.0
            _sweep(ms_eta, msT, 0, x, 1.0, 0, m, m_rows)
            s0 = thd * thd
            # the quadratic terms, the hub row's first part and the logged series, together
            quad = 0.0
            cor = 0.0
            r = 0.0
            w = 0.0
            vv = 0.0
            va = 0.0
            kk = 0.0
            for i in range(m):
                e, ed, me = x[i], x[nq + i], ms_eta[i]
                quad += e * me
                cor += ed * me
                r += s0 * rrow[i] * me
                w += tip[i] * e
                vv += ed * ed
                va += ed * a_hub[i]
                kk += kdiag[i] * e * e
            # the hub row: theta'' ("pd") or the drive torque (prescribed)
            for i in range(p):
                r += rsat[i] * vs[i]
            for i in range(nq):
                r -= rk[i] * x[i] + RC[k, i] * x[nq + i]
            if prescribed:
                torque = r - aa * th_d2[n] + (J + quad) * th_d2[n] + 2.0 * thd * cor
                h0 = th_d2[n]
                th = th_d[n]
            else:
                nl_m = -2.0 * thd * cor - quad * st[0]
                h0 = kp * th_d[n] + nl_m
                st[0] = r + rrow[m] * h0
                th = x[m]
                torque = kp * (th_d[n] - th) - kv * thd
            if n % every == 0:
                for j in range(nx):
                    X[n // every, j] = x[j]
            vpow = 0.0
            for i in range(p):
                V[n, i] = volt[i]
                AS[n, i] = sig[i]
                LS[n, i] = sig[p + i]
                vpow += volt[i] * sig[i]
            dth = th - th_d[n]
            S[S_TIP, n] = w
            S[S_TH, n] = th
            S[S_THD, n] = thd
            S[S_TORQUE, n] = torque
            S[S_KINETIC, n] = 0.5 * (vv + 2.0 * thd * va + thd * thd * (J + quad))
            S[S_STRAIN, n] = 0.5 * kk
            S[S_HUB_SPRING, n] = 0.5 * kp * (dth * dth)
            S[S_HUB_POWER, n] = thd * torque
            S[S_PZT_POWER, n] = c * vpow
            S[S_SPRING_RATE, n] = kp * dth * (thd - th_d1[n])
            bad = not abs(w) <= length
            if n % 200 == 0 and not bad:
                for j in range(nx):
                    if not np.isfinite(x[j]):
                        bad = True
            if bad:
                return n, FE_DIVERGED, mask
            if n == n_last:
                return n, FE_DONE, mask
            # the step: exact, first-order hold; the rotating-frame term's end value implicit
            if prescribed:
                s1 = th_d1[n + 1] ** 2
                h1 = th_d2[n + 1]
            else:
                thd1 = thd if st[3] == 0.0 else 2.0 * thd - st[1]
                s1 = thd1 * thd1
                h1 = kp * th_d[n + 1] + (nl_m if st[3] == 0.0 else 2.0 * nl_m - st[2])
                st[1] = thd
                st[2] = nl_m
                st[3] = 1.0
            u[0] = h0
            u[1] = h1
            for j in range(nx):
                u[2 + j] = x[j]
            for j in range(m):
                u[c_eta + j] = s0 * x[j]
            for j in range(p):
                u[c_vs + j] = vs[j]
            # y = [GH0 GH1 Phi GE0 GS] u, zero columns skipped
            for i in range(rows):
                y[i] = BIG[k, 0, i] * h0 + BIG[k, 1, i] * h1
            _sweep(y, BIG, k, u, 1.0, 2, c_vs if s0 != 0.0 else c_eta, rows)
            if held:
                _sweep(y, BIG, k, u, 1.0, c_vs, n_cols, rows)
            if s1 != 0.0:
                # eta+ = y + s1 N eta+ with N = GE1[:m]: Neumann series while s1 |N| is small
                rr = s1 * NNORM[k]
                for i in range(m):
                    eta1[i] = y[i]
                if rr < 0.05:
                    # the terms while the next one's bound rr^(k+1) |y| is above round-off
                    n_terms = 0
                    bound = rr
                    while bound > 1e-16:
                        n_terms += 1
                        bound *= rr
                    for i in range(m):
                        term[i] = y[i]
                    for _ in range(n_terms):
                        for i in range(m_rows):
                            nxt[i] = 0.0
                        _sweep(nxt, GE1, k, term, s1, 0, m, m_rows)
                        for i in range(m):
                            term[i] = nxt[i]
                            eta1[i] += nxt[i]
                else:
                    eta1[:] = np.linalg.solve(np.eye(m) - s1 * GE1[k, :, :m].T, y[:m].copy())
                _sweep(y, GE1, k, eta1, s1, 0, m, rows)
            if hooked or (dissip != CLIP_DISSIPATIVE and not end_clip):
                break
            if dissip != CLIP_DISSIPATIVE:   # the end's signals (the next step's start's)
                for i in range(sig_e.size):
                    sig_e[i] = 0.0
                _sweep(sig_e, blT, 0, y[nq:], 1.0, 0, m, sig_e.size)
                sig_next = True
            if dissip == CLIP_A_PRIORITY:
                # each channel's region of the law at the step's end: where it is not the one
                # the step was taken in, the step again in the one it asks for
                worst = _ap_worst(sig_e, k_A, k_L, v_max, ap_cur, ap_ovr)
                if worst < 0:
                    break
                ap_set |= 1 << worst
                continue
            if dissip == CLIP_NONE:
                # The channels' pattern checked at the step's end (backward Euler in the clipped
                # law, as the MuJoCo step: plain_check): a free channel whose law there is
                # beyond the limit takes the step again held there, a held one whose law is
                # back inside (or beyond the other limit) takes it again free. Decided at the
                # step's start, a clipped channel alternated between the limit and the law from
                # one step to the next (a relay at the step's rate). A channel that contradicts
                # both (the law crosses the limit within the step) takes the one it contradicts
                # less. The worst first.
                worst = -1
                excess = 0.0
                to = 0.0
                at_worst = False
                for i in range(p):
                    if (fixed >> i) & 1:
                        continue
                    d_e = -k_L[i] * sig_e[p + i] - k_A[i] * sig_e[i]
                    at_limit = not (mask >> i) & 1
                    if at_limit:
                        e = v_max - (d_e if volt[i] > 0.0 else -d_e)
                    else:
                        e = abs(d_e) - v_max
                    if e > excess:
                        worst, excess, to, at_worst = i, e, d_e, at_limit
                if worst < 0:
                    break
                i = worst
                bit = 1 << i
                d_e = to
                if not at_worst:        # free, ends beyond: held there
                    if freed & bit:     # contradicts both: the pattern it contradicts less
                        fixed |= bit
                        if excess <= held_excess[i]:
                            continue    # free (taken again alike: the others' checks go on)
                        freed &= ~bit
                    if d_e > 0.0:
                        hold_p |= bit
                    else:
                        hold_n |= bit
                else:                   # held, ends inside (or beyond the other limit): free
                    hold_p &= ~bit
                    hold_n &= ~bit
                    freed |= bit
                    held_excess[i] = excess
                continue
            # The law at the step's end: a channel whose composite voltage there would put
            # energy in takes the step again on its A part alone (dissipative throughout:
            # -k_A a^2 <= 0); a held channel whose held voltage meets an A signal of its own
            # sign there is held at 0 V. So V a <= 0 at both ends of every step.
            changed = False
            for i in range(p):
                a_e, l_e = _patch_signals(b, l, y, nq, i)
                if (mask >> i) & 1:
                    if not (a_only >> i) & 1 and (-k_L[i] * l_e - k_A[i] * a_e) * a_e > 0.0:
                        a_only |= 1 << i
                        changed = True
                    elif (a_only >> i) & 1 and abs(k_A[i] * a_e) > v_max:
                        a_held |= 1 << i
                        a_end_d[i] = -k_A[i] * a_e
                        changed = True
                elif not (zero >> i) & 1 and vs[i] * a_e > 0.0:
                    zero |= 1 << i
                    changed = True
            if not changed:
                break
        for i in range(nx):
            x[i] = y[i]
    return n1, FE_CHUNK_END, 0
