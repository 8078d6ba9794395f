"""``flexsim bode``: Bode figures of the tip deflection per hub input and per patch voltage,
FE and MuJoCo chain on one figure, PZT loop open and closed, with sine-sweep points of the
nonlinear MuJoCo run on top (:mod:`flexsim.analysis.frequency`).

Writes ``DIR/bode_<input>.png`` per input and ``DIR/bode.json``; JSON keys (a contract):
``controller``, ``models``, ``figures``, ``sweeps`` (per input and loop: ``input``,
``controller``, ``frequency_hz``, ``gain_abs``, ``linear_gain_abs``, ``rel_error``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from controllers import CONTROLLERS

from ... import linear
from ...analysis.frequency import responses, sine_sweep
from ..args import UsageError, config_from_args

HELP = "Bode figures of the linearised plants (FE and chain, open and closed) with a sine-sweep check"


def add_arguments(p) -> None:
    p.add_argument("--model", default="fe,mujoco", metavar="M[,M]",
                   help="comma-separated models: fe, mujoco (default: both)")
    p.add_argument("--controller", choices=CONTROLLERS, default="composite",
                   help="the PZT law of the closed loop (default: composite)")
    p.add_argument("--out", metavar="DIR", required=True, help="folder for the PNGs and bode.json")
    p.add_argument("--no-sweep", action="store_true", help="skip the sine sweeps of the MuJoCo run")
    p.add_argument("--json", action="store_true", help="print bode.json's object on stdout")


def run(args) -> int:
    models = [m.strip() for m in args.model.split(",") if m.strip()]
    bad = [m for m in models if m not in linear.MODELS]
    if bad or not models:
        raise UsageError(f"--model {args.model!r}: must be a comma-separated list of "
                         f"{', '.join(linear.MODELS)}")
    cfg = config_from_args(args, args.controller)
    from ...output.figures.bode import bode

    out = Path(args.out)
    r_open = responses(cfg, models)
    r_closed = responses(cfg, models, args.controller) if args.controller != "hub" else None
    mode_hz = [m["frequency_hz"] for m in linear.oscillatory_modes(linear.plant(cfg, models[0]), 8)]
    sweep_ok = "mujoco" in models and not args.no_sweep and cfg.maneuver.mode == "pd"
    figures, sweeps = [], []
    for name in r_open["inputs"]:
        these = []
        if sweep_ok:
            for ctl in (None, args.controller if r_closed else None)[: 2 if r_closed else 1]:
                print(f"flexsim bode: sine sweep on {name} ({ctl or 'open'})", file=sys.stderr)
                these.append(sine_sweep(cfg, name, controller=ctl))
        figures.append(str(bode({"open": r_open, "closed": r_closed}, out / f"bode_{name}.png",
                                input_name=name, controller=args.controller, sweeps=these,
                                mode_hz=mode_hz)))
        sweeps += these
    data = {"controller": args.controller, "models": models, "figures": figures,
            "sweeps": [{"input": s.input, "controller": s.controller,
                        "frequency_hz": s.frequency_hz.tolist(),
                        "gain_abs": np.abs(s.gain).tolist(),
                        "linear_gain_abs": np.abs(s.linear_gain).tolist(),
                        "rel_error": (np.abs(s.gain) / np.abs(s.linear_gain) - 1).tolist()}
                       for s in sweeps]}
    (out / "bode.json").write_text(json.dumps(data, indent=1))
    if args.json:
        print(json.dumps(data))
        return 0
    for f in figures:
        print(f"figure: {f}")
    for s in data["sweeps"]:
        worst = max(abs(e) for e in s["rel_error"])
        print(f"sweep {s['input']} ({s['controller'] or 'open'}): |G| of the nonlinear run vs "
              f"the chain's plant, worst {100 * worst:.2f} % at {len(s['rel_error'])} frequencies")
    return 0
