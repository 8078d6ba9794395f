"""``flexsim modes``: natural frequencies of the link clamped at a locked hub.

``--model fe`` (default): the FE model beside the analytic uniform beam. ``--model mujoco``: the
MuJoCo chain, from its mass matrix and joint stiffness and, independently, from a
finite-difference linearisation of one step (:mod:`flexsim.chain.linear`). ``--model both``: all of
them, with the chain's per-mode difference from FE in percent.

JSON keys (a contract): ``fe = {omega_rad_s, elements}``, ``analytic_uniform_rad_s``,
``mujoco = {omega_rad_s, fd_omega_rad_s, bodies, tuned, layout}``, and with ``both``
``mujoco_vs_fe_percent`` (100 (omega_chain / omega_FE - 1) per mode).
"""

from __future__ import annotations

import json
import math

from ... import fe
from ...fe import eigen
from ...link import analytic, bare_section
from ..args import config_from_args

HELP = "natural frequencies of the clamped link (hub locked): FE, analytic uniform beam, MuJoCo chain"
N_MODES = 6


def add_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--model", choices=("fe", "mujoco", "both"), default="fe",
                   help="which model's frequencies (default: fe)")
    p.add_argument("--untuned", action="store_true",
                   help="the bar chain without stiffness tuning (overrides chain.tuned)")


def fe_frequencies(cfg, n_modes: int = N_MODES):
    model = fe.assemble(cfg)
    omega, _ = eigen.natural_frequencies(model.M, model.K, n_modes)
    return model, omega


def mujoco_frequencies(cfg, tuned: bool | None, n_modes: int = N_MODES) -> dict:
    """``{omega_rad_s, fd_omega_rad_s, bodies, tuned, layout}`` of the MuJoCo chain, hub locked."""
    from ...chain import build_model, fd_frequencies, mass_matrix_frequencies

    model, info = build_model(cfg, tuned, locked_hub=True)
    n = min(n_modes, info.n_bodies)
    return {"omega_rad_s": mass_matrix_frequencies(model, n).tolist(),
            "fd_omega_rad_s": fd_frequencies(model, n).tolist(),
            "bodies": info.n_bodies, "tuned": info.tuned, "layout": cfg.chain.layout}


def run(args) -> int:
    cfg = config_from_args(args)
    tuned = False if args.untuned else None
    out = {}
    if args.model in ("fe", "both"):
        model, omega = fe_frequencies(cfg)
        out["fe"] = {"omega_rad_s": omega.tolist(), "elements": model.mesh.n_elements}
    bare = bare_section(cfg)
    uniform = analytic.clamped_free_omega(bare.ei_nm2, bare.rho_a_kg_m, cfg.beam.length_m, N_MODES)
    out["analytic_uniform_rad_s"] = uniform.tolist()
    if args.model in ("mujoco", "both"):
        out["mujoco"] = mujoco_frequencies(cfg, tuned)
    if args.model == "both":
        out["mujoco_vs_fe_percent"] = [100.0 * (c / f - 1.0) for c, f in
                                       zip(out["mujoco"]["omega_rad_s"], out["fe"]["omega_rad_s"])]
    if args.json:
        print(json.dumps(out))
        return 0
    _print_table(cfg, out)
    return 0


def _print_table(cfg, out: dict) -> None:
    parts = []
    if "fe" in out:
        parts.append(f"FE with {out['fe']['elements']} Hermite elements")
    if "mujoco" in out:
        mj = out["mujoco"]
        parts.append(f"MuJoCo chain of {mj['bodies']} bodies ({'tuned' if mj['tuned'] else 'untuned'}, "
                     f"layout {mj['layout']}; M: mass matrix, FD: mjd_transitionFD)")
    print(f"Clamped link, hub locked, {len(cfg.patches)} patch(es): " + "; ".join(parts)
          + "; analytic = uniform bare beam")
    cols = [("analytic rad/s", out["analytic_uniform_rad_s"])]
    if "fe" in out:
        cols += [("FE rad/s", out["fe"]["omega_rad_s"])]
    if "mujoco" in out:
        cols += [("chain M rad/s", out["mujoco"]["omega_rad_s"]),
                 ("chain FD rad/s", out["mujoco"]["fd_omega_rad_s"])]
    if "mujoco_vs_fe_percent" in out:
        cols += [("chain-FE %", out["mujoco_vs_fe_percent"])]
    first = out["fe"]["omega_rad_s"] if "fe" in out else out["mujoco"]["omega_rad_s"]
    print(f"{'mode':>4} {'Hz':>9} " + " ".join(f"{name:>15}" for name, _ in cols))
    for k in range(len(first)):
        cells = []
        for name, values in cols:
            v = values[k] if k < len(values) else float("nan")
            cells.append(f"{v:>+15.4f}" if name.endswith("%") else f"{v:>15.5f}")
        print(f"{k + 1:>4} {first[k] / (2 * math.pi):>9.5f} " + " ".join(cells))
