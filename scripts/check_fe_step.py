"""Before/after check of the FE run's step: the same runs give the same results to round-off.

    PYTHONPATH=/path/to/old/checkout .venv/bin/python scripts/check_fe_step.py save REF.npz
    .venv/bin/python scripts/check_fe_step.py compare REF.npz   # on this checkout

Runs the default composite, hub, A, dissipative and a_priority FE slews, the same controllers
on the 2 s slew that saturates (several saturation patterns), and the Kane spin-up preset
(``--controller hub``); ``compare`` prints per case the largest difference of every logged
series as a fraction of that series' peak (the tip trace first) and of the metrics relative to
their size (stability, pattern count and warnings must be equal), and exits 1 if any is above ``--tol`` (default 1e-9).
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexsim import config  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402

FAST = ["maneuver.rise_time_s=2", "sim.duration_s=5"]
CASES = ([(f"default/{c}", None, [], c) for c in
          ("composite", "hub", "A", "dissipative", "a_priority")]
         + [(f"fast/{c}", None, FAST, c) for c in ("composite", "dissipative", "a_priority")]
         + [("kane/hub", "kane_spinup", [], "hub")])
SERIES = ("tip_deflection_m", "hub_angle_rad", "hub_rate_rad_s", "hub_torque_nm", "voltage_v",
          "a_signal_rad_s", "l_signal_m_s", "kinetic_j", "strain_j", "hub_spring_j",
          "hub_power_w", "pzt_power_w", "hub_spring_rate_w", "frame_nodes_hub_m")


def results() -> dict:
    out = {}
    for name, path, sets, controller in CASES:
        res = simulate(config.load(path, sets), controller, "fe")
        for key in SERIES:
            out[f"{name}/{key}"] = np.asarray(getattr(res, key), float)
        for key, value in res.metrics.as_dict().items():
            out[f"{name}/metric/{key}"] = np.asarray(
                np.nan if value is None else value, float)
        out[f"{name}/stable"] = np.asarray(res.stable)
        out[f"{name}/warnings"] = np.asarray("\n".join(res.warnings))
        out[f"{name}/patterns"] = np.asarray(res.info["saturation_patterns"])
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("save", "compare"))
    ap.add_argument("path")
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args()
    new = results()
    if args.action == "save":
        np.savez(args.path, **new)
        print(f"saved {len(new)} arrays to {args.path}")
        return 0
    ref = dict(np.load(args.path))
    worst = 0.0
    for name, *_ in CASES:
        keys = sorted(k for k in ref if k.startswith(name + "/"))
        row = []
        for k in keys:
            a, b = ref[k], new[k]
            if a.shape != b.shape:
                print(f"{k}: shape {a.shape} -> {b.shape}")
                worst = np.inf
                continue
            if k.endswith(("/stable", "/patterns", "/warnings")):
                if not np.array_equal(a, b):
                    print(f"{k}: {a} -> {b}")
                    worst = np.inf
                continue
            if not np.array_equal(np.isnan(a), np.isnan(b)):
                print(f"{k}: {a} -> {b}")
                worst = np.inf
                continue
            a, b = a[~np.isnan(a)], b[~np.isnan(b)]
            scale = np.abs(a).max() if a.size else 0.0
            d = np.abs(a - b).max() if a.size else 0.0
            rel = d / scale if scale > 0 else d
            worst = max(worst, rel)
            row.append((rel, k[len(name) + 1:]))
        tip = next(r for r, k in row if k == "tip_deflection_m")
        top = max(row)
        print(f"{name:<22} tip {tip:.1e} of peak; largest {top[0]:.1e} ({top[1]})")
    print(f"worst {worst:.1e} (tolerance {args.tol:g})")
    return 0 if worst <= args.tol else 1


if __name__ == "__main__":
    sys.exit(main())
