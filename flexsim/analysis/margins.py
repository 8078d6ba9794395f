"""Stability margins of the 100 Hz sampled experiment loop (issue 14 item 3), from the
eigenvalues of its discrete closed loop (:func:`flexsim.analysis.sampled_stability.closed_loop`:
FE link with the hub locked, the sensing chain's differentiator, Butterworth filter, transport
delay and zero-order hold; no noise, saturation or amplifier lag).

The loop is multivariable (every patch senses and acts), so the margins are taken the way the
loop is tuned, on one scalar at a time: the **gain margin** is the factor on all the law's
gains at which the spectral radius reaches 1 (a loop unstable at its gains has a margin below
1: the factor it must be cut to), the **delay margin** the extra transport delay it tolerates
(0 if unstable as it is), and the **phase margin** the phase that extra delay takes at the
frequency of the root it destabilises. All by bisection on the spectral radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import PztFeedback

from .sampled_stability import closed_loop

GAIN_RANGE = (1e-3, 1e3)
DELAY_MAX_S = 0.1


@dataclass(frozen=True)
class Margins:
    """``controller``; ``spectral_radius`` at the law's gains; ``gain_margin`` (the largest
    factor on the gains that keeps the loop stable; None if stable over all of GAIN_RANGE);
    ``delay_margin_s`` (extra delay tolerated, s; 0 if unstable, None beyond DELAY_MAX_S);
    ``phase_margin_deg``: the phase that delay takes at ``crossing_freq_rad_s``, the frequency
    of the closed-loop root that crosses the boundary (below Nyquist; None when the delay
    margin is 0 or None);
    ``least_damped_mode`` (1-based) and its decay rate (1/s, negative: growing)."""

    controller: str
    spectral_radius: float
    gain_margin: float | None
    delay_margin_s: float | None
    phase_margin_deg: float | None
    crossing_freq_rad_s: float | None
    least_damped_mode: int
    least_decay_1_s: float


def _radius(cfg, law, scale=1.0, extra_delay_s=0.0, n_modes=10):
    return closed_loop(cfg, scale * law.k_L, scale * law.k_A, n_modes,
                       delay_s=cfg.sensing.delay_s + extra_delay_s)


def _bisect(stable_at, lo, hi, iters=16, log=True):
    """The boundary between ``lo`` (stable) and ``hi`` (unstable)."""
    for _ in range(iters):
        mid = np.sqrt(lo * hi) if log else 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable_at(mid) else (lo, mid)
    return lo


def margins(cfg, controller: str, n_modes: int = 10) -> Margins:
    """The margins of ``controller`` (a name of :data:`controllers.CONTROLLERS`) on ``cfg``'s
    link and sensing chain."""
    law = PztFeedback.from_config(cfg, controller)
    base = _radius(cfg, law, n_modes=n_modes)

    def stable_gain(g):
        return _radius(cfg, law, g, n_modes=n_modes).stable

    lo, hi = GAIN_RANGE
    if base.stable:
        gm = None if stable_gain(hi) else _bisect(stable_gain, 1.0, hi)
    else:
        gm = 0.0 if not stable_gain(lo) else _bisect(stable_gain, lo, 1.0)
    gm = None if gm is None else float(gm)
    if not base.stable:
        dm = 0.0
    elif _radius(cfg, law, 1.0, DELAY_MAX_S, n_modes).stable:
        dm = None
    else:
        dm = _bisect(lambda d: _radius(cfg, law, 1.0, d, n_modes).stable, 0.0, DELAY_MAX_S,
                     log=False)
    pm = crit = None
    if dm:   # the phase the extra delay takes at the frequency of the root that crosses
        crit = _radius(cfg, law, 1.0, dm * (1 + 1e-3), n_modes).dominant_freq_rad_s
        pm = float(np.degrees(crit * dm))
    k = int(np.argmin(base.decay_1_s))
    return Margins(controller, base.spectral_radius, gm, dm, pm, crit, k + 1,
                   float(base.decay_1_s[k]))


def radius_curve(cfg, controller: str, scales, n_modes: int = 10) -> np.ndarray:
    """The spectral radius at each factor of ``scales`` on the law's gains."""
    law = PztFeedback.from_config(cfg, controller)
    return np.array([_radius(cfg, law, g, n_modes=n_modes).spectral_radius for g in scales])
