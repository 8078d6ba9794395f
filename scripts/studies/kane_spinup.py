"""The ``kane_spinup`` preset's hub-angle table: the Kane, Ryan & Banerjee (1987) spin-up,
theta(t) = (Ws/Ts)[t^2/2 + (Ts/2pi)^2 (cos(2 pi t/Ts) - 1)] for t <= Ts and Ws (t - Ts/2) after,
with Ts = 15 s, Ws = 6 rad/s.

    .venv/bin/python scripts/studies/kane_spinup.py            # flexsim/config/presets/kane_spinup.csv
    .venv/bin/python scripts/studies/kane_spinup.py --check    # exit 1 if that file is stale
    .venv/bin/python scripts/studies/kane_spinup.py --quick --out DIR

The table runs to 30 s, well past the preset's 20 s window: a table profile is a cubic spline with
zero end rates, held after its last sample, so the table must outlast the window for the hub to
keep spinning at Ws through it (the clamped end's wiggle decays within a few samples).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):  # run as a file: scripts/ holds _docs and studies
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from studies import _common  # noqa: E402

TS, WS, DT, END = 15.0, 6.0, 0.02, 30.0
PRESET = _common.ROOT / "flexsim" / "config" / "presets" / "kane_spinup.csv"


@dataclass(frozen=True)
class KaneSpinupResults:
    """The sampled spin-up: ``t_s`` (s) and ``theta_rad`` (rad) every ``dt_s`` to ``end_s``, for
    final rate ``ws_rad_s`` (rad/s) reached at ``ts_s`` (s); ``csv``: the table's text
    (``t_s,theta_rad``, the preset's columns)."""

    t_s: np.ndarray
    theta_rad: np.ndarray
    ws_rad_s: float
    ts_s: float
    dt_s: float
    end_s: float
    csv: str


def theta(t, ws=WS, ts=TS):
    t = np.asarray(t, float)
    up = ws / ts * (t**2 / 2 + (ts / (2 * np.pi)) ** 2 * (np.cos(2 * np.pi * t / ts) - 1))
    return np.where(t <= ts, up, ws * (t - ts / 2))


def run(quick: bool = False, fig_dir: Path | None = None, ws: float = WS) -> KaneSpinupResults:
    """The table (cheap: ``quick`` and ``fig_dir`` change nothing; accepted for the common
    command line)."""
    t = np.round(np.arange(0.0, END + DT / 2, DT), 10)
    th = theta(t, ws)
    rows = "\n".join(f"{a:.4f},{b:.12g}" for a, b in zip(t, th))
    return KaneSpinupResults(t_s=t, theta_rad=th, ws_rad_s=ws, ts_s=TS, dt_s=DT, end_s=END,
                             csv="t_s,theta_rad\n" + rows + "\n")


def write(r: KaneSpinupResults, out: Path | None = None) -> list[Path]:
    """Write the table: the preset's file, or ``kane_spinup.csv`` in the folder ``out`` (or the
    file ``out`` where it names a .csv)."""
    if out is None:
        path = PRESET
    else:
        out = Path(out)
        path = out if out.suffix == ".csv" else out / "kane_spinup.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(r.csv)
    return [path]


def check() -> list[str]:
    return [] if PRESET.read_text() == run().csv else [PRESET.name]


def main(argv=None) -> int:
    return _common.main(argv, "kane_spinup", __doc__, run, write, check)


if __name__ == "__main__":
    sys.exit(main())
