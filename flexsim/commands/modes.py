"""``flexsim modes``: natural frequencies of the link clamped at a locked hub."""

from __future__ import annotations

import json
import math

from .. import analytic, eigen, fe
from ..cli import config_from_args
from ..section import bare_section

HELP = "natural frequencies of the clamped link (hub locked), FE beside the analytic uniform beam"
N_MODES = 6


def add_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def fe_frequencies(cfg, n_modes: int = N_MODES):
    model = fe.assemble(cfg)
    omega, _ = eigen.natural_frequencies(model.M, model.K, n_modes)
    return model, omega


def run(args) -> int:
    cfg = config_from_args(args)
    model, omega = fe_frequencies(cfg)
    bare = bare_section(cfg)
    uniform = analytic.clamped_free_omega(bare.ei_nm2, bare.rho_a_kg_m, cfg.beam.length_m, N_MODES)
    if args.json:
        print(json.dumps({
            "fe": {"omega_rad_s": omega.tolist(), "elements": model.mesh.n_elements},
            "analytic_uniform_rad_s": uniform.tolist(),
        }))
        return 0
    print(f"Clamped link, hub locked: FE with {model.mesh.n_elements} Hermite elements, "
          f"{len(cfg.patches)} patch(es); analytic = uniform bare beam")
    print(f"{'mode':>4} {'FE rad/s':>12} {'FE Hz':>10} {'analytic rad/s':>15} {'analytic Hz':>12}")
    for k, (w, wa) in enumerate(zip(omega, uniform), 1):
        print(f"{k:>4} {w:>12.5f} {w / (2 * math.pi):>10.5f} {wa:>15.5f} {wa / (2 * math.pi):>12.5f}")
    return 0
