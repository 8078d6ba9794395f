"""Cross-checks of the MuJoCo chain against the FE model (frequency and time domain).

- :func:`mass_matrix_frequencies`: natural frequencies at rest, hub locked, from MuJoCo's mass
  matrix (``mj_fullM``) and the joint stiffnesses (``jnt_stiffness``).
- :func:`fd_frequencies`: the same, independently, from the finite-difference linearisation of
  one step (``mjd_transitionFD``): the discrete-time eigenvalues ``mu`` give
  ``omega = |log mu| / h``.
- :func:`release_test`: release from the FE static shape under a tip load and compare the FE and
  MuJoCo tip traces.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import scipy.linalg

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from .chain_tuning import chain_modes  # noqa: E402


def _beam_dofs(model) -> np.ndarray:
    """DOF indices of the hinges ``hinge1..hingeN`` (the hub DOF, if any, is excluded)."""
    out = []
    for j in range(model.njnt):
        if model.joint(j).name.startswith("hinge"):
            out.append(model.jnt_dofadr[j])
    return np.array(out, int)


def mass_matrix_frequencies(model, n_modes: int) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) at ``qpos = 0``, hub locked (hub row and
    column dropped), from ``mj_fullM`` and ``jnt_stiffness``."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dofs = _beam_dofs(model)
    M = full[np.ix_(dofs, dofs)]
    jnt = [model.dof_jntid[d] for d in dofs]
    return chain_modes(M, model.jnt_stiffness[jnt], n_modes)[0]


def fd_frequencies(model, n_modes: int, eps: float = 1e-6) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) from the finite-difference linearisation of
    one step at rest (``mjd_transitionFD``, centred), independently of :func:`mass_matrix_frequencies`.

    ``model`` must have the hub locked (``build_model(..., locked_hub=True)``) and nothing
    velocity-dependent, so that one step of ``implicitfast``/``Euler`` is the symplectic Euler
    map of ``M q'' + K q = 0``, whose eigenvalues ``mu = exp(+-i theta)`` satisfy
    ``cos theta = 1 - h^2 omega^2 / 2``: ``omega = (2/h) sin(theta/2)`` inverts it exactly.
    """
    if model.opt.integrator not in (mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                                    mujoco.mjtIntegrator.mjINT_EULER):
        raise ValueError("fd_frequencies inverts the semi-implicit Euler step: use implicitfast "
                         "or Euler")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(model, data, eps, True, A, None, None, None)
    mu = np.linalg.eigvals(A)
    theta = np.sort(np.abs(np.angle(mu[mu.imag > 0])))
    return (2.0 / model.opt.timestep) * np.sin(theta[:n_modes] / 2.0)


@dataclass(frozen=True)
class ReleaseResult:
    """Tip traces after release from the FE static shape under a tip load (hub locked).

    ``t_s`` (n,), ``fe_tip_m`` and ``chain_tip_m`` (n,): hub-frame tip deflection of the FE model
    (exact modal solution of ``M d'' + K d = 0``, all modes) and of the MuJoCo chain;
    ``rms_diff_m``: RMS of their difference; ``rms_fe_m``: RMS of the FE trace;
    ``period_fe_s``, ``period_chain_s``: first-mode period (:func:`first_mode_period`).
    """

    t_s: np.ndarray
    fe_tip_m: np.ndarray
    chain_tip_m: np.ndarray
    rms_diff_m: float
    rms_fe_m: float
    period_fe_s: float
    period_chain_s: float

    @property
    def rms_rel(self) -> float:
        return self.rms_diff_m / self.rms_fe_m

    @property
    def period_rel(self) -> float:
        return self.period_chain_s / self.period_fe_s - 1.0


def fe_shape_to_hinges(fe_model, d: np.ndarray, nodes_m: np.ndarray) -> np.ndarray:
    """Hinge angles (N,) rad whose chain passes through the FE deflection ``d`` at the chain's
    nodes: each segment takes the chord between its end nodes; hinge j is the change of chord
    angle across node j (the root hinge: the first chord's angle)."""
    w, _, _ = fe_model.deflection(d, nodes_m)
    chord = np.arctan2(np.diff(w), np.diff(nodes_m))
    return np.diff(np.concatenate([[0.0], chord]))


