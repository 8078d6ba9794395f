"""``flexsim linearize``: the linearised plant as A, B, C, D with names, in an ``.npz`` that
:func:`flexsim.linear.load` reads back as a python-control ``StateSpace``.

JSON keys (a contract): ``model``, ``controller`` (null: PZT loop open), ``file``, ``n_states``,
``inputs``, ``outputs`` (names), ``poles`` (every pole as ``[re, im]``, 1/s), ``stable``,
``modes`` (the first oscillatory poles: ``frequency_hz``, ``damping_ratio``, ``pole``).
"""

from __future__ import annotations

import json

import numpy as np

from ... import linear
from ...run.simulate import ALL_CONTROLLERS, law_for
from ..args import config_from_args

HELP = "the linearised plant (hub PD closed, PZT law optional) as A, B, C, D in an .npz"
N_MODES = 6


def add_arguments(p) -> None:
    p.add_argument("--model", choices=linear.MODELS, default="fe",
                   help="fe: the FE model in sim.fe_modes clamped modes; mujoco: the chain "
                        "linearised about rest with MuJoCo's derivatives (default: fe)")
    p.add_argument("--controller", choices=ALL_CONTROLLERS, default=None,
                   help="close the PZT loop with this law (default: open)")
    p.add_argument("--out", metavar="FILE", required=True, help="the .npz to write")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args) -> int:
    cfg = config_from_args(args, args.controller)
    law = None if args.controller is None else law_for(cfg, args.controller)
    G = linear.plant(cfg, args.model, law)
    path = linear.save(args.out, G, model=args.model, controller=args.controller or "")
    poles = np.asarray(G.poles(), complex)
    modes = linear.oscillatory_modes(G, N_MODES)
    out = {"model": args.model, "controller": args.controller, "file": str(path),
           "n_states": G.nstates, "inputs": list(G.input_labels),
           "outputs": list(G.output_labels),
           "poles": [[float(z.real), float(z.imag)] for z in poles],
           "stable": bool(np.all(poles.real < 0)), "modes": modes}
    if args.json:
        print(json.dumps(out))
        return 0
    loop = f"PZT law {args.controller}" if args.controller else "PZT loop open"
    print(f"{args.model} plant, hub PD closed, {loop}: {G.nstates} states, "
          f"inputs {', '.join(out['inputs'])}; outputs {', '.join(out['outputs'])}")
    print(f"{'mode':>4} {'Hz':>10} {'zeta':>10}")
    for k, m in enumerate(modes):
        print(f"{k + 1:>4} {m['frequency_hz']:>10.4f} {m['damping_ratio']:>10.2e}")
    print(f"{'stable' if out['stable'] else 'UNSTABLE'}; written: {path} "
          f"(read it with flexsim.linear.load)")
    return 0
