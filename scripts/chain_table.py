"""The MuJoCo chain beside FE: frequency table, A-type damping, integrator study, release test.

    .venv/bin/python scripts/chain_table.py            # print, and write docs/chain.md blocks,
                                                       # the README block, docs/chain_release.png,
                                                       # docs/chain_scene.png (needs EGL)
    .venv/bin/python scripts/chain_table.py --check    # exit 1 if a written block is stale

Deterministic blocks (checked by tests/test_readme.py): ``chain-table`` (README.md and
docs/chain.md) and ``chain-damping`` (docs/chain.md). The integrator study (``chain-integrators``)
includes wall-clock step times, so it is written but never checked.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import _docs

import numpy as np


from flexsim._mujoco import mujoco  # noqa: E402
from tqdm import tqdm  # noqa: E402

from flexsim.link import analytic  # noqa: E402
from flexsim import chain  # noqa: E402
from flexsim.chain import tuning as chain_tuning  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim.analysis import crosscheck  # noqa: E402
from flexsim import fe  # noqa: E402
from flexsim.link import bare_section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BODIES = (10, 20, 40, 80)
FE_MODES = (10, 40, 80)  # modal truncations shown beside the chain (fixed, not sim.fe_modes)
N_MODES = 6


def _cfg(*overrides):
    return config.load(overrides=list(overrides))


def _pct(x: float) -> str:
    """A relative difference in percent, 3 decimals; below 0.0005% printed as 0.000."""
    return "0.000" if abs(x) < 5e-6 else f"{100 * x:+.3f}"


def table() -> str:
    """Analytic (uniform bare beam), FE, and the chain's error vs FE, untuned and tuned."""
    cfg = _cfg()
    fe_w = fe.clamped_frequencies(cfg, N_MODES)
    bare = bare_section(cfg)
    uni = analytic.clamped_free_omega(bare.ei_nm2, bare.rho_a_kg_m, cfg.beam.length_m, N_MODES)
    head = "| | " + " | ".join(f"mode {k + 1}" for k in range(N_MODES)) + " |"
    rule = "|---|" + "---:|" * N_MODES
    rows = [head, rule,
            "| analytic, uniform bare beam (rad/s) | " + " | ".join(f"{w:.4f}" for w in uni) + " |",
            f"| FE, {fe.assemble(cfg).mesh.n_elements} Hermite elements (rad/s) | "
            + " | ".join(f"{w:.4f}" for w in fe_w) + " |"]
    other = "nodes" if cfg.chain.layout == "midpoints" else "midpoints"
    for layout, n in [(cfg.chain.layout, n) for n in BODIES] + [(other, cfg.sim.bodies)]:
        c = _cfg(f"sim.bodies={n}", f'chain.layout="{layout}"')
        for tuned in (False, True):
            w = chain.chain_frequencies(c, N_MODES, tuned=tuned)
            k = min(c.chain.tune_modes, n // 3)
            label = f"chain `{layout}` N = {n}, " + (f"tuned ({k} modes)" if tuned else "untuned")
            rows.append(f"| {label}: chain/FE - 1 (%) | "
                        + " | ".join(_pct(a / b - 1) for a, b in zip(w, fe_w)) + " |")
    return ("Clamped link, hub locked, default patches; `chain.layout` in backquotes. Chain "
            "frequencies from MuJoCo's mass matrix and joint stiffness (`flexsim modes --model "
            "both`); made by `scripts/chain_table.py`.\n\n" + "\n".join(rows))


def damping() -> str:
    """Decay rates of modes 1-3 under feedback: chain (both layouts) and a truncated FE model
    against the FE model on all its DOFs."""
    cfg = _cfg()
    rows = ["| feedback | model | a_1 vs FE | a_2 | a_3 |", "|---|---|---:|---:|---:|"]
    ref = {}

    def row(law, name, a):
        rows.append(f"| {law} | {name} | "
                    + " | ".join(f"{100 * (x / y - 1):+.1f}%" for x, y in zip(a, ref[law])) + " |")

    for law in ("A-type", "composite"):
        a_only = law == "A-type"
        ref[law] = crosscheck.fe_feedback_rates(cfg, 3, a_type_only=a_only)
        for layout in ("nodes", "midpoints"):
            for n in (20, 40):
                c = _cfg(f"sim.bodies={n}")
                par = chain.chain_params(c, layout=layout)
                # A-type through MuJoCo's actuator path (FD linearisation); composite linear.
                a = (crosscheck.chain_a_type_rates(c, 3, par) if a_only
                     else crosscheck.chain_feedback_rates(c, 3, par))
                row(law, f"chain `{layout}`, N = {n}", a)
        for n_fe in FE_MODES:
            row(law, f"FE on its first {n_fe} clamped modes (as with `sim.fe_modes`)",
                crosscheck.fe_feedback_rates(cfg, 3, fe_modes=n_fe, a_type_only=a_only))
    head = "; ".join(f"{law}: " + ", ".join(f"a_{k + 1} = {v:.5f}" for k, v in enumerate(r))
                     for law, r in ref.items())
    return ("Decay rates a_k (1/s) of modes 1-3, hub locked, Table 4.2's gains (A-type: k_L = 0), "
            f"relative to the FE model on all its DOFs ({head}). A-type chain rates come from "
            "MuJoCo's FD linearisation with the actuator velocity terms, composite ones from "
            "MuJoCo's mass matrix with the chain's linear feedback matrix. Made by "
            "`scripts/chain_table.py`.\n\n" + "\n".join(rows))


def facts() -> str:
    """Segment lengths, what the tuning changed, and the free-hub frequencies (default chain)."""
    lines = []
    for layout in ("nodes", "midpoints"):
        cfg = _cfg(f'chain.layout="{layout}"')
        untuned = chain.chain_params(cfg, tuned=False)
        tuned = chain.chain_params(cfg)
        seg = np.diff(tuned.nodes_m)
        ratio = tuned.stiffness_nm_per_rad / untuned.stiffness_nm_per_rad
        frozen = chain.patch_hinges(cfg, tuned.nodes_m)
        lines += [f"- `{layout}`: segment lengths (N = {cfg.sim.bodies}) {1e3 * seg.min():.1f} .. "
                  f"{1e3 * seg.max():.1f} mm (nominal {1e3 * cfg.beam.length_m / cfg.sim.bodies:.1f}"
                  f" mm); tuning ({len(tuned.tune_residual)} modes) changed the hinge stiffnesses"
                  f" by {100 * (ratio.min() - 1):+.1f}% .. {100 * (ratio.max() - 1):+.1f}%, "
                  f"{int(frozen.sum())} hinges wholly inside patches kept; residual "
                  f"{np.max(np.abs(tuned.tune_residual)):.1e}"]
        lines.append(f"- `{layout}`: " + _tendon_facts(cfg, tuned))
        tip = _cfg(f'chain.layout="{layout}"', "patches=[{start_m=0.95}]")
        lines.append(f"- `{layout}`, a single patch at the free end: "
                     + _tendon_facts(tip, chain.chain_params(tip)))
        for name, t in (("untuned", False), ("tuned", True)):
            c, f = crosscheck.free_hub_frequencies(cfg, 4, tuned=t)
            lines.append(f"- `{layout}`, hub free (no PD), {name}: flexible modes 1-4 chain/FE - 1"
                         " = " + ", ".join(f"{100 * (a / b - 1):+.2f}%" for a, b in zip(c, f)))
    return "Made by `scripts/chain_table.py`.\n\n" + "\n".join(lines)


def _tendon_facts(cfg, par) -> str:
    """Tendon weights of patch 1 and its local compliance sum_j w_j^2 / k_j (the tendon's static
    stretch per unit tendon force) relative to the FE patch's l_p / EI_p."""
    from flexsim.link import patch_section

    w = par.patch_weights[0]
    on = np.nonzero(w)[0]
    local = np.sum(w[on] ** 2 / par.stiffness_nm_per_rad[on])
    fe_local = cfg.pzt.length_m / patch_section(cfg).ei_nm2
    return (f"patch 1 tendon weights {', '.join(f'{x:.3f}' for x in w[on])}; its local "
            f"compliance is {local / fe_local:.2f} of the FE patch's")


def _energy_run(integrator: str, h: float, seconds: float = 20.0, a_type: bool = False):
    cfg = _cfg(f'chain.integrator="{integrator}"', f"sim.timestep_s={h}")
    model, info = chain.build_model(cfg, locked_hub=a_type)
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    sig = chain.ChainSignals(model)
    if a_type:
        model.actuator_biasprm[sig.pzt_actuator_ids, 2] = \
            [-p.k_A / info.moment_constant_nm_per_v for p in cfg.patches]
    else:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    data = mujoco.MjData(model)
    x = info.params.nodes_m[:-1]
    q0 = (cfg.beam.length_m - x) / info.params.stiffness_nm_per_rad
    data.qpos[sig.hinge_qpos] = q0 * 0.02 / np.sum(q0 * (cfg.beam.length_m - x))
    mujoco.mj_forward(model, data)
    e0 = data.energy.sum()
    n = int(round(seconds / h))
    worst, t0 = 0.0, time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
        worst = max(worst, abs(data.energy.sum() - e0) / e0)
        if not np.isfinite(data.qacc).all() or data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            return None, None, (time.perf_counter() - t0) / n
    mujoco.mj_forward(model, data)
    return worst, data.energy.sum() / e0 - 1.0, (time.perf_counter() - t0) / n


def integrators() -> str:
    cfg = _cfg()
    par = chain.chain_params(cfg)
    M = chain_tuning.chain_mass_matrix(par.nodes_m, par.inertia)
    w_max = chain_tuning.chain_modes(M, par.stiffness_nm_per_rad, cfg.sim.bodies)[0][-1]
    cases = [(i, h, a) for a in (False, True) for i in ("implicitfast", "Euler", "discrete", "RK4")
             for h in (5e-4, 1e-3, 1.2e-3)]
    rows = ["| run | integrator | h (s) | max abs(E/E0 - 1) | E(20 s)/E0 - 1 | step (us) |",
            "|---|---|---:|---:|---:|---:|"]
    for integ, h, a in tqdm(cases, desc="integrator study", file=sys.stderr):
        worst, final, step = _energy_run(integ, h, a_type=a)
        run = "A-type k_A, hub locked" if a else "undamped, free hub"
        if worst is None:
            rows.append(f"| {run} | {integ} | {h:g} | unstable | unstable | - |")
        else:
            rows.append(f"| {run} | {integ} | {h:g} | {worst:.2e} | {final:+.2e} | {1e6 * step:.0f} |")
    bound = _energy_bound(cfg)
    return (f"Default chain (N = {cfg.sim.bodies}, tuned): omega_max = {w_max:.0f} rad/s "
            f"(hub locked), so explicit joint springs need h < 2/omega_max = "
            f"{2 / w_max * 1e3:.2f} ms, {2 / w_max / cfg.sim.timestep_s:.1f} times the default "
            "step. 20 s from a 2 cm static tip deflection. Step times are "
            "wall clock on the machine that ran `scripts/chain_table.py` (indicative only). "
            f"Symplectic bound on max abs(E/E0 - 1) for the undamped run at h = "
            f"{cfg.sim.timestep_s:g} s: sum_k s_k h omega_k = {bound:.2e}.\n\n"
            + "\n".join(rows))


def _energy_bound(cfg) -> float:
    """sum_k s_k h omega_k over the free-hub modes of the 2 cm static shape (see docs)."""
    import scipy.linalg

    model, info = chain.build_model(cfg)
    sig = chain.ChainSignals(model)
    data = mujoco.MjData(model)
    x = info.params.nodes_m[:-1]
    q0 = (cfg.beam.length_m - x) / info.params.stiffness_nm_per_rad
    data.qpos[sig.hinge_qpos] = q0 * 0.02 / np.sum(q0 * (cfg.beam.length_m - x))
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    w2, phi = scipy.linalg.eigh(np.diag(model.jnt_stiffness), full)
    share = 0.5 * w2 * (phi.T @ full @ data.qpos) ** 2
    return float(np.sum(share / share.sum() * cfg.sim.timestep_s * np.sqrt(np.clip(w2, 0, None))))


def release_figure(path: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = _cfg()
    tuned = crosscheck.release_test(cfg, tuned=True, progress=True)
    untuned = crosscheck.release_test(cfg, tuned=False, progress=True)
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax[0].plot(tuned.t_s, 1e3 * tuned.fe_tip_m, "k", lw=1.5, label="FE (all modes)")
    ax[0].plot(tuned.t_s, 1e3 * tuned.chain_tip_m, "C1--", lw=1, label="MuJoCo chain, tuned")
    ax[0].set_ylabel("tip deflection (mm)")
    ax[0].legend(loc="upper right")
    ax[1].plot(untuned.t_s, 1e6 * (untuned.chain_tip_m - untuned.fe_tip_m), "C0", lw=0.8,
               label="untuned - FE")
    ax[1].plot(tuned.t_s, 1e6 * (tuned.chain_tip_m - tuned.fe_tip_m), "C1", lw=0.8,
               label="tuned - FE")
    ax[1].set_ylabel("difference (um)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper left")
    fig.suptitle(f"Release from the FE static shape under a tip load (hub locked, "
                 f"N = {cfg.sim.bodies}, h = {cfg.sim.timestep_s:g} s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    lines = ["| chain | RMS(chain - FE) / RMS(FE) | first-mode period chain/FE - 1 |",
             "|---|---:|---:|"]
    for name, r in (("untuned", untuned), ("tuned", tuned)):
        lines.append(f"| {name} | {100 * r.rms_rel:.2f}% | {r.period_rel:+.1e} |")
    return (f"Tip released from 5 mm, 10 s, FE period {tuned.period_fe_s:.4f} s. Figure: "
            f"`docs/{path.name}`. Made by `scripts/chain_table.py`.\n\n" + "\n".join(lines))


def scene_figure(path: Path) -> None:
    """Offscreen render (EGL) of mjcf/scene.xml, the chain bent into its first clamped mode
    (tip at 25 cm, for visibility), PZT patches in orange."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / "scene.xml"))
    data = mujoco.MjData(model)
    sig = chain.ChainSignals(model)
    par = chain.chain_params(config.defaults())
    M = chain_tuning.chain_mass_matrix(par.nodes_m, par.inertia)
    _, phi = chain_tuning.chain_modes(M, par.stiffness_nm_per_rad, 1)
    shape = phi[:, 0] / np.sum(phi[:, 0] * (par.nodes_m[-1] - par.nodes_m[:-1]))
    data.qpos[sig.hinge_qpos] = 0.25 * shape
    mujoco.mj_forward(model, data)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = [0.5, 0.08, 0.0]
    cam.distance, cam.azimuth, cam.elevation = 1.2, -90.0, -60.0
    with mujoco.Renderer(model, 420, 720) as renderer:
        renderer.update_scene(data, camera=cam)
        plt.imsave(path, renderer.render())


DETERMINISTIC = {"chain-table": table, "chain-damping": damping, "chain-facts": facts}


def check() -> int:
    blocks = {name: f() for name, f in DETERMINISTIC.items()}
    bad = (_docs.stale(ROOT / "README.md", {"chain-table": blocks["chain-table"]})
           + _docs.stale(ROOT / "docs" / "chain.md", blocks))
    if bad:
        print("stale: " + ", ".join(bad) + " (run scripts/chain_table.py)", file=sys.stderr)
        return 1
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if a deterministic block is stale")
    args = ap.parse_args()
    if args.check:
        return check()
    blocks = {name: f() for name, f in DETERMINISTIC.items()}
    blocks["chain-integrators"] = integrators()
    blocks["chain-release"] = release_figure(ROOT / "docs" / "chain_release.png")
    scene_figure(ROOT / "docs" / "chain_scene.png")
    for name, body in blocks.items():
        print(f"## {name}\n{body}\n")
    _docs.write(ROOT / "docs" / "chain.md", blocks)
    _docs.write(ROOT / "README.md", {"chain-table": blocks["chain-table"]})
    return 0


if __name__ == "__main__":
    sys.exit(main())
