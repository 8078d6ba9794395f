"""Hub PD law, Eq. (2.39): u = -k_p (theta - theta_d) - k_v theta'."""

from __future__ import annotations

from dataclasses import dataclass

from .base import Signals


@dataclass(frozen=True)
class HubPD:
    """``kp_nm_per_rad`` (N m/rad) and ``kv_nms_per_rad`` (N m s/rad), both >= 0.

    The derivative term acts on the hub rate itself, not on the rate error, as (2.39) prints it;
    MuJoCo's ``position`` actuator (force = kp (ctrl - q) - kv q') is the same law.
    """

    kp_nm_per_rad: float
    kv_nms_per_rad: float

    def output(self, s: Signals) -> float:
        """Hub torque u in N m."""
        return -self.kp_nm_per_rad * (s.hub_angle_rad - s.hub_ref_rad) - self.kv_nms_per_rad * s.hub_rate_rad_s

    @classmethod
    def from_config(cls, cfg) -> "HubPD":
        return cls(cfg.hub.kp_nm_per_rad, cfg.hub.kv_nms_per_rad)
