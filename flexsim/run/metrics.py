"""Metrics of one slew run, computed from its time series (SI units).

- ``tip_peak_m``: max |tip deflection| over the whole run (hub frame);
- ``tip_peak_after_slew_m``, ``tip_rms_after_slew_m``: max and RMS of the tip deflection over
  ``t >= slew_end_s`` (the residual vibration once the hub profile has stopped);
- ``settling_time_s``: the first time after which |tip deflection| stays within ``band_m`` to the
  end of the run (0 if it never leaves the band; None if it is outside at the end);
- ``max_voltage_v``: per patch, max |V| (V);
- ``pzt_effort_v2s``: per patch, the electrical effort ``int V^2 dt`` (V^2 s; times the patch
  capacitance over 2 it is the energy cycled through it; the thesis gives no capacitance);
- ``saturated_fraction``: per patch, the fraction of samples at |V| >= max_voltage_v.

All use the trapezoidal rule on the run's own samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ._kernels import voltage_metrics


@dataclass(frozen=True)
class Metrics:
    tip_peak_m: float
    tip_peak_after_slew_m: float
    tip_rms_after_slew_m: float
    settling_time_s: float | None
    settle_band_m: float
    slew_end_s: float
    max_voltage_v: list
    pzt_effort_v2s: list
    saturated_fraction: list

    def as_dict(self) -> dict:
        return asdict(self)


def rms(t: np.ndarray, y: np.ndarray) -> float:
    """Time-weighted RMS of y(t) (trapezoidal); 0 for fewer than two samples."""
    if len(t) < 2:
        return float(np.abs(y).max()) if len(y) else 0.0
    return float(np.sqrt(np.trapezoid(y**2, t) / (t[-1] - t[0])))


def settling_time(t: np.ndarray, y: np.ndarray, band: float) -> float | None:
    """First time after which |y| <= band until the end; None if |y| > band at the end."""
    outside = np.nonzero(np.abs(y) > band)[0]
    if outside.size == 0:
        return 0.0
    k = outside[-1]
    if k == len(t) - 1:
        return None
    return float(t[k + 1])


def compute(t, tip, voltage, slew_end_s: float, band_m: float, v_max: float) -> Metrics:
    """Metrics of the series ``t`` (T,), ``tip`` (T,), ``voltage`` (T, p)."""
    t, tip = np.asarray(t, float), np.asarray(tip, float)
    voltage = np.asarray(voltage, float).reshape(len(t), -1)
    after = t >= slew_end_s
    ta, ya = t[after], tip[after]
    # per patch max |V|, int V^2 dt (trapezoidal) and the samples at the limit, in one pass
    p = voltage.shape[1]
    v_peak, effort, n_sat = np.empty(p), np.empty(p), np.empty(p, np.int64)
    voltage_metrics(t, np.ascontiguousarray(voltage), v_max * (1 - 1e-9), v_peak,
                             effort, n_sat)
    return Metrics(
        tip_peak_m=float(np.max(np.abs(tip))) if len(tip) else 0.0,
        tip_peak_after_slew_m=float(np.max(np.abs(ya))) if ya.size else float("nan"),
        tip_rms_after_slew_m=rms(ta, ya) if ya.size else float("nan"),
        # a window that ends before the slew does has not settled (it was 0.0: "in the band")
        settling_time_s=settling_time(t, tip, band_m) if len(t) and t[-1] >= slew_end_s else None,
        settle_band_m=band_m,
        slew_end_s=slew_end_s,
        max_voltage_v=v_peak.tolist() if len(t) else [],
        pzt_effort_v2s=effort.tolist(),
        saturated_fraction=(n_sat / len(t)).tolist() if len(t) else [],
    )
