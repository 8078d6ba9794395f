"""FE time-domain model of the slewing link: modal truncation and an exponential integrator.

NumPy/SciPy only. The equations are those of :mod:`flexsim.fe` (Eq. (2.32) plus the geometric
stiffness), with ``Ms = M - K_sigma``, hub inertia ``J = J_h + D``:

    M d'' + A theta'' + [K - theta'^2 Ms] d = c b^T V
    A^T d'' + (J + d^T Ms d) theta'' + 2 theta' d^T Ms d' = u

Modal truncation. ``d = Phi eta`` with the first ``sim.fe_modes`` mass-normalised modes of the
link clamped at a locked hub (patches included), so ``M -> I``, ``K -> diag(omega^2)``. Why: the
ideal L-type law is non-collocated, and on the full 80-element model it destabilises modes far
above 10^4 rad/s that the mesh does not converge (they move with the mesh) and no sensor or
amplifier could follow; the thesis analyses the first 10 modes (Chapter 3). docs/simulation.md
shows the truncation's convergence in ``fe_modes``.

Integrator. The stiff part is linear: bending stiffness, hub PD (2.39) and the unsaturated PZT
feedback ``V = -k_L l^T d' - k_A b^T d'`` (a damping matrix, :meth:`FEModel.feedback_damping`).
With ``q = [eta, theta]`` and ``x = [q, q']`` it is ``x' = F x + E f(t)``; each step uses the exact
discretisation ``x+ = Phi x + Gamma_a f_n + Gamma_1 f_{n+1}`` for ``f`` linear over the step
(first-order hold), from one matrix exponential, so the feedback is integrated exactly however
stiff (no explicit-update chatter). ``f`` holds the reference ``k_p theta_d`` (exact at both
ends), the saturated channels' voltage (held at +-V_max over the step: a saturated channel leaves
the damping matrix; one exponential per saturation pattern, cached) and the small nonlinear terms
``theta'^2 Ms d``, ``-2 theta' d^T Ms d' - d^T Ms d theta''`` (extrapolated linearly from the last
two steps: second order). In ``prescribed`` mode the hub row is dropped and theta, theta',
theta'' come from the profile.

:func:`run` returns the raw series that :func:`flexsim.simulate.simulate` turns into a Result.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from . import eigen, fe
from .maneuver import Profile

FRAME_RATE_HZ = 50.0  # shape frames for drawing (Rerun, plots)


class Modal:
    """The FE model projected on its first ``n_modes`` clamped modes (all arrays modal)."""

    def __init__(self, model: fe.FEModel, n_modes: int):
        n_modes = min(n_modes, model.n_dof)
        omega, phi = eigen.natural_frequencies(model.M, model.K, n_modes)
        self.model = model
        self.phi = phi                                   # (n_dof, m)
        self.omega = omega                               # (m,) rad/s
        self.k = np.diag(omega**2)
        self.ms = np.eye(n_modes) - phi.T @ model.K_sigma @ phi
        self.a = phi.T @ model.A                         # (m,)
        self.b = model.b @ phi                           # (p, m) A-signal rows
        self.l = model.l @ phi                           # (p, m) L-signal rows
        self.tip = phi[model.tip_w]                      # (m,)
        self.c = model.c_nm_per_v
        self.J = model.hub_inertia_kg_m2 + model.D

    def damping(self, k_L, k_A, active) -> np.ndarray:
        """Modal feedback damping of the unsaturated channels ``active`` (bool (p,))."""
        kl = np.where(active, k_L, 0.0)
        ka = np.where(active, k_A, 0.0)
        return self.c * self.b.T @ (kl[:, None] * self.l + ka[:, None] * self.b)


def _discretise(Mq, Cq, Kq, h):
    """``(Phi, Gamma_a, Gamma_1)`` of ``Mq q'' + Cq q' + Kq q = f`` for f linear over a step h."""
    n = Mq.shape[0]
    minv = np.linalg.inv(Mq)
    F = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ Kq, -minv @ Cq]])
    E = np.vstack([np.zeros((n, n)), minv])
    Z = np.zeros((4 * n, 4 * n))
    Z[: 2 * n, : 2 * n] = F * h
    Z[: 2 * n, 2 * n: 3 * n] = E * h
    Z[2 * n: 3 * n, 3 * n:] = np.eye(n)
    X = scipy.linalg.expm(Z)
    phi, g0, g1 = X[: 2 * n, : 2 * n], X[: 2 * n, 2 * n: 3 * n], X[: 2 * n, 3 * n:]
    return phi, g0 - g1, g1


