"""Butterworth low-pass with state, applied sample by sample (section 5.2: 30 Hz cut-off).

Digital design by the bilinear transform with the cut-off pre-warped (``scipy.signal.butter`` with
``fs``), so the gain at ``cutoff_hz`` is exactly ``1/sqrt(2)`` (-3 dB) at the sample rate used.
Realised as second-order sections in transposed direct form II, one state pair per section and
channel. The state starts at the steady state of the first sample, so a constant input passes
unchanged from the first sample on.
"""

from __future__ import annotations

import numpy as np
from scipy import signal


def butter_sos(cutoff_hz: float, sample_hz: float, order: int) -> np.ndarray:
    """Second-order sections (n_sections, 6) of the digital Butterworth low-pass."""
    if order < 1:
        raise ValueError(f"order = {order!r}: must be an integer >= 1")
    if not 0 < cutoff_hz < 0.5 * sample_hz:
        raise ValueError(
            f"cutoff_hz = {cutoff_hz!r}: must be > 0 and below the Nyquist frequency "
            f"{0.5 * sample_hz:g} Hz of the {sample_hz:g} Hz sampling")
    return signal.butter(order, cutoff_hz, btype="low", fs=sample_hz, output="sos")


class ButterworthLowPass:
    """Low-pass of ``n_channels`` signals at ``sample_hz``; ``step`` one sample at a time."""

    def __init__(self, cutoff_hz: float, sample_hz: float, order: int = 2, n_channels: int = 1):
        self.sos = butter_sos(cutoff_hz, sample_hz, order)
        self._z = np.zeros((len(self.sos), 2, n_channels))
        self._started = False

    def step(self, x) -> np.ndarray:
        """Filter one sample ``x`` (n_channels,); return the output (n_channels,)."""
        x = np.asarray(x, float).reshape(self._z.shape[2])
        if not self._started:
            self._z = signal.sosfilt_zi(self.sos)[:, :, None] * x[None, None, :]
            self._started = True
        y = x
        for i, (b0, b1, b2, _, a1, a2) in enumerate(self.sos):
            u = y
            y = b0 * u + self._z[i, 0]
            self._z[i, 0] = b1 * u - a1 * y + self._z[i, 1]
            self._z[i, 1] = b2 * u - a2 * y
        return y
