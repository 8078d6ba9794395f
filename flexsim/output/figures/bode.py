"""Bode figures of the linearised plants (matplotlib, Agg backend; PNG): one figure per input,
|G| and phase of the tip deflection per that input, each model open (dashed) and closed
(solid) PZT loop, and the sine-sweep points of the nonlinear MuJoCo run on top."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = {"fe": "tab:blue", "mujoco": "tab:orange"}
UNITS = {"hub_ref_rad": "m/rad", "hub_torque_nm": "m/(N m)"}


def bode(responses: dict, path, *, input_name: str, controller: str | None,
         sweeps=(), mode_hz=()) -> Path:
    """``responses``: ``{"open": r, "closed": r or None}`` with ``r`` a
    :func:`flexsim.analysis.frequency.responses` result; ``sweeps``: :class:`Sweep` objects of
    this input (drawn as markers, open or closed by their controller); ``mode_hz``: vertical
    guides at the open plant's modes."""
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for loop, r in responses.items():
        if r is None:
            continue
        j = r["inputs"].index(input_name)
        f_hz = r["omega"] / (2 * np.pi)
        for model in ("fe", "mujoco"):
            if model not in r:
                continue
            g = r[model][0, j]
            label = f"{'FE' if model == 'fe' else 'MuJoCo chain'}, " + (
                "PZT loop open" if loop == "open" else f"{controller} closed")
            ls = "--" if loop == "open" else "-"
            ax_m.loglog(f_hz, np.abs(g), ls, color=COLORS[model], lw=1.2, label=label)
            ax_p.semilogx(f_hz, np.degrees(np.angle(g)), ls, color=COLORS[model],
                          lw=1.2)
    for s in sweeps:
        closed = s.controller is not None
        label = f"sine sweep, nonlinear MuJoCo run ({s.controller + ' closed' if closed else 'open'})"
        mk = "o" if closed else "s"
        ax_m.loglog(s.frequency_hz, np.abs(s.gain), mk, mfc="none", color="k", ms=7, label=label)
        ax_p.semilogx(s.frequency_hz, np.degrees(np.angle(s.gain)), mk, mfc="none", color="k",
                      ms=7)
    for f in mode_hz:
        for ax in (ax_m, ax_p):
            ax.axvline(f, color="0.85", lw=0.8, zorder=0)
    unit = UNITS.get(input_name, "m/V")
    ax_m.set_ylabel(f"|tip deflection / {input_name}| ({unit})")
    ax_p.set_ylabel("phase (deg, wrapped to +-180)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_m.set_title(f"tip deflection per {input_name}; hub PD closed; grey: open-loop modes")
    ax_m.legend(fontsize=8, loc="lower left")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def loop_gain_curves(curves: dict, scales, path) -> Path:
    """The sampled loop's spectral radius against a factor on the law's gains:
    ``curves[(link, controller)]`` (len(scales),). Above 1: unstable."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for (link, ctl), r in curves.items():
        ax.loglog(scales, r, "-" if "damped" in link and "un" not in link else "--",
                  label=f"{ctl}, {link}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("factor on the law's gains (1: Table 4.2)")
    ax.set_ylabel("spectral radius of the 100 Hz loop")
    ax.set_title("sampled experiment loop: stable below the line")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
