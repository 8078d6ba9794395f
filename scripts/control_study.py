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
from dataclasses import dataclass, replace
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
    for (link, case), rho in st.rho.items():
        if case != "lqg":
            lines.append(f"- {link}, `{case}`: rho = {rho:.4g}")
    und = next(iter(LINKS))
    comp, lqr = st.runs[(und, "composite", "fe")], st.runs[(und, "lqr", "fe")]
    full = st.runs[(und, "lqr_vmax", "fe")]
    lines.append(
        f"\nOn the FE model of the undamped link the composite law leaves "
        f"{_mm(comp.metrics.tip_rms_after_slew_m)} mm RMS after the slew at a peak of "
        f"{max(comp.metrics.max_voltage_v):.2f} V; LQR at the same peak voltage leaves "
        f"{_mm(lqr.metrics.tip_rms_after_slew_m)} mm; LQR at its full-voltage point "
        f"(peak {max(full.metrics.max_voltage_v):.1f} V, the amplifier limit is "
        f"{cfg.pzt.max_voltage_v:g} V) {_mm(full.metrics.tip_rms_after_slew_m)} mm"
        f"{'' if full.stable else ' and is not stable'}.")
    return "\n".join(lines)


def figure(st: Study) -> Path:
    from flexsim.output.figures.slew import tip_deflections

    damped = list(LINKS)[1]          # every law stable there
    res = [r for (link, _, _), r in st.runs.items() if link == damped]
    return tip_deflections(res, FIG / "tip_traces.png")


def blocks(st: Study) -> dict[str, str]:
    return {"control-table": table(st), "control-design": design_note(st)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    st = run(a.quick)
    b = blocks(st)
    print(b["control-table"])
    print(b["control-design"])
    if a.quick:
        return 0
    if a.check:
        bad = _docs.stale(DOC, b)
        if bad:
            print("stale: " + ", ".join(bad), file=sys.stderr)
        return 1 if bad else 0
    _docs.write(DOC, b)
    print(f"figure: {figure(st)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
