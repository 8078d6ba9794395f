"""Size of `make run`'s recording and how long Rerun takes to read it back.

    .venv/bin/python scripts/bench_rrd.py [--out DIR]

Runs `flexsim compare` at the defaults (10 runs x 40 s) into DIR (default: a temporary folder),
then times `rerun rrd verify` on DIR/compare.rrd. Prints the size (MB) and the verify time (s)
with the machine's load average, since the time depends on it (docs/playback.md, "Size").
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flexsim.cli import main as flexsim_main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path)
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="section.key=value passed to flexsim compare (a smaller recording)")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="flexsim-bench-rrd-"))
    t0 = time.perf_counter()
    sets = [a for kv in args.overrides for a in ("--set", kv)]
    rc = flexsim_main(["compare", "--out", str(out), "--json", *sets])
    took_compare = time.perf_counter() - t0
    rrd = out / "compare.rrd"
    if rc != 0:  # 1: a run in the table is not stable; its recording is still complete
        print(f"flexsim compare exited {rc}", file=sys.stderr)
        if rc != 1 or not rrd.exists():
            return rc
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    t0 = time.perf_counter()
    ok = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    took = time.perf_counter() - t0
    load = os.getloadavg()[0]
    print(f"compare.rrd: {rrd.stat().st_size / 1e6:.1f} MB (compare {took_compare:.1f} s); "
          f"rerun rrd verify: {'ok' if ok.returncode == 0 else 'FAILED'} in {took:.1f} s "
          f"(load average {load:.1f} on {os.cpu_count()} cores)")
    return 0 if ok.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
