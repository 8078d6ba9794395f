"""``flexsim simulate``: one slew on the MuJoCo chain or the FE model, with metrics."""

from __future__ import annotations

import json
import sys

from controllers import CONTROLLERS

from ...run.simulate import MODELS, SCENARIOS, simulate
from ..args import UsageError, config_from_args

HELP = "simulate one slew (hub PD + PZT control) and print its metrics"


def add_arguments(p) -> None:
    p.add_argument("--controller", choices=CONTROLLERS, default="composite",
                   help="PZT law: hub (hub PD only), L (2.45), A (2.43), composite (2.47); "
                        "without --config, L runs the thesis's L-type case (the preset ltype_tip; "
                        "with --scenario experiment the three patches, as in section 5.3)")
    p.add_argument("--model", choices=MODELS, default="mujoco", help="MuJoCo chain or FE model")
    p.add_argument("--scenario", choices=SCENARIOS, default="ideal",
                   help="ideal: continuous feedback of the true signals; experiment: the 22 s slew "
                        "under the sampled ShapeTape chain, amplifier and motor limits "
                        "(section 5.2, [sensing] and [actuation]; MuJoCo only)")
    p.add_argument("--rrd", metavar="PATH", help="write a Rerun recording of the run")
    p.add_argument("--csv", metavar="PATH", help="write the time series as CSV (header row)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args) -> int:
    # Ideal scenario: L alone is Table 4.2's tip-patch case. The experiment drove the three
    # patches with the L-type law (section 5.3), so that scenario keeps the configuration given.
    cfg = config_from_args(args, args.controller if args.scenario == "ideal" else None)
    if args.scenario == "experiment" and args.model != "mujoco":
        raise UsageError(f"--scenario experiment needs --model mujoco, not {args.model!r}")
    res = simulate(cfg, args.controller, args.model, scenario=args.scenario,
                   progress=not args.json or sys.stderr.isatty())
    if args.csv:
        res.write_csv(args.csv)
    if args.rrd:
        from ...output.rerun import write_rrd

        write_rrd(args.rrd, [res], cfg)
    if args.json:
        print(json.dumps(res.to_json()))
    else:
        print(summary(res))
        if args.csv:
            print(f"series: {args.csv}")
        if args.rrd:
            print(f"recording: {args.rrd} (play it with: rerun {args.rrd})")
    if not res.stable:
        print(f"flexsim simulate: {res.message}", file=sys.stderr)
        return 1
    return 0


def summary(res) -> str:
    m = res.metrics
    settle = "never (outside the band at the end)" if m.settling_time_s is None \
        else f"{m.settling_time_s:.2f} s"
    volts = ", ".join(f"{v:.1f}" for v in m.max_voltage_v) or "none"
    return "\n".join([
        f"{res.model} model, controller {res.controller}: {res.t_s[-1]:.2f} of "
        f"{res.duration_s:g} s at h = {res.timestep_s:g} s, "
        + ("stable" if res.stable else "NOT STABLE"),
        f"  tip peak {1e3 * m.tip_peak_m:.3f} mm; after the slew (t >= {m.slew_end_s:g} s): "
        f"peak {1e3 * m.tip_peak_after_slew_m:.3f} mm, RMS {1e3 * m.tip_rms_after_slew_m:.3f} mm",
        f"  settling into +-{1e3 * m.settle_band_m:g} mm: {settle}",
        f"  max |V| per patch: {volts} V",
    ])
