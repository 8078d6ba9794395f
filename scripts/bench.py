"""Real-time factors of the default 12 s composite slew on each model, and where the time goes.

    .venv/bin/python scripts/bench.py [--repeat 3] [--set section.key=value ...] [--grid 101]
    FLEXSIM_JIT=0 .venv/bin/python scripts/bench.py     # the same step interpreted, for the ratio

Printed from one run: each model's real-time factor and their ratio; the design map's time on
one core (``--grid`` gains per axis, default the command's 101) and the ratio of the wall time
of ``flexsim design --json`` to that of ``flexsim simulate --json``, each in its own process as a
user runs them, after a warm-up run of each (issue 16's figures; ``--no-design`` leaves them
out).

One core: BLAS threads are limited to 1 (MuJoCo steps on one thread anyway). For each model it
times the whole run (``flexsim.run.simulate.simulate``, the simulated window is ``sim.duration_s``)
and, separately on the same model, the loop's parts:

- MuJoCo: ``build`` (chain parameters, tuning and compilation, once per configuration: cached
  by later runs), ``physics`` (the hub reference and ``mj_step`` alone, same steps),
  ``control`` (the run's loop without its logging, minus physics: the backward-Euler L part),
  ``logging`` (the rest of the run: copying the state every step, the series computed after).
  The parts are timed on the run's own step (:mod:`flexsim.run._kernels`), compiled, or
  interpreted under ``FLEXSIM_JIT=0``;
- FE: ``physics`` (the exact exponential update alone), ``control`` (feedback demand and
  saturation, the same number of times), ``logging`` (the rest).

Real-time factor = simulated seconds / wall seconds of the run (build excluded; printed too).
Prints the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from controllers import PztFeedback  # noqa: E402
from flexsim.run import _kernels as _jit  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim import fe  # noqa: E402
from flexsim.fe.modal import Modal, discretise  # noqa: E402
from flexsim.fe.slewing import damping_matrix, system_matrices  # noqa: E402
from flexsim.run import maneuver  # noqa: E402
from flexsim.chain import tuning  # noqa: E402
from flexsim.fe import model as fe_model  # noqa: E402
from flexsim.run import mujoco_run as mj_sim  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bench_mujoco(cfg, repeat):
    """The run, and its loop's parts timed on the loop the run uses (compiled or Python)."""
    import mujoco

    law = PztFeedback.from_config(cfg, "composite")
    profile = maneuver.build(cfg)
    tuning._chain_params.cache_clear()  # time the build from scratch
    fe_model._clamped_frequencies.cache_clear()
    mj_sim._COMPILED.clear()
    build = best(lambda: mj_sim.prepare(cfg, law), 1)
    total = best(lambda: simulate(cfg, "composite", "mujoco"), repeat)
    model, data, sig, ex = mj_sim.prepare(cfg, law)
    n = int(round(cfg.sim.duration_s / cfg.sim.timestep_s)) + 1
    t = np.arange(n) * cfg.sim.timestep_s
    ref = (profile.angle(t), profile.rate(t), profile.accel(t))
    l_part = mj_sim.LPart(model, sig, ex, law)
    logs = (np.zeros((n, model.nq)), np.zeros((n, model.nv)), np.zeros((n, model.nu)),
            np.zeros((n, len(law.k_L))), np.zeros(n))

    def loop(use_l):  # the run's own step (flexsim.run._kernels), without its logging
        args = mj_sim.kernel_args(data, sig, ex, l_part, False, ref, logs, use_l=use_l, log=False)
        mujoco.mj_resetData(model, data)
        _jit.step_range(model._address, data._address, 0, n, *args)

    phys = best(lambda: loop(False), repeat)  # hub reference and mj_step: the physics
    ctrl = max(0.0, best(lambda: loop(True), repeat) - phys)
    return {"build": build, "total": total, "physics": phys, "control": ctrl,
            "logging": max(0.0, total - phys - ctrl)}


