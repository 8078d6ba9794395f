"""Closed-form answers for the uniform clamped-free Euler-Bernoulli beam (test oracles)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def clamped_free_beta_l(n_modes: int) -> np.ndarray:
    """Roots beta_n L of ``1 + cos(bL) cosh(bL) = 0`` (1.875104, 4.694091, 7.854757, ...).

    Solved in the scaled form ``cos(x) + 1/cosh(x) = 0``; root n lies in ((n - 1) pi, n pi), near (n - 1/2) pi."""
    f = lambda x: math.cos(x) + 1.0 / math.cosh(x)  # noqa: E731
    return np.array([brentq(f, (n - 1) * math.pi, n * math.pi, xtol=1e-15, rtol=1e-15)
                     for n in range(1, n_modes + 1)])


def clamped_free_omega(ei_nm2: float, rho_a_kg_m: float, length_m: float, n_modes: int) -> np.ndarray:
    """Natural frequencies (rad/s) ``(beta_n L)^2 sqrt(EI / (rhoA L^4))``."""
    return clamped_free_beta_l(n_modes) ** 2 * math.sqrt(ei_nm2 / (rho_a_kg_m * length_m**4))


def tip_load_deflection(p_n: float, ei_nm2: float, length_m: float) -> float:
    """Static tip deflection under a tip load: P L^3 / (3 EI)."""
    return p_n * length_m**3 / (3.0 * ei_nm2)
