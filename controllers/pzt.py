"""PZT velocity feedback: L-type (2.45), A-type (2.43) and composite (2.47), saturated.

Per patch i: ``V_i = sat(-k_L,i l_i - k_A,i a_i)`` with ``sat`` clipping to +-max_voltage_v, where
``a_i`` is the relative rotation rate of the patch ends (rad/s) and ``l_i`` their relative
transverse velocity in the hub frame (m/s). The four controllers of Chapter 4 differ only in which
gains of the configuration they keep: ``hub`` none (hub PD alone), ``L`` only k_L, ``A`` only k_A,
``composite`` both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Signals

CONTROLLERS = ("hub", "L", "A", "composite")


@dataclass(frozen=True)
class PztFeedback:
    """Gains ``k_L`` (p,) in V s/m and ``k_A`` (p,) in V s/rad; saturation at ``v_max`` volts."""

    name: str
    k_L: np.ndarray
    k_A: np.ndarray
    v_max: float

    @property
    def n_patches(self) -> int:
        return len(self.k_L)

    def demand(self, s: Signals) -> np.ndarray:
        """Unsaturated voltages (p,), V."""
        return -self.k_L * np.asarray(s.l_m_s, float) - self.k_A * np.asarray(s.a_rad_s, float)

    def output(self, s: Signals) -> np.ndarray:
        """Applied voltages (p,), V: the demand clipped to +-v_max."""
        return np.clip(self.demand(s), -self.v_max, self.v_max)

    def l_part(self, l_m_s: np.ndarray) -> np.ndarray:
        """The L-type part alone, ``-k_L l`` (p,), V, unsaturated (a model that treats the A part
        implicitly adds ``-k_A a`` itself and saturates the sum)."""
        return -self.k_L * np.asarray(l_m_s, float)

    @classmethod
    def from_config(cls, cfg, controller: str) -> "PztFeedback":
        """The law ``controller`` (one of :data:`CONTROLLERS`) with the configuration's gains."""
        if controller not in CONTROLLERS:
            raise ValueError(f"controller = {controller!r}: must be one of {', '.join(CONTROLLERS)}")
        k_L = np.array([p.k_L for p in cfg.patches], float)
        k_A = np.array([p.k_A for p in cfg.patches], float)
        if controller in ("hub", "A"):
            k_L = np.zeros_like(k_L)
        if controller in ("hub", "L"):
            k_A = np.zeros_like(k_A)
        return cls(controller, k_L, k_A, float(cfg.pzt.max_voltage_v))
