"""Hub maneuvers: the desired hub angle theta_d(t), its rate and acceleration (rad, rad/s, rad/s^2).

Profiles (``[maneuver] profile``), each a rest-to-rest slew from 0 to ``angle_rad`` over
``rise_time_s`` T, then held; with ``s = t / T`` and ``Theta = angle_rad``:

- ``quintic``: ``Theta (10 s^3 - 15 s^4 + 6 s^5)``; rate and acceleration zero at both ends, jerk
  finite (peak rate 1.875 Theta/T, peak acceleration 5.77 Theta/T^2). The default (docs/simulation.md).
- ``cycloidal``: ``Theta (s - sin(2 pi s) / (2 pi))``; zero rate and acceleration at the ends.
- ``trapezoid``: trapezoidal velocity, constant acceleration over the first and last
  :data:`TRAPEZOID_RAMP_FRACTION` of T, constant rate between; acceleration jumps.
- ``ramp``: constant rate ``Theta / T`` from the first instant to the end: the rate jumps at
  both ends (a hub loop's reference as a ramp, section 5.2's "30 degrees in 22 seconds" read
  literally); its acceleration is the two impulses, which ``accel`` leaves out, so the
  ``prescribed`` mode refuses it. A step is a ramp with a short ``rise_time_s``.
- ``table``: samples ``t_s, theta_rad`` from a CSV file (header row), interpolated by a cubic spline
  with zero end rates ("clamped"), held at the last value after the last sample.

Mode (``[maneuver] mode``) is not used here: "pd" means the hub PD (2.39) tracks theta_d,
"prescribed" means the simulators impose theta = theta_d exactly.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ConfigError
from ..config.files import read_text

TRAPEZOID_RAMP_FRACTION = 1.0 / 3.0


@dataclass(frozen=True)
class Profile:
    """A rest-to-rest hub profile. ``end_s``: when the slew ends (the "after the slew" metrics
    start there). Methods take scalars or arrays of time in s."""

    kind: str
    angle_rad: float
    end_s: float
    _table: object = None  # scipy CubicSpline for "table"

    def _s(self, t):
        return np.clip(np.asarray(t, float) / self.end_s, 0.0, 1.0)

    def _on_slew(self, t, f):
        """``f(s)`` at ``s = clip(t / T, 0, 1)``, evaluated on the samples inside the slew
        (0 < s < 1) only; the others get ``f`` at s = 0 or 1, evaluated once. A run's window
        is mostly after the slew (the default: 12 s of 40 s), where the polynomial was being
        evaluated at s = 1 over and over."""
        s = self._s(t)
        if s.ndim == 0:
            return f(s)
        out = np.where(s >= 1.0, f(np.ones(1))[0], f(np.zeros(1))[0])
        inside = (s > 0.0) & (s < 1.0)
        out[inside] = f(s[inside])
        return out

    def angle(self, t):
        """theta_d(t), rad."""
        if self.kind == "table":
            return self._eval(t, 0)
        a = self.angle_rad
        if self.kind == "quintic":
            return self._on_slew(t, lambda s: a * s**3 * (10 - 15 * s + 6 * s**2))
        if self.kind == "cycloidal":
            return self._on_slew(t, lambda s: a * (s - np.sin(2 * np.pi * s) / (2 * np.pi)))
        if self.kind == "ramp":
            return a * self._s(t)
        return a * _trap(self._s(t), 0)

    def rate(self, t):
        """theta_d'(t), rad/s."""
        if self.kind == "table":
            return self._eval(t, 1)
        a, T = self.angle_rad, self.end_s
        if self.kind == "quintic":
            return self._on_slew(t, lambda s: a / T * 30 * s**2 * (1 - s) ** 2)
        if self.kind == "cycloidal":
            return self._on_slew(t, lambda s: a / T * (1 - np.cos(2 * np.pi * s)))
        if self.kind == "ramp":
            t = np.asarray(t, float)
            return np.where((t > 0) & (t < T), a / T, 0.0)
        return a / T * _trap(self._s(t), 1)

    def accel(self, t):
        """theta_d''(t), rad/s^2 (zero before 0 and after the end)."""
        if self.kind == "table":
            return self._eval(t, 2)
        t = np.asarray(t, float)
        s, a, T = self._s(t), self.angle_rad, self.end_s
        inside = (t > 0) & (t < T)
        if self.kind == "quintic":
            v = self._on_slew(t, lambda s: a / T**2 * 60 * s * (1 - s) * (1 - 2 * s))
        elif self.kind == "cycloidal":
            v = self._on_slew(t, lambda s: a / T**2 * 2 * np.pi * np.sin(2 * np.pi * s))
        elif self.kind == "ramp":
            v = np.zeros_like(s)  # the two impulses at the ends are not representable
        else:
            v = a / T**2 * _trap(s, 2)
        return np.where(inside, v, 0.0)

    def _eval(self, t, nu):
        t = np.asarray(t, float)
        spline = self._table
        t0, t1 = spline.x[0], spline.x[-1]
        v = spline(np.clip(t, t0, t1), nu)
        if nu == 0:
            return v
        return np.where((t >= t0) & (t <= t1), v, 0.0)


