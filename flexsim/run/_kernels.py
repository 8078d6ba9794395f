"""The MuJoCo run loop compiled with Numba: the same steps as the Python loop of
:func:`flexsim.run.mujoco_run.run`, without the interpreter's cost per step.

At the default step the Python loop spent more time around ``mj_step`` (setting the hub
reference, logging the state, the backward-Euler L part: about 10 us) than in it (about 6 us);
compiled, that overhead is a few hundred nanoseconds (``scripts/bench.py``). ``mj_step`` is
called straight from the compiled code through MuJoCo's C library (``libmujoco``, shipped in the
``mujoco`` wheel), with the addresses of the ``mjModel`` and ``mjData`` that the Python bindings
own; the arrays passed in are views of that ``mjData``, so both sides see one state.

The kernel is compiled once per machine (about 2 s) and cached on disk by Numba. Without Numba
(or with ``FLEXSIM_JIT=0`` in the environment) :data:`step_range` is None and the Python loop
runs instead; tests check that both give the same run.
"""

from __future__ import annotations

import glob
import os

from .._mujoco import mujoco
import numpy as np

step_range = None
kinetic = None
REASON = ""


def _library() -> str | None:
    """MuJoCo's C library in the installed wheel, or None."""
    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco.so*"))
                  + glob.glob(os.path.join(here, "libmujoco*.dylib")))
    return libs[0] if libs else None


try:  # an optional speed-up: the Python loop is the fallback
    import llvmlite.binding as llvm
    import numba
    from numba import types
except ImportError as exc:
    numba = None
    REASON = f"numba is not importable ({exc})"
if os.environ.get("FLEXSIM_JIT", "1") == "0":
    numba = None
    REASON = "FLEXSIM_JIT=0"
elif numba is not None and _library() is None:
    numba = None
    REASON = "no libmujoco next to the mujoco package"

if numba is not None:
    # The kernels are module-level functions (not closures) so that Numba's on-disk cache
    # recognises them in the next process: a closure's cell contents are part of its cache key.
    llvm.load_library_permanently(_library())
    # void mj_step(const mjModel*, mjData*): the pointers travel as machine-word integers
    _mj_step = types.ExternalFunction("mj_step", types.void(types.intp, types.intp))

    @numba.njit(cache=True, nogil=True)
    def _step_range(m_addr, d_addr, n0, n1, prescribed, th_d, th_d1, th_d2, arm, hub_q,
                    hub_dof, hub_act, qpos, qvel, ctrl, force, qfrc, qacc, log_qpos, log_qvel,
                    log_force, log_vl, log_qacc, s_full, gain, h_gain, dof_q, pz, v_max, use_l,
                    log):
        p = len(pz)
        nv = len(qvel)
        v_l = [0.0] * p if p > 0 else [0.0]
        for n in range(n0, n1):
            if prescribed:
                qpos[hub_q] = th_d[n]
                qvel[hub_dof] = th_d1[n]
                qfrc[hub_dof] = arm * th_d2[n]
            else:
                ctrl[hub_act] = th_d[n]
            if log:
                log_qpos[n, :] = qpos
                log_qvel[n, :] = qvel
            _mj_step(m_addr, d_addr)
            if log:
                log_force[n, :] = force
            if use_l:
                # LPart.__call__: V_L = -S qvel, the sum with V_A clipped, then G V_L
                clip = False
                for i in range(p):
                    acc = 0.0
                    for j in range(nv):
                        acc += s_full[i, j] * qvel[j]
                    v_l[i] = -acc
                    total = force[pz[i]] - acc
                    if total > v_max or total < -v_max:
                        clip = True
                if clip:
                    for i in range(p):
                        v_a = force[pz[i]]
                        v_l[i] = min(max(v_a + v_l[i], -v_max), v_max) - v_a
                for j in range(nv):
                    dv = 0.0
                    dq = 0.0
                    for i in range(p):
                        dv += gain[j, i] * v_l[i]
                        dq += h_gain[j, i] * v_l[i]
                    qvel[j] += dv
                    qpos[dof_q[j]] += dq
                if log:
                    for i in range(p):
                        log_vl[n, i] = v_l[i]
            if prescribed and log:
                log_qacc[n] = qacc[hub_dof]

    @numba.njit(cache=True, nogil=True)
    def _kinetic(qpos, qvel, pos, com, mass, izz, armature, out):
        # flexsim.run.mujoco_run.planar_kinetic_energy, one state at a time, in the hub's frame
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

    step_range = _step_range
    kinetic = _kinetic
