"""The numbers of docs/saturation.md (issue 12, first part): the dissipative law against A-type
and composite feedback on the thesis's slew and on a fast 2 s slew, on both models, and the FE
model's convergence in its number of modes under the switching law.

    .venv/bin/python scripts/saturation_study.py [--quick]

``run(quick)`` returns a :class:`SaturationStudy`; ``write`` fills the generated blocks of
docs/saturation.md (the prose around them is hand-written). ``--quick`` shortens the windows
(checks the script; not the published numbers) and writes nothing.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np

from _docs import ROOT, write

from flexsim import config
from flexsim.run.simulate import simulate

DOC = ROOT / "docs" / "saturation.md"
LAWS = ("hub", "A", "composite", "dissipative")
FAST = ["maneuver.rise_time_s=2", "sim.duration_s=15"]
FE_MODES = (10, 20, 40, 80)


@dataclass(frozen=True)
class Row:
    """One run: ``rms_mm`` the post-slew RMS tip deflection, ``peak_v`` the largest |V|,
    ``max_power_w`` the largest logged ``pzt_power_w`` (> 0: the law put energy in at that
    step), ``energy_ratio`` the link's energy (kinetic + strain + hub spring) at the end over
    its value when the slew ended, ``verdict`` the run's stability verdict and message."""

    case: str
    model: str
    law: str
    stable: bool
    rms_mm: float
    peak_v: float
    max_power_w: float
    energy_ratio: float
    message: str


@dataclass(frozen=True)
class SaturationStudy:
    """``rows``: every law on both models for the thesis's slew (``case="thesis"``) and the 2 s
    slew (``case="fast"``); ``fe_modes``: the dissipative law on the thesis's slew on the FE
    model at each number of modes (``case="fe_modes=N"``)."""

    rows: tuple[Row, ...]
    fe_modes: tuple[Row, ...]
    quick: bool


def _row(case, model, law, sets) -> Row:
    cfg = config.load(None, sets)
    r = simulate(cfg, law, model)
    e = r.kinetic_j + r.strain_j + r.hub_spring_j
    after = r.t_s >= cfg.maneuver.rise_time_s
    ratio = float(e[after][-1] / e[after][0]) if after.sum() > 1 else float("nan")
    rms = r.metrics.tip_rms_after_slew_m
    return Row(case, model, law, bool(r.stable), float("nan") if rms is None else 1e3 * rms,
               float(np.abs(r.voltage_v).max()) if r.voltage_v.size else 0.0,
               float(r.pzt_power_w.max()), ratio, r.message)


def run(quick: bool = False) -> SaturationStudy:
    short = ["sim.duration_s=13"] if quick else []
    fast = ["maneuver.rise_time_s=2", "sim.duration_s=4"] if quick else FAST
    rows = []
    for case, sets in (("thesis", short), ("fast", fast)):
        for model in ("mujoco", "fe"):
            for law in LAWS:
                rows.append(_row(case, model, law, sets))
                print(f"{case} {model} {law}", file=sys.stderr)
    modes = [_row(f"fe_modes={n}", "fe", "dissipative", short + [f"sim.fe_modes={n}"])
             for n in (FE_MODES[:2] if quick else FE_MODES)]
    return SaturationStudy(tuple(rows), tuple(modes), quick)


def _table(rows) -> str:
    out = ["| slew | model | law | verdict | post-slew RMS mm | peak abs V | max pzt_power_w W | "
           "energy end / slew end |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        verdict = "stable" if r.stable else "NOT stable: " + r.message.split(":")[0]
        out.append(f"| {r.case} | {r.model} | {r.law} | {verdict} | {r.rms_mm:.3f} | "
                   f"{r.peak_v:.3g} | {r.max_power_w:.3g} | {r.energy_ratio:.3g} |")
    return "\n".join(out)


def write_doc(study: SaturationStudy) -> bool:
    return write(DOC, {"saturation-runs": _table(study.rows),
                       "saturation-fe-modes": _table(study.fe_modes)})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs; writes nothing")
    args = ap.parse_args(argv)
    study = run(args.quick)
    if args.quick:
        print(_table(study.rows + study.fe_modes))
        return 0
    print(f"{DOC.relative_to(ROOT)}: {'updated' if write_doc(study) else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
