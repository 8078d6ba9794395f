"""Least-squares FIR differentiator (section 5.2: "a least squares FIR differentiator").

Causal: at sample k it fits a polynomial of degree ``order`` to the newest ``n_taps`` samples
``x_k, x_{k-1}, ..., x_{k-n_taps+1}`` (times ``0, -T, ..., -(n_taps-1) T``) by least squares and
returns the fitted polynomial's slope at the newest sample,

    xdot_k = sum_j h_j x_{k-j},   h = (row 1 of pinv(V)),   V_jm = (-j T)^m,  m = 0..order,

so it is exact on every polynomial of degree <= ``order``. More taps average out noise (the white
noise gain is ``||h||``); a higher order removes the lag of a low order fit on curved signals but
amplifies noise.
"""

from __future__ import annotations

import math

import numpy as np

from .history import History


def ls_coefficients(n_taps: int, order: int, sample_period_s: float) -> np.ndarray:
    """Taps ``h`` (n_taps,), ``h[j]`` weighting ``x_{k-j}``; units 1/s."""
    if order < 1:
        raise ValueError(f"order = {order!r}: must be an integer >= 1")
    if n_taps < order + 1:
        raise ValueError(f"n_taps = {n_taps!r}: must be >= order + 1 = {order + 1}")
    if not (math.isfinite(sample_period_s) and sample_period_s > 0):
        raise ValueError(f"sample_period_s = {sample_period_s!r}: must be > 0")
    tau = -np.arange(n_taps, dtype=float)  # in units of T, for conditioning
    vander = tau[:, None] ** np.arange(order + 1)[None, :]
    return np.linalg.pinv(vander)[1] / sample_period_s


class FIRDifferentiator:
    """Sample-by-sample differentiator of ``n_channels`` signals.

    Before ``n_taps`` samples have arrived the missing history is taken equal to the first sample,
    so a constant signal reads zero rate from the start.
    """

    def __init__(self, n_taps: int, order: int, sample_period_s: float, n_channels: int = 1):
        self.h = ls_coefficients(n_taps, order, sample_period_s)
        self._history = History(n_taps, n_channels)

    def step(self, x) -> np.ndarray:
        """Push sample ``x`` (n_channels,); return the rate estimate (n_channels,), units/s."""
        return self.h @ self._history.push(x)
