"""Time the full default design map (every 1 cm position x 101^2 gains x 10 modes) on one core.

    .venv/bin/python scripts/bench_design.py [--repeat N] [--workers W]

The process is pinned to one CPU (where the OS allows) and the map runs with one worker, so the
figure is the map time on one core. The compiled kernel's start-up (Numba compilation on the
first run on a machine, or loading it from Numba's on-disk cache in any later process) is timed
separately on a tiny map first and not counted in the map time; whether the cache hit is printed.
Also printed: process CPU time and the load average before each run (other work on the machine
inflates the wall time). The issue's target (issue 16): under 5 s of map time on one core.
"""

from __future__ import annotations

import argparse
import os
import time

from flexsim import config
from flexsim.analysis.design import _newton, maps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--workers", type=int, default=1, help="threads (default 1: one core)")
    p.add_argument("--grid", type=int, default=101, help="gains per axis (default 101)")
    args = p.parse_args()
    if args.workers == 1 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    cfg = config.defaults()
    w0 = time.perf_counter()
    maps.design_map(cfg, positions_m=[0.5], grid=3, workers=1, progress=False)
    stats = _newton.map_position.stats
    hits, misses = sum(stats.cache_hits.values()), sum(stats.cache_misses.values())
    print(f"kernel start-up {time.perf_counter() - w0:.2f} s "
          f"({'on-disk cache hit' if hits and not misses else 'compiled'}: "
          f"{hits} hit(s), {misses} miss(es))")
    runs = []
    for _ in range(args.repeat):
        load0 = os.getloadavg()[0]
        w0, c0 = time.perf_counter(), time.process_time()
        dm = maps.design_map(cfg, grid=args.grid, workers=args.workers, progress=False)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        runs.append((wall, cpu, load0))
        print(f"map {len(dm.positions_m)} positions x {dm.k_L.size}x{dm.k_A.size} gains x "
              f"{dm.n_modes} modes: wall {wall:.2f} s, CPU {cpu:.2f} s, load before "
              f"{load0:.2f} ({os.cpu_count()} cores, {args.workers} worker(s)), "
              f"eigvals share {100 * dm.eig_fraction:.2f}%")
    wall, cpu, load = min(runs)
    where = "one core" if args.workers == 1 else f"{args.workers} workers"
    print(f"README: full default design map ({len(dm.positions_m)} x {dm.k_L.size}^2 x "
          f"{dm.n_modes} modes) in {wall:.1f} s on {where} ({cpu:.1f} s CPU), "
          f"`python scripts/bench_design.py`")


if __name__ == "__main__":
    main()
