"""Real-time factors of the default 12 s composite slew on each model, and where the time goes.

    .venv/bin/python scripts/bench.py [--repeat 3] [--set section.key=value ...] [--grid 101]
                                      [--sweep 100] [--no-design] [--write]
    FLEXSIM_JIT=0 .venv/bin/python scripts/bench.py     # the same step interpreted, for the ratio

Printed from one run: each model's real-time factor and their ratio (FE / MuJoCo, measured in
the same run; issue 11's target 100); a gain sweep of ``--sweep`` composite slews per model with
the setup shared (target: the FE sweep in < 5 % of the MuJoCo one); ``--write`` puts those
figures in docs/speed_fe.md and the design figures below in docs/speed_design.md, which
``scripts/update_readme.py`` copies into README "Speed".
Then the design map's time on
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
- FE: ``build`` (the reduced model and the step matrices, once per link and gains: cached),
  ``physics`` (the compiled loop, :func:`flexsim.run._kernels.fe_steps`: exact step, PZT law and
  saturation together, so ``control`` is inside it, and the per-step series it logs),
  ``logging`` (the rest: the profile, the shape frames, the metrics).

Real-time factor = simulated seconds / wall seconds of the run (build excluded; printed too).
Prints the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from controllers import PztFeedback  # noqa: E402
from flexsim.run import _kernels as _jit  # noqa: E402
from flexsim import config  # noqa: E402
from flexsim.run import maneuver  # noqa: E402
from flexsim.chain import tuning  # noqa: E402
from flexsim.fe import model as fe_model  # noqa: E402
from flexsim.run import fe_run  # noqa: E402
from flexsim.run import mujoco_run as mj_sim  # noqa: E402
from flexsim.run.simulate import simulate  # noqa: E402


ROOT = Path(__file__).resolve().parents[1]
FE_DOC = ROOT / "docs" / "speed_fe.md"   # the README "Speed" block of the FE figures
DESIGN_DOC = ROOT / "docs" / "speed_design.md"   # ... and of the design figures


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
    """The run (its reduced model and step matrices built once per link and gains, then cached:
    ``build``, timed from scratch), and the compiled loop alone on the same run (``physics``:
    the exact step with the PZT law and saturation inside it, and the series it logs; the rest
    is ``logging``: the profile, the shape frames, the metrics)."""
    law = PztFeedback.from_config(cfg, "composite")
    profile = maneuver.build(cfg)
    fe_run._CACHE.clear()
    t = time.perf_counter()
    simulate(cfg, "composite", "fe")
    first = time.perf_counter() - t
    total = best(lambda: simulate(cfg, "composite", "fe"), repeat)
    calls = []
    kernel = _jit.fe_steps

    def timed(*a):
        t0 = time.perf_counter()
        out = kernel(*a)
        calls.append(time.perf_counter() - t0)
        return out

    loop = []
    for _ in range(repeat):
        calls.clear()
        _jit.fe_steps = timed
        try:
            fe_run.run(cfg, law, profile)
        finally:
            _jit.fe_steps = kernel
        loop.append(sum(calls))
    phys = min(loop)
    return {"build": max(0.0, first - total), "total": total, "physics": phys, "control": 0.0,
            "logging": max(0.0, total - phys)}


def gain_sweep(cfg, n):
    """Wall time of ``n`` default composite slews on each model, the gains of every patch scaled
    by factors from 0.5 to 2 (one per run), the setup shared as a sweep shares it (the chain and
    the FE reduced model are built once per link; FE step matrices depend on the gains)."""
    scales = np.geomspace(0.5, 2.0, n)
    cfgs = [replace(cfg, patches=[replace(pt, k_L=s * pt.k_L, k_A=s * pt.k_A)
                                  for pt in cfg.patches]) for s in scales]
    out = {}
    for model in ("fe", "mujoco"):
        simulate(cfgs[0], "composite", model)   # the shared setup
        t = time.perf_counter()
        for i, c in enumerate(cfgs):
            simulate(c, "composite", model)
            if (i + 1) % 25 == 0:
                print(f"  {model}: {i + 1}/{n} slews", file=sys.stderr, flush=True)
        out[model] = time.perf_counter() - t
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--grid", type=int, default=101, help="design map gains per axis")
    ap.add_argument("--no-design", action="store_true", help="skip the design figures")
    ap.add_argument("--sweep", type=int, default=100,
                    help="slews per model in the gain sweep (0: none)")
    ap.add_argument("--write", action="store_true",
                    help=f"write the FE figures to {FE_DOC.relative_to(ROOT)} (README \"Speed\")")
    args = ap.parse_args()
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    cfg = config.load(None, args.overrides)
    load = os.getloadavg()[0]
    print(f"load average {load:.1f}")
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
    ratio = rtf["fe"] / rtf["mujoco"]
    print(f"FE / MuJoCo real-time factor: {ratio:.1f} (the FE run is {ratio:.1f}x faster; "
          f"issue 11's target: >= 100)")
    sweep = gain_sweep(cfg, args.sweep) if args.sweep > 0 else None
    if sweep:
        share = 100 * sweep["fe"] / sweep["mujoco"]
        print(f"gain sweep, {args.sweep} composite slews per model: FE {sweep['fe']:.2f} s, "
              f"MuJoCo {sweep['mujoco']:.2f} s, FE = {share:.1f} % of MuJoCo (target < 5 %)")
    load_end = os.getloadavg()[0]   # other jobs that start during the run slow both sides
    print(f"load average at the end {load_end:.1f}")
    if args.write:
        FE_DOC.write_text(_fe_block(cfg, args, rtf, sweep, f"{load:.1f} (at the end {load_end:.1f})"))
        print(f"wrote {FE_DOC.relative_to(ROOT)}")
    if not args.no_design:
        figures = bench_design(cfg, args)
        if args.write:
            DESIGN_DOC.write_text(_design_block(args, figures, load))
            print(f"wrote {DESIGN_DOC.relative_to(ROOT)}")
    return 0


def _design_block(args, f, load) -> str:
    """The README "Speed" block of the design figures (``--write``)."""
    return (f"The full design map ({f['positions']} positions x {args.grid}^2 gains x "
            f"{f['modes']} modes) takes {f['map_s']:.2f} s on one core, and `flexsim design "
            f"--json` takes {f['ratio']:.2f}x the wall time of `flexsim simulate --json` "
            f"({f['design_s']:.2f} s against {f['simulate_s']:.2f} s, each in its own process, "
            f"the second of two runs; load average {load:.1f} on the 2-core machine; issue 16's "
            f"target: <= 2x); made by `scripts/bench.py --write`.\n")


def _fe_block(cfg, args, rtf, sweep, load) -> str:
    """The README "Speed" block of the FE figures (``--write``)."""
    lines = [f"Default composite slew ({cfg.maneuver.angle_deg:g} deg over "
             f"{cfg.maneuver.rise_time_s:g} s, window {cfg.sim.duration_s:g} s, "
             f"h = {cfg.sim.timestep_s:g} s), one core, best of {args.repeat}, load average "
             f"{load} on the 2-core machine; made by `scripts/bench.py --write`.", "",
             "| model | real-time x |", "|---|---:|",
             f"| MuJoCo chain ({cfg.sim.bodies} bodies) | {rtf['mujoco']:.0f} |",
             f"| FE ({cfg.sim.fe_modes} modes + static residual) | {rtf['fe']:.0f} |", "",
             f"FE / MuJoCo in the same run: {rtf['fe'] / rtf['mujoco']:.1f}x (issue 11's "
             f"target: 100x)."]
    if sweep:
        lines.append(f"Gain sweep of {args.sweep} composite slews per model (gains x 0.5..2, "
                     f"setup shared): FE {sweep['fe']:.2f} s, MuJoCo {sweep['mujoco']:.1f} s, "
                     f"FE = {100 * sweep['fe'] / sweep['mujoco']:.1f} % of MuJoCo (target "
                     f"< 5 %).")
    return "\n".join(lines) + "\n"


def bench_design(cfg, args) -> dict:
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
    return {"positions": len(dm.positions_m), "modes": dm.n_modes, "map_s": map_s,
            "design_s": design_s, "simulate_s": sim_s, "ratio": design_s / sim_s}


if __name__ == "__main__":
    sys.exit(main())
