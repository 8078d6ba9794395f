"""The one interface every feedback law shares: ``law.output(signals)``.

A law sees only a :class:`Signals` record (hub angle, rate and reference; per patch the A and L
signals), never MuJoCo or the FE matrices, so the same law drives both models and, later, the
sampled experiment loop (issue 6), where the signals come from the sensing chain instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Signals:
    """What a controller may read at one instant (SI units, hub frame).

    ``hub_angle_rad``, ``hub_rate_rad_s``: hub angle theta and rate theta' (rad, rad/s);
    ``hub_ref_rad``: the desired hub angle theta_d of the maneuver (rad);
    ``a_rad_s`` (p,): per patch the relative rotation rate of its ends, phi'(e) - phi'(s) (2.43);
    ``l_m_s`` (p,): per patch the relative transverse velocity of its ends in the hub frame,
    w'(e) - w'(s) (2.45), where ' is the time derivative.
    """

    hub_angle_rad: float = 0.0
    hub_rate_rad_s: float = 0.0
    hub_ref_rad: float = 0.0
    a_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l_m_s: np.ndarray = field(default_factory=lambda: np.zeros(0))


class Law(Protocol):
    """A feedback law: the hub PD returns a torque (N m), a PZT law a voltage per patch (V)."""

    def output(self, s: Signals) -> float | np.ndarray: ...
