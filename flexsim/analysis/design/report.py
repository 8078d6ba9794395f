"""The design study as data: the single-patch maps, the per-position best gains and the joint
design, gathered into one JSON-able dict (the schema of ``flexsim design --json``), and the
figures written from it.

JSON (SI units; a in 1/s, b and omega in rad/s, k_L in V s/m, k_A in V s/rad)::

    {"positions": [{"start_m", "pure_A_unstable", "feasible_fraction",
                    "best": [{"mode", "k_A", "k_L", "a", "b"}, ...],     # modes 1-3, feasible
                    "best_stable": [...]}, ...],                         # (3.3) only
     "joint_design": {"design": {...}, "thesis": {...}, "evaluations", "time_domain"},
     "best_per_mode": [{"mode", "start_m", "k_A", "k_L", "a", "b"}, ...],
     "settings": {"modes", "grid", "gain_max", "chatter_tol", "retained_modes", "eig_fraction"}}

``best`` is empty at a position whose feasible region is empty.
"""

from __future__ import annotations

from concurrent.futures.process import BrokenProcessPool

from threadpoolctl import threadpool_limits

from ...config import Config
from . import joint, maps

DEFAULT_CHATTER_TOL = 0.05
REPORT_MODES = 3


def position_entries(dm: maps.DesignMap) -> list[dict]:
    out = []
    k = min(REPORT_MODES, dm.n_modes)
    for i, x in enumerate(dm.positions_m):
        best = [dm.best(i, m) for m in range(1, k + 1)]
        stable = [dm.best(i, m, dm.all_stable[i]) for m in range(1, k + 1)]
        out.append({
            "start_m": float(x), "pure_A_unstable": bool(dm.pure_A_unstable[i]),
            "feasible_fraction": float(dm.feasible[i].mean()),
            "best": [b for b in best if b is not None],
            "best_stable": [b for b in stable if b is not None],
        })
    return out


def best_per_mode(dm: maps.DesignMap) -> list[dict]:
    """For each mode 1-3, the placement and gains with the fastest decay inside the feasible
    region over all positions (absent if no position has a feasible point)."""
    out = []
    for m in range(1, min(REPORT_MODES, dm.n_modes) + 1):
        cands = [(b["a"], i, b) for i in range(len(dm.positions_m))
                 if (b := dm.best(i, m)) is not None]
        if cands:
            _, i, b = min(cands, key=lambda c: c[0])
            out.append({"start_m": float(dm.positions_m[i]), **b})
    return out


def thesis_layout(cfg: Config):
    """The configuration's own patches as (starts, k_L, k_A): Table 4.2 in the defaults."""
    p = cfg.patches
    return ([q.start_m for q in p], [q.k_L for q in p], [q.k_A for q in p])


def start_joint(cfg: Config, gain_max: float, n_modes: int, retained: int, chatter_tol: float,
                max_evals: int = 300):
    """The joint design's search from the configured layout, started in another process before
    the map (it needs none of it): pass the result to :func:`joint_entry` as ``first``. None
    when the configuration does not have 3 patches or no process can be forked."""
    mine = thesis_layout(cfg)
    if len(mine[0]) != 3:
        return None
    return joint.search_first(cfg, mine, gain_max, n_modes, retained, chatter_tol, max_evals)


def joint_entry(cfg: Config, dm: maps.DesignMap, gain_max: float, max_evals: int = 300,
                progress=None, first=None) -> tuple[dict, joint.JointDesign, joint.JointDesign]:
    """Joint 3-patch design from the configured layout and from the map's single-patch optima,
    and the configured layout judged on the same model. ``first``: :func:`start_joint`'s
    handle for the same settings (the result is the same with or without it). ``progress``:
    optional callable ``progress(n=1)``, told of every evaluation (of the first search's at
    once, when it is taken from ``first``)."""
    n_modes, tol, ret = dm.n_modes, dm.chatter_tol, dm.retained_modes
    starts = []
    mine = thesis_layout(cfg)
    state = None
    if first is not None:
        try:
            state = first.result()
        except BrokenProcessPool:   # the forked search died (killed): search here instead
            state = None
        if state is not None and progress is not None:
            progress(state.count)
    if len(mine[0]) == 3:
        starts.append(mine)
    from_map = joint.starts_from_map(dm, cfg)
    if from_map is not None:
        starts.append(from_map)
    if not starts:
        raise ValueError("joint design: the configuration does not have 3 patches and the map "
                         "offers no feasible single-patch optimum to start from")
    design, n = joint.optimise(cfg, starts, gain_max, n_modes, ret, tol, max_evals, progress,
                               first=state)
    thesis = None
    if len(mine[0]) == 3:
        # One BLAS thread, as in the search: with OpenBLAS's threads these small solves took
        # 1.4-2.0 s instead of 0.08-0.15 s on the 2-core machine with another job running.
        with threadpool_limits(1):
            thesis = joint.evaluate(cfg, *mine, n_modes, ret, tol, full_check=True)
    entry = {"design": design.as_dict(), "thesis": thesis.as_dict() if thesis else None,
             "evaluations": n, "search_starts": [
                 {"starts_m": list(map(float, s)), "k_L": list(map(float, kl)),
                  "k_A": list(map(float, ka))} for s, kl, ka in starts],
             "time_domain": None}
    return entry, design, thesis


def time_domain(cfg: Config, designs: dict) -> dict:
    """Slew each design {label: JointDesign} with the FE slew simulator (composite law)."""
    from ...run import simulate

    out = {}
    for label, d in designs.items():
        res = simulate.simulate(cfg.with_patches(d.patches()), "composite", model="fe")
        m = res.metrics
        out[label] = {"stable": bool(res.stable), "tip_peak_after_slew_m": m.tip_peak_after_slew_m,
                      "tip_rms_after_slew_m": m.tip_rms_after_slew_m,
                      "settling_time_s": m.settling_time_s, "max_voltage_v": list(m.max_voltage_v),
                      "duration_s": res.duration_s}
    return out
