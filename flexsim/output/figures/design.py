"""Figures of the design study (matplotlib, Agg backend; PNG). Each function writes one file.

Axes follow the thesis: k_L (V s/m) horizontal, k_A (V s/rad) vertical; solid curves a_k = 0
(3.3), dashed curves b_k = (1 + chatter_tol) omega_k (3.4; the thesis's b_k = omega_k when the
tolerance is 0), light grey the feasible region of modes 1..K.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..files import atomic  # noqa: E402

from ...analysis.design import maps  # noqa: E402


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic(path) as tmp:  # never a half-written figure under its name
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format=path.suffix[1:] or "png")
    plt.close(fig)
    return path


def _boundaries(ax, dm: maps.DesignMap, i: int) -> None:
    kl, ka = dm.k_L, dm.k_A
    feas = dm.feasible[i].T.astype(float)
    if feas.any():
        ax.contourf(kl, ka, feas, levels=[0.5, 1.5], colors=["0.85"])
    colors = plt.cm.tab10(np.arange(dm.n_modes) % 10)
    for k in range(dm.n_modes):
        a = dm.a[i, :, :, k].T
        rise = (dm.b[i, :, :, k] / ((1 + dm.chatter_tol) * dm.omega[i, k]) - 1.0).T
        if np.nanmin(a) < 0 < np.nanmax(a):
            ax.contour(kl, ka, a, levels=[0.0], colors=[colors[k]], linestyles="solid",
                       linewidths=1.2)
        if np.nanmin(rise) < 0 < np.nanmax(rise):
            ax.contour(kl, ka, rise, levels=[0.0], colors=[colors[k]], linestyles="dashed",
                       linewidths=1.0)
        ax.plot([], [], color=colors[k], label=f"mode {k + 1}")
    ax.plot([], [], "k-", label="$a_k = 0$")
    ax.plot([], [], "k--", label=r"$b_k = (1+\tau)\,\omega_k$" if dm.chatter_tol else
            r"$b_k = \omega_k$")
    ax.set_xlabel("$k_L$ (V s/m)")
    ax.set_ylabel("$k_A$ (V s/rad)")
    ax.legend(fontsize=6, loc="upper right", ncol=2)


def placement(dm: maps.DesignMap, i: int, path, title: str) -> Path:
    """Figs. 3.2-3.8 in one: left the boundaries and feasible region, right the a_1 contours."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    _boundaries(ax1, dm, i)
    frac = dm.feasible[i].mean()
    ax1.set_title(f"{title}: feasible {100 * frac:.1f}% of the grid "
                  f"(chatter tol {100 * dm.chatter_tol:g}%)", fontsize=9)
    a1 = dm.a[i, :, :, 0].T
    cs = ax2.contourf(dm.k_L, dm.k_A, a1, levels=15, cmap="viridis_r")
    fig.colorbar(cs, ax=ax2, label="$a_1$ (1/s)")
    if dm.feasible[i].any():
        ax2.contour(dm.k_L, dm.k_A, dm.feasible[i].T.astype(float), levels=[0.5],
                    colors="w", linewidths=1.5)
        b = dm.best(i, 1)
        ax2.plot(b["k_L"], b["k_A"], "r*", ms=12, label=f"best $a_1$ = {b['a']:.4g} 1/s")
        ax2.legend(fontsize=7, loc="lower right")
    ax2.set_xlabel("$k_L$ (V s/m)")
    ax2.set_ylabel("$k_A$ (V s/rad)")
    ax2.set_title("decay rate of mode 1 (white: feasible boundary)", fontsize=9)
    return _save(fig, path)


def summary(dm: maps.DesignMap, path, title: str = "") -> Path:
    """Best decay -a_k of modes 1-3 against patch position, in the feasible region (solid) and
    the stable region (dotted), and the feasible share of the gain grid."""
    fig, ax = plt.subplots(figsize=(8, 4.4))
    x = dm.positions_m
    for k, col in zip(range(3), ("C0", "C1", "C2")):
        for region, style, lab in ((dm.feasible, "-", "feasible"),
                                   (dm.all_stable, ":", "stable only")):
            best = [dm.best(i, k + 1, region[i]) for i in range(len(x))]
            y = np.array([-b["a"] if b else np.nan for b in best])
            ax.semilogy(x, y, style, color=col, label=f"mode {k + 1}, {lab}")
    ax.set_xlabel("patch start from the hub (m)")
    ax.set_ylabel("best decay rate $-a_k$ (1/s)")
    ax2 = ax.twinx()
    ax2.plot(x, 100 * dm.feasible.mean(axis=(1, 2)), "k-", alpha=0.3, lw=3)
    ax2.set_ylabel("feasible share of the gain grid (%, grey)")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title or "best decay per mode against placement", fontsize=9)
    return _save(fig, path)


def l_type_sweep(k_L: np.ndarray, t: maps.Tracked, path) -> Path:
    """Fig. 3.9: a_k of L-type feedback alone, patch on the tip element, against k_L."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for k in range(t.a.shape[1]):
        ax.plot(k_L, t.a[:, k], lw=2 if k < 3 else 0.8, label=f"mode {k + 1}")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("$k_L$ (V s/m), $k_A$ = 0")
    ax.set_ylabel("$a_k$ (1/s)")
    ax.set_title("L-type feedback alone, patch on element 7 (7-element model)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    return _save(fig, path)


def joint_comparison(designs: dict, path) -> Path:
    """Decay rates -a_k of modes 1-10 of several multi-patch designs {label: JointDesign}."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    for n, (label, d) in enumerate(designs.items()):
        k = np.arange(1, d.a.size + 1)
        ax.semilogy(k + 0.1 * n, -d.a, "o-", label=f"{label}: max(a_1..a_3) = "
                    f"{d.slowest_decay:.4f} 1/s")
        for s in d.starts_m:
            ax2.plot([s, s + 0.05], [n, n], lw=8, solid_capstyle="butt", color=f"C{n}")
    ax.set_xlabel("mode k")
    ax.set_ylabel("decay rate $-a_k$ (1/s)")
    ax.legend(fontsize=7)
    ax2.set_yticks(range(len(designs)), list(designs))
    ax2.set_xlim(0, 1)
    ax2.set_xlabel("position along the link (m)")
    ax2.set_title("patch layouts", fontsize=9)
    return _save(fig, path)


def write_figures(dm: maps.DesignMap, out: Path, step_m: float = 0.1,
                  designs: dict | None = None) -> list[Path]:
    """Summary figure, placement figures every ``step_m`` of the sweep, joint comparison."""
    out = Path(out)
    paths = [summary(dm, out / "summary.png",
                             f"one patch, {len(dm.positions_m)} positions, "
                             f"{dm.k_L.size}x{dm.k_A.size} gains, modes 1-{dm.n_modes}")]
    pos = dm.positions_m
    picks = sorted({int(np.argmin(np.abs(pos - x)))
                    for x in np.arange(pos[0], pos[-1] + 1e-9, step_m)} | {len(pos) - 1})
    for i in picks:
        paths.append(placement(dm, i, out / f"placement_{pos[i]:.3f}m.png",
                                       f"patch at {pos[i]:.3f} m"))
    if designs:
        paths.append(joint_comparison(designs, out / "joint.png"))
    return paths