def first_mode_period(t: np.ndarray, y: np.ndarray, omega_cut: float) -> float:
    """First-mode period (s) of the trace ``y(t)``: zero-phase low-pass (4th-order Butterworth,
    ``filtfilt``, cut-off ``omega_cut`` rad/s, set between modes 1 and 2) removes the higher
    modes, which would otherwise shift the zero crossings; the crossings (up and down) outside
    the first and last 10% of the record (filter edge effects) are fitted by a straight line
    ``t_n = t_0 + n T / 2``."""
    from scipy.signal import butter, filtfilt

    h = t[1] - t[0]
    b, a = butter(4, omega_cut / (np.pi / h))
    z = filtfilt(b, a, y)
    i = np.nonzero(np.signbit(z[:-1]) != np.signbit(z[1:]))[0]
    tc = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    span = t[-1] - t[0]
    tc = tc[(tc > t[0] + 0.1 * span) & (tc < t[-1] - 0.1 * span)]
    if len(tc) < 2:
        raise ValueError("fewer than two zero crossings of the first mode: record too short")
    slope = np.polyfit(np.arange(len(tc)), tc, 1)[0]
    return float(2.0 * slope)


def release_test(cfg, tip_deflection_m: float = 0.005, duration_s: float = 10.0,
                 tuned: bool | None = None, progress: bool = False) -> ReleaseResult:
    """Release the clamped link (hub locked) from the FE static shape under a tip load that
    deflects the tip by ``tip_deflection_m``, and compare FE and MuJoCo tip traces."""
    from . import fe
    from .chain import ChainSignals, build_model

    fe_model = fe.assemble(cfg)
    f = np.zeros(fe_model.n_dof)
    f[fe_model.tip_w] = 1.0
    d0 = fe_model.static(f)
    d0 *= tip_deflection_m / d0[fe_model.tip_w]
    w2, phi = scipy.linalg.eigh(fe_model.K, fe_model.M)
    amp = phi[fe_model.tip_w] * (phi.T @ fe_model.M @ d0)   # tip amplitude of each mode

    model, info = build_model(cfg, tuned, locked_hub=True)
    sig = ChainSignals(model)
    data = mujoco.MjData(model)
    data.qpos[:] = fe_shape_to_hinges(fe_model, d0, info.params.nodes_m)
    h = model.opt.timestep
    n = int(round(duration_s / h))
    t = np.arange(n + 1) * h
    chain_tip = np.empty(n + 1)
    steps = range(n + 1)
    if progress:
        from tqdm import tqdm

        steps = tqdm(steps, desc="release test", unit="step", mininterval=0.5)
    for k in steps:
        mujoco.mj_forward(model, data)
        chain_tip[k] = sig.tip_deflection(data)
        mujoco.mj_step(model, data)
    fe_tip = np.cos(np.outer(t, np.sqrt(np.clip(w2, 0, None)))) @ amp
    diff = chain_tip - fe_tip
    omega = np.sqrt(np.clip(w2[:2], 0, None))
    cut = np.sqrt(omega[0] * omega[1])  # geometric mean of modes 1 and 2
    return ReleaseResult(t, fe_tip, chain_tip, float(np.sqrt(np.mean(diff**2))),
                         float(np.sqrt(np.mean(fe_tip**2))), first_mode_period(t, fe_tip, cut),
                         first_mode_period(t, chain_tip, cut))


