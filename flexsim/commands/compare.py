"""``flexsim compare``: hub-only, L, A and composite slews on both models, a table, figures and
one .rrd holding every run.

Cases (the thesis's Chapter 4): ``hub``, ``A`` and ``composite`` on the configuration given
(defaults: the three-patch layout of Table 4.2); ``L`` on the thesis's L-type layout (one patch
at the tip, ``--l-config``, default ``configs/ltype_tip.toml``), with its own hub-only reference
``hub_ltype`` on that layout, so every PZT case is compared with the hub PD alone on the same
link. The same ``--set`` overrides apply to both layouts.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

from ..cli import L_TYPE_CONFIG, UsageError, config_from_args
from ..config import load
from ..simulate import simulate
from .simulate import add_rrd_arguments

HELP = "run hub/L/A/composite on both models: table, PNG figures (Fig. 4.21 style), one .rrd"


def add_arguments(p) -> None:
    p.add_argument("--out", metavar="DIR", default="out/compare", help="output folder")
    p.add_argument("--models", default="mujoco,fe", help="comma list of mujoco, fe")
    p.add_argument("--l-config", metavar="FILE", default=None,
                   help="configuration of the L-type case ('same': the main one; default: "
                        "configs/ltype_tip.toml)")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="runs in parallel processes (default: up to 2)")
    p.add_argument("--json", action="store_true", help="print the table as one JSON object")
    add_rrd_arguments(p)


def cases(args):
    """[(case, controller, config)] of the comparison."""
    cfg = config_from_args(args)
    if args.l_config == "same":
        l_cfg = cfg
    else:
        path = Path(args.l_config) if args.l_config else L_TYPE_CONFIG
        if not path.exists():
            raise UsageError(f"--l-config {str(path)!r}: no such file (use 'same' for the main "
                             f"configuration)")
        l_cfg = load(path, args.overrides)
    out = [("hub", "hub", cfg), ("A", "A", cfg), ("composite", "composite", cfg)]
    if l_cfg is cfg:
        out.insert(1, ("L", "L", cfg))
    else:
        out[1:1] = [("hub_ltype", "hub", l_cfg), ("L", "L", l_cfg)]
    return cfg, out


def run(args) -> int:
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    bad = [m for m in models if m not in ("mujoco", "fe")]
    if bad or not models:
        raise UsageError(f"--models {args.models!r}: must be a comma list of mujoco, fe")
    cfg, todo = cases(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs}: must be >= 1")
    if not args.log_rate_hz > 0:
        raise UsageError(f"--log-rate-hz {args.log_rate_hz:g}: must be > 0")
    jobs = [(case, controller, c, model) for case, controller, c in todo for model in models]
    results = run_all(jobs, args.jobs)
    table = summarise(results)
    figures = write_figures(results, out)
    from ..rrd import write_rrd

    rrd_path = out / "compare.rrd"
    write_rrd(rrd_path, results, cfg, recording_id=args.recording_id,
              log_rate_hz=args.log_rate_hz, log_all=args.log_all)
    if args.json:
        print(json.dumps({"runs": table, "figures": [str(f) for f in figures],
                          "rrd": str(rrd_path), **agreement(results)}))
    else:
        print(format_table(table))
        ag = agreement(results)
        if ag:
            print(f"MuJoCo vs FE, hub-only slew: RMS difference {100 * ag['hub_rms_diff_rel']:.2f} %"
                  f" of the hub-only peak")
        print(f"figures: {', '.join(str(f) for f in figures)}")
        print(f"recording: {rrd_path} (play it with: rerun --bind 127.0.0.1 {rrd_path})")
    return 0


def _one(job):
    case, controller, c, model = job
    res = simulate(c, controller, model)
    res.case = case
    return res


def run_all(jobs, n_proc: int) -> list:
    """Run every (case, controller, config, model) job, in order, on up to n_proc processes."""
    from tqdm import tqdm

    bar = tqdm(total=len(jobs), desc="compare", unit="run", file=sys.stderr)
    try:
        if n_proc == 1:
            out = []
            for job in jobs:
                out.append(_one(job))
                bar.update()
            return out
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(n_proc) as pool:
            futures = [pool.submit(_one, job) for job in jobs]
            for f in futures:
                f.add_done_callback(lambda _: bar.update())
            return [f.result() for f in futures]
    finally:
        bar.close()


def summarise(results) -> list[dict]:
    """One row per run, with the reduction of the post-slew RMS against the hub-only run on the
    same layout and model."""
    rows = []
    for r in results:
        on_l_layout = r.case in ("L", "hub_ltype") and any(x.case == "hub_ltype" for x in results)
        ref_case = "hub_ltype" if on_l_layout else "hub"
        ref = next((x for x in results if x.case == ref_case and x.model == r.model), None)
        row = r.to_json()
        row["case"] = r.label
        if ref is not None and ref.stable and r.stable and ref.metrics.tip_rms_after_slew_m > 0:
            row["rms_reduction_vs_hub"] = 1.0 - r.metrics.tip_rms_after_slew_m / \
                ref.metrics.tip_rms_after_slew_m
        else:
            row["rms_reduction_vs_hub"] = None
        rows.append(row)
    return rows


def agreement(results) -> dict:
    """RMS of (MuJoCo - FE) tip deflection of the hub-only case, relative to its peak."""
    mj = next((r for r in results if r.case == "hub" and r.model == "mujoco"), None)
    fe = next((r for r in results if r.case == "hub" and r.model == "fe"), None)
    if mj is None or fe is None:
        return {}
    n = min(len(mj.t_s), len(fe.t_s))
    diff = mj.tip_deflection_m[:n] - fe.tip_deflection_m[:n]
    peak = max(mj.metrics.tip_peak_m, fe.metrics.tip_peak_m)
    return {"hub_rms_diff_rel": float(np.sqrt(np.mean(diff**2)) / peak)}


def write_figures(results, out: Path) -> list[Path]:
    from .. import plots

    figs = [plots.tip_deflections(results, out / "tip_deflections.png")]
    for case in dict.fromkeys(r.label for r in results):
        if any(r.label == case and r.controller != "hub" for r in results):
            figs.append(plots.voltages(results, out / f"voltages_{case}.png", case))
    mj = next((r for r in results if r.case == "hub" and r.model == "mujoco"), None)
    fe = next((r for r in results if r.case == "hub" and r.model == "fe"), None)
    if mj is not None and fe is not None:
        figs.append(plots.model_agreement(mj, fe, out / "mujoco_vs_fe_hub.png"))
    return figs


def format_table(rows) -> str:
    head = (f"{'case':<10} {'model':<7} {'peak mm':>8} {'RMS after mm':>12} {'vs hub':>7} "
            f"{'settle s':>8} {'max |V| per patch':<22} stable")
    lines = [head]
    for r in rows:
        red = r["rms_reduction_vs_hub"]
        settle = r["settling_time_s"]
        rms = r["tip_rms_after_slew_m"]
        lines.append(
            f"{r['case']:<10} {r['model']:<7} {1e3 * r['tip_peak_m']:>8.3f} "
            f"{(1e3 * rms if rms is not None else float('nan')):>12.3f} "
            f"{(f'{100 * red:+.1f}%' if red is not None else '-'):>7} "
            f"{(f'{settle:.2f}' if settle is not None else 'never'):>8} "
            f"{', '.join(f'{v:.1f}' for v in r['max_voltage_v']) or '-':<22} {r['stable']}")
    return "\n".join(lines)
