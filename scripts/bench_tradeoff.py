"""Speed against accuracy of the MuJoCo chain: real-time factor of the default composite slew
for several (sim.bodies, sim.timestep_s), and what each loses against the default model.

    .venv/bin/python scripts/bench_tradeoff.py [--repeat 2] [--write docs/speed.md]

One core (BLAS threads limited to 1). The reference is the default chain at a quarter of the
default step (20 bodies, 0.25 ms); the default is 20 bodies at 1 ms. Every case keeps its step below its explicit-spring limit 2/omega_max (joint springs are
explicit, docs/chain.md), which the short patch and tip segments set, so it falls only slowly
with fewer bodies. Columns: real-time factor (simulated s / wall s,
build excluded), the post-slew RMS tip deflection, its change against the reference, and the RMS
difference of the tip traces (on the coarse run's times) relative to the reference's peak.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from controllers import PztFeedback  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim.run import mujoco_run as mj_sim  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402

CASES = [(20, 2.5e-4), (20, 5e-4), (20, 1e-3), (16, 1.1e-3), (12, 1.4e-3), (10, 1.5e-3)]


def timed(cfg, repeat):
    simulate(cfg, "composite", "mujoco")  # build and cache the chain first
    best, res = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        res = simulate(cfg, "composite", "mujoco")
        best = min(best, time.perf_counter() - t)
    return res, best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--write", metavar="FILE", help="also write the table there (Markdown)")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="section.key=value for every case (e.g. a short sim.duration_s)")
    args = ap.parse_args()
    rows, ref = [], None
    for bodies, h in CASES:
        cfg = config.load(overrides=args.overrides + [f"sim.bodies={bodies}",
                                                      f"sim.timestep_s={h}"])
        model, *_ = mj_sim.prepare(cfg, PztFeedback.from_config(cfg, "composite"))
        limit = 2.0 / mj_sim.omega_max(model)
        res, wall = timed(cfg, args.repeat)
        if ref is None:
            ref = res
        ref_tip = np.interp(res.t_s, ref.t_s, ref.tip_deflection_m)
        trace = np.sqrt(np.mean((res.tip_deflection_m - ref_tip) ** 2))
        trace /= np.max(np.abs(ref.tip_deflection_m))
        rms = res.metrics.tip_rms_after_slew_m
        default = config.defaults().sim
        label = " (reference)" if res is ref else (
            " (default)" if (bodies, h) == (default.bodies, default.timestep_s) else "")
        rows.append((f"{bodies}{label}", h, limit, res.duration_s / wall, rms * 1e3,
                     100 * (rms / ref.metrics.tip_rms_after_slew_m - 1), 100 * trace, res.stable))
        print(f"  {bodies} bodies, h = {h} s: done", file=sys.stderr)
    lines = [f"Composite slew (window {ref.duration_s:g} s), MuJoCo chain, one core, best of "
             f"{args.repeat}; made by `scripts/bench_tradeoff.py`.", "",
             "| bodies | step s | 2/omega_max s | real-time x | post-slew RMS mm | vs reference % "
             "| trace RMS diff, % of peak | stable |",
             "|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]:g} | {r[2]:.2g} | {r[3]:.0f} | {r[4]:.3f} | {r[5]:+.2f} "
                     f"| {r[6]:.2f} | {r[7]} |")
    print("\n".join(lines))
    if args.write:
        with open(args.write, "w") as fh:
            fh.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
