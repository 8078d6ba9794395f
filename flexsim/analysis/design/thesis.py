"""The thesis's placement study (section 3.4) reproduced: 7 equal elements, the patch one element.

The thesis models the clamped link with 7 Hermite elements (14 DOF) and lets the PZT occupy one
whole element (1/7 m, although the patch is 50 mm long), sliding it over elements 2-7, with
``0 <= k_A, k_L <= 1e4`` (Figs. 3.2-3.9). :func:`thesis_config` builds that model from a
configuration (only ``pzt.length_m`` and the mesh change), and :func:`table_4_3` evaluates the
eigenvalues at the Table 4.2 gains on it and on the converged model with the real 50 mm patch.

``THESIS_TABLE_4_3`` holds the thesis's printed numbers. They are QUOTED FROM THE THESIS as the
reference column only; nothing here is fitted to them. The errata explain why they cannot come
from the Table 4.1 beam (first three frequencies ~1.9, 11.9, 33.3 rad/s, ratios 1 : 6.27 : 17.5).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import fe
from ...config import Config, Patch
from . import maps

N_ELEMENTS = 7
ELEMENTS = (2, 3, 4, 5, 6, 7)

# Table 4.3 of the thesis, QUOTED (not computed): {(element, controller): (a1, b1, a2, b2, a3, b3)}.
# The printed "-0.99" for b_1 (element 6, L-type) is read as 0.99 (every other b carries an "i").
THESIS_TABLE_4_3 = {
    (2, "L"): (-0.47, 1.01, -0.17, 39.61, 0.002, 239.7),
    (2, "A"): (-64.04, 2.17, -2.37, 47.36, -0.13, 291.96),
    (2, "C"): (-81.12, 2.32, -3.185, 49.03, -0.214, 297.19),
    (4, "L"): (-0.31, 1.12, -0.19, 39.8, -0.001, 244.0),
    (4, "A"): (-57.18, 2.15, -3.15, 48.11, -0.12, 289.89),
    (4, "C"): (-70.33, 2.28, -5.46, 50.47, -0.189, 291.5),
    (6, "L"): (-0.12, 0.99, -0.16, 38.3, 0.001, 240.0),
    (6, "A"): (-48.93, 2.09, -1.02, 45.8, -1.02, 299.62),
    (6, "C"): (-67.72, 2.27, -1.98, 47.04, -1.04, 302.81),
}

# Table 4.2: the gain used with the patch on each element (V s/m for k_L, V s/rad for k_A), and
# the real patch's start in the thesis's final layout, which lies on the same element.
TABLE_4_2 = {2: (7500.0, 0.21), 4: (6000.0, 0.47), 6: (3000.0, 0.73)}
CONTROLLERS = {"L": "L-type", "A": "A-type", "C": "composite"}


def thesis_config(cfg: Config) -> Config:
    """``cfg`` with a patch as long as one of 7 equal elements and a 7-element mesh."""
    length = cfg.beam.length_m
    out = replace(cfg, pzt=replace(cfg.pzt, length_m=length / N_ELEMENTS),
                  sim=replace(cfg.sim, fe_elements=N_ELEMENTS))
    return out.with_patches([])


def element_start(cfg: Config, element: int) -> float:
    """Start (m) of element ``element`` (1-based) of the 7-element mesh."""
    return cfg.beam.length_m * (element - 1) / N_ELEMENTS


def thesis_map(cfg: Config, grid: int = 101, gain_max: float = 1e4, n_modes: int = 10,
               chatter_tol: float = 0.0, progress: bool = True) -> maps.DesignMap:
    """Maps of Figs. 3.2-3.7 on the 7-element model: every mode retained (14 DOF, no residual)."""
    tc = thesis_config(cfg)
    pos = [element_start(tc, j) for j in ELEMENTS]
    return maps.design_map(tc, positions_m=pos, gain_max=gain_max, grid=grid, n_modes=n_modes,
                           retained=2 * N_ELEMENTS, progress=progress, chatter_tol=chatter_tol)


def _gains(controller: str, k: float):
    return {"L": (k, 0.0), "A": (0.0, k), "C": (k, k)}[controller]


def table_4_3(cfg: Config, retained: int = 12) -> list[dict]:
    """Rows of Table 4.3: for elements 2, 4, 6 and the L/A/composite gains of Table 4.2, the first
    three eigenvalues (a_k 1/s, b_k rad/s) quoted from the thesis, ours on the 7-element model, and
    ours on the converged model (``cfg``'s mesh) with the real 50 mm patch at its Table 4.2 start.
    Also ``omega`` (rad/s) of each patch-loaded model."""
    tc = thesis_config(cfg)
    rows = []
    for element, (k, start) in TABLE_4_2.items():
        seven = fe.assemble(tc.with_patches([Patch(start_m=element_start(tc, element))]))
        real = fe.assemble(maps.single_patch_config(cfg, start))
        mp7 = maps.modal_patches(seven, 2 * N_ELEMENTS)
        mpr = maps.modal_patches(real, retained)
        for ctl in CONTROLLERS:
            k_L, k_A = _gains(ctl, k)
            t7 = maps.tracked_modes(mp7, [[k_L]], [[k_A]], 3)
            tr = maps.tracked_modes(mpr, [[k_L]], [[k_A]], 3)
            rows.append({
                "element": element, "controller": CONTROLLERS[ctl], "k_L": k_L, "k_A": k_A,
                "patch_start_m": start,
                "thesis": dict(zip(("a1", "b1", "a2", "b2", "a3", "b3"),
                                   THESIS_TABLE_4_3[(element, ctl)])),
                "seven_element": _ab(t7), "converged": _ab(tr),
                "omega_seven": mp7.omega[:3].tolist(), "omega_converged": mpr.omega[:3].tolist(),
            })
    return rows


def _ab(t: maps.Tracked) -> dict:
    out = {}
    for k in range(3):
        out[f"a{k + 1}"] = float(t.a[0, k])
        out[f"b{k + 1}"] = float(t.b[0, k])
    return out


def l_type_tip_sweep(cfg: Config, k_L: np.ndarray, n_modes: int = 10) -> maps.Tracked:
    """Fig. 3.9: L-type feedback alone, patch on element 7 (the tip), eigenvalues vs ``k_L``."""
    tc = thesis_config(cfg)
    model = fe.assemble(tc.with_patches([Patch(start_m=element_start(tc, 7))]))
    mp = maps.modal_patches(model, 2 * N_ELEMENTS)
    k_L = np.asarray(k_L, float).reshape(-1, 1)
    return maps.tracked_modes(mp, k_L, np.zeros_like(k_L), n_modes)