def damped_eigenvalues(model, n_modes: int, eps: float = 1e-6) -> np.ndarray:
    """First ``n_modes`` oscillatory eigenvalues ``a + i b`` (1/s) of the model at rest, from the
    one-step map of ``mjd_transitionFD``: ``lambda = log(mu) / h`` (ordered by frequency b).
    Includes whatever velocity terms the model has (joint damping, actuator bias velocity)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(model, data, eps, True, A, None, None, None)
    lam = np.log(np.linalg.eigvals(A).astype(complex)) / model.opt.timestep
    lam = lam[lam.imag > 0]
    return lam[np.argsort(lam.imag)][:n_modes]


def chain_feedback_rates(cfg, n_modes: int = 3, params=None) -> np.ndarray:
    """Decay rates (1/s) of the chain's modes 1..n under the configuration's composite gains,
    hub locked, linear: MuJoCo's mass matrix and joint stiffness with
    ``C = c W^T (K_L L + K_A W)`` (W: tendon weights, L: :func:`flexsim.chain.l_lever_arms`)."""
    from . import eigen
    from .chain import build_model, l_lever_arms

    model, info = build_model(cfg, None, locked_hub=True, params=params)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    k_l = np.array([p.k_L for p in cfg.patches])
    k_a = np.array([p.k_A for p in cfg.patches])
    W = info.params.patch_weights
    Lm = l_lever_arms(cfg, info.params.nodes_m)
    C = info.moment_constant_nm_per_v * W.T @ (k_l[:, None] * Lm + k_a[:, None] * W)
    return eigen.damped_modes(M, C, np.diag(model.jnt_stiffness), n_modes).a


def chain_a_type_rates(cfg, n_modes: int = 3, params=None) -> np.ndarray:
    """Decay rates (1/s) of the chain's modes 1..n under the configuration's k_A (k_L ignored),
    hub locked, through MuJoCo's actuator path: ``biasprm[2] = -k_A / c`` and the FD
    linearisation of one step (:func:`damped_eigenvalues`)."""
    from .chain import ChainSignals, build_model

    model, info = build_model(cfg, None, locked_hub=True, params=params)
    ids = ChainSignals(model).pzt_actuator_ids
    k_a = np.array([p.k_A for p in cfg.patches])
    model.actuator_biasprm[ids, 2] = -k_a / info.moment_constant_nm_per_v
    return damped_eigenvalues(model, n_modes).real


def fe_feedback_rates(cfg, n_modes: int = 3, fe_modes: int | None = None,
                      a_type_only: bool = False) -> np.ndarray:
    """Decay rates (1/s) of the FE model's modes 1..n under the configuration's gains (k_L set
    to 0 with ``a_type_only``), (2.49)-(2.51) on all DOFs, or projected on the first
    ``fe_modes`` clamped modes (the basis of a modal time-domain model)."""
    from . import eigen, fe

    k_l = np.array([0.0 if a_type_only else p.k_L for p in cfg.patches])
    k_a = np.array([p.k_A for p in cfg.patches])
    m = fe.assemble(cfg)
    Mf, Cf, Kf = m.M, m.feedback_damping(k_l, k_a), m.K
    if fe_modes is not None:
        _, phi = eigen.natural_frequencies(Mf, Kf, fe_modes)
        Mf, Cf, Kf = phi.T @ Mf @ phi, phi.T @ Cf @ phi, phi.T @ Kf @ phi
    return eigen.damped_modes(Mf, Cf, Kf, n_modes).a


def a_type_comparison(cfg, n_modes: int = 3, params=None):
    """``(chain, fe)`` decay rates of modes 1..n under the configuration's k_A alone
    (:func:`chain_a_type_rates`, :func:`fe_feedback_rates`)."""
    return (chain_a_type_rates(cfg, n_modes, params),
            fe_feedback_rates(cfg, n_modes, a_type_only=True))


def free_hub_frequencies(cfg, n_modes: int = 4, tuned: bool | None = None):
    """Flexible-mode frequencies (rad/s) with the hub FREE (no PD, no rotation rate): the chain's
    from ``mj_fullM`` over all DOFs, the FE model's from ``[[J_h + D, A^T], [A, M]]`` and
    ``diag(0, K)`` (2.32 linearised at rest). The rigid rotation (omega = 0) is dropped.
    Returns ``(chain, fe)``, each (n_modes,)."""
    from . import fe
    from .chain import build_model

    model, _ = build_model(cfg, tuned)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    stiff = np.zeros(model.nv)
    stiff[model.jnt_dofadr] = model.jnt_stiffness
    m = fe.assemble(cfg)
    n = m.n_dof
    M = np.zeros((n + 1, n + 1))
    M[0, 0] = m.hub_inertia_kg_m2 + m.D
    M[0, 1:] = M[1:, 0] = m.A
    M[1:, 1:] = m.M
    K = np.zeros((n + 1, n + 1))
    K[1:, 1:] = m.K
    out = []
    for mass, k in ((full, np.diag(stiff)), (M, K)):
        w2 = scipy.linalg.eigh(k, mass, eigvals_only=True, subset_by_index=[1, n_modes])
        out.append(np.sqrt(w2))
    return out[0], out[1]
