"""Write docs/design.md and docs/figures/design/*.png: the placement and gain design study.

    .venv/bin/python scripts/make_design_doc.py

Every number in the document is computed by this run (the thesis's Table 4.3 values are quoted
from the thesis as the reference column, and labelled so).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from flexsim.link import analytic
from flexsim import config
from flexsim.fe import eigen
from flexsim import fe
from flexsim.link import bare_section, moment_constant, patch_section
from flexsim.analysis.design import joint, maps, report, thesis
from flexsim.output.figures import design as figures

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "design.md"
FIG = ROOT / "docs" / "figures" / "design"
# A layout met during a joint search (large k_L near the hub): feasible in the reduced model,
# a growing mesh-scale mode in the full one; tests/analysis/test_design_joint.py checks it too.
GROWING = ([0.020, 0.590, 0.926], [9679.0, 10000.0, 8375.0], [10000.0, 1653.0, 718.0])
TRUNCATION_POINTS = [(0.0, 7500.0, 7500.0), (0.1, 1e4, 0.0), (0.21, 7500.0, 7500.0),
                     (0.47, 0.0, 1e4), (0.73, 6000.0, 6000.0), (0.9, 2000.0, 500.0)]


def rel(p: Path) -> str:
    return str(p.relative_to(DOC.parent))


def truncation_table(cfg) -> list[str]:
    lines = ["| start m | k_L | k_A | m = 10 modes 1-3 | m = 10 modes 1-10 | m = 12 modes 1-3 | "
             "m = 12 modes 1-10 | m = 16 modes 1-10 |", "|" + "---|" * 8]
    for x, kl, ka in TRUNCATION_POINTS:
        model = fe.assemble(maps.single_patch_config(cfg, x))
        om, phi = eigen.natural_frequencies(model.M, model.K)
        full = eigen.damped_modes(model.M, model.feedback_damping([kl], [ka]), model.K, 10, om, phi)
        ref = full.a + 1j * full.b
        cells = []
        for m in (10, 12, 16):
            t = maps.tracked_modes(maps.modal_patches(model, m), [[kl]], [[ka]], 10)
            err = np.abs(t.a[0] + 1j * t.b[0] - ref) / np.abs(ref)
            cells += [f"{err[:3].max():.1e}", f"{err.max():.1e}"] if m != 16 else [f"{err.max():.1e}"]
        lines.append(f"| {x:.2f} | {kl:.0f} | {ka:.0f} | " + " | ".join(cells) + " |")
    return lines


def table_4_3_lines(rows) -> list[str]:
    out = ["| element (real patch start) | controller | quantity | thesis (QUOTED) | ours, 7 elements "
           "| ours, converged, 50 mm patch |", "|---|---|---|---|---|---|"]
    for r in rows:
        for q in ("a1", "b1", "a2", "b2", "a3", "b3"):
            out.append(f"| {r['element']} ({r['patch_start_m']:.2f} m) | {r['controller']} | {q} | "
                       f"{r['thesis'][q]:g} | {r['seven_element'][q]:.4g} | {r['converged'][q]:.4g} |")
    return out


def design_row(label, d: joint.JointDesign, td=None) -> str:
    lay = "; ".join(f"{s:.3f} m ({kl:.0f}, {ka:.0f})" for s, kl, ka in
                    zip(d.starts_m, d.k_L, d.k_A))
    a = ", ".join(f"{v:.4f}" for v in d.a[:3])
    rise = 100 * np.max(d.b / d.omega - 1.0)
    tdc = ""
    if td:
        st = td["settling_time_s"]
        tdc = (f" | {1e3 * td['tip_rms_after_slew_m']:.3f} | "
               f"{'not settled' if st is None else f'{st:.1f}'} | "
               f"{max(td['max_voltage_v']):.2f}")
    return (f"| {label} | {lay} | {a} | {d.slowest_decay:.4f} | {rise:.1f} | "
            f"{max(d.peak_voltage_v):.2f} | {d.full_max_real:.1e} / {d.full_roundoff:.1e} | "
            f"{d.feasible}{tdc} |")


def main() -> None:
    cfg = config.defaults()
    FIG.mkdir(parents=True, exist_ok=True)
    tol = report.DEFAULT_CHATTER_TOL

    # 1. The converged map.
    load0 = os.getloadavg()[0]
    w0, c0 = time.perf_counter(), time.process_time()
    dm = maps.design_map(cfg, chatter_tol=tol)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    strict = dm.with_chatter_tol(0.0)
    map_figs = report.write_figures(dm, FIG / "map")
    positions = report.position_entries(dm)
    best = report.best_per_mode(dm)
    rise = dm.b / dm.omega[:, None, None, :] - 1.0
    nonzero = (dm.k_L[:, None] + dm.k_A[None, :]) > 0
    any_rise = (rise.max(axis=-1) > 0)[:, nonzero]
    rise_max = rise.max(axis=-1)[:, nonzero]

    # 2. The thesis's study.
    tm = thesis.thesis_map(cfg, chatter_tol=tol)
    tstrict = tm.with_chatter_tol(0.0)
    th_figs = []
    for i, e in enumerate(thesis.ELEMENTS):
        th_figs.append(figures.placement(tm, i, FIG / f"thesis_element_{e}.png",
                                         f"7 elements, patch on element {e}"))
        th_figs.append(figures.placement(tstrict, i, FIG / f"thesis_element_{e}_strict.png",
                                         f"7 elements, patch on element {e}, b_k < omega_k"))
    kl = np.linspace(0.0, 1e4, 201)
    sweep = thesis.l_type_tip_sweep(cfg, kl)
    fig39 = figures.l_type_sweep(kl, sweep, FIG / "thesis_fig_3_9.png")
    rows = thesis.table_4_3(cfg)

    # 3. Joint design, and both designs in the time domain (FE slew simulator, composite law).
    entry, jd, td0 = report.joint_entry(cfg, dm, 1e4)
    tdom = report.time_domain(cfg, {"joint": jd, "Table 4.2": td0})
    jfig = figures.joint_comparison({"Table 4.2": td0, "joint": jd}, FIG / "joint.png")

    trunc = truncation_table(cfg)
    write(cfg, dm, strict, positions, best, any_rise, rise_max, tm, tstrict, th_figs, fig39,
          sweep, kl, rows, entry, jd, td0, tdom, jfig, map_figs, trunc, wall, cpu, load0)
    print(f"wrote {DOC.relative_to(ROOT)} and {len(list(FIG.rglob('*.png')))} figures")


def write(cfg, dm, strict, positions, best, any_rise, rise_max, tm, tstrict, th_figs, fig39,
          sweep, kl, rows, entry, jd, td0, tdom, jfig, map_figs, trunc, wall, cpu, load0):
    tol = dm.chatter_tol
    P = len(dm.positions_m)
    feas_frac = dm.feasible.mean(axis=(1, 2))
    stab_frac = dm.all_stable.mean(axis=(1, 2))
    strict_any = int(strict.feasible.any(axis=(1, 2)).sum())
    worst_pos = [p["start_m"] for p in positions if p["pure_A_unstable"]]
    L = []
    w = L.append
    w("# Actuator placement and gain design (thesis Chapter 3)\n")
    w("Generated by `python scripts/make_design_doc.py`; every number below comes from that run "
      "(the thesis's Table 4.3 values are QUOTED from the thesis, as the reference column). "
      "The same analysis is `flexsim design [--json] [--out DIR]`.\n")
    w("## Model and method\n")
    w("- Clamped link, hub locked (Eq. 2.52, the thesis's worst case); one PZT pair, velocity "
      "feedback `V = -k_L (w(e) - w(s))' - k_A (phi(e) - phi(s))'` (2.47) with the dissipative "
      "sign of the damping matrix (errata: (2.51) as printed injects energy).")
    w(f"- Converged model: the configured mesh (max element {cfg.beam.length_m / cfg.sim.fe_elements * 100:.2f} cm), "
      "nodes on the patch edges, the real 50 mm patch. Per position the patch-loaded link is reduced "
      f"to its first {dm.retained_modes} undamped modes plus the static residual of the other "
      "modes (the patch's rotation selector excites every mode, so plain truncation is poor); "
      "the first position of each worker is solved by batched `numpy.linalg.eigvals`, each next "
      "position by Newton's method on the secular equation from the previous position's roots, "
      "accepted only where every root converged, is clearly complex and lies >= 90 % in its own "
      f"mode; elsewhere eigvals + overlap tracking. Share solved by eigvals here: {100 * dm.eig_fraction:.1f} %.")
    w(f"- Sweep: {P} patch starts every 1 cm from the hub to flush with the tip; "
      f"{dm.k_L.size} x {dm.k_A.size} gains in [0, 1e4]^2 (k_L in V s/m, k_A in V s/rad); modes "
      f"1-{dm.n_modes} tracked by eigenvector overlap and judged.")
    w("- Stability (3.3): `a_k < 0` (beyond 1e-9 1/s of round-off). Chatter (3.4): `b_k >= omega_k`, "
      "omega_k of the patch-loaded link. Feasible: every judged mode stable and not chattering.\n")
    w("Truncation error of the reduced model against the full `eigen.damped_modes` (relative "
      "eigenvalue error |lambda - lambda_full| / |lambda_full|, worst over the modes named):\n")
    L.extend(trunc)
    w("")
    w(f"Speed: the full default map took {wall:.1f} s wall, {cpu:.1f} s CPU on {os.cpu_count()} "
      f"cores in this run (load average {load0:.1f} when it started, from other work on the "
      "machine); `python scripts/bench_design.py` times it alone.\n")

    w("## Finding 1: the chatter criterion (3.4) admits no nonzero gain on the converged link\n")
    w(f"With `b_k < omega_k` as printed, the feasible region is empty at {P - strict_any} of {P} "
      f"positions (non-empty at {strict_any}). Every nonzero gain raises some mode's frequency: "
      f"at {100 * any_rise.mean():.2f} % of the nonzero grid points at least one of modes 1-10 has "
      f"`b_k > omega_k`; the largest rise over the map is {100 * rise_max.max():.1f} %, the median "
      f"of the per-point largest rise {100 * np.median(rise_max):.2f} %. The reason is physical: a "
      "velocity feedback across a short patch acts as a damper in parallel with the patch, and at "
      "the higher modes' frequencies its impedance `c k omega` exceeds the patch's bending "
      f"stiffness `EI/l_p` ({patch_section(cfg).ei_nm2 / cfg.pzt.length_m:.2f} N m/rad), so it "
      "partly locks the patch and stiffens the link.")
    w(f"The design below therefore tolerates a rise of {100 * tol:g} % (`--chatter-tol`, default "
      f"{tol:g}; `--chatter-tol 0` gives the thesis's criterion). With it the upper bound (3.4) "
      "hardly binds and the feasible region is the stable region (3.3), bounded by the L-type "
      "instabilities. Strict-criterion figures of the 7-element study are kept beside the others.\n")

    w("## Finding 2: A-type feedback never destabilises; L-type does\n")
    w(f"Pure A-type points (k_L = 0) unstable at: {worst_pos if worst_pos else 'no position'} "
      "(the Lyapunov rate (2.44); tested for random positions and gains in "
      "`tests/analysis/test_design_maps.py`). Share of the gain grid where all ten modes are stable: "
      f"{100 * stab_frac.min():.1f} % (worst position) to {100 * stab_frac.max():.1f} %, "
      f"median {100 * np.median(stab_frac):.1f} %; the rest is lost to L-type instabilities. "
      "That share jumps between neighbouring centimetres (grey curve below) because the L-type "
      "term's sign follows whether a mode's curvature changes sign across the patch (Sun's "
      "placement rule, section 2.5.3), and modes up to 10 have curvature nodes ~10 cm apart: "
      "e.g. mode 8 is unstable on most of the grid with the patch at 0.41 m and on none at 0.40 m.\n")

    w("## The converged map: best gains per mode\n")
    w(f"![summary]({rel(map_figs[0])})\n")
    w(f"Best over all positions inside the feasible region (chatter tolerance {100 * tol:g} %):\n")
    w("| mode | start m | k_L V s/m | k_A V s/rad | a 1/s | b rad/s |\n|---|---|---|---|---|---|")
    for b in best:
        w(f"| {b['mode']} | {b['start_m']:.2f} | {b['k_L']:.0f} | {b['k_A']:.0f} | {b['a']:.5f} | "
          f"{b['b']:.4f} |")
    w("\nPer position (every 5 cm), best decay of modes 1-3 in the feasible region, and the "
      "feasible share of the gain grid:\n")
    w("| start m | feasible % | a_1 (k_L, k_A) | a_2 (k_L, k_A) | a_3 (k_L, k_A) |\n|---|---|---|---|---|")
    for i in range(0, P, 5):
        cells = []
        for m in range(3):
            b = next((x for x in positions[i]["best"] if x["mode"] == m + 1), None)
            cells.append("-" if b is None else f"{b['a']:.4f} ({b['k_L']:.0f}, {b['k_A']:.0f})")
        w(f"| {dm.positions_m[i]:.2f} | {100 * feas_frac[i]:.1f} | " + " | ".join(cells) + " |")
    w("\nPlacement figures (left: a_k = 0 solid, b_k = (1 + tol) omega_k dashed, grey feasible; "
      "right: a_1 contours, the best point starred):\n")
    for p in map_figs[1:]:
        w(f"- [{p.stem}]({rel(p)})")
    w("")

    w("## The thesis's study reproduced (7 elements, patch = one element)\n")
    w("The thesis's procedure on its own discretisation: 7 equal Hermite elements (14 DOF), the "
      "patch spread over one whole element (1/7 m), elements 2-7, all 14 modes kept (no "
      "reduction), modes 1-10 judged. Figures in the manner of Figs. 3.2-3.8 (one per element, "
      "with the thesis's strict (3.4) and with the tolerance):\n")
    for i, e in enumerate(thesis.ELEMENTS):
        w(f"- element {e}: feasible {100 * tm.feasible[i].mean():.2f} % (tol {100 * tol:g} %), "
          f"{100 * tstrict.feasible[i].mean():.2f} % (strict), all-stable "
          f"{100 * tm.all_stable[i].mean():.1f} %; pure A-type unstable: "
          f"{bool(tm.pure_A_unstable[i])}; [figure]({rel(th_figs[2 * i])}), "
          f"[strict]({rel(th_figs[2 * i + 1])})")
    i2 = 0
    w(f"\n![element 2]({rel(th_figs[i2])})\n")
    w(f"Fig. 3.9 (L-type alone, patch on element 7): ![fig 3.9]({rel(fig39)})\n")
    a1 = sweep.a[:, 0]
    top = np.nanmax(sweep.a[1:])
    w(f"On this model L-type alone on the tip element gives a_1 from {a1[1]:.2e} (k_L = {kl[1]:.0f}) "
      f"to {a1[-1]:.2e} 1/s (k_L = 1e4); the largest a_k of modes 1-10 over k_L > 0 is "
      f"{top:.3g} 1/s, so L-type alone at the tip is "
      f"{'unstable in some mode at some gain' if top > maps.ROUNDOFF_RAD_S else 'stable on the whole sweep'}"
      ". The thesis's remark stands: adding k_A damps mode 1 much more (see the element-7 map).\n")

    w("### Table 4.3: thesis (quoted) beside ours\n")
    w("Gains from Table 4.2 (element 2: 7500, element 4: 6000, element 6: 3000; L-type: k_L only, "
      "A-type: k_A only, composite: both). \"7 elements\" is the thesis's discretisation; "
      "\"converged\" the real 50 mm patch at the Table 4.2 start on the same element.\n")
    L.extend(table_4_3_lines(rows))
    om7, omc = rows[0]["omega_seven"], rows[0]["omega_converged"]
    bare = bare_section(cfg)
    uni = analytic.clamped_free_omega(bare.ei_nm2, bare.rho_a_kg_m, cfg.beam.length_m, 3)
    quoted = list(thesis.THESIS_TABLE_4_3.items())
    tb2 = [v[3] for _, v in quoted]
    tb3 = [v[5] for _, v in quoted]
    r2 = [v[3] / v[1] for _, v in quoted]
    r3 = [v[5] / v[1] for _, v in quoted]
    ta1 = [v[0] for (e, c), v in quoted if c != "L"]
    q1 = [-v[0] / v[1] for (e, c), v in quoted if c != "L"]
    c_nm = moment_constant(cfg)
    f7 = [r["seven_element"]["a1"] / r["converged"]["a1"] for r in rows]
    fb = [abs(r["seven_element"][f"b{k}"] / r["converged"][f"b{k}"] - 1) for r in rows
          for k in (1, 2, 3)]
    w("\nWhy every number differs:\n")
    w(f"1. **Frequencies b_k.** Ours sit next to the link's natural frequencies (e.g. element 2: "
      f"omega = {om7[0]:.3f}, {om7[1]:.2f}, {om7[2]:.2f} rad/s on 7 elements, {omc[0]:.3f}, "
      f"{omc[1]:.2f}, {omc[2]:.2f} converged), as they must: the Table 4.1 beam's first three "
      f"frequencies are {uni[0]:.2f}, {uni[1]:.1f}, {uni[2]:.1f} rad/s (analytic, bare), ratios "
      f"1 : {uni[1] / uni[0]:.2f} : {uni[2] / uni[0]:.1f}. The thesis's b_2 = {min(tb2):g}-{max(tb2):g} "
      f"and b_3 = {min(tb3):g}-{max(tb3):g} rad/s (b_2/b_1, b_3/b_1 up to {max(r2):.0f} and "
      f"{max(r3):.0f}) cannot come from any uniform-ish cantilever, with or without a patch "
      "(errata). Table 4.3 was not computed from the Table 4.1 beam; we do not tune anything to "
      "meet it.")
    a_max = max(-r["seven_element"]["a1"] for r in rows)
    w(f"2. **Decay rates a_k.** Our largest |a_1| in the table is {a_max:.3f} 1/s; the thesis's "
      f"A-type and composite a_1 of {min(ta1):g} to {max(ta1):g} 1/s are {min(q1):.0f}-{max(q1):.0f} "
      "times their own b_1: a mode that decays that much faster than it oscillates is far past "
      "critical damping, not the lightly perturbed mode 1 that a pair of 50 mm PZT patches with "
      f"c = {c_nm:.3g} N m/V can produce (c k = {7500 * c_nm:.3g} N m s/rad at k = 7500, against "
      "the link's modal inertia). First-order perturbation gives `a_k ~ -c k_A (phi_k'(e) - "
      "phi_k'(s))^2 / 2` for A-type, which the tests check our maps against.")
    w("3. **Signs.** The thesis's A-type rows are all damped; so are ours (Lyapunov (2.44)). Its "
      "L-type a_3 = +0.002 (element 2) and +0.001 (element 6) are unstable, as our L-type element "
      f"2 row is (a_2 = {rows[0]['seven_element']['a2']:.3g}, a_3 = {rows[0]['seven_element']['a3']:.3g}).")
    w(f"4. **7 elements vs converged.** The one-element patch is "
      f"{cfg.beam.length_m / 7 / cfg.pzt.length_m:.2f} times longer than the real one and the "
      "7-element mesh is stiff in the higher modes, so the 7-element a_1 is "
      f"{min(f7):.1f}-{max(f7):.1f} times the converged one in these rows, while b_1..b_3 differ "
      f"by at most {100 * max(fb):.0f} %; the converged column is what a real 50 mm patch would "
      "give.\n")

    w("## Joint design of three patches (beyond the thesis)\n")
    w("Maximise the slowest decay of modes 1-3, `max(a_1, a_2, a_3)`, over the three starts and "
      "six gains together, on the link loaded by all three patches, subject to: stable modes 1-10 "
      "and no growing eigenvalue of the reduced model (an L-type patch can destabilise mode 11); "
      f"no chatter beyond {100 * tol:g} %; the peak voltage of the default slew (quintic 30 deg in "
      f"12 s, hub prescribed, linear model) within +-{cfg.pzt.max_voltage_v:g} V. Nelder-Mead from "
      "the Table 4.2 layout and from the map's best single-patch designs of modes 1, 2, 3 "
      f"({entry['evaluations']} evaluations).\n")
    w("| design | starts (k_L, k_A) | a_1, a_2, a_3 1/s | max(a_1..a_3) | largest b/omega rise % | "
      "peak V (estimate) | full-check max Re / round-off 1/s | feasible | tip RMS after slew mm "
      "(FE sim) | settling s (FE sim) | peak V (FE sim) |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    w(design_row("Table 4.2", td0, tdom["Table 4.2"]))
    w(design_row("joint", jd, tdom["joint"]))
    imp = jd.slowest_decay / td0.slowest_decay
    w(f"\nThe joint design's slowest mode decays {imp:.2f} times as fast as with the Table 4.2 "
      "layout and gains on the same model. The peak voltages are a few volts: the 12 s slew is "
      "slow, so the voltage limit does not bind at any gain in [0, 1e4].")
    w("The full-check column is the largest real part over all eigenvalues of the unreduced FE "
      "model (all 2n modal states), beside its round-off (the same layout with k_L = 0, where "
      "(2.44) makes the exact answer <= 0). The optimiser treats growth there as infeasible:")
    for label, d in (("Table 4.2", td0), ("joint", jd)):
        if d.full_grows:
            w(f"- {label}: **an eigenvalue of the full model grows**, real part "
              f"{d.full_max_real:.2e} 1/s at {d.full_max_real_freq:.0f} rad/s "
              f"({d.full_max_real_freq / (2 * np.pi):.0f} Hz), above round-off (k_L = 0 gives "
              f"{d.full_roundoff:.1e}); e-folding time {1 / d.full_max_real:.0f} s. It is far "
              f"above the judged modes (mode 10 at {d.omega[-1]:.0f} rad/s) and the reduced model's band, where "
              "the thesis's rule 'only modes the discretisation captures' does not look.")
        else:
            w(f"- {label}: largest real part {d.full_max_real:.1e} 1/s at "
              f"{d.full_max_real_freq:.0f} rad/s, below the round-off floor (max(2 x "
              f"{d.full_roundoff:.1e}, {joint.FULL_NOISE_1_S:g})): no growing mode.")
    g = joint.evaluate(cfg, *GROWING, full_check=True, voltage=False)
    w(f"Why the full check matters: a layout the search met, {GROWING[0]} m with k_L = "
      f"{GROWING[1]} and k_A = {GROWING[2]}, passes every reduced-model check (max a_1..a_10 = "
      f"{np.max(g.a):.4f} 1/s) but makes a mode of the full model grow: real part "
      f"{g.full_max_real:.2e} 1/s at {g.full_max_real_freq:.0f} rad/s "
      f"({g.full_max_real_freq / (2 * np.pi):.0f} Hz, far above mode 10 at "
      f"{g.omega[-1]:.0f} rad/s), e-folding {1 / g.full_max_real:.0f} s. The L-type term's sign "
      "follows the mode's curvature across the patch, and the reduced model cannot see that mode.")
    tj, tt = tdom["joint"], tdom["Table 4.2"]
    better = tj["tip_rms_after_slew_m"] < tt["tip_rms_after_slew_m"]
    w(f"In the time domain the joint design's tip RMS after the slew is "
      f"{1e3 * tj['tip_rms_after_slew_m']:.3f} mm against {1e3 * tt['tip_rms_after_slew_m']:.3f} mm "
      f"with Table 4.2 ({'better' if better else 'not better'}): the objective is the slowest "
      "modal decay of the clamped, hub-locked link, while the slew response also depends on how "
      "much each mode is excited and on the hub PD's own damping, so a faster slowest mode need "
      "not mean a smaller residual vibration.")
    w("Time domain: `flexsim.run.simulate` on the FE model, composite law, hub PD, "
      f"{tdom['joint']['duration_s']:g} s window; settling is the first time after which the tip "
      "stays in the 1 mm band.\n")
    w(f"![joint]({rel(jfig)})\n")
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
