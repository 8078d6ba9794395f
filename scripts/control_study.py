"""The optimal baselines against the thesis's laws (issue 14): docs/control.md's blocks and
its figure, every number from this run.

    .venv/bin/python scripts/control_study.py            # run, print, write docs/control.md
                                                         # blocks and docs/figures/control/
    .venv/bin/python scripts/control_study.py --quick    # a 6 s slew on 20 FE modes (a smoke test)
    .venv/bin/python scripts/control_study.py --check    # exit 1 if a block is stale

Cases: hub PD only, A, composite (Table 4.2 gains), LQR at the composite's peak voltage, LQR
at the full-voltage design point, LQG at the first, on both models, on the undamped link of
the defaults and on the same link with a structural damping ratio of 1e-4.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import _docs

import numpy as np

from flexsim import config  # noqa: E402
from flexsim import linear  # noqa: E402
from flexsim.linear import design as D  # noqa: E402
from flexsim.run.simulate import law_for, simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "control.md"
FIG = ROOT / "docs" / "figures" / "control"
CASES = ("hub", "A", "composite", "lqr", "lqr_vmax", "lqg")
LINKS = {"undamped (defaults)": [], "structural damping ratio 1e-4": ["beam.structural_damping_ratio=1e-4"]}
QUICK = ["sim.duration_s=6.0", "maneuver.rise_time_s=3.0", "maneuver.angle_deg=3.0", "sim.fe_modes=20"]


@dataclass(frozen=True)
class Study:
    """``runs[(link, case, model)]``: the :class:`flexsim.run.Result`; ``rho[case]`` the design
    weight per link; ``damping[(link, case, model)]``: the first modes' damping ratios of the
    linear closed loop; ``max_growth``: its largest pole real part (1/s)."""

    runs: dict
    rho: dict
    damping: dict
    max_growth: dict
    overrides: list


def run(quick: bool = False) -> Study:
    extra = QUICK if quick else []
    runs, rho, damping, growth = {}, {}, {}, {}
    for link, over in LINKS.items():
        cfg = config.load(None, over + extra)
        for case in CASES:
            law = law_for(cfg, case)
            if hasattr(law, "rho"):
                rho[(link, case)] = law.rho
            for model in ("fe", "mujoco"):
                print(f"control_study: {link}, {case}, {model}", file=sys.stderr)
                runs[(link, case, model)] = simulate(cfg, law if hasattr(law, "K") else case, model)
                G = linear.plant(cfg, model, None if case == "hub" else law)
                damping[(link, case, model)] = [m["damping_ratio"] for m in
                                                linear.oscillatory_modes(G, 5)[1:]]
                growth[(link, case, model)] = float(np.max(G.poles().real))
    return Study(runs, rho, damping, growth, extra)


def _mm(x):
    return "-" if x is None else f"{1e3 * x:.3f}"


def table(st: Study) -> str:
    rows = ["| link | law | model | stable | post-slew RMS (mm) | settling (s) | peak \\|V\\| (V) "
            "| effort sum V^2 dt (V^2 s) | linear loop: zeta modes 1-4 (%) | max Re(pole) (1/s) |",
            "|---|---|---|---|---:|---:|---:|---:|---|---:|"]
    for (link, case, model), r in st.runs.items():
        m = r.metrics
        zeta = ", ".join(f"{100 * z:.2f}" for z in st.damping[(link, case, model)])
        settle = "-" if m.settling_time_s is None else f"{m.settling_time_s:.2f}"
        rows.append(f"| {link} | {case} | {model} | {'yes' if r.stable else '**no**'} | "
                    f"{_mm(m.tip_rms_after_slew_m)} | {settle} | {max(m.max_voltage_v):.2f} | "
                    f"{sum(m.pzt_effort_v2s):.4g} | {zeta} | {st.max_growth[(link, case, model)]:.2e} |")
    return "\n".join(rows)


def design_note(st: Study) -> str:
    cfg = config.load(None, st.overrides)
    lines = [f"Design model: {D.DESIGN_MODES} clamped FE modes, hub prescribed; tip scale "
             f"{1e3 * D.TIP_SCALE_M:g} mm; Kalman noise {', '.join(f'{k} = {v:g}' for k, v in D.NOISE.items())}."]
    from flexsim.run import maneuver

    prof = maneuver.build(cfg)
    t = np.arange(0.0, cfg.sim.duration_s, D.REFERENCE_STEP_S)
    ref = (t, prof.angle(t), prof.rate(t))
    lines.append(f"Cheap-control peak |V| on this slew (rho -> 0, linear design model): "
                 f"{D.cheap_control_peak(cfg, ref):.1f} V; the composite law's peak on the "
                 f"linear FE plant: {D.velocity_feedback_peak(cfg, law_for(cfg, 'composite'), ref):.2f} V.")
    for (link, case), rho in st.rho.items():
        if case != "lqg":
            lines.append(f"- {link}, `{case}`: rho = {rho:.4g}")
    und, damped = list(LINKS)
    r = {c: st.runs[(damped, c, "fe")] for c in ("composite", "lqr", "lqr_vmax", "lqg")}
    rms = {c: _mm(x.metrics.tip_rms_after_slew_m) for c, x in r.items()}
    peak = {c: max(x.metrics.max_voltage_v) for c, x in r.items()}
    effort = {c: sum(x.metrics.pzt_effort_v2s) for c, x in r.items()}
    lines.append(
        f"\nFE model, link with structural damping ratio 1e-4: the composite law leaves {rms['composite']} mm "
        f"RMS after the slew at a peak of {peak['composite']:.2f} V and an effort of "
        f"{effort['composite']:.4g} V^2 s; LQR at the same peak voltage ({peak['lqr']:.2f} V) leaves "
        f"{rms['lqr']} mm with {effort['lqr']:.4g} V^2 s, LQG {rms['lqg']} mm; LQR at its full-voltage "
        f"point ({peak['lqr_vmax']:.1f} V, of the {cfg.pzt.max_voltage_v:g} V limit) {rms['lqr_vmax']} mm. "
        f"Unstable on the undamped link: "
        + (", ".join(f"{c} on {m}" for (lk, c, m), x in st.runs.items() if lk == und and not x.stable)
           or "none") + ".")
    return "\n".join(lines)


def figure(st: Study) -> Path:
    from flexsim.output.figures.slew import tip_deflections

    damped = list(LINKS)[1]          # every law stable there
    res = [r for (link, _, _), r in st.runs.items() if link == damped]
    return tip_deflections(res, FIG / "tip_traces.png")


MARGIN_SCALES = np.geomspace(0.01, 10.0, 25)


def margin_study(quick: bool = False):
    """``(rows, curves)``: :func:`flexsim.analysis.margins.margins` of A and composite on the
    undamped link and the experiment's damped one, and their spectral-radius curves."""
    from flexsim.analysis.margins import margins, radius_curve
    from flexsim.run.scenarios import experiment_config

    cfg = config.load()
    links = {"undamped link": cfg, "experiment's damped link": experiment_config(cfg)}
    rows, curves = {}, {}
    scales = MARGIN_SCALES[::4] if quick else MARGIN_SCALES
    for link, c in links.items():
        zeta = c.beam.structural_damping_ratio
        for ctl in ("A", "composite"):
            print(f"control_study: margins, {link}, {ctl}", file=sys.stderr)
            rows[(link, zeta, ctl)] = margins(c, ctl)
            curves[(link, ctl)] = radius_curve(c, ctl, scales)
    return rows, curves, scales


