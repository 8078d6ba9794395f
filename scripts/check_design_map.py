"""Check the compiled design map against the NumPy implementations on the full default map.

    .venv/bin/python scripts/check_design_map.py [--grid N]

The reference: every grid point by batched ``numpy.linalg.eigvals`` + overlap tracking
(:func:`flexsim.analysis.design.maps.tracked_modes`, the product's own fallback), one position
at a time (about 75 s on one core). (When the kernel landed it was also checked against the
NumPy Newton map it replaced, commit 01809ae; that code imports the old flat module layout and
no longer loads in this tree, so the check was dropped with the re-tree.)

Passes when: the eigenvalues agree within 1e-8 relative, the overdamped
flags, the stable mask (3.3) and the feasible masks at chatter tolerance 0 and the report's 5 %
are identical, and the best gains per position and mode (``report.position_entries``,
``report.best_per_mode``) are the same grid points. Exit status 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from flexsim import config
from flexsim import fe
from flexsim.analysis.design import maps, report

RTOL = 1e-8


def _eigvals_map(cfg, dm: maps.DesignMap) -> maps.DesignMap:
    KL, KA = (g.reshape(-1, 1) for g in np.meshgrid(dm.k_L, dm.k_A, indexing="ij"))
    shape = dm.a.shape[1:]
    a, b = np.empty_like(dm.a), np.empty_like(dm.b)
    over, ovl = np.empty_like(dm.overdamped), np.empty_like(dm.overlap_min)
    with threadpool_limits(1):
        for i, x in enumerate(dm.positions_m):
            mp = maps.modal_patches(fe.assemble(maps.single_patch_config(cfg, x)),
                                    dm.retained_modes)
            t = maps.tracked_modes(mp, KL, KA, dm.n_modes)
            a[i], b[i] = t.a.reshape(shape), t.b.reshape(shape)
            over[i] = t.overdamped.reshape(shape)
            ovl[i] = t.overlap.min(axis=1).reshape(shape[:-1])
    return maps.DesignMap(dm.positions_m, dm.k_L, dm.k_A, dm.omega, a, b, over, ovl,
                          dm.retained_modes)


def _same_best(x: list[dict], y: list[dict]) -> bool:
    if len(x) != len(y):
        return False
    for p, q in zip(x, y):
        if set(p) != set(q):
            return False
        for key in p:
            if key in ("a", "b"):
                if abs(p[key] - q[key]) > RTOL * max(abs(q[key]), 1e-300):
                    return False
            elif isinstance(p[key], list):
                if not _same_best(p[key], q[key]):
                    return False
            elif p[key] != q[key]:
                return False
    return True


def compare(got: maps.DesignMap, ref: maps.DesignMap, name: str) -> bool:
    lg, lr = got.a + 1j * got.b, ref.a + 1j * ref.b
    nan_same = np.array_equal(np.isnan(lg), np.isnan(lr))
    fin = np.isfinite(lr)
    err = float(np.max(np.abs(lg[fin] - lr[fin]) / np.abs(lr[fin]))) if fin.any() else 0.0
    checks = {
        f"eigenvalues within {RTOL:g} relative (worst {err:.2e})": err <= RTOL and nan_same,
        "overdamped flags identical": np.array_equal(got.overdamped, ref.overdamped),
        "stable mask identical": np.array_equal(got.stable, ref.stable),
    }
    for tol in (0.0, report.DEFAULT_CHATTER_TOL):
        g, r = got.with_chatter_tol(tol), ref.with_chatter_tol(tol)
        diff = int((g.feasible != r.feasible).sum())
        checks[f"feasible mask identical at chatter tol {tol:g} ({diff} differ)"] = diff == 0
        checks[f"best gains identical at chatter tol {tol:g}"] = (
            _same_best(report.position_entries(g), report.position_entries(r))
            and _same_best(report.best_per_mode(g), report.best_per_mode(r)))
    ok = all(checks.values())
    print(f"against {name}: {'PASS' if ok else 'FAIL'}")
    for text, passed in checks.items():
        print(f"  [{'ok' if passed else 'FAIL'}] {text}")
    return ok


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grid", type=int, default=101)
    args = p.parse_args()
    cfg = config.defaults()
    t0 = time.perf_counter()
    dm = maps.design_map(cfg, grid=args.grid, workers=1, progress=False)
    print(f"compiled map: {len(dm.positions_m)} positions x {args.grid}^2 gains x "
          f"{dm.n_modes} modes in {time.perf_counter() - t0:.1f} s (compile or cache load "
          f"included), eigvals share {100 * dm.eig_fraction:.2f} %")
    t0 = time.perf_counter()
    ref = _eigvals_map(cfg, dm)
    print(f"eigvals reference in {time.perf_counter() - t0:.1f} s")
    ok = compare(dm, ref, "batched eigvals at every point")
    print("RESULT:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
