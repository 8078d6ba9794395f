"""Throughput of ``flexsim sweep`` on the embedded Dask cluster: runs per second on the FE model
and the MuJoCo chain with 1 and 2 workers, and the scheduling overhead as a share of run time.

    .venv/bin/python scripts/bench_sweep.py [--runs 24] [--set sim.duration_s=14 ...]

Each case is a gain sweep (``patches.0.k_A`` over ``--runs`` values, composite law, so every run
shares its link and the worker's model setup): the cluster is started and warmed first (one run
per worker: imports, Numba compilation, the model's setup), then the sweep is timed from the first
task submitted to the last part written (:func:`flexsim.analysis.sweep.engine.execute`).

- ``runs/s``: runs / that elapsed time;
- ``overhead``: ``1 - sum(run wall times) / (workers x elapsed)``: the share of the workers' time
  not spent inside a run (Dask's scheduling, serialisation, writing the parts, the idle tail of the
  last batch). The issue's target is < 5 %.

Numbers are this machine's, and move with whatever else runs on it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from flexsim.analysis.sweep import engine, spec
from flexsim.analysis.sweep import table as tbl
from flexsim.config import load_table


def bench(model: str, workers: int, runs: int, overrides: list[str], batch: int | None) -> dict:
    from distributed import Client

    base = load_table(None, overrides)
    vary = spec.parse_vary(f"patches.0.k_A=3000:9000:{runs}")
    plan = spec.plan(base, [vary], controllers=("composite",), models=(model,))
    warm = spec.plan(base, [spec.parse_vary("patches.0.k_A=[2000, 2500]")],
                     controllers=("composite",), models=(model,))
    with engine.local_cluster(workers) as cluster, Client(cluster) as client, \
            tempfile.TemporaryDirectory() as tmp:
        engine.execute(client, base, warm, Path(tmp) / "warm", batch_size=1, progress=False)
        out = Path(tmp) / "timed"
        res = engine.execute(client, base, plan, out, batch_size=batch, progress=False)
        table = tbl.merge(out, tbl.schema(plan), drop_parts=True)
    walls = np.asarray(table.column("wall_s").to_pylist())
    statuses = set(table.column("status").to_pylist())
    return {"model": model, "workers": workers, "runs": runs, "elapsed_s": res.elapsed_s,
            "runs_per_s": runs / res.elapsed_s, "mean_run_s": float(walls.mean()),
            "overhead": 1.0 - float(walls.sum()) / (workers * res.elapsed_s),
            "status": sorted(statuses)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=24, help="runs per case (default 24)")
    p.add_argument("--models", default="fe,mujoco")
    p.add_argument("--workers", default="1,2")
    p.add_argument("--batch", type=int, help="runs per task (default: the sweep's own choice)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="SECTION.KEY=VALUE",
                   help="configuration overrides (default: sim.duration_s=14, the 12 s slew "
                        "and 2 s after it)")
    args = p.parse_args(argv)
    overrides = args.overrides or ["sim.duration_s=14"]
    print(f"gain sweep of {args.runs} composite runs, {' '.join(overrides)}")
    print(f"{'model':8s} {'workers':>7s} {'runs/s':>8s} {'run (s)':>8s} {'elapsed (s)':>11s} "
          f"{'overhead':>8s}")
    rows = []
    for model in args.models.split(","):
        for n in (int(w) for w in args.workers.split(",")):
            r = bench(model, n, args.runs, overrides, args.batch)
            rows.append(r)
            print(f"{model:8s} {n:7d} {r['runs_per_s']:8.2f} {r['mean_run_s']:8.3f} "
                  f"{r['elapsed_s']:11.2f} {r['overhead']:8.1%}", flush=True)
    for model in args.models.split(","):
        one = [r for r in rows if r["model"] == model and r["workers"] == 1]
        two = [r for r in rows if r["model"] == model and r["workers"] == 2]
        if one and two:
            print(f"{model}: 2 workers / 1 worker throughput = "
                  f"{two[0]['runs_per_s'] / one[0]['runs_per_s']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
