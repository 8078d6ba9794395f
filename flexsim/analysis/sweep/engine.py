"""The sweep engine on Dask distributed: runs batched per task, results written as batches finish.

:func:`local_cluster` starts the default engine, a :class:`distributed.LocalCluster` of process
workers with one thread each, its scheduler and dashboard bound to 127.0.0.1;
:func:`connect` joins an existing cluster by address (``dask scheduler`` and
``dask worker tcp://HOST:PORT`` on machines that have flexsim installed). :func:`execute` sends
the runs not yet on disk as batches (one Dask task each, retried if a worker dies) and writes
each finished batch as a parquet part (:mod:`.table`); a run that raises or diverges is a row
with its status and never stops the sweep.

Setup is shared through the workers' own caches: the runs are ordered by what their model
depends on (:func:`flexsim.chain.model_key`: the link, the hub, the mesh, the step, never the
gains or the maneuver), so a batch of a gain sweep builds its MuJoCo chain
(:func:`flexsim.run.mujoco_run._compiled`) and its FE matrices (the caches of
:mod:`flexsim.fe.model`) once per worker process and reuses them for every run.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from ...chain import model_key
from ...config import ConfigError
from ...run.simulate import simulate
from . import table as tbl
from .spec import Run, run_config

RETRIES = 2           # Dask resubmits a batch whose worker died this many times
TASKS_PER_WORKER = 8  # default batching: about this many batches per worker (progress, resume)
MAX_BATCH = 25


def run_one(base: dict, run: Run) -> dict:
    """One run as a table row (:mod:`.table`); never raises for a failing run."""
    t0 = time.perf_counter()
    row = {"run_id": run.run_id, **run.values, "controller": run.controller,
           "model": run.model, "scenario": run.scenario, "error": "", "warnings": []}
    out: dict = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = simulate(run_config(base, run), run.controller, run.model,
                           scenario=run.scenario)
        except Exception as e:  # noqa: BLE001 - any failure of one run becomes its row
            line = f"{type(e).__name__}: {e}".splitlines()[0] if str(e) else type(e).__name__
            row.update(status="error", error=line, stable=False, message="")
        else:
            out = res.to_json()
            row.update({k: out[k] for k in tbl.METRICS if k != "info"})
            row["info"] = json.dumps(out["info"], sort_keys=True)
            if res.stable:
                row["status"] = "ok"
            else:
                stopped = len(res.t_s) and res.t_s[-1] < res.duration_s - 0.5 * res.timestep_s
                row["status"] = "diverged" if stopped else "unstable"
    row["warnings"] = (list(out.get("warnings", [])) if row["error"] == "" else []) + [
        f"{w.category.__name__}: {w.message}".splitlines()[0] for w in caught]
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = _worker_name()
    return row


def run_batch(base: dict, runs: list[Run]) -> list[dict]:
    """The rows of a batch of runs, in order (the Dask task)."""
    return [run_one(base, r) for r in runs]


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


def setup_key(base: dict, run: Run):
    """What the run's model setup depends on (runs with equal keys share it)."""
    return (run.model, model_key(run_config(base, run)))


def batches(base: dict, runs, batch_size: int) -> list[list[Run]]:
    """``runs`` ordered so runs that share a setup (:func:`setup_key`) are neighbours, then cut
    into batches of ``batch_size``."""
    order: dict = {}
    groups: dict = {}
    for r in runs:
        k = setup_key(base, r)
        order.setdefault(k, len(order))
        groups.setdefault(k, []).append(r)
    flat = [r for k in sorted(groups, key=order.get) for r in groups[k]]
    return [flat[i:i + batch_size] for i in range(0, len(flat), batch_size)]


def default_batch(n_runs: int, n_workers: int) -> int:
    return max(1, min(MAX_BATCH, math.ceil(n_runs / (TASKS_PER_WORKER * max(1, n_workers)))))


def _quiet() -> None:
    """Dask's scheduler and nannies log at INFO; a sweep shows its own progress instead."""
    logging.getLogger("distributed").setLevel(logging.WARNING)


def local_cluster(n_workers: int):
    """An embedded cluster: ``n_workers`` process workers, one thread each, on 127.0.0.1."""
    from distributed import LocalCluster

    _quiet()
    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                        host="127.0.0.1", scheduler_port=0, dashboard_address="127.0.0.1:0")


def connect(address: str):
    """A :class:`distributed.Client` of the cluster at ``address`` (``tcp://HOST:PORT``)."""
    from distributed import Client

    _quiet()
    if "://" not in address:
        raise ConfigError(f"--scheduler {address!r}: expected an address such as "
                          f"tcp://127.0.0.1:8786")
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError) as e:
        raise ConfigError(f"--scheduler {address}: cannot reach the scheduler "
                          f"({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None


@dataclass
class Outcome:
    """What :func:`execute` did: runs in the plan, runs already on disk, runs done now, and
    the seconds from the first task submitted to the last result in."""

    total: int
    before: int
    done_now: int
    elapsed_s: float
    interrupted: bool = False
    signum: int = 2  # the signal that interrupted it (SIGINT unless told otherwise)


def execute(client, base: dict, plan, out: Path, *, batch_size: int | None = None,
            progress: bool = True) -> Outcome:
    """Run the plan's runs not yet in ``out`` on ``client``'s cluster, writing each finished
    batch as a part. A KeyboardInterrupt stops it with every finished batch on disk."""
    from distributed import as_completed

    sch = tbl.schema(plan)
    done = tbl.done_ids(out, sch)
    todo = [r for r in plan.runs if r.run_id not in done]
    n_workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
    size = batch_size or default_batch(len(todo), n_workers)
    work = batches(base, todo, size)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(plan.runs), initial=len(done), unit="run", desc="sweep",
                   dynamic_ncols=True, mininterval=0.5, smoothing=0.1)
    t0 = time.perf_counter()
    n_now = 0
    futures = []
    try:
        # the base table is a few kB: it travels inside each task, no scatter needed
        futures = [client.submit(run_batch, base, b, retries=RETRIES, pure=False)
                   for b in work]
        for fut in as_completed(futures):
            rows = fut.result()
            tbl.write_part(out, rows, sch)
            n_now += len(rows)
            if bar is not None:
                bar.update(len(rows))
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGINT/SIGTERM under the CLI's handlers
        client.cancel(futures)
        return Outcome(len(plan.runs), len(done), n_now, time.perf_counter() - t0, True,
                       int(getattr(e, "signum", 2)))
    finally:
        if bar is not None:
            bar.close()
    return Outcome(len(plan.runs), len(done), n_now, time.perf_counter() - t0)


def summary(table) -> dict:
    """Counts by status and the best stable point per controller (least post-slew RMS)."""
    rows = table.to_pylist()
    counts = {s: sum(r["status"] == s for r in rows) for s in tbl.STATUSES}
    best = {}
    meta = {"run_id", "controller", "model", "scenario", *tbl.METRICS, *tbl.TAIL}
    for r in rows:
        rms = r.get("tip_rms_after_slew_m")
        if r["status"] != "ok" or rms is None:
            continue
        label = f"{r['controller']}/{r['model']}"
        if label not in best or rms < best[label]["tip_rms_after_slew_m"]:
            best[label] = {"run_id": r["run_id"], "tip_rms_after_slew_m": rms,
                           "values": {k: v for k, v in r.items() if k not in meta}}
    return {"runs": len(rows), "status": counts, "best": best}


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("flexsim", "mujoco", "numpy", "scipy", "dask", "distributed", "pyarrow"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = ""
    return out
