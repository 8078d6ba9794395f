"""Figures of a sweep (matplotlib, Agg backend): PNG files of ``results.parquet``'s post-slew RMS.

- :func:`heatmap`: two grid keys, one panel per controller (and model); runs that are not
  ``ok`` are left blank;
- :func:`scatter`: the RMS against each varied key, a colour per controller;
- :func:`histogram`: the RMS distribution per controller (a random sweep).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .slew import STYLE, _save  # noqa: E402

METRIC = "tip_rms_after_slew_m"
LABEL = "post-slew tip RMS (mm)"


def _cases(rows):
    return sorted({(r["controller"], r["model"]) for r in rows})


def _rms_mm(r):
    v = r.get(METRIC)
    return np.nan if r["status"] != "ok" or v is None else 1e3 * v


def heatmap(rows: list[dict], kx: str, ky: str, path) -> Path:
    """The RMS over the grid of ``kx`` x ``ky``, one panel per (controller, model)."""
    cases = _cases(rows)
    xs = sorted({r[kx] for r in rows})
    ys = sorted({r[ky] for r in rows})
    fig, axes = plt.subplots(1, len(cases), figsize=(4.6 * len(cases), 4.0), squeeze=False)
    for ax, (ctrl, model) in zip(axes[0], cases):
        z = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if (r["controller"], r["model"]) == (ctrl, model):
                z[ys.index(r[ky]), xs.index(r[kx])] = _rms_mm(r)
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis",
                       extent=_extent(xs) + _extent(ys))
        fig.colorbar(im, ax=ax, label=LABEL)
        ax.set(title=f"{STYLE.get(ctrl, (None, ctrl))[1]} ({model})", xlabel=kx, ylabel=ky)
    fig.tight_layout()
    return _save(fig, path)


def _extent(vals) -> list[float]:
    v = np.asarray(vals, float)
    if len(v) == 1:
        return [v[0] - 0.5, v[0] + 0.5]
    half = 0.5 * (v[1] - v[0])
    return [v[0] - half, v[-1] + half]


def scatter(rows: list[dict], keys: list[str], path) -> Path:
    """The RMS against each numeric key in ``keys``, one panel per key."""
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.6), squeeze=False)
    for ax, key in zip(axes[0], keys):
        for ctrl, model in _cases(rows):
            sel = [r for r in rows if (r["controller"], r["model"]) == (ctrl, model)]
            color, name = STYLE.get(ctrl, (None, ctrl))
            ax.plot([r[key] for r in sel], [_rms_mm(r) for r in sel], "o", ms=3, alpha=0.6,
                    color=color, label=f"{name} ({model})")
        ax.set(xlabel=key, ylabel=LABEL)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def histogram(rows: list[dict], path) -> Path:
    """The RMS distribution of the runs that are ``ok``, per (controller, model)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for ctrl, model in _cases(rows):
        v = np.array([_rms_mm(r) for r in rows if (r["controller"], r["model"]) == (ctrl, model)])
        v = v[np.isfinite(v)]
        if v.size:
            color, name = STYLE.get(ctrl, (None, ctrl))
            ax.hist(v, bins=30, histtype="step", color=color, label=f"{name} ({model})")
    ax.set(xlabel=LABEL, ylabel="runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def sweep_figures(rows: list[dict], grid_keys: list[str], random_keys: list[str],
                  out) -> list[Path]:
    """The figures a sweep writes into its folder: a heat map for two grid keys, else a scatter
    over the numeric keys, and a histogram when any key is random."""
    out = Path(out)
    numeric = [k for k in grid_keys + random_keys
               if all(isinstance(r[k], (int, float)) for r in rows)]
    paths = []
    if len(grid_keys) == 2 and not random_keys and set(grid_keys) <= set(numeric):
        paths.append(heatmap(rows, *grid_keys, out / "heatmap.png"))
    elif numeric:
        paths.append(scatter(rows, numeric, out / "scatter.png"))
    if random_keys:
        paths.append(histogram(rows, out / "histogram.png"))
    return paths

