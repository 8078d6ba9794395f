"""``flexsim sweep``: many slews over any configuration key, on Dask, resumable."""

from __future__ import annotations

import json
import os
import signal
import sys
import tomllib
from pathlib import Path

from controllers import CONTROLLERS

from ...analysis.sweep import engine, spec
from ...analysis.sweep import table as tbl
from ...config import from_dict, load_table
from ...run.simulate import MODELS, SCENARIOS
from ..args import UsageError
from ..signals import exit_status

HELP = "sweep slews over configuration keys (grids, Monte Carlo) on a Dask cluster, resumable"


def add_arguments(p) -> None:
    p.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                   help="a key to vary (repeatable; any --set key, patch keys as "
                        "patches.0.start_m); SPEC: a:b:n (n points), [v1, v2, ...] (TOML list), "
                        "normal(mu, sigma), uniform(a, b), lognormal(mu, sigma) (of the log)")
    p.add_argument("--samples", type=int, metavar="N",
                   help="points drawn for the random SPECs (crossed with the grid)")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    p.add_argument("--controller", default="composite", metavar="X[,Y...]",
                   help=f"controllers, comma-separated, of: {', '.join(CONTROLLERS)} (default "
                        f"composite; L runs on the configuration given, not the ltype_tip preset)")
    p.add_argument("--model", default="fe", metavar="M[,..]",
                   help=f"models, comma-separated, of: {', '.join(MODELS)} (default fe)")
    p.add_argument("--scenario", choices=SCENARIOS, default="ideal",
                   help="as for flexsim simulate (experiment: MuJoCo only)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask cluster (tcp://HOST:PORT; its workers need flexsim "
                            "installed: `dask scheduler`, then `dask worker ADDRESS`)")
    where.add_argument("--workers", type=int, metavar="N",
                       help="workers of the embedded local cluster (default: this machine's cores)")
    p.add_argument("--batch", type=int, metavar="N",
                   help="runs per Dask task (default: about 8 tasks per worker, at most 25 runs)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="folder of results.parquet, sweep.toml and the figures")
    p.add_argument("--resume", action="store_true",
                   help="run only the runs missing from DIR (the same sweep as before)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def _names(flag: str, text: str, allowed) -> tuple[str, ...]:
    names = tuple(s.strip() for s in text.split(",") if s.strip())
    for n in names or ("",):
        if n not in allowed:
            raise UsageError(f"{flag} {n!r}: must be one of {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise UsageError(f"{flag} {text!r}: a name is given twice")
    return names


def _plan(args):
    controllers = _names("--controller", args.controller, CONTROLLERS)
    models = _names("--model", args.model, MODELS)
    if args.scenario == "experiment" and models != ("mujoco",):
        raise UsageError(f"--scenario experiment needs --model mujoco, not {args.model!r}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: must be >= 1")
    if args.batch is not None and args.batch < 1:
        raise UsageError(f"--batch {args.batch}: must be >= 1")
    varies = [spec.parse_vary(v) for v in args.vary]
    base = load_table(args.config, args.overrides)
    from_dict(base)  # the configuration without the varied keys must be valid too
    plan = spec.plan(base, varies, controllers=controllers, models=models,
                     scenario=args.scenario, samples=args.samples, seed=args.seed)
    return base, plan


def _record(args, base, plan) -> dict:
    return {
        "sweep": {"vary": [f"{v.key}={v.spec}" for v in plan.varies], "samples": plan.samples,
                  "seed": plan.seed, "controllers": list(plan.controllers),
                  "models": list(plan.models), "scenario": plan.scenario,
                  "runs": len(plan.runs), "fingerprint": plan.fingerprint(base),
                  "config_file": args.config or "", "set": list(args.overrides)},
        "drawn": plan.drawn,
        "versions": engine.versions(),
        "config": base,
    }


def _prepare_out(args, base, plan) -> Path:
    out = Path(args.out)
    record = out / tbl.SWEEP_TOML
    if record.exists():
        if not args.resume:
            raise UsageError(f"--out {out}: holds a sweep already; give --resume to finish it "
                             f"or another folder")
        with record.open("rb") as fh:
            old = tomllib.load(fh).get("sweep", {}).get("fingerprint")
        if old != plan.fingerprint(base):
            raise UsageError(f"--resume: {out} holds another sweep (its sweep.toml differs in "
                             f"the configuration or the runs); give the same arguments or "
                             f"another --out")
    elif args.resume:
        raise UsageError(f"--resume: {out} holds no sweep (no {tbl.SWEEP_TOML})")
    else:
        out.mkdir(parents=True, exist_ok=True)
        tbl.write_sweep_toml(out, _record(args, base, plan))
    return out


def run(args) -> int:
    base, plan = _plan(args)
    out = _prepare_out(args, base, plan)
    sch = tbl.schema(plan)
    if len(tbl.done_ids(out, sch)) == len(plan.runs):
        return _report(args, plan, out, tbl.merge(out, sch, drop_parts=True), 0, 0.0)
    cluster = client = outcome = None
    signum = signal.SIGINT
    try:
        if args.scheduler:
            client = engine.connect(args.scheduler)
            where = f"the cluster at {args.scheduler}"
        else:
            n = args.workers or len(os.sched_getaffinity(0))
            cluster = engine.local_cluster(n)
            from distributed import Client

            client = Client(cluster)
            where = (f"a local cluster of {n} workers (scheduler {cluster.scheduler_address}, "
                     f"dashboard {cluster.dashboard_link})")
        print(f"flexsim sweep: {len(plan.runs)} runs on {where}", file=sys.stderr)
        outcome = engine.execute(client, base, plan, out, batch_size=args.batch,
                                 progress=not args.json or sys.stderr.isatty())
    except KeyboardInterrupt as e:  # before the runs were sent: every finished part is on disk
        signum = getattr(e, "signum", signal.SIGINT)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    complete = outcome is not None and not outcome.interrupted
    if outcome is not None and outcome.interrupted:
        signum = outcome.signum
    table = tbl.merge(out, sch, drop_parts=complete)
    if not complete:
        print(f"flexsim sweep: interrupted; {table.num_rows} of {len(plan.runs)} runs are in "
              f"{out / tbl.RESULTS}; finish with the same command and --resume", file=sys.stderr)
        return exit_status(signum)
    return _report(args, plan, out, table, outcome.done_now, outcome.elapsed_s)


def _report(args, plan, out, table, ran_now, elapsed_s) -> int:
    from ...output.figures.sweep import sweep_figures

    rows = table.to_pylist()
    figures = sweep_figures(rows, [v.key for v in plan.varies if not v.random],
                            [v.key for v in plan.varies if v.random], out)
    result = engine.summary(table)
    result.update(out=str(out), results=str(out / tbl.RESULTS),
                  figures=[str(f) for f in figures], ran_now=ran_now, elapsed_s=elapsed_s)
    if args.json:
        print(json.dumps(result))
    else:
        counts = ", ".join(f"{v} {k}" for k, v in result["status"].items() if v)
        print(f"{result['runs']} runs ({counts}) in {out / tbl.RESULTS}")
        for label, b in result["best"].items():
            values = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                               for k, v in b["values"].items())
            print(f"  best {label}: post-slew RMS {1e3 * b['tip_rms_after_slew_m']:.4f} mm "
                  f"(run {b['run_id']}{', ' + values if values else ''})")
    return 0
