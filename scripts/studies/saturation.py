"""The numbers of docs/saturation.md (issue 12): the dissipative law against A-type and
composite feedback on the thesis's slew and on a fast 2 s slew, on both models; the FE model's
convergence in its number of modes under the switching law; the composite law's saturated runs
refined in step and modes (item 1); and the clipping-strategy study (item 3): composite, A-type,
dissipative and A-priority clipping over rise times x gain scales on both models, at the
resolutions the refinement found converged for saturated runs, with its stability-map figure.

    .venv/bin/python scripts/studies/saturation.py               # docs/saturation.md (~4 min)
    .venv/bin/python scripts/studies/saturation.py --quick --out DIR

``run(quick)`` returns a :class:`SaturationStudy`; ``write`` fills the generated blocks of
docs/saturation.md (the prose around them is hand-written).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from pathlib import Path

if __package__ in (None, ""):  # run as a file: scripts/ holds _docs and studies
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import _docs  # noqa: E402
from studies import _common  # noqa: E402

from controllers import PztFeedback  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim.run.simulate import (DECAY_RATIO, LINEAR_DEFLECTION_FRACTION,  # noqa: E402
                                  energy_balance, saturated_at_end, simulate)

PAGE = "saturation.md"
LAWS = ("hub", "A", "composite", "dissipative", "a_priority")
FAST = ["maneuver.rise_time_s=2", "sim.duration_s=15"]
FE_MODES = (10, 20, 40, 80)
# Item 1's cases (composite law): (rise time s, angle deg); window = rise + 13 s.
CONVERGENCE_CASES = ((1.0, 30.0), (2.0, 30.0), (4.0, 30.0), (8.0, 30.0), (2.0, 90.0))
MUJOCO_STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5)
FE_SETTINGS = ((80, 1e-3), (40, 1e-3), (20, 1e-3), (20, 5e-4), (10, 1e-3), (6, 1e-3))
CONVERGED = 0.01  # a refinement that moves the tip trace by < 1 % of its peak (RMS) has converged
# Item 3's strategy study: laws x rise times x gain scales (every patch's k_L and k_A times the
# scale), 30 degrees, window rise + STRATEGY_TAIL_S, at the resolutions the refinement found
# converged on the saturated slews: MuJoCo 0.25 ms; FE its defaults (6 modes and the static
# residual, 1 ms: 20 modes and more diverge at 1 ms on the fastest slews, see the refinement).
STRATEGY_LAWS = ("composite", "A", "dissipative", "a_priority")
STRATEGY_RISES = (1.0, 2.0, 4.0, 8.0, 12.0)
STRATEGY_SCALES = (0.5, 1.0, 2.0, 3.0)
STRATEGY_TAIL_S = 10.0
STRATEGY_RESOLUTION = {"mujoco": ["sim.timestep_s=0.00025"], "fe": []}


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
    decaying: bool = False


@dataclass(frozen=True)
class Refinement:
    """One run of the convergence study: ``case`` (rise time, angle), ``model`` and its
    ``setting`` (MuJoCo: the step; FE: modes and step), the verdict, the post-slew RMS, and
    ``diff_ref`` the RMS difference of its tip trace from the reference (the finest MuJoCo
    step) as a share of the reference's peak |tip|; ``diff_small`` the same up to the first
    instant the reference's |tip| exceeds :data:`LINEAR_DEFLECTION_FRACTION` of the length
    (the issue's trace bar holds while the deflection stays below it); ``peak_frac`` the run's
    peak |tip| over the length."""

    case: str
    model: str
    setting: str
    stable: bool
    rms_mm: float
    diff_ref: float
    message: str
    decaying: bool = False
    diff_small: float = float("nan")
    peak_frac: float = float("nan")


@dataclass(frozen=True)
class SaturationStudy:
    """``rows``: every law on both models for the thesis's slew (``case="thesis"``) and the 2 s
    slew (``case="fast"``); ``fe_modes``: the dissipative law on the thesis's slew on the FE
    model at each number of modes (``case="fe_modes=N"``); ``refinement``: the composite law
    on item 1's cases at each MuJoCo step and FE setting, against the finest MuJoCo run;
    ``mujoco_converged_s``: per case ``(case, h, diffs)``: the largest MuJoCo step from which
    every further halving moves the trace by less than :data:`CONVERGED` (nan: none), and the
    moves of the successive halvings (RMS difference over the finer run's peak)."""

    rows: tuple[Row, ...]
    fe_modes: tuple[Row, ...]
    refinement: tuple[Refinement, ...]
    mujoco_converged_s: tuple[tuple[str, float, tuple], ...]
    quick: bool
    strategy: tuple = ()
    strategy_figure: Path | None = None
    mechanism: tuple = ()
    modal: tuple = ()


@dataclass(frozen=True)
class StrategyPoint:
    """One run of the strategy study: ``law`` on ``model`` at ``rise_s`` and gain ``scale``;
    ``verdict`` ``stable``, ``decaying`` (stable, but a voltage is still at the limit over the
    last 10 % while the link's energy falls: :func:`flexsim.run.simulate.decaying`), ``held``
    (at the limit there and the energy not falling: a limit cycle held by the amplifier) or
    ``diverged``; ``loss_gain`` for a run at the limit at the end, the smaller over the two
    windows of :func:`flexsim.run.simulate.energy_balance` of the energy lost over the energy
    gained (nan otherwise); ``rms_ratio`` the post-slew RMS tip deflection
    over the hub-only run's at the same rise time; ``peak_v`` the largest |V|; ``effort_v2s``
    the electrical effort summed over the patches (int V^2 dt); ``clipped`` the share of
    samples with some patch at the limit; ``energy_trend`` the link's energy (kinetic + strain
    + hub spring) at the end over its value halfway through the post-slew window (< 1: still
    falling, so a ``held`` run is a slow decay at the limit rather than a sustained cycle);
    ``unresolved``: some patch's A signal peaks above half the step's Nyquist frequency over
    the last :data:`MECHANISM_TAIL_S` (the one-step relay cycle of docs/saturation.md: the
    point's verdict is the step's, not the link's)."""

    model: str
    law: str
    rise_s: float
    scale: float
    verdict: str
    rms_ratio: float
    peak_v: float
    effort_v2s: float
    clipped: float
    energy_trend: float
    unresolved: bool
    loss_gain: float = float("nan")


def _row(case, model, law, sets) -> Row:
    cfg = config.load(None, sets)
    r = simulate(cfg, law, model)
    e = r.lyapunov_j
    after = r.t_s >= cfg.maneuver.rise_time_s
    ratio = float(e[after][-1] / e[after][0]) if after.sum() > 1 else float("nan")
    rms = r.metrics.tip_rms_after_slew_m
    return Row(case, model, law, bool(r.stable), float("nan") if rms is None else 1e3 * rms,
               float(np.abs(r.voltage_v).max()) if r.voltage_v.size else 0.0,
               float(r.pzt_power_w.max()), ratio, r.message,
               _verdict(r, cfg.pzt.max_voltage_v) == "decaying")


def run(quick: bool = False, fig_dir: Path | None = None) -> SaturationStudy:
    """The study (``quick``: short windows and few settings, to check the study itself;
    ``fig_dir``: where the stability map goes, default docs/figures/saturation)."""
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
    mechanism = _mechanism(quick)
    strategy = _strategy(quick)
    figure = _strategy_figure(strategy, fig_dir if fig_dir is not None
                              else _common.fig_dir(None, "saturation"))
    return SaturationStudy(tuple(rows), tuple(modes), tuple(refinement), tuple(converged), quick,
                           tuple(strategy), figure, tuple(mechanism), _modal_damping())


# Item 1's mechanism: the composite law on the cases the refinement found clipping for long, at
# the strategy study's resolutions; the growing/sustained motion's frequency is the spectral peak
# of each patch's A signal over the last MECHANISM_TAIL_S of the window.
MECHANISM_CASES = ((1.0, 30.0), (2.0, 90.0), (2.0, 30.0))
MECHANISM_TAIL_S = 6.0
MODES_SHOWN = 4


@dataclass(frozen=True)
class Mechanism:
    """One composite run for the mechanism: per patch the share of post-slew samples at the
    limit (``clipped``), the describing-function gain ``gain`` (least squares of the applied
    voltage on the demand over the post-slew window: 1 unclipped, -> 0 for a relay), the
    frequency ``freq_hz`` of its A signal over the tail and its peak ``a_peak`` there (rad/s);
    ``nyquist_hz`` = 1 / (2 h); ``acting_peak_v`` per patch the largest logged |V| after the
    slew (both models log the law at the step's start, clipped; both steps clip the voltage
    that acts at the step's end, so no acting voltage exceeds the limit); ``work_in_j`` /
    ``work_out_j`` the positive and negative parts of the PZT work of the post-slew steps at
    which some patch is clipped, per step ``c V_n (psi_n+1 - psi_n)`` with the logged voltage
    (MuJoCo: ``psi_n+1 - psi_n = h a_n+1``, exact; FE: ``h (a_n + a_n+1) / 2``)."""

    case: str
    model: str
    verdict: str
    clipped: tuple
    gain: tuple
    freq_hz: tuple
    a_peak: tuple
    nyquist_hz: float
    acting_peak_v: tuple
    work_in_j: float
    work_out_j: float


def _peak_hz(t, y) -> float:
    """The largest peak of the Hann-windowed spectrum of y(t) (its mean removed), Hz."""
    y = y - y.mean()
    spec = np.abs(np.fft.rfft(y * np.hanning(len(y))))
    return float((np.argmax(spec[1:]) + 1) / (len(y) * (t[1] - t[0])))


def _mechanism(quick: bool) -> list[Mechanism]:
    from flexsim import fe

    cases = MECHANISM_CASES[:1] if quick else MECHANISM_CASES
    tail = 2.0 if quick else MECHANISM_TAIL_S
    out = []
    for rise, angle in cases:
        for model in ("mujoco", "fe"):
            cfg = config.load(None, [f"maneuver.rise_time_s={rise}", f"maneuver.angle_deg={angle}",
                                     f"sim.duration_s={rise + (3.0 if quick else 13.0)}"]
                              + STRATEGY_RESOLUTION[model])
            law = PztFeedback.from_config(cfg, "composite")
            r = simulate(cfg, law, model)
            after, end = r.t_s >= rise, r.t_s >= r.t_s[-1] - tail
            d = law.demand(type("S", (), {"l_m_s": r.l_signal_m_s,
                                          "a_rad_s": r.a_signal_rad_s})())
            V, a, h = r.voltage_v, r.a_signal_rad_s, cfg.sim.timestep_s
            gain = (V[after] * d[after]).sum(0) / np.maximum((d[after] ** 2).sum(0), 1e-300)
            acting = V[:-1]
            dpsi = h * a[1:] if model == "mujoco" else 0.5 * h * (a[1:] + a[:-1])
            c = fe.assemble(cfg).c_nm_per_v
            work = c * acting * dpsi
            clipped_step = (after[:-1] & np.any(np.abs(V[:-1]) >= law.v_max * (1 - 1e-9),
                                                  axis=1))[:, None]
            out.append(Mechanism(
                f"{rise:g} s, {angle:g} deg", model, _verdict(r, law.v_max),
                tuple(np.mean(np.abs(V[after]) >= law.v_max * (1 - 1e-9), axis=0)),
                tuple(gain), tuple(_peak_hz(r.t_s[end], r.a_signal_rad_s[end, i])
                                   for i in range(V.shape[1])),
                tuple(np.abs(r.a_signal_rad_s[end]).max(axis=0)), 0.5 / cfg.sim.timestep_s,
                tuple(np.abs(acting[after[:-1]]).max(axis=0)),
                float(np.sum(np.where(clipped_step & (work > 0), work, 0.0))),
                float(np.sum(np.where(clipped_step & (work < 0), work, 0.0)))))
            print(f"mechanism {rise:g} s {angle:g} deg {model}", file=sys.stderr)
    return out


def _modal_damping():
    """Per patch and mode (first :data:`MODES_SHOWN` clamped modes of the FE model,
    default gains): the A part's and the L part's diagonal modal damping, ``c k_A b_ik^2`` and
    ``c k_L b_ik l_ik`` (N m s, the terms of (2.46)); returns (freqs_hz, A (p, m), L (p, m))."""
    from flexsim import fe
    from flexsim.fe.modal import Modal

    cfg = config.load(None, STRATEGY_RESOLUTION["fe"])
    md = Modal(fe.assemble(cfg), cfg.sim.fe_modes, fe.structural_damping_beta(cfg))
    law = PztFeedback.from_config(cfg, "composite")
    k = slice(0, MODES_SHOWN)
    a_part = md.c * law.k_A[:, None] * md.b[:, k] ** 2
    l_part = md.c * law.k_L[:, None] * md.b[:, k] * md.l[:, k]
    return (tuple(md.omega[k] / (2 * np.pi)), a_part, l_part)


def _mechanism_table(study) -> str:
    out = ["| case | model | verdict | patch | clipped share | DF gain | A-signal peak Hz (tail) "
           "| Nyquist Hz | peak abs a rad/s (tail) | peak abs V |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for m in study.mechanism:
        for i in range(len(m.clipped)):
            out.append(f"| {m.case} | {m.model} | {m.verdict} | {i + 1} | {m.clipped[i]:.3f} | "
                       f"{m.gain[i]:.3f} | {m.freq_hz[i]:.3g} | {m.nyquist_hz:g} | "
                       f"{m.a_peak[i]:.3g} | {m.acting_peak_v[i]:.3g} |")
    out += ["", "PZT work of the post-slew steps at which a patch is clipped (J, from the "
            "logged voltage): "
            + "; ".join(f"{m.case} {m.model}: in {m.work_in_j:.3g}, out {m.work_out_j:.3g}"
                        for m in study.mechanism) + "."]
    if study.modal:
        freqs, a_part, l_part = study.modal
        out += ["", "Modal damping of the composite law, per patch (A part + L part = total, "
                "N m s; the FE model's clamped modes, default gains):", "",
                "| patch | " + " | ".join(f"mode {k + 1} ({f:.3g} Hz)"
                                         for k, f in enumerate(freqs)) + " |",
                "|---|" + "---|" * len(freqs)]
        for i in range(a_part.shape[0]):
            out.append(f"| {i + 1} | " + " | ".join(
                f"{a_part[i, k]:.3g} {l_part[i, k]:+.3g} = {a_part[i, k] + l_part[i, k]:.3g}"
                for k in range(len(freqs))) + " |")
        out.append("| all | " + " | ".join(f"{(a_part[:, k] + l_part[:, k]).sum():.3g}"
                                          for k in range(len(freqs))) + " |")
        out += ["", "The same damping under clipping, each patch's terms times its describing-"
                "function gain from the table above (sum over patches of N_i (A + L)):", "",
                "| case | model | " + " | ".join(f"mode {k + 1}" for k in range(len(freqs)))
                + " |", "|---|---|" + "---|" * len(freqs)]
        for m in study.mechanism:
            df = np.asarray(m.gain)[:, None] * (a_part + l_part)
            out.append(f"| {m.case} | {m.model} | "
                       + " | ".join(f"{df[:, k].sum():.3g}" for k in range(len(freqs))) + " |")
    return "\n".join(out)


def _verdict(r, v_max: float) -> str:
    if r.stable:
        return "decaying" if saturated_at_end(r.t_s, r.voltage_v, v_max) else "stable"
    return "diverged" if r.t_s[-1] < r.duration_s - 0.5 * r.timestep_s else "held"


def _loss_gain(r, v_max: float, slew_end_s: float) -> float:
    """For a run at the limit at the end (not diverged): the smaller over the two windows of
    :func:`energy_balance` of the link's energy lost over its energy gained; nan otherwise."""
    if _verdict(r, v_max) not in ("decaying", "held"):
        return float("nan")
    balance = energy_balance(r.t_s, r.lyapunov_j, slew_end_s)
    return float("nan") if balance is None else min(q for _, _, q in balance)


def _strategy(quick: bool) -> list[StrategyPoint]:
    """Every law of :data:`STRATEGY_LAWS` at every rise time and gain scale on both models, and
    hub-only at every rise time (the RMS reference); ``quick``: two rise times, two scales and
    a 1 s tail."""
    rises = (1.0, 4.0) if quick else STRATEGY_RISES
    scales = (1.0, 3.0) if quick else STRATEGY_SCALES
    tail = 1.0 if quick else STRATEGY_TAIL_S
    out = []
    for model in ("mujoco", "fe"):
        for rise in rises:
            cfg = config.load(None, [f"maneuver.rise_time_s={rise}",
                                     f"sim.duration_s={rise + tail}"] + STRATEGY_RESOLUTION[model])
            hub = simulate(cfg, "hub", model).metrics.tip_rms_after_slew_m
            for law in STRATEGY_LAWS:
                base = PztFeedback.from_config(cfg, law)
                for scale in scales:
                    r = simulate(cfg, replace(base, k_L=scale * base.k_L, k_A=scale * base.k_A),
                                 model)
                    at_limit = np.abs(r.voltage_v) >= base.v_max * (1 - 1e-9)
                    e = r.lyapunov_j
                    mid = np.searchsorted(r.t_s, rise + 0.5 * tail)
                    out.append(StrategyPoint(
                        model, law, rise, scale, _verdict(r, base.v_max),
                        r.metrics.tip_rms_after_slew_m / hub, float(np.abs(r.voltage_v).max()),
                        float(np.sum(r.metrics.pzt_effort_v2s)),
                        float(at_limit.any(axis=1).mean()),
                        float(e[-1] / e[mid]) if mid < len(e) else float("nan"),
                        _unresolved(r, min(MECHANISM_TAIL_S, tail)),
                        _loss_gain(r, base.v_max, rise)))
            print(f"strategy {model} rise {rise:g} s", file=sys.stderr)
    return out


def _unresolved(r, tail_s: float) -> bool:
    """Whether some patch's A signal peaks above half the Nyquist frequency over the last
    ``tail_s`` of the run."""
    end = r.t_s >= r.t_s[-1] - tail_s
    if end.sum() < 10 or not r.a_signal_rad_s.size:
        return False
    nyquist = 0.5 / r.timestep_s
    return any(_peak_hz(r.t_s[end], r.a_signal_rad_s[end, i]) > 0.5 * nyquist
               for i in range(r.a_signal_rad_s.shape[1]))


_VERDICT_CODE = {"stable": 0, "decaying": 1, "held": 2, "diverged": 3}


def _strategy_figure(points, fig_dir: Path) -> Path:
    """The stability map: one panel per law (columns) and model (rows), rise time x gain scale,
    each cell coloured by its verdict and labelled with the post-slew RMS over hub-only."""
    plt = _common.pyplot()
    from matplotlib.colors import ListedColormap

    rises = sorted({p.rise_s for p in points})
    scales = sorted({p.scale for p in points})
    models = ("mujoco", "fe")
    cmap = ListedColormap(["#9fd89f", "#d4eec0", "#f5c26b", "#e06666"])
    fig, axes = plt.subplots(len(models), len(STRATEGY_LAWS), figsize=(3.2 * len(STRATEGY_LAWS),
                             2.9 * len(models)), sharex=True, sharey=True, squeeze=False)
    for i, model in enumerate(models):
        for j, law in enumerate(STRATEGY_LAWS):
            ax = axes[i, j]
            grid = np.full((len(scales), len(rises)), np.nan)
            for p in points:
                if p.model == model and p.law == law:
                    r, c = scales.index(p.scale), rises.index(p.rise_s)
                    grid[r, c] = _VERDICT_CODE[p.verdict]
                    label = "div" if p.verdict == "diverged" else f"{p.rms_ratio:.2f}"
                    label += "*" if p.unresolved else ""
                    ax.text(c, r, label, ha="center", va="center", fontsize=8)
            ax.imshow(grid, cmap=cmap, vmin=-0.5, vmax=3.5, origin="lower", aspect="auto")
            ax.set_xticks(range(len(rises)), [f"{x:g}" for x in rises])
            ax.set_yticks(range(len(scales)), [f"x{x:g}" for x in scales])
            ax.set_title(f"{law} ({model})", fontsize=10)
            if i == len(models) - 1:
                ax.set_xlabel("rise time (s)")
            if j == 0:
                ax.set_ylabel("gain scale")
    fig.suptitle("30 deg slews: green stable (pale: still at the limit, energy falling), orange "
                 "held at the limit, red diverged;\nnumbers: post-slew RMS / hub-only; *: a "
                 "Nyquist-rate cycle of the step", fontsize=10)
    fig.tight_layout()
    Path(fig_dir).mkdir(parents=True, exist_ok=True)
    path = Path(fig_dir) / "strategy_map.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _strategy_summary(points) -> str:
    out = ["| model | law | stable | of which still at the limit (min loss/gain) | held at limit "
           "(max loss/gain; energy lower at the end) | diverged | median RMS / hub-only (stable) "
           "| max RMS / hub-only (stable) | max peak abs V | median effort V^2 s | "
           "median clipped share | Nyquist-rate cycle |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for model in ("mujoco", "fe"):
        for law in STRATEGY_LAWS:
            pts = [p for p in points if p.model == model and p.law == law]
            if not pts:
                continue
            n = len(pts)
            count = {v: sum(p.verdict == v for p in pts) for v in _VERDICT_CODE}
            ok = [p.rms_ratio for p in pts if p.verdict in ("stable", "decaying")]
            med = f"{np.median(ok):.3f}" if ok else "-"
            worst = f"{max(ok):.3f}" if ok else "-"
            falling = sum(p.verdict == "held" and p.energy_trend < 1.0 for p in pts)
            out.append(f"| {model} | {law} | {count['stable'] + count['decaying']}/{n} | "
                       f"{count['decaying']}/{n} ({_extreme(pts, 'decaying', min)}) | "
                       f"{count['held']}/{n} ({_extreme(pts, 'held', max)}; {falling}) | "
                       f"{count['diverged']}/{n} | {med} | {worst} | "
                       f"{max(p.peak_v for p in pts):.3g} | "
                       f"{np.median([p.effort_v2s for p in pts]):.3g} | "
                       f"{np.median([p.clipped for p in pts]):.3f} | "
                       f"{sum(p.unresolved for p in pts)}/{n} |")
    out += ["", f"A run at the limit at the end is stable if, over the last 10 % of the window and "
            f"over the second half after the slew, the link's energy loses at least "
            f"{DECAY_RATIO:g} times what it gains (`flexsim.run.simulate.decaying`); loss/gain "
            f"is the smaller of the two."]
    return "\n".join(out)


def _extreme(points, verdict: str, pick) -> str:
    """``pick`` (min or max) of the loss/gain ratio of the points with ``verdict``; "-" if none."""
    q = [p.loss_gain for p in points if p.verdict == verdict and np.isfinite(p.loss_gain)]
    never = any(p.verdict == verdict and np.isinf(p.loss_gain) for p in points)
    if not q:
        return "never rising" if never else "-"
    return f"{pick(q):.3g}"


def _strategy_table(points) -> str:
    scales = sorted({p.scale for p in points})
    out = ["| model | law | rise s | " + " | ".join(f"x{s:g}" for s in scales) + " |",
           "|---|---|---|" + "---|" * len(scales)]
    mark = {"stable": "", "decaying": " (at limit, decaying)", "held": " (held)",
            "diverged": " (diverged)"}
    keys = sorted({(p.model, p.law, p.rise_s) for p in points},
                  key=lambda k: (k[0] != "mujoco", STRATEGY_LAWS.index(k[1]), k[2]))
    for model, law, rise in keys:
        cells = {p.scale: f"{p.rms_ratio:.3f}{mark[p.verdict]}{' *' if p.unresolved else ''}"
                 for p in points
                 if (p.model, p.law, p.rise_s) == (model, law, rise)}
        out.append(f"| {model} | {law} | {rise:g} | "
                   + " | ".join(cells.get(s, "-") for s in scales) + " |")
    return "\n".join(out)


def _rms_diff(r, ref, until_s: float = np.inf) -> float:
    """RMS difference of r's tip trace from ref's (ref interpolated onto r's instants), over
    ref's peak |tip|; ``until_s``: only the instants before it."""
    tip_ref = np.interp(r.t_s, ref.t_s, ref.tip_deflection_m)
    n = min(len(r.t_s), np.searchsorted(r.t_s, min(ref.t_s[-1], until_s), "right"))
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
        runs, v_max = {}, config.load(None, sets).pzt.max_voltage_v
        for h in steps:
            runs[("mujoco", f"h = {h:g} s")] = simulate(
                config.load(None, sets + [f"sim.timestep_s={h}"]), "composite", "mujoco")
        for modes, h in fe_set:
            runs[("fe", f"{modes} modes, h = {h:g} s")] = simulate(
                config.load(None, sets + [f"sim.fe_modes={modes}", f"sim.timestep_s={h}"]),
                "composite", "fe")
        print(f"refinement {case}", file=sys.stderr)
        ref = runs[("mujoco", f"h = {steps[-1]:g} s")]
        length = config.load(None, sets).beam.length_m
        large = np.nonzero(np.abs(ref.tip_deflection_m) > LINEAR_DEFLECTION_FRACTION * length)[0]
        small_until = ref.t_s[large[0]] if len(large) else np.inf
        mj = [runs[("mujoco", f"h = {h:g} s")] for h in steps]
        diffs = [_rms_diff(a, b) for a, b in zip(mj, mj[1:])]
        # converged from h on: every refinement after h moves the trace by < CONVERGED
        ok = [h for k, h in enumerate(steps[:-1]) if max(diffs[k:]) < CONVERGED]
        converged.append((case, max(ok) if ok else float("nan"), tuple(diffs)))
        for (model, setting), r in runs.items():
            rms = r.metrics.tip_rms_after_slew_m
            rows.append(Refinement(case, model, setting, bool(r.stable),
                                   float("nan") if rms is None else 1e3 * rms,
                                   _rms_diff(r, ref), r.message,
                                   _verdict(r, v_max) == "decaying",
                                   _rms_diff(r, ref, small_until),
                                   float(np.abs(r.tip_deflection_m).max()) / length))
    return rows, converged


def _refinement_table(study) -> str:
    out = ["| case | model | setting | verdict | post-slew RMS mm | peak abs tip / length | "
           "trace diff / ref peak | same, while abs tip < 10 % of the length |",
           "|---|---|---|---|---|---|---|---|"]
    for r in study.refinement:
        verdict = _verdict_text(r)
        out.append(f"| {r.case} | {r.model} | {r.setting} | {verdict} | {r.rms_mm:.2f} | "
                   f"{r.peak_frac:.2f} | {100 * r.diff_ref:.2f} % | {100 * r.diff_small:.2f} % |")
    out.append("")
    out.append("Converged means that halving the step moves the MuJoCo tip trace by less than "
               f"{100 * CONVERGED:g} % of its peak (RMS). Per case, the moves of the successive "
               "halvings, then the largest step from which every further halving is within that: "
               + "; ".join(f"{c}: " + ", ".join(f"{100 * d:.2f}" for d in diffs)
                           + f" %, converged from {'(none)' if not np.isfinite(h) else f'{h:g} s'}"
                           for c, h, diffs in study.mujoco_converged_s) + ".")
    return "\n".join(out)


def _verdict_text(r) -> str:
    """A row's verdict: ``stable``, ``stable, decaying at the limit`` (a voltage still at the
    limit at the end while the energy falls) or ``NOT stable:`` and the message's first part."""
    if r.stable:
        return "stable, decaying at the limit" if r.decaying else "stable"
    return "NOT stable: " + r.message.split(":")[0]


def _table(rows) -> str:
    out = ["| slew | model | law | verdict | post-slew RMS mm | peak abs V | max pzt_power_w W | "
           "energy end / slew end |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        verdict = _verdict_text(r)
        out.append(f"| {r.case} | {r.model} | {r.law} | {verdict} | {r.rms_mm:.3f} | "
                   f"{r.peak_v:.3g} | {r.max_power_w:.3g} | {r.energy_ratio:.3g} |")
    return "\n".join(out)


def blocks(study: SaturationStudy) -> dict[str, str]:
    return {"saturation-runs": _table(study.rows),
            "saturation-fe-modes": _table(study.fe_modes),
            "saturation-refinement": _refinement_table(study),
            "saturation-strategy-summary": _strategy_summary(study.strategy),
            "saturation-strategy": _strategy_table(study.strategy),
            "saturation-mechanism": _mechanism_table(study)}


def write(study: SaturationStudy, out: Path | None = None) -> list[Path]:
    page = _common.page(out, PAGE)
    _docs.write(page, blocks(study))
    return [page] + ([study.strategy_figure] if study.strategy_figure else [])


def main(argv=None) -> int:
    return _common.main(argv, "saturation", __doc__, run, write)


if __name__ == "__main__":
    sys.exit(main())