def _trap(s, nu):
    """Normalised trapezoidal-velocity profile on s in [0, 1] and its derivatives (nu = 0, 1, 2)."""
    r = TRAPEZOID_RAMP_FRACTION
    vmax = 1.0 / (1.0 - r)          # area under the normalised rate = 1
    acc = vmax / r
    s = np.asarray(s, float)
    up, down = s < r, s > 1 - r
    if nu == 0:
        mid = 0.5 * acc * r**2 + vmax * (s - r)
        return np.where(up, 0.5 * acc * s**2, np.where(down, 1 - 0.5 * acc * (1 - s) ** 2, mid))
    if nu == 1:
        return np.where(up, acc * s, np.where(down, acc * (1 - s), vmax))
    return np.where(up, acc, np.where(down, -acc, 0.0))


def read_table(path: str | Path):
    """Read a CSV with a header row holding columns ``t_s`` and ``theta_rad``.

    Returns ``(t_s, theta_rad)`` as arrays; raises :class:`ConfigError` on a bad file.
    """
    p = Path(path)
    where = f"maneuver.file = {str(p)!r}"
    try:
        rows = list(csv.DictReader(io.StringIO(read_text(path, where), newline="")))
    except csv.Error as e:
        raise ConfigError(f"{where}: not a readable CSV ({e})") from None
    if not rows or not {"t_s", "theta_rad"} <= set(rows[0]):
        raise ConfigError(f"{where}: needs a header row with columns t_s,theta_rad")
    try:
        t = np.array([float(r["t_s"]) for r in rows])
        th = np.array([float(r["theta_rad"]) for r in rows])
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: every t_s and theta_rad must be a number") from None
    if len(t) < 2 or not np.all(np.isfinite(t)) or not np.all(np.isfinite(th)):
        raise ConfigError(f"{where}: needs at least 2 rows of finite numbers")
    if not np.all(np.diff(t) > 0):
        raise ConfigError(f"{where}: t_s must be strictly increasing")
    return t, th


def build(cfg) -> Profile:
    """The profile of ``cfg.maneuver`` (a :class:`~flexsim.config.Config` or its Maneuver)."""
    m = getattr(cfg, "maneuver", cfg)
    if m.profile != "table":
        return Profile(m.profile, m.angle_rad, m.rise_time_s)
    if not m.file:
        raise ConfigError("maneuver.file = '': profile = 'table' needs a CSV file (t_s,theta_rad)")
    from scipy.interpolate import CubicSpline

    t, th = read_table(m.file)
    spline = CubicSpline(t, th, bc_type="clamped")
    return Profile("table", float(th[-1]), float(t[-1]), spline)


def peak_rate(profile: Profile, n: int = 2001) -> float:
    """Largest |theta_d'| over the slew, rad/s (sampled at ``n`` points)."""
    return float(np.max(np.abs(profile.rate(np.linspace(0.0, profile.end_s, n)))))


__all__ = ["Profile", "build", "read_table", "peak_rate", "TRAPEZOID_RAMP_FRACTION"]
