"""Transport delay of a sampled signal (the half-duplex serial link of section 5.2).

The ShapeTape frame used at sample k was taken ``delay_s`` earlier. For a delay of ``D = delay_s /
T`` samples (T the sample period, D need not be whole) the output is the linear interpolation
between the samples ``floor(D)`` and ``floor(D) + 1`` steps old; a whole number of samples is
delayed exactly. Before enough history exists the first sample stands in for the older ones.
"""

from __future__ import annotations

import math

import numpy as np

from .history import History


class TransportDelay:
    def __init__(self, delay_s: float, sample_period_s: float, n_channels: int = 1):
        if not (math.isfinite(delay_s) and delay_s >= 0):
            raise ValueError(f"delay_s = {delay_s!r}: must be a finite number >= 0")
        if not sample_period_s > 0:
            raise ValueError(f"sample_period_s = {sample_period_s!r}: must be > 0")
        d = delay_s / sample_period_s
        self._whole = int(math.floor(d + 1e-9))
        self._frac = max(0.0, d - self._whole)
        self._history = History(self._whole + 2, n_channels)

    def step(self, x) -> np.ndarray:
        """Push sample ``x`` (n_channels,); return the delayed sample (n_channels,)."""
        rows = self._history.push(x)
        return (1 - self._frac) * rows[self._whole] + self._frac * rows[self._whole + 1]
