"""FE time-domain model of the slewing link: modal truncation and an exponential integrator.

NumPy/SciPy only. The equations are those of :mod:`flexsim.fe` (Eq. (2.32) plus the geometric
stiffness), with ``Ms = M - K_sigma``, hub inertia ``J = J_h + D``:

    M d'' + A theta'' + [K - theta'^2 Ms] d = c b^T V
    A^T d'' + (J + d^T Ms d) theta'' + 2 theta' d^T Ms d' = u

Reduced model. ``d = Psi eta`` with the first ``sim.fe_modes`` mass-normalised modes of the link
clamped at a locked hub (patches included) plus the static residual of the truncated modes for
every input (each patch's moment, saturated or not, and the hub coupling ``A theta''``):
:class:`flexsim.fe.modal.Modal` with ``residual=True``, so ``M -> I``, ``K -> diag(omega^2)``.
At the default 6 modes (+ 4 residual shapes) the default composite slew's tip trace is within
1e-5 of its peak of the full-order run and a_1..a_3 within 0.01 % of the full model
(docs/simulation.md, ``tests/run/test_fe_reduced.py``). ``sim.fe_modes = 0`` is the full order
(every mode of the mesh, no residual), for validation: the composite and A-type laws are then
stable (largest real part ~1e-11 1/s, round-off), but the ideal L-type law is non-collocated and
destabilises the mesh's unresolved modes there (+4.6e3 1/s near 8e4 rad/s at 80 elements), so an
L-type run at full order diverges within a fraction of a second; on the reduced model it
diverges too (at its physical mode-2 instability, a_2 > 0 at the Table 4.2 positions, and faster
through the residual shapes), as the stability check before the run says.

Integrator. The stiff part is linear: bending stiffness, hub PD (2.39) and the unsaturated PZT
feedback ``V = -k_L l^T d' - k_A b^T d'`` (a damping matrix, :meth:`FEModel.feedback_damping`).
With ``q = [eta, theta]`` and ``x = [q, q']`` it is ``x' = F x + E f(t)``; each step uses the exact
discretisation ``x+ = Phi x + Gamma_a f_n + Gamma_1 f_{n+1}`` for ``f`` linear over the step
(first-order hold), from one matrix exponential, so the feedback is integrated exactly however
stiff (no explicit-update chatter). ``f`` holds the reference ``k_p theta_d`` (exact at both
ends), the saturated channels' voltage (held at +-V_max over the step: a saturated channel leaves
the damping matrix; one exponential per saturation pattern, cached) and the nonlinear terms.
Under plain clipping each channel's pattern (in the damping matrix, or held) is checked at the
step's end, as on the MuJoCo step (backward Euler in the clipped law): a channel left in the
damping matrix whose demand there is beyond +-V_max takes the step again held at that limit, and
a held channel whose demand there is back inside (or beyond the other limit) takes it again in
the damping matrix; one that contradicts both (its demand crosses the limit within the step)
takes the pattern whose end misses by less. Decided on the start's demand alone, a channel near
the limit alternated between the limit and the law from one step to the next, a relay at the
step's rate whose trace moved with every halving of the step (docs/saturation.md). A-priority
clipping takes each channel's step in the region its law asks for at the step's end, as on the
MuJoCo step: the sum in the damping matrix, held at the limit, or its A part doubled (its L gain
out) in the damping matrix with the limit held on top (``V = 2 V_A +- V_max``, where the L part
is beyond the budget against the A part). The end check's patch signals are the next step's
start signals. The dissipative law takes a channel whose composite demand at the step's start
would put energy in, or is beyond +-V_max, on its A part alone (its L gain out of the damping
matrix: ``V a = -k_A a^2 <= 0`` all through the step), as the MuJoCo step's first fallback; and
it checks the step's end: a channel whose composite voltage there would put energy in takes the
step again on its A part alone, one on its A part alone whose A part ends the step beyond
+-V_max takes it again held at the limit (out of the damping matrix), and a held channel whose A
signal there has its voltage's sign is held at 0 V instead. So ``V a <= 0`` at both ends of
every step. (Checked at the start only, the law chattered at the step's rate: on the default
slew it left the post-slew RMS within 2 % of hub-only while MuJoCo's end-checked step gave 31 %.
Held at 0 V or at the limit from the step's start where the A part alone would do, it removed
almost nothing on the 1 s slew: 0.99 of hub-only against MuJoCo's 0.93.)
In ``prescribed`` mode the hub row is dropped and theta, theta', theta'' come from the profile.

Rotating-frame term, implicit. ``theta'^2 Ms eta`` is stiffness-sized (Kane's 10 m link at
6 rad/s: theta'^2 = 36 against omega_1^2 = 14), so it must not be fed forward explicitly onto the
undamped exact step: extrapolated from the last two steps it made the one-step map grow by up to
4e-3 per step at 80 modes (at its high modes) and the Kane spin-up diverged at t ~ 13 s. Its
value at the step's end, ``s1 Ms eta_{n+1}`` with ``s1 = theta'^2(t_{n+1})``, is instead taken
implicitly in the same first-order hold: ``x+ = y + Gamma_1[:, :m] s1 Ms eta+`` with ``y`` the
step with everything else known, solved for eta+ (``(I - s1 Gamma_1[:m, :m] Ms) eta+ = y[:m]``,
an m x m system; a Neumann series to round-off while ``s1 |Gamma_1 Ms|`` is small, as it is since
Gamma_1 is O(h^2) on resolved modes and O(1/omega^2) on the rest; a dense solve otherwise). Why
this and not a re-discretisation of ``K - theta'^2 Ms`` as theta' changes: it needs no new matrix
exponential (one costs ~0.7 s at 80 modes, and a spin-up would need hundreds of them), it is exact
in theta'(t) (nothing quantised), and the step stays symmetric (trapezoidal in the perturbation on
top of an exact step): for constant theta' its eigenvalues lie on the unit circle to round-off
(|lambda| - 1 < 1e-11 at Ws = 6..12 rad/s, 80 modes), so it neither pumps nor drains energy;
at small theta' (the default slews) it changes the tip trace by < 1e-9 of its peak. In ``pd``
mode theta'_{n+1} is not known at the step's start: s1 uses the rate extrapolated from the last
two steps (a slow parameter, not a stiffness-sized feedback), and the hub row's small quadratic
terms ``-2 theta' eta^T Ms eta' - eta^T Ms eta theta''`` stay extrapolated (second order).

Loop. The steps run in :func:`flexsim.run._kernels.fe_steps` (Numba, the one copy; under
``FLEXSIM_JIT=0`` the same function interpreted, for debugging), in chunks of
:data:`CHUNK_STEPS` with the interrupt check and progress between; it returns when a state meets
a saturation pattern not seen yet, whose matrices are computed here once (:class:`_Patterns`)
and stacked for it. A hook (a Python callable) runs one step per call. Each step is one fused
column sweep of the pattern's matrix over ``[h0, h1, x, theta'^2 eta, held voltages]`` plus the
implicit rotating-frame correction; the loop also forms the Trajectory's per-step series from
the quantities it already has (tip, signals, hub row, energies' parts), so the modal state is
kept at the shape frames only (every step with ``keep_state``) and nothing is rebuilt after it.
The logs are views of one allocation (:func:`_one_buffer`). Outside the loop a run evaluates
the hub profile (on the slew only: after it theta_d is constant; theta_d'' in the prescribed mode
only), draws the shape frames and computes the metrics (the voltage ones in one compiled pass,
:func:`flexsim.run._kernels.voltage_metrics`).

Cost of a step, and what did not pay. At the default 6 modes + 4 residual shapes (m = 10,
nq = 11, nx = 22, p = 3) a step is about 1.4e3 multiply-adds: the pattern's sweep (32 columns x
24 rows with the hub forcing's two), the end-of-step rotating-frame sweep (10 x 24), the Neumann
terms (10 x 12 each: none, one or two at the default slew's rates), Ms eta (10 x 12) and the
signals (10 x 8); ``scripts/bench.py`` puts about four fifths of the run in the loop. Phi in
a block-diagonal (real modal) basis would not save work (counted, not built): the
rotating-frame term ``theta'^2 Ms eta`` and the logged series (tip, signals, the hub row, the
energies) need ``eta`` and ``eta'`` at every step, so the state would be transformed back every
step (nx^2 multiply-adds, what Phi costs), and the step matrix ``Phi + s0 Gamma_a Ms`` is dense
in any basis. Timed against this loop on the default slew and found no faster (so not kept):
precomputed powers ``GE1 N^k`` in one sweep instead of the Neumann terms (more multiply-adds),
8-column passes, rows held in registers, split partial sums, row-major dot products (with or
without reassociation), FMA contraction. The dimensions as
compile-time constants were faster, but each model size would then need its own compilation of
the whole loop (seconds each), where one compilation now serves every size.

:func:`run` returns the :class:`flexsim.run.Trajectory` that :func:`flexsim.run.simulate` turns
into a Result.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import replace

import numpy as np

from .. import fe
from ..fe.modal import Modal, discretise
from ..fe.slewing import damping_matrix, system_matrices
from . import _kernels as _jit
from . import interrupt
from .maneuver import Profile
from .result import Trajectory

FRAME_RATE_HZ = 50.0  # shape frames for drawing (Rerun, plots)
CHUNK_STEPS = 10000   # steps per call of the compiled loop (interrupt checks and progress between)












def run(cfg, law, profile: Profile, *, duration_s: float | None = None,
        timestep_s: float | None = None, progress=None, hook=None,
        keep_state: bool = False) -> Trajectory:
    """Simulate ``cfg``'s link on the FE model under the PZT ``law`` and the hub ``profile``.

    ``law``: a :class:`controllers.PztFeedback` (its gains enter the exact update; its
    ``v_max`` the saturation). ``progress``: a callable ``progress(n_steps_done)`` or None.
    ``hook``: None, or ``hook(t, x) -> (p,)`` voltages (:mod:`flexsim.run.hooks`), saturated and
    held over each step, for a law with no damping-matrix form (``law`` must then have zero
    gains). ``keep_state``: add the modal state ``x = [eta, (theta,) eta', (theta')]`` at every
    step (``info["modal_state"]``, (T, 2 nq)) and the :class:`Modal` (``info["modal"]``), for
    checks on the state itself (tests). Returns the run's :class:`flexsim.run.Trajectory`.
    """
    h = cfg.sim.timestep_s if timestep_s is None else timestep_s
    T = cfg.sim.duration_s if duration_s is None else duration_s
    n_steps = int(round(T / h))
    key, model, md = _reduced_model(cfg)
    m, p = md.omega.size, md.b.shape[0]
    kp, kv = cfg.hub.kp_nm_per_rad, cfg.hub.kv_nms_per_rad
    prescribed = cfg.maneuver.mode == "prescribed"
    k_L, k_A, vmax = np.asarray(law.k_L, float), np.asarray(law.k_A, float), law.v_max
    clip_mode = _jit.clip_mode(law)
    if hook is not None and (np.any(k_L) or np.any(k_A)):
        raise ValueError("fe_run.run: a hook needs a law with zero gains")

    nq = m if prescribed else m + 1
    Mq, Kq = system_matrices(md, cfg, prescribed)
    # the hub row: theta'' = Mq^-1[m] . rhs ("pd"), or the drive torque a . rhs (prescribed)
    rrow = md.a.copy() if prescribed else np.linalg.inv(Mq)[m]
    pats = _Patterns(md, cfg, law, prescribed, Mq, Kq, h, rrow, key)

    t_all = np.arange(n_steps + 1) * h
    th_d, th_d1 = profile.angle(t_all), profile.rate(t_all)
    # theta_d'' drives the prescribed hub only (the "pd" step never reads it)
    th_d2 = profile.accel(t_all) if prescribed else np.zeros(n_steps + 1)
    frame_every = max(1, int(round(1.0 / (FRAME_RATE_HZ * h))))
    every = 1 if keep_state else frame_every   # the modal state is logged at the frames only
    n_frames, n_nodes = n_steps // frame_every + 1, model.mesh.nodes_m.size
    # the loop writes every logged state's row (the rows past a stop are cut off below)
    X, V, a_log, l_log, S, frames, scratch = _one_buffer(
        (n_steps // every + 1, 2 * nq), (n_steps + 1, p), (n_steps + 1, p), (n_steps + 1, p),
        (_jit.N_SERIES, n_steps + 1), (n_frames, n_nodes, 2), (n_frames, n_nodes - 1))
    x = np.zeros(2 * nq)
    st = np.zeros(4)                  # theta'', theta'_(n-1), hub nl_(n-1), has_previous
    const = (md.b, md.l, _padded(np.vstack([md.b, md.l]).T)[None], k_L, k_A, float(vmax),
             float(md.c), _padded(md.ms.T)[None], md.tip, md.a,
             np.diag(md.k).copy(), float(cfg.beam.length_m), float(md.J), rrow, rrow @ Kq,
             rrow[:m] @ (md.c * md.b.T))
    stable, message, last, interrupted = True, "", n_steps, False
    n, chunk = 0, (1 if hook is not None else CHUNK_STEPS)
    while True:
        n1 = min((n // chunk + 1) * chunk, n_steps + 1)   # chunk ends on multiples of chunk
        if hook is not None:   # zero-gain law: the hook's voltages act as a held force
            V[n] = np.clip(np.asarray(hook(t_all[n], x), float), -vmax, vmax)
        n_at, code, mask = _jit.fe_steps(
            n, n1, n_steps, prescribed, clip_mode, hook is not None, every, x, st, X, V, a_log,
            l_log, S, th_d, th_d1, th_d2, kp, kv, *const, *pats.arrays())
        if progress is not None and n_at > n:
            progress(n_at - n)
        n = n_at
        if code == _jit.FE_NEW_PATTERN:
            pats.add(mask)
            continue
        if code == _jit.FE_DIVERGED:
            # state n is the first bad one: the step from n - 1 diverged; keep what came before
            tip = float(md.tip @ x[:m])
            stable, last = False, max(n - 1, 0)
            message = (f"FE run diverged at t = {t_all[last]:.4g} s: |tip deflection| = "
                       f"{abs(tip):.3g} m exceeds the link length {cfg.beam.length_m:g} m "
                       f"(or is not finite); series kept up to there")
            break
        if code == _jit.FE_DONE:
            break
        if interrupt.requested() is not None:   # a chunk ended
            interrupted, last = True, n - 1
            message = f"interrupted at t = {t_all[last]:.4g} s; series kept up to there"
            break
    cache = pats.slots

    # The series the loop logged.
    sl = slice(0, last + 1)
    t, S = t_all[sl], S[:, sl]
    out = {
        "t_s": t, "hub_ref_rad": th_d[sl], "voltage_v": V[sl], "a_signal_rad_s": a_log[sl],
        "l_signal_m_s": l_log[sl],
        **{name: S[row] for name, row in (
            ("tip_deflection_m", _jit.S_TIP), ("hub_angle_rad", _jit.S_TH),
            ("hub_rate_rad_s", _jit.S_THD), ("hub_torque_nm", _jit.S_TORQUE),
            ("kinetic_j", _jit.S_KINETIC), ("strain_j", _jit.S_STRAIN),
            ("hub_spring_j", _jit.S_HUB_SPRING), ("hub_power_w", _jit.S_HUB_POWER),
            ("pzt_power_w", _jit.S_PZT_POWER), ("hub_spring_rate_w", _jit.S_SPRING_RATE))},
    }
    fi = np.arange(0, last + 1, frame_every)
    out.update(frame_t_s=t[fi], frame_nodes_hub_m=_frames(
                   md, model.mesh.nodes_m, X[fi // every, :m], frames[:fi.size],
                   scratch[:fi.size]), stable=stable,
               message=message, interrupted=interrupted, patch_spans_m=cfg.patch_intervals(),
               info={"fe_modes": md.n_kept, "fe_residual_shapes": md.n_residual,
                     "fe_elements": model.mesh.n_elements,
                     "omega_max_rad_s": float(md.omega[-1]),
                     "saturation_patterns": len(cache)})
    if keep_state:
        out["info"].update(modal_state=X[sl], modal=md)
    return Trajectory(**out)


_CACHE: OrderedDict = OrderedDict()  # the reduced models and step matrices of recent runs
_CACHE_SIZE = 256


_BLAS = None   # threadpoolctl's controller, made on first use


def _cached(key, make):
    """``make()``, kept for the next run with the same ``key`` (least recently used dropped).
    The BLAS thread counts are part of the key: LAPACK's eigen-solutions and exponentials move
    in their last bits with them, and a run must give the same bits as a fresh process at the
    same settings (the sweep's workers, ``tests/cli/test_sweep.py``)."""
    global _BLAS
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    key = (key, tuple(lib.num_threads for lib in _BLAS.lib_controllers))
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    value = _CACHE[key] = make()
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return value


def _reduced_model(cfg):
    """``(key, FEModel, Modal)`` of ``cfg``'s link, built once per link (a gain sweep or a
    repeated run shares it: the eigen-solution and residual shapes are its setup)."""
    beta = fe.structural_damping_beta(cfg)
    key = repr(("modal", cfg.beam, cfg.pzt, [pt.start_m for pt in cfg.patches],
                cfg.hub.inertia_kg_m2, cfg.sim.fe_elements, cfg.sim.fe_modes, beta))

    def make():
        model = fe.assemble(cfg)
        return model, Modal(model, cfg.sim.fe_modes, beta, residual=True)

    return (key, *_cached(key, make))


class _Patterns:
    """The exact step's matrices per saturation pattern, computed when a pattern first occurs
    and stacked for :func:`flexsim.run._kernels.fe_steps` (its docstring names them)."""

    def __init__(self, md, cfg, law, prescribed, Mq, Kq, h, rrow, key):
        self.md, self.cfg, self.law, self.prescribed = md, cfg, law, prescribed
        self.Mq, self.Kq, self.h, self.rrow = Mq, Kq, h, rrow
        self.key = (key, tuple(np.asarray(law.k_L, float)), tuple(np.asarray(law.k_A, float)),
                    cfg.hub.kp_nm_per_rad, cfg.hub.kv_nms_per_rad, h, prescribed)
        p = md.b.shape[0]
        # bits 0..p-1: the channel is in the damping matrix; for the dissipative law and
        # A-priority clipping, bits p..2p-1: on its A part alone (their end-of-step checks,
        # :func:`_kernels.fe_steps`)
        # A-priority also bits 2p..3p-1: its A gain doubled (with bit p + i: _kernels._ap_region)
        # The masks seen are few: they are looked up in a small hash table
        # (_kernels.slot_of), not in one indexed by every mask (2^(3p) entries).
        self.slot = np.full((2, 16), -1, dtype=np.int64)
        self.slots: dict[int, int] = {}
        self._stack: list[tuple] = []
        self._arrays = None
        self.add((1 << p) - 1)   # the unsaturated pattern: the common one, computed up front

    def add(self, mask: int) -> None:
        self._stack.append(_cached(self.key + (mask,), lambda: self._matrices(mask)))
        self.slots[mask] = len(self._stack) - 1
        if 4 * len(self.slots) > self.slot.shape[1]:   # at most a quarter full
            self.slot = np.full((2, 4 * self.slot.shape[1]), -1, dtype=np.int64)
            for key, value in self.slots.items():
                _jit.slot_insert(self.slot, key, value)
        else:
            _jit.slot_insert(self.slot, mask, self.slots[mask])
        self._arrays = None

    def _matrices(self, mask: int) -> tuple:
        md, m = self.md, self.md.omega.size
        p = md.b.shape[0]
        active = np.array([(mask >> i) & 1 == 1 for i in range(p)], bool)
        a_only = np.array([(mask >> (i + p)) & 1 == 1 for i in range(p)], bool)
        doubled = np.array([(mask >> (i + 2 * p)) & 1 == 1 for i in range(p)], bool)
        law = self.law
        if a_only.any():   # those channels' L gains out of the damping matrix
            law = replace(law, k_L=np.where(a_only, 0.0, np.asarray(law.k_L, float)))
        if doubled.any():  # A-priority's third state: the A gain doubled
            law = replace(law, k_A=np.where(doubled, 2.0, 1.0) * np.asarray(law.k_A, float))
        Cq = damping_matrix(md, self.cfg, law, active, self.prescribed)
        phi, ga, g1 = discretise(self.Mq, Cq, self.Kq, self.h)
        ge1 = g1[:, :m] @ md.ms
        if self.prescribed:   # the hub's drive enters as -a theta_d''
            gh0, gh1 = -(ga[:, :m] @ md.a), -(g1[:, :m] @ md.a)
        else:                 # k_p theta_d and the hub row's small terms
            gh0, gh1 = ga[:, m].copy(), g1[:, m].copy()
        gs = (ga + g1)[:, :m] @ (md.c * md.b.T)
        # the step's columns, [h0, h1 | x | theta'^2 eta | held voltages] (_kernels.fe_steps)
        big = np.vstack([gh0, gh1, phi.T, (ga[:, :m] @ md.ms).T, gs.T])
        return (_padded(big), _padded(ge1.T), self.rrow @ Cq, float(np.linalg.norm(ge1[:m], 2)))

    def arrays(self) -> tuple:
        """``(slot, BIG, GE1, RC, NNORM)``, C-contiguous."""
        if self._arrays is None:
            cols = list(zip(*self._stack))
            self._arrays = (self.slot,) + tuple(np.ascontiguousarray(np.stack(c)) for c in cols)
        return self._arrays


def _padded(a: np.ndarray) -> np.ndarray:
    """``a`` (k, n) with its rows padded by zero columns to a multiple of
    :data:`flexsim.run._kernels.ROW_PAD` (the kernel's row sweeps), C-contiguous."""
    n = a.shape[1]
    out = np.zeros((a.shape[0], -(-n // _jit.ROW_PAD) * _jit.ROW_PAD))
    out[:, :n] = a
    return out


def _frames(md: Modal, x_nodes: np.ndarray, eta: np.ndarray, out: np.ndarray,
            scratch: np.ndarray) -> np.ndarray:
    """``out`` (F, n_nodes, 2) filled with every mesh node's (x, transverse deflection) (root
    included, m, hub frame) at the modal coordinates ``eta`` (F, m); ``scratch`` (F,
    n_nodes - 1) C-contiguous, overwritten."""
    out[:, :, 0] = x_nodes
    out[:, 0, 1] = 0.0
    np.matmul(eta, np.ascontiguousarray(md.phi[0::2].T), out=scratch)
    out[:, 1:, 1] = scratch
    return out


def _one_buffer(*shapes) -> list[np.ndarray]:
    """Uninitialised arrays of these shapes, C-contiguous views of one allocation (the caller
    writes every element it keeps). Why one: the dozen separate arrays a run used to allocate
    were mapped afresh by every run, a page fault each 4 kB (about 3000 per default run,
    measured with getrusage: some 8 ms of its then 26 ms of CPU time on the 2-core machine);
    one allocation of this size is reused from run to run (or mapped in large pages, which
    NumPy asks for from 4 MB), and the faults are gone."""
    sizes = [int(np.prod(shape)) for shape in shapes]
    buf = np.empty(sum(sizes))
    out, start = [], 0
    for shape, size in zip(shapes, sizes):
        out.append(buf[start:start + size].reshape(shape))
        start += size
    return out


__all__ = ["run", "FRAME_RATE_HZ"]
