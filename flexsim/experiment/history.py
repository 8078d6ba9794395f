"""The sample history that the delay and the differentiator both keep."""

from __future__ import annotations

import numpy as np


class History:
    """The newest ``length`` samples of ``n_channels`` signals, newest first: ``rows`` (length,
    n_channels). Before enough samples have arrived the first sample stands in for the older
    ones, so a constant signal looks constant from the start."""

    def __init__(self, length: int, n_channels: int = 1):
        self.rows = np.zeros((length, n_channels))
        self._started = False

    def push(self, x) -> np.ndarray:
        """Add sample ``x`` (n_channels,) and return :attr:`rows`."""
        x = np.asarray(x, float).reshape(self.rows.shape[1])
        if not self._started:
            self.rows[:] = x
            self._started = True
        else:
            self.rows = np.roll(self.rows, 1, axis=0)
            self.rows[0] = x
        return self.rows
