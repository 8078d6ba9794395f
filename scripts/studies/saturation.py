"""The numbers of docs/saturation.md (issue 12, first part): the dissipative law against A-type
and composite feedback on the thesis's slew and on a fast 2 s slew, on both models; the FE
model's convergence in its number of modes under the switching law; and the composite law's
saturated runs refined in step and modes (item 1).

    .venv/bin/python scripts/studies/saturation.py               # docs/saturation.md (~8 min)
    .venv/bin/python scripts/studies/saturation.py --quick --out DIR

``run(quick)`` returns a :class:`SaturationStudy`; ``write`` fills the generated blocks of
docs/saturation.md (the prose around them is hand-written).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):  # run as a file: scripts/ holds _docs and studies
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import _docs  # noqa: E402
from studies import _common  # noqa: E402

from flexsim import config  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402

PAGE = "saturation.md"
LAWS = ("hub", "A", "composite", "dissipative")
FAST = ["maneuver.rise_time_s=2", "sim.duration_s=15"]
FE_MODES = (10, 20, 40, 80)
# Item 1's cases (composite law): (rise time s, angle deg); window = rise + 13 s.
CONVERGENCE_CASES = ((1.0, 30.0), (2.0, 30.0), (4.0, 30.0), (8.0, 30.0), (2.0, 90.0))
MUJOCO_STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
FE_SETTINGS = ((80, 1e-3), (40, 1e-3), (20, 1e-3), (20, 5e-4), (10, 1e-3))
CONVERGED = 0.01  # a refinement that moves the tip trace by < 1 % of its peak (RMS) has converged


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
class Refinement:
    """One run of the convergence study: ``case`` (rise time, angle), ``model`` and its
    ``setting`` (MuJoCo: the step; FE: modes and step), the verdict, the post-slew RMS, and
    ``diff_ref`` the RMS difference of its tip trace from the reference (the finest MuJoCo
    step) as a share of the reference's peak |tip|."""

    case: str
    model: str
    setting: str
    stable: bool
    rms_mm: float
    diff_ref: float
    message: str


@dataclass(frozen=True)
class SaturationStudy:
    """``rows``: every law on both models for the thesis's slew (``case="thesis"``) and the 2 s
    slew (``case="fast"``); ``fe_modes``: the dissipative law on the thesis's slew on the FE
    model at each number of modes (``case="fe_modes=N"``); ``refinement``: the composite law
    on item 1's cases at each MuJoCo step and FE setting, against the finest MuJoCo run;
    ``mujoco_converged_s``: per case the largest MuJoCo step whose trace is within
    :data:`CONVERGED` of the next finer one."""

    rows: tuple[Row, ...]
    fe_modes: tuple[Row, ...]
    refinement: tuple[Refinement, ...]
    mujoco_converged_s: tuple[tuple[str, float], ...]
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


def run(quick: bool = False, fig_dir: Path | None = None) -> SaturationStudy:
    """The study (``quick``: short windows and few settings, to check the study itself;
    ``fig_dir``: accepted for the common command line, the page has no figure yet)."""
    short = ["maneuver.rise_time_s=2", "sim.duration_s=3"] if quick else []
    fast = ["maneuver.rise_time_s=2", "sim.duration_s=4"] if quick else FAST
    laws = ("A", "dissipative") if quick else LAWS
    rows = []
    for case, sets in (("thesis", short), ("fast", fast)):
        for model in ("mujoco", "fe"):
            for law in laws:
                rows.append(_row(case, model, law, sets))
                print(f"{case} {model} {law}", file=sys.stderr)
    modes = [_row(f"fe_modes={n}", "fe", "dissipative", short + [f"sim.fe_modes={n}"])
             for n in (FE_MODES[:1] if quick else FE_MODES)]
    refinement, converged = _refinement(quick)
    return SaturationStudy(tuple(rows), tuple(modes), tuple(refinement), tuple(converged), quick)