def run(cfg, law, profile: Profile, *, duration_s: float | None = None,
        timestep_s: float | None = None, progress=None) -> dict:
    """Simulate ``cfg``'s link on the FE model under the PZT ``law`` and the hub ``profile``.

    ``law``: a :class:`controllers.PztFeedback` (its gains enter the exact update; its
    ``v_max`` the saturation). ``progress``: a callable ``progress(n_steps_done)`` or None.
    Returns a dict of series (see :mod:`flexsim.simulate`), plus ``stable`` and ``message``.
    """
    h = cfg.sim.timestep_s if timestep_s is None else timestep_s
    T = cfg.sim.duration_s if duration_s is None else duration_s
    n_steps = int(round(T / h))
    model = fe.assemble(cfg)
    md = Modal(model, cfg.sim.fe_modes)
    m, p = md.omega.size, md.b.shape[0]
    kp, kv = cfg.hub.kp_nm_per_rad, cfg.hub.kv_nms_per_rad
    prescribed = cfg.maneuver.mode == "prescribed"
    k_L, k_A, vmax = np.asarray(law.k_L, float), np.asarray(law.k_A, float), law.v_max

    nq = m if prescribed else m + 1
    if prescribed:
        Mq, Kq = np.eye(m), md.k
    else:
        Mq = np.block([[np.eye(m), md.a[:, None]], [md.a[None, :], np.array([[md.J]])]])
        Kq = np.zeros((nq, nq))
        Kq[:m, :m] = md.k
        Kq[m, m] = kp
    cache: dict[bytes, tuple] = {}

    def step_matrices(active):
        key = active.tobytes()
        if key not in cache:
            Cq = np.zeros((nq, nq))
            Cq[:m, :m] = md.damping(k_L, k_A, active)
            if not prescribed:
                Cq[m, m] = kv
            cache[key] = _discretise(Mq, Cq, Kq, h) + (Cq,)
        return cache[key]

    t_all = np.arange(n_steps + 1) * h
    th_d, th_d1, th_d2 = profile.angle(t_all), profile.rate(t_all), profile.accel(t_all)

    def known(n):
        """Reference forcing at step n (exact in time)."""
        f = np.zeros(nq)
        if prescribed:
            f[:m] = -md.a * th_d2[n]
        else:
            f[m] = kp * th_d[n]
        return f

    frame_every = max(1, int(round(1.0 / (FRAME_RATE_HZ * h))))
    out = {k: np.zeros(n_steps + 1) for k in (
        "t_s", "hub_angle_rad", "hub_rate_rad_s", "hub_ref_rad", "hub_torque_nm",
        "tip_deflection_m", "kinetic_j", "strain_j", "hub_spring_j", "hub_power_w",
        "pzt_power_w", "hub_spring_rate_w")}
    for k in ("voltage_v", "a_signal_rad_s", "l_signal_m_s"):
        out[k] = np.zeros((n_steps + 1, p))
    frames_t, frames_eta = [], []

    x = np.zeros(2 * nq)
    theta_dd = 0.0
    n_prev = None
    stable, message, last = True, "", n_steps
    for n in range(n_steps + 1):
        q, qd = x[:nq], x[nq:]
        eta, etad = q[:m], qd[:m]
        if prescribed:
            th, thd, thdd = th_d[n], th_d1[n], th_d2[n]
        else:
            th, thd = q[m], qd[m]
        a_sig, l_sig = md.b @ etad, md.l @ etad
        demand = -k_L * l_sig - k_A * a_sig
        volt = np.clip(demand, -vmax, vmax)
        active = np.abs(demand) <= vmax
        phi, ga, g1, Cq = step_matrices(active)
        ms_eta = md.ms @ eta
        quad = eta @ ms_eta
        # Nonlinear and saturated-channel forcing at this step.
        nl = np.zeros(nq)
        nl[:m] = thd**2 * ms_eta
        sat = np.zeros(nq)
        sat[:m] = md.c * md.b.T @ np.where(active, 0.0, volt)
        if not prescribed:
            nl[m] = -2.0 * thd * (etad @ ms_eta) - quad * theta_dd
        # Accelerations (for the hub torque in prescribed mode and theta'' in the hub row).
        rhs = known(n) + nl + sat - Kq @ q - Cq @ qd
        if prescribed:
            etadd = rhs
            torque = md.a @ etadd + (md.J + quad) * thdd + 2.0 * thd * (etad @ ms_eta)
        else:
            qdd = np.linalg.solve(Mq, rhs)
            theta_dd = qdd[m]
            torque = kp * (th_d[n] - th) - kv * thd
        # Record.
        out["t_s"][n] = t_all[n]
        out["hub_angle_rad"][n] = th
        out["hub_rate_rad_s"][n] = thd
        out["hub_ref_rad"][n] = th_d[n]
        out["hub_torque_nm"][n] = torque
        out["tip_deflection_m"][n] = md.tip @ eta
        out["voltage_v"][n] = volt
        out["a_signal_rad_s"][n] = a_sig
        out["l_signal_m_s"][n] = l_sig
        out["kinetic_j"][n] = 0.5 * (etad @ etad + 2.0 * thd * (md.a @ etad) + thd**2 * (md.J + quad))
        out["strain_j"][n] = 0.5 * eta @ (md.k @ eta)
        dth = th - th_d[n]
        out["hub_spring_j"][n] = 0.5 * kp * dth**2
        out["hub_power_w"][n] = thd * torque
        out["pzt_power_w"][n] = md.c * volt @ a_sig
        out["hub_spring_rate_w"][n] = kp * dth * (thd - th_d1[n])
        if n % frame_every == 0:
            frames_t.append(t_all[n])
            frames_eta.append(eta.copy())
        if not (np.all(np.isfinite(x)) and abs(out["tip_deflection_m"][n]) <= cfg.beam.length_m):
            stable, last = False, n
            message = (f"FE run diverged at t = {t_all[n]:.4g} s: |tip deflection| = "
                       f"{abs(out['tip_deflection_m'][n]):.3g} m exceeds the link length "
                       f"{cfg.beam.length_m:g} m (or is not finite); series kept up to there")
            break
        if n == n_steps:
            break
        # Exact step with first-order hold on the forcing.
        nl_next = nl if n_prev is None else 2.0 * nl - n_prev
        f0 = known(n) + nl + sat
        f1 = known(n + 1) + nl_next + sat
        n_prev = nl
        x = phi @ x + ga @ f0 + g1 @ f1
        if progress is not None and n % 1000 == 999:
            progress(1000)

    out = {k: v[: last + 1] for k, v in out.items()}
    w_nodes = _node_deflections(md, np.array(frames_eta).reshape(-1, m))
    x_nodes = model.mesh.nodes_m
    xy = np.stack([np.broadcast_to(x_nodes, w_nodes.shape), w_nodes], axis=-1)
    out.update(frame_t_s=np.array(frames_t), frame_nodes_hub_m=xy, stable=stable,
               message=message, patch_spans_m=cfg.patch_intervals(),
               info={"fe_modes": m, "fe_elements": model.mesh.n_elements,
                     "omega_max_rad_s": float(md.omega[-1]),
                     "saturation_patterns": len(cache)})
    return out


def _node_deflections(md: Modal, eta: np.ndarray) -> np.ndarray:
    """(F, n_nodes) transverse deflection of every mesh node (root included), m, hub frame."""
    w = eta @ md.phi[0::2].T
    return np.concatenate([np.zeros((w.shape[0], 1)), w], axis=1)


__all__ = ["run", "Modal", "FRAME_RATE_HZ"]
