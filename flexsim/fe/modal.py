"""The FE model projected on its clamped modes, and the exact discretisation of a linear
second-order system over one step (first-order hold). NumPy/SciPy only.

``d = Phi eta`` with the first ``n_modes`` mass-normalised modes of the link clamped at a locked
hub (patches included), so ``M -> I``, ``K -> diag(omega^2)``; the hub coupling, the PZT
selectors and the geometric stiffness are projected with them (:class:`Modal`, the one modal
projection of the slewing model).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .eigen import natural_frequencies
from .model import FEModel, feedback_damping


class Modal:
    """The FE model projected on its first ``n_modes`` clamped modes (all arrays modal);
    ``beta``: structural damping ``C = beta K`` (:func:`flexsim.fe.model.structural_damping_beta`),
    modal ``beta Omega^2``."""

    def __init__(self, model: FEModel, n_modes: int, beta: float = 0.0):
        n_modes = min(n_modes, model.n_dof)
        omega, phi = natural_frequencies(model.M, model.K, n_modes)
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
        self.structural = beta * self.k

    def damping(self, k_L, k_A, active) -> np.ndarray:
        """Modal feedback damping of the unsaturated channels ``active`` (bool (p,))."""
        kl = np.where(active, k_L, 0.0)
        ka = np.where(active, k_A, 0.0)
        return feedback_damping(self.c, self.b, self.l, kl, ka)


def discretise(Mq, Cq, Kq, h):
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