def _rms_diff(r, ref) -> float:
    """RMS difference of r's tip trace from ref's (ref interpolated onto r's instants), over
    ref's peak |tip|."""
    tip_ref = np.interp(r.t_s, ref.t_s, ref.tip_deflection_m)
    n = min(len(r.t_s), np.searchsorted(r.t_s, ref.t_s[-1], "right"))
    d = r.tip_deflection_m[:n] - tip_ref[:n]
    return float(np.sqrt(np.mean(d**2)) / np.abs(ref.tip_deflection_m).max())


def _refinement(quick: bool):
    cases = CONVERGENCE_CASES[1:2] if quick else CONVERGENCE_CASES
    steps = MUJOCO_STEPS[:1] + MUJOCO_STEPS[2:3] if quick else MUJOCO_STEPS
    fe_set = FE_SETTINGS[2:3] if quick else FE_SETTINGS
    rows, converged = [], []
    for rise, angle in cases:
        case = f"{rise:g} s, {angle:g} deg"
        sets = [f"maneuver.rise_time_s={rise}", f"maneuver.angle_deg={angle}",
                f"sim.duration_s={rise + (1.0 if quick else 13.0)}"]
        runs = {}
        for h in steps:
            runs[("mujoco", f"h = {h:g} s")] = simulate(
                config.load(None, sets + [f"sim.timestep_s={h}"]), "composite", "mujoco")
        for modes, h in fe_set:
            runs[("fe", f"{modes} modes, h = {h:g} s")] = simulate(
                config.load(None, sets + [f"sim.fe_modes={modes}", f"sim.timestep_s={h}"]),
                "composite", "fe")
        print(f"refinement {case}", file=sys.stderr)
        ref = runs[("mujoco", f"h = {steps[-1]:g} s")]
        mj = [runs[("mujoco", f"h = {h:g} s")] for h in steps]
        ok = [h for h, a, b in zip(steps, mj, mj[1:]) if _rms_diff(a, b) < CONVERGED]
        converged.append((case, max(ok) if ok else float("nan")))
        for (model, setting), r in runs.items():
            rms = r.metrics.tip_rms_after_slew_m
            rows.append(Refinement(case, model, setting, bool(r.stable),
                                   float("nan") if rms is None else 1e3 * rms,
                                   _rms_diff(r, ref), r.message))
    return rows, converged


def _refinement_table(study) -> str:
    out = ["| case | model | setting | verdict | post-slew RMS mm | trace diff / ref peak |",
           "|---|---|---|---|---|---|"]
    for r in study.refinement:
        verdict = "stable" if r.stable else "NOT stable: " + r.message.split(":")[0]
        out.append(f"| {r.case} | {r.model} | {r.setting} | {verdict} | {r.rms_mm:.2f} | "
                   f"{100 * r.diff_ref:.2f} % |")
    out.append("")
    out.append("Largest MuJoCo step within 1 % (RMS of the trace, of its peak) of the next finer "
               "one: " + "; ".join(f"{c}: {h:g} s" for c, h in study.mujoco_converged_s) + ".")
    return "\n".join(out)


def _table(rows) -> str:
    out = ["| slew | model | law | verdict | post-slew RMS mm | peak abs V | max pzt_power_w W | "
           "energy end / slew end |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        verdict = "stable" if r.stable else "NOT stable: " + r.message.split(":")[0]
        out.append(f"| {r.case} | {r.model} | {r.law} | {verdict} | {r.rms_mm:.3f} | "
                   f"{r.peak_v:.3g} | {r.max_power_w:.3g} | {r.energy_ratio:.3g} |")
    return "\n".join(out)


def blocks(study: SaturationStudy) -> dict[str, str]:
    return {"saturation-runs": _table(study.rows),
            "saturation-fe-modes": _table(study.fe_modes),
            "saturation-refinement": _refinement_table(study)}


def write(study: SaturationStudy, out: Path | None = None) -> list[Path]:
    page = _common.page(out, PAGE)
    _docs.write(page, blocks(study))
    return [page]


def main(argv=None) -> int:
    return _common.main(argv, "saturation", __doc__, run, write)


if __name__ == "__main__":
    sys.exit(main())