def bench_fe(cfg, repeat):
    law = PztFeedback.from_config(cfg, "composite")
    total = best(lambda: simulate(cfg, "composite", "fe"), repeat)
    md = Modal(fe.assemble(cfg), cfg.sim.fe_modes, fe.structural_damping_beta(cfg))
    m = md.omega.size
    Mq, Kq = system_matrices(md, cfg)
    Cq = damping_matrix(md, cfg, law, np.ones(len(law.k_L), bool))
    phi, ga, g1 = discretise(Mq, Cq, Kq, cfg.sim.timestep_s)
    n = int(round(cfg.sim.duration_s / cfg.sim.timestep_s)) + 1
    x, f = np.zeros(2 * (m + 1)), np.zeros(m + 1)

    def physics():
        y = x
        for _ in range(n):
            y = phi @ y + ga @ f + g1 @ f

    def control():
        v = np.zeros(m)
        for _ in range(n):
            a, l_ = md.b @ v, md.l @ v
            d = -law.k_L * l_ - law.k_A * a
            np.clip(d, -law.v_max, law.v_max)
            np.abs(d) <= law.v_max

    phys, ctrl = best(physics, repeat), best(control, repeat)
    return {"build": 0.0, "total": total, "physics": phys, "control": ctrl,
            "logging": max(0.0, total - phys - ctrl)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--grid", type=int, default=101, help="design map gains per axis")
    ap.add_argument("--no-design", action="store_true", help="skip the design figures")
    args = ap.parse_args()
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    cfg = config.load(None, args.overrides)
    print(f"default slew: {cfg.maneuver.angle_deg:g} deg {cfg.maneuver.profile} over "
          f"{cfg.maneuver.rise_time_s:g} s, window {cfg.sim.duration_s:g} s, h = "
          f"{cfg.sim.timestep_s:g} s, composite controller, one core; best of {args.repeat}")
    loop = "compiled (numba)" if _jit.COMPILED else f"interpreted ({_jit.REASON})"
    print(f"MuJoCo loop: {loop}")
    print(f"{'model':<7} {'real-time x':>11} {'run s':>7} {'physics':>8} {'control':>8} "
          f"{'logging':>8} {'build s':>8}")
    rtf = {}
    for name, fn in (("mujoco", bench_mujoco), ("fe", bench_fe)):
        r = fn(cfg, args.repeat)
        tot = r["total"]
        rtf[name] = cfg.sim.duration_s / tot
        print(f"{name:<7} {rtf[name]:>11.1f} {tot:>7.3f} "
              f"{100 * r['physics'] / tot:>7.0f}% {100 * r['control'] / tot:>7.0f}% "
              f"{100 * r['logging'] / tot:>7.0f}% {r['build']:>8.2f}")
        sys.stdout.flush()
    print(f"MuJoCo / FE real-time factor: {rtf['mujoco'] / rtf['fe']:.2f}")
    if not args.no_design:
        bench_design(cfg, args)
    return 0


def bench_design(cfg, args) -> None:
    """The design map on one core, and `flexsim design --json` against `flexsim simulate --json`
    (each in its own process, as a user runs them)."""
    import subprocess

    from flexsim.analysis.design import maps

    maps.design_map(cfg, positions_m=[0.5], grid=3, workers=1, progress=False)  # load the kernel
    t = time.perf_counter()
    dm = maps.design_map(cfg, grid=args.grid, workers=1, progress=False)
    map_s = time.perf_counter() - t
    print(f"design map: {len(dm.positions_m)} positions x {args.grid}^2 gains x {dm.n_modes} "
          f"modes in {map_s:.2f} s on one core")
    sets = [a for kv in args.overrides for a in ("--set", kv)]

    def command(argv):
        """Wall time of the command as a user runs it (its own process: imports included), the
        second of two runs (the first fills Numba's and the OS's caches)."""
        cmd = [sys.executable, "-m", "flexsim", *argv, *sets]
        subprocess.run(cmd, capture_output=True, check=False)
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=False)
        return time.perf_counter() - t

    sim_s = command(["simulate", "--json"])
    design_s = command(["design", "--json", "--grid", str(args.grid)])
    print(f"flexsim design --json {design_s:.2f} s / flexsim simulate --json {sim_s:.2f} s "
          f"= {design_s / sim_s:.2f}x (issue 16's target: <= 2x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
