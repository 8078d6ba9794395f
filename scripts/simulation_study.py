"""Writes docs/simulation.md: profile choice, window length, FE truncation, step convergence,
controller ordering vs the thesis, MuJoCo vs FE, real-time factors. Every number in that file
comes from this script (about 3-4 minutes on one core).

    .venv/bin/python scripts/simulation_study.py [--quick]

``--quick`` skips the step-convergence and real-time sections (for a look at the rest).
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
from contextlib import redirect_stdout
from dataclasses import replace
from pathlib import Path


import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from controllers import PztFeedback  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim.fe import eigen  # noqa: E402
from flexsim import fe  # noqa: E402
from flexsim.fe.modal import Modal  # noqa: E402
from flexsim.fe.slewing import slewing_eigenvalues  # noqa: E402
from flexsim.output.figures import slew as plots  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "simulation.md"
FIG = ROOT / "docs" / "figures" / "simulation"
L_CONFIG = "ltype_tip"  # the preset (flexsim/config/presets/ltype_tip.toml)
CASES = [("hub", "hub", None), ("hub_ltype", "hub", L_CONFIG), ("L", "L", L_CONFIG),
         ("L_3patch", "L", None), ("A", "A", None), ("composite", "composite", None)]


def mm(x):
    return "-" if x is None or not np.isfinite(x) else f"{1e3 * x:.3f}"


def slewing_eigen(cfg, controller):
    """The first 3 flexible modes' eigenvalues of the linearised slewing system
    (:func:`flexsim.fe.slewing.slewing_eigenvalues`) and the largest real part of all."""
    lam = slewing_eigenvalues(cfg, PztFeedback.from_config(cfg, controller))
    osc = lam[lam.imag > 1e-6]
    osc = osc[np.argsort(osc.imag)]
    return osc[:3], float(lam.real.max())


def section_profiles(out):
    cfg0 = config.load()
    rows = []
    for prof in tqdm(("quintic", "cycloidal", "trapezoid"), desc="profiles", file=sys.stderr):
        cfg = replace(cfg0, maneuver=replace(cfg0.maneuver, profile=prof))
        r = simulate(cfg, "hub", "fe")
        rows.append((prof, r.metrics.tip_peak_m, r.metrics.tip_rms_after_slew_m,
                     float(np.abs(r.hub_torque_nm).max())))
    out.append("## Default profile: quintic\n")
    out.append("Figure 4.1 (the thesis's profile) is not in our copy. Candidates for the 30 deg, "
               "12 s rest-to-rest slew, hub PD only, FE model, default window "
               f"({cfg0.sim.duration_s:g} s):\n")
    out.append("| profile | tip peak (mm) | tip RMS after the slew (mm) | peak hub torque (N m) |")
    out.append("|---|---|---|---|")
    for p, pk, rms, tq in rows:
        out.append(f"| {p} | {mm(pk)} | {mm(rms)} | {tq:.4f} |")
    best = min(rows, key=lambda r: r[2])[0]
    out.append("")
    sweep = []
    for T in tqdm((10.0, 11.0, 12.0, 13.0, 14.0), desc="rise times", file=sys.stderr):
        row = [T]
        for prof in ("quintic", "cycloidal"):
            cfg = replace(cfg0, maneuver=replace(cfg0.maneuver, profile=prof, rise_time_s=T),
                          sim=replace(cfg0.sim, duration_s=T + 16.0))
            row.append(simulate(cfg, "hub", "fe").metrics.tip_rms_after_slew_m)
        sweep.append(row)
    out.append(f"Lowest residual vibration at 12 s: **{best}**. But the ranking of the two smooth "
               "profiles depends on where the first mode (period 3.3 s) falls in each profile's "
               "spectrum, i.e. on the rise time (hub only, FE, window = rise time + 16 s):\n")
    out.append("| rise time (s) | quintic RMS after (mm) | cycloidal RMS after (mm) |")
    out.append("|---|---|---|")
    for T, q, c in sweep:
        out.append(f"| {T:g} | {mm(q)} | {mm(c)} |")
    out.append("")
    out.append(
        "Neither smooth profile is uniformly better; both have zero rate and acceleration at "
        "the ends (the trapezoid's acceleration jumps, and it leaves 2-3 times the residual "
        "vibration). flexsim keeps the **quintic** as the default: the textbook smooth "
        "rest-to-rest profile, reproducible without Figure 4.1, and not tuned to the beam "
        "(choosing the profile that happens to minimise the residual at 12 s would flatter "
        "the hub-only baseline). Choose another with `--set maneuver.profile=...` or give "
        "samples (`profile = \"table\"`, CSV `t_s,theta_rad`).\n")


def section_window(out):
    out.append("## Window length: why 40 s\n")
    out.append("Eigenvalues `a + i b` (1/s, rad/s) of the first three flexible modes of the "
               "linearised slewing system (free hub under the PD (2.39), the FE model's "
               "`sim.fe_modes` clamped modes, PZT law unsaturated); `tau_1 = -1/a_1` is the "
               "first mode's decay time:\n")
    taus = {}
    out.append("| layout | controller | mode 1 | mode 2 | mode 3 | tau_1 (s) | max Re (1/s) |")
    out.append("|---|---|---|---|---|---|---|")
    for name, path, ctrls in (("three patches (defaults)", None, ("hub", "L", "A", "composite")),
                              ("tip patch (ltype_tip)", L_CONFIG, ("hub", "L"))):
        cfg = config.load(path)
        for c in ctrls:
            lam, mx = slewing_eigen(cfg, c)
            tau = -1.0 / lam[0].real if lam[0].real < 0 else float("inf")
            taus[(path, c)] = tau
            out.append(f"| {name} | {c} | " + " | ".join(f"{z.real:.4f} {z.imag:+.2f}i"
                                                          for z in lam)
                       + f" | {tau:.0f} | {mx:+.3g} |")
    out.append("")
    out.append(
        "The hub PD alone barely damps the link: with the assumed hub inertia "
        "(`hub.inertia_kg_m2`, not given by the thesis) and k_v = 49.8 N m s/rad the hub is "
        "nearly locked, so the coupling through the Coriolis terms of (2.32) leaves a first-mode "
        f"decay time of {taus[(None, 'hub')]:.0f} s: no practical window shows the hub-only "
        f"vibration die out. The composite law's first mode decays in "
        f"{taus[(None, 'composite')]:.0f} s, the A-type's in {taus[(None, 'A')]:.0f} s. The "
        "default window `sim.duration_s = 40` is the 12 s slew plus about one composite decay "
        "time: long enough to see the controlled vibrations die down and the hub-only one "
        "persist, short enough for `make run`. The settling band is 1 mm (`sim.settle_band_m`).\n"
        "\nL-type feedback on the three-patch layout has modes with positive real parts "
        "(max Re above): it is unstable, as the Lyapunov rate (2.46) allows; "
        "`flexsim simulate --controller L --config three_patch` stops with a clear "
        "message (FE) or ends saturated (MuJoCo, marked not stable). The thesis's L-type case "
        "is the tip patch, the preset `ltype_tip` (Table 4.2's L-type column), and that is "
        "what `flexsim simulate --controller L` runs when no `--config` is given.\n")


def section_modes(out):
    cfg0 = config.load()
    lcfg0 = config.load(L_CONFIG)
    model, lmodel = fe.assemble(cfg0), fe.assemble(lcfg0)
    k_L = np.array([p.k_L for p in cfg0.patches])
    k_A = np.array([p.k_A for p in cfg0.patches])
    out.append("## FE truncation: `sim.fe_modes = 80`\n")
    out.append("The FE time-domain model keeps the first `sim.fe_modes` clamped modes. Decay rates "
               "a_1..a_3 (1/s) of the clamped link under the composite law (Table 4.2 gains) and "
               "the largest real part of any mode under the tip patch's L-type law, vs modes kept "
               f"(full = all {model.n_dof} DOFs of the {model.mesh.n_elements}-element model):\n")
    out.append("| modes | highest omega (rad/s) | composite a_1 | a_2 | a_3 | "
               "L tip patch: max Re (1/s) |")
    out.append("|---|---|---|---|---|---|")
    for m in (10, 20, 40, 80, 120, model.n_dof):
        md, lmd = Modal(model, m), Modal(lmodel, m)
        dm = eigen.damped_modes(np.eye(md.omega.size),
                                md.damping(k_L, k_A, np.ones(len(k_L), bool)), md.k, 3)
        lk = np.array([p.k_L for p in lcfg0.patches])
        K1, K2 = eigen.state_matrices(np.eye(lmd.omega.size),
                                      lmd.damping(lk, 0 * lk, np.ones(len(lk), bool)), lmd.k)
        import scipy.linalg

        mx = scipy.linalg.eig(K2, K1, right=False).real.max()
        name = "full" if m == model.n_dof else str(m)
        out.append(f"| {name} | {md.omega[-1]:.0f} | {dm.a[0]:.4f} | {dm.a[1]:.4f} | "
                   f"{dm.a[2]:.4f} | {mx:+.3g} |")
    out.append("")
    out.append("Post-slew RMS tip deflection (mm), default slew, vs modes kept:\n")
    out.append("| modes | hub | A | composite | L (tip patch) |")
    out.append("|---|---|---|---|---|")
    for m in tqdm((10, 40, 80), desc="fe_modes", file=sys.stderr):
        cfg = replace(cfg0, sim=replace(cfg0.sim, fe_modes=m))
        lcfg = replace(lcfg0, sim=replace(lcfg0.sim, fe_modes=m))
        vals = [simulate(cfg, "hub", "fe"), simulate(cfg, "A", "fe"),
                simulate(cfg, "composite", "fe"), simulate(lcfg, "L", "fe")]
        out.append(f"| {m} | " + " | ".join(mm(v.metrics.tip_rms_after_slew_m) for v in vals)
                   + " |")
    out.append("")
    out.append(
        "Why truncate at all: the ideal L-type law is non-collocated, and on the full model it "
        "makes modes far above any sensing bandwidth unstable (tip patch: a mode near 5.8e4 "
        "rad/s, present from about 120 modes on; it moves with the mesh). Why 80: the collocated "
        "A-type part converges slowly in the number of modes (a patch's moment pair is a local "
        "load: with 10 modes a_2 and a_3 come out 4-16 times too large, the first-mode rate "
        "20 % too large); 80 modes is the most the L-type case allows stably, and brings "
        "a_1..a_3 within about 3, 17 and 18 % of the full model. The hub-only and L-type "
        "results do not depend on the choice.\n")


def run_cases(step_factor=1.0, desc="cases"):
    res = {}
    for case, ctrl, path in tqdm(CASES, desc=desc, file=sys.stderr):
        cfg = config.load(path)
        for model in ("mujoco", "fe"):
            r = simulate(cfg, ctrl, model, timestep_s=cfg.sim.timestep_s * step_factor)
            r.case = case
            res[(case, model)] = r
    return res


def section_results(out, res):
    out.append("## Controllers on both models, and the thesis's claims\n")
    h = config.defaults().sim.timestep_s
    out.append(f"Default slew (30 deg quintic, 12 s, window 40 s, h = {h:g} s; 2.5e-4 s on the "
               "tip-patch layout); reduction of the "
               "post-slew RMS against the hub-only run on the same layout and model. Produced by "
               "`flexsim compare` too (`make run`).\n")
    out.append("| case | model | tip peak (mm) | RMS after slew (mm) | vs hub | settling (s) | "
               "max abs V (V) | effort (V^2 s) | stable |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for (case, model), r in res.items():
        ref = res[("hub_ltype" if case in ("L", "hub_ltype") else "hub", model)]
        red = (1 - r.metrics.tip_rms_after_slew_m / ref.metrics.tip_rms_after_slew_m
               if r.stable and np.isfinite(r.metrics.tip_rms_after_slew_m) else None)
        st = r.metrics.settling_time_s
        out.append(
            f"| {case} | {model} | {mm(r.metrics.tip_peak_m)} | "
            f"{mm(r.metrics.tip_rms_after_slew_m)} | "
            f"{'-' if red is None else f'{100 * red:+.1f} %'} | "
            f"{'never' if st is None else f'{st:.2f}'} | "
            f"{', '.join(f'{v:.1f}' for v in r.metrics.max_voltage_v) or '-'} | "
            f"{', '.join(f'{v:.1f}' for v in r.metrics.pzt_effort_v2s) or '-'} | {r.stable} |")
    mj, f = res[("hub", "mujoco")], res[("hub", "fe")]
    diff = mj.tip_deflection_m - f.tip_deflection_m
    rel = np.sqrt(np.mean(diff**2)) / max(mj.metrics.tip_peak_m, f.metrics.tip_peak_m)
    out.append("")
    out.append(f"**MuJoCo vs FE, hub-only default slew:** RMS of the tip difference "
               f"{100 * rel:.2f} % of the hub-only peak (bar: 5 %).\n")
    out.append("![tip deflections](figures/simulation/tip_deflections.png)\n")
    reds = {mdl: {c: 1 - res[(c, mdl)].metrics.tip_rms_after_slew_m
                  / res[("hub_ltype" if c == "L" else "hub", mdl)].metrics.tip_rms_after_slew_m
                  for c in ("L", "A", "composite")} for mdl in ("fe", "mujoco")}
    red = reds["fe"]
    eig = {c: slewing_eigen(config.load(p), k)[0][0].real for c, k, p in
           (("hub", "hub", None), ("A", "A", None), ("composite", "composite", None),
            ("hub_ltype", "hub", L_CONFIG), ("L", "L", L_CONFIG))}
    out.append("Against the thesis (section 4.6 and 4.3):\n")
    rm = reds["mujoco"]
    out.append(f"- *Composite best*: yes. Composite {100 * red['composite']:.1f} %, A-type "
               f"{100 * red['A']:.1f} %, L-type {100 * red['L']:.1f} % less post-slew RMS "
               f"than the hub PD alone on the FE model; {100 * rm['composite']:.1f} %, "
               f"{100 * rm['A']:.1f} %, {100 * rm['L']:.1f} % on the MuJoCo chain.")
    out.append("- *A better than L*: yes, by far. The decay rate of mode 1 (table above) is "
               f"a_1 = {eig['A']:.4f} 1/s with A-type and {eig['composite']:.4f} with composite, "
               f"against {eig['hub']:.5f} for the hub alone; the tip patch's L-type law moves it "
               f"only from {eig['hub_ltype']:.5f} to {eig['L']:.5f} 1/s.")
    seven = config.load(L_CONFIG, [f"pzt.length_m={1 / 7!r}",
                                   f"patches=[{{start_m={6 / 7!r}, k_L=7000.0, k_A=0.0}}]"])
    h7, l7 = simulate(seven, "hub", "fe"), simulate(seven, "L", "fe")
    red7 = 1 - l7.metrics.tip_rms_after_slew_m / h7.metrics.tip_rms_after_slew_m
    out.append(
        f"- *L-type reduces the tip deflection by 3-5 %*: not with the real 50 mm patch; we get "
        f"{100 * red['L']:.1f} %. The eigenvalue above says why: over a 50 mm patch at the tip "
        "the first mode's relative transverse velocity is small (its chord barely bends: "
        "curvature vanishes at a free end), so V = -k_L dw is a few volts (max abs V in the "
        "table) and adds almost no damping. The thesis's FE study puts the patch over a whole "
        "1/7 m element (errata). With that geometry (`--set pzt.length_m=1/7` and the patch on "
        f"[6/7, 1] m, same k_L = 7000, FE model) we get {100 * red7:.1f} % less post-slew RMS "
        f"and max abs V = {l7.metrics.max_voltage_v[0]:.1f} V: the thesis's 3-5 % is the "
        "7-element patch's number, not the real patch's. Nothing was tuned.")
    out.append(
        "- Magnitudes: the thesis reports tens of percent to near-total suppression in "
        "simulation and 30 % (A) / 45 % (composite) in the experiment. Our reductions are "
        "computed on the stated beam and gains with no tuning; our first-mode decay rates (a "
        "few hundredths per second, table above) are three orders of magnitude below Table "
        "4.3's a_1, which cannot come from this beam (errata; issue 5 recomputes that table).\n")


def section_convergence(out, coarse):
    fine = run_cases(step_factor=0.5, desc="h/2")
    out.append("## Step convergence\n")
    out.append(f"Post-slew RMS tip deflection at each case's step h "
               f"({config.defaults().sim.timestep_s:g} s, the default; "
               "2.5e-4 s for the tip-patch layout, see the preset `ltype_tip`) and at h/2, "
               "default slew and window (bar: < 1 % change):\n")
    out.append("| case | model | h (s) | RMS at h (mm) | RMS at h/2 (mm) | change | stable (h, h/2) |")
    out.append("|---|---|---|---|---|---|---|")
    for key, r in coarse.items():
        f = fine[key]
        a, b = r.metrics.tip_rms_after_slew_m, f.metrics.tip_rms_after_slew_m
        ch = abs(b / a - 1) if np.isfinite(a) and np.isfinite(b) and a > 0 else float("nan")
        out.append(f"| {key[0]} | {key[1]} | {r.timestep_s:g} | {mm(a)} | {mm(b)} | "
                   f"{'-' if not np.isfinite(ch) else f'{100 * ch:.3f} %'} | "
                   f"{r.stable}, {f.stable} |")
    out.append("")
    out.append(
        "How the ideal feedback stays numerically sound: on the FE model the whole linear "
        "feedback (hub PD, k_A and k_L parts) is inside the exact exponential step "
        "(`flexsim/run/fe_run.py`). On MuJoCo the A-type part is an actuator velocity term "
        "(`actuator_biasprm[:, 2] = -k_A / c`) that `implicitfast` integrates implicitly (MuJoCo "
        "drops that derivative while the force is clamped, so saturation is exact); the L-type "
        "part is non-collocated, so it cannot be an actuator velocity term: it is applied by "
        "backward Euler on top of each step, V_L = -k_L l(v_{n+1}), using the step's exact "
        "affine dependence on the PZT controls (`flexsim/run/mujoco_run.py`). The first version of the "
        "loop fed the L part explicitly through `ctrl`; its composite run on the chain "
        "chattered to the +-200 V limit at h = 5e-4 s (the default step then).\n")


def section_speed(out):
    buf = io.StringIO()
    cmd = [sys.executable, str(ROOT / "scripts" / "bench.py"), "--repeat", "3"]
    buf.write(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    out.append("## Real-time factors\n")
    out.append("`.venv/bin/python scripts/bench.py` (one core; the numbers depend on the machine "
               "and its load; this run was on the development machine, 2 cores shared):\n")
    out.append("```\n" + buf.getvalue().rstrip() + "\n```\n")
    out.append(
        "The issue's target is >= 100x real time for MuJoCo. What made it: (1) the run loop is "
        "compiled (`flexsim/run/_kernels.py`, Numba, calling MuJoCo's C `mj_step` directly): in Python "
        "the hub reference, the state copies and the backward-Euler L part cost more than "
        "`mj_step` itself (`FLEXSIM_JIT=0 scripts/bench.py` runs the same step interpreted, "
        "for the ratio); (2) energies, shapes and signals are computed from the logged states after "
        "the run, and the run model skips sensors, collisions and the constraint solver; "
        "(3) the default step is 1 ms, 0.85 of the chain's explicit spring limit "
        "(docs/chain.md), since halving it moves the post-slew RMS by < 0.03 % (table above). "
        "'physics' is now most of the run: a faster MuJoCo run needs fewer bodies "
        "(`scripts/bench_tradeoff.py`, README 'Speed').\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    FIG.mkdir(parents=True, exist_ok=True)
    out = ["# Slewing simulations (issue 4)", "",
           "Generated by `.venv/bin/python scripts/simulation_study.py`; do not edit by hand. "
           "Commands: `flexsim simulate [--controller hub|L|A|composite] [--model mujoco|fe] "
           "[--json] [--csv F] [--rrd F]`, `flexsim compare --out DIR` (table, figures, one "
           ".rrd), `flexsim view` (MuJoCo viewer; F9 next controller, F10 restart).", ""]
    section_profiles(out)
    section_window(out)
    section_modes(out)
    with redirect_stdout(sys.stderr):
        res = run_cases()
    plots.tip_deflections([r for r in res.values() if r.case != "L_3patch"],
                          FIG / "tip_deflections.png")
    section_results(out, res)
    if not args.quick:
        section_convergence(out, res)
        section_speed(out)
    DOC.write_text("\n".join(out) + "\n")
    print(f"wrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
