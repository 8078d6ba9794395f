"""Write flexsim/config/presets/kane_spinup.csv: the hub angle of the Kane, Ryan & Banerjee (1987)
spin-up, theta(t) = (Ws/Ts)[t^2/2 + (Ts/2pi)^2 (cos(2 pi t/Ts) - 1)] for t <= Ts and
Ws (t - Ts/2) after, with Ts = 15 s, Ws = 6 rad/s.

The table runs to 30 s, well past the preset's 20 s window: a table profile is a cubic spline with
zero end rates, held after its last sample, so the table must outlast the window for the hub to
keep spinning at Ws through it (the clamped end's wiggle decays within a few samples).

    python scripts/kane_spinup_table.py [WS_RAD_S] [OUT.csv]
"""

import sys
from pathlib import Path

import numpy as np

TS, WS, DT, END = 15.0, 6.0, 0.02, 30.0


def theta(t, ws=WS, ts=TS):
    t = np.asarray(t, float)
    up = ws / ts * (t**2 / 2 + (ts / (2 * np.pi)) ** 2 * (np.cos(2 * np.pi * t / ts) - 1))
    return np.where(t <= ts, up, ws * (t - ts / 2))


def write(path, ws=WS, dt=DT, end=END):
    t = np.round(np.arange(0.0, end + dt / 2, dt), 10)
    rows = "\n".join(f"{a:.4f},{b:.12g}" for a, b in zip(t, theta(t, ws)))
    Path(path).write_text("t_s,theta_rad\n" + rows + "\n")


if __name__ == "__main__":
    ws = float(sys.argv[1]) if len(sys.argv) > 1 else WS
    out = sys.argv[2] if len(sys.argv) > 2 else (Path(__file__).resolve().parents[1]
                                                 / "flexsim/config/presets/kane_spinup.csv")
    write(out, ws)
