"""``flexsim compare``: hub-only, L, A and composite slews on both models, a table, figures and
one .rrd holding every run.

Cases (the thesis's Chapter 4): ``hub``, ``A`` and ``composite`` on the configuration given
(defaults: the three-patch layout of Table 4.2); ``L`` on the thesis's L-type layout (one patch
at the tip, ``--l-config``, default the preset ``ltype_tip``), with its own hub-only reference
``hub_ltype`` on that layout, so every PZT case is compared with the hub PD alone on the same
link. The same ``--set`` overrides apply to both layouts.
"""

from __future__ import annotations

import json
import os
import sys

from ...analysis import comparison
from ...config import load
from ...output.files import check_file, check_folder
from ...run.simulate import ALL_CONTROLLERS, check_run, law_for
from ..args import L_TYPE_PRESET, UsageError, config_from_args
from .simulate import add_rrd_arguments

HELP = "run hub/L/A/composite on both models: table, PNG figures (Fig. 4.21 style), one .rrd"


def add_arguments(p) -> None:
    p.add_argument("--out", metavar="DIR", default="out/compare", help="output folder")
    p.add_argument("--models", default="mujoco,fe", help="comma list of mujoco, fe")
    p.add_argument("--controllers", default="hub,L,A,composite", metavar="C[,C...]",
                   help="comma list of the laws to compare (default hub,L,A,composite; the "
                        "optimal baselines lqr, lqr_vmax, lqg may be added; hub always runs)")
    p.add_argument("--l-config", metavar="FILE", default=None,
                   help="configuration of the L-type case, a file or a preset's name ('same': "
                        "the main one; default: the preset ltype_tip)")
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
        l_cfg = load(args.l_config or L_TYPE_PRESET, args.overrides)
    names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    bad = [c for c in names if c not in ALL_CONTROLLERS]
    if bad or not names:
        raise UsageError(f"--controllers {args.controllers!r}: must be a comma list of "
                         f"{', '.join(ALL_CONTROLLERS)}")
    return cfg, comparison.cases(cfg, l_cfg, names)


def run(args) -> int:
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    bad = [m for m in models if m not in ("mujoco", "fe")]
    if bad or not models:
        raise UsageError(f"--models {args.models!r}: must be a comma list of mujoco, fe")
    cfg, todo = cases(args)
    if args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs}: must be >= 1")
    if not args.log_rate_hz > 0:
        raise UsageError(f"--log-rate-hz {args.log_rate_hz:g}: must be > 0")
    jobs = [(case, controller, c, model) for case, controller, c in todo for model in models]
    for _, controller, c, model in jobs:  # refuse a run that cannot go before any has run
        check_run(c, law_for(c, controller), model)
    out = check_folder(args.out, "--out")  # before the runs, not after them
    rrd_path = check_file(out / "compare.rrd", "--out")
    results = comparison.run_all(jobs, args.jobs)
    table = comparison.summarise(results)
    from ...output.figures.slew import comparison_figures
    from ...output.rerun import write_rrd

    figures = comparison_figures(results, out)
    write_rrd(rrd_path, results, cfg, recording_id=args.recording_id,
              log_rate_hz=args.log_rate_hz, log_all=args.log_all)
    if args.json:
        print(json.dumps({"runs": table, "figures": [str(f) for f in figures],
                          "rrd": str(rrd_path), **comparison.agreement(results)}))
    else:
        print(format_table(table))
        ag = comparison.agreement(results)
        if ag:
            print(f"MuJoCo vs FE, hub-only slew: RMS difference {100 * ag['hub_rms_diff_rel']:.2f} %"
                  f" of the hub-only peak")
        print(f"figures: {', '.join(str(f) for f in figures)}")
        print(f"recording: {rrd_path} (play it with: rerun --bind 127.0.0.1 {rrd_path})")
    unstable = [f"{r.label} ({r.model})" for r in results if not r.stable]
    if unstable:  # written and shown, but not a success
        print(f"flexsim compare: not stable: {', '.join(unstable)} (the table says why)",
              file=sys.stderr)
        return 1
    return 0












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