def margin_table(rows) -> str:
    out = ["| link (mode-1 damping ratio) | law | spectral radius | gain margin (factor) | "
           "delay margin (ms) | phase margin (deg, at Hz) | least damped mode: decay (1/s) |",
           "|---|---|---:|---:|---:|---:|---|"]
    for (link, zeta, ctl), m in rows.items():
        gm = "none (unstable at 1e-3)" if m.gain_margin == 0 else (
            "> 1000" if m.gain_margin is None else f"{m.gain_margin:.3f}")
        dm = "0 (unstable)" if m.delay_margin_s == 0 else (
            "> 100" if m.delay_margin_s is None else f"{1e3 * m.delay_margin_s:.2f}")
        pm = "-" if m.phase_margin_deg is None else \
            f"{m.phase_margin_deg:.1f} (at {m.crossing_freq_rad_s / (2 * np.pi):.2f} Hz)"
        out.append(f"| {link} ({zeta:.3g}) | {ctl} | {m.spectral_radius:.4f} | {gm} | {dm} | "
                   f"{pm} | {m.least_damped_mode}: {m.least_decay_1_s:.3f} |")
    return "\n".join(out)


def blocks(st: Study, margin_rows=None) -> dict[str, str]:
    b = {"control-table": table(st), "control-design": design_note(st)}
    if margin_rows is not None:
        b["control-margins"] = margin_table(margin_rows)
    return b


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    st = run(a.quick)
    mrows, curves, scales = margin_study(a.quick)
    b = blocks(st, mrows)
    for text in b.values():
        print(text)
    if a.quick:
        return 0
    if a.check:
        bad = _docs.stale(DOC, b)
        if bad:
            print("stale: " + ", ".join(bad), file=sys.stderr)
        return 1 if bad else 0
    _docs.write(DOC, b)
    print(f"figure: {figure(st)}")
    from flexsim.output.figures.bode import loop_gain_curves

    print(f"figure: {loop_gain_curves(curves, scales, FIG / 'sampled_loop_gain.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
