"""Time the full default design map (every 1 cm position x 101^2 gains x 10 modes).

    .venv/bin/python scripts/bench_design.py [--repeat N]

Prints wall-clock and process CPU time per run, the load average (other work on the machine
inflates the wall time), and one line for the README. The issue's target: under 60 s on a 2-core
machine.
"""

from __future__ import annotations

import argparse
import os
import time

from flexsim import config
from flexsim.analysis.design import maps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=1)
    args = p.parse_args()
    cfg = config.defaults()
    runs = []
    for _ in range(args.repeat):
        load0 = os.getloadavg()[0]
        w0, c0 = time.perf_counter(), time.process_time()
        dm = maps.design_map(cfg, progress=True)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        runs.append((wall, cpu, load0))
        print(f"map {len(dm.positions_m)} positions x {dm.k_L.size}x{dm.k_A.size} gains x "
              f"{dm.n_modes} modes: wall {wall:.1f} s, CPU {cpu:.1f} s, load before "
              f"{load0:.2f} ({os.cpu_count()} cores), eigvals share {100 * dm.eig_fraction:.1f}%")
    wall, cpu, load = min(runs)
    print(f"README: full default design map ({len(dm.positions_m)} x {dm.k_L.size}^2 x "
          f"{dm.n_modes} modes) in {wall:.1f} s wall ({cpu:.1f} s CPU) on {os.cpu_count()} cores, "
          f"`python scripts/bench_design.py`")


if __name__ == "__main__":
    main()
