"""Model-based PZT laws (issue 14): state feedback ``V = sat(-K (x - x_ref))`` on the reduced FE
modal state (LQR), and the same gain on a Kalman estimate of that state (LQG). NumPy only: the
gains and the estimator's matrices are designed in :mod:`flexsim.linear.design` and handed in.

The design state is ``x = [eta_1..eta_n, theta, eta_1'..eta_n', theta']`` (the first n clamped
modes of the FE model and the hub angle); the gain is zero on the hub's states (it was
designed with the hub prescribed), so the law regulates the vibration, never the slew.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OPTIMAL = ("lqr", "lqr_vmax", "lqg")


@dataclass(frozen=True)
class StateFeedback:
    """``K`` (p, n) in V per state unit (zero on the hub's states); ``v_max`` the saturation
    (V); ``rho`` the design's voltage weight (for the record)."""

    name: str
    K: np.ndarray
    v_max: float
    rho: float

    @property
    def n_patches(self) -> int:
        return self.K.shape[0]

    def output(self, x: np.ndarray) -> np.ndarray:
        """Applied voltages (p,), V: ``-K x`` clipped to +-v_max."""
        return np.clip(-self.K @ np.asarray(x, float), -self.v_max, self.v_max)


@dataclass(frozen=True)
class Lqg(StateFeedback):
    """:class:`StateFeedback` on the estimate of a discrete Kalman predictor, stepped at the
    run's step: ``x_hat+ = Ad x_hat + Bu [theta_d, V] + By y`` with ``y`` the measured signals
    (the patch A and L signals and the hub encoder, in that order)."""

    Ad: np.ndarray = None
    Bu: np.ndarray = None
    By: np.ndarray = None

    def update(self, x_hat: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The next estimate from this step's input ``u`` ([hub input, V...]) and output ``y``."""
        return self.Ad @ x_hat + self.Bu @ u + self.By @ y
