"""One run API for both models: ``simulate(cfg, controller, model) -> Result``.

    from flexsim import config
    from flexsim.run.simulate import simulate
    res = simulate(config.load(), controller="composite", model="mujoco")
    res.tip_deflection_m, res.voltage_v, res.metrics.tip_rms_after_slew_m, res.to_json()

Arguments: ``cfg`` a :class:`flexsim.config.Config`; ``controller`` one of ``hub``, ``L``,
``A``, ``composite`` (:data:`controllers.CONTROLLERS`; gains from ``cfg.patches``) or a
:class:`controllers.PztFeedback`; ``model`` ``mujoco`` (:mod:`flexsim.run.mujoco_run`, the chain of
:mod:`flexsim.chain`) or ``fe`` (:mod:`flexsim.run.fe_run`); ``timestep_s`` / ``duration_s`` override
``cfg.sim``; ``progress=True`` shows a tqdm bar on stderr. The hub profile is
:func:`flexsim.run.maneuver.build` of ``cfg.maneuver`` (mode ``pd`` or ``prescribed``).

:class:`Result` (SI units, hub frame; T samples at every step from t = 0, p patches):

- ``t_s`` (T,); ``hub_angle_rad``, ``hub_rate_rad_s``, ``hub_ref_rad`` (theta_d), ``hub_torque_nm``;
- ``tip_deflection_m`` (T,): transverse tip deflection in the hub frame;
- ``voltage_v`` (T, p): applied (saturated) voltages; ``force_n`` (T, p): Eq. (4.1)
  ``E_p d31 w_p V``; ``a_signal_rad_s``, ``l_signal_m_s`` (T, p): the A and L signals;
- Lyapunov function (2.36) ``lyapunov_j = kinetic_j + strain_j + hub_spring_j`` and its rate
  ``lyapunov_rate_w = hub_power_w + pzt_power_w + hub_spring_rate_w`` with ``hub_power_w =
  theta' u``, ``pzt_power_w = sum_i c V_i a_i``, ``hub_spring_rate_w = k_p (theta - theta_d)
  (theta' - theta_d')``; with the PD law this is (2.40) ``-k_v theta'^2 + d'^T F`` plus the
  term of a moving reference that (2.37) drops;
- ``frame_t_s`` (F,), ``frame_nodes_hub_m`` (F, n, 2): the link's shape at 50 Hz, node (x, y);
- ``patch_spans_m``: [(start, end)] per patch; ``metrics``: :class:`flexsim.run.metrics.Metrics`;
- ``stable``: False if the run diverged (it then stops and keeps what it logged, ``message``
  says where) or if a voltage is still saturated over the last 10 % of the run while the link's
  energy is not falling there (a limit cycle of an unstable loop held by the amplifier limit:
  :func:`decaying`); a run saturated at the end whose energy is still falling is stable, with
  a warning that a longer window would show it settle.

``Result.to_json()`` gives the keys of ``flexsim simulate --json``; ``Result.write_csv(path)``
the columns of ``--csv`` (:meth:`Result.columns`).
"""

from __future__ import annotations

import sys
from dataclasses import replace as _replace

import numpy as np

from controllers import CONTROLLERS, PztFeedback
from controllers.state_feedback import OPTIMAL

from . import interrupt, maneuver
from .metrics import compute
from .result import Result, Trajectory
from ..config import ConfigError
from ..config.limits import check_memory, memory_limit_bytes
from ..link import block_force_per_volt

MODELS = ("mujoco", "fe")
ALL_CONTROLLERS = CONTROLLERS + OPTIMAL   # OPTIMAL: LQR/LQG, designed here (flexsim.linear.design)
SCENARIOS = ("ideal", "experiment")  # experiment: issue 6's sampled sensing chain
END_WINDOW_FRACTION = 0.1  # saturation over this last part of the run: unstable unless decaying
# A run saturated at the end is decaying, not a limit cycle, if over the last END_WINDOW_FRACTION
# of the run and over the second half of the time after the slew the link's energy (the
# Lyapunov function (2.36)) loses at least DECAY_RATIO times what it gains (:func:`decaying`;
# docs/saturation.md tabulates the ratio of the strategy map's saturated runs).
DECAY_RATIO = 3.0
# A run that saturates is a switching system (docs/saturation.md, scripts/studies/saturation.py):
# on fast slews the FE model's verdict depended on its undamped high modes (it diverged with 20
# to 80 modes at 1 ms, not with 10 or fewer). Such runs get a warning.
SATURATED_FE_MODES = 10
# Beyond this fraction of the link's length the tip deflection is no longer small: a warning.
LINEAR_DEFLECTION_FRACTION = 0.1


def law_for(cfg, controller):
    """The law ``controller`` names for ``cfg``: a :class:`controllers.PztFeedback` with the
    configuration's gains, or for ``lqr``, ``lqr_vmax``, ``lqg`` the design of
    :func:`flexsim.linear.design.design` on ``cfg``'s maneuver."""
    if not isinstance(controller, str):
        return controller
    if controller in OPTIMAL:
        from ..linear.design import REFERENCE_STEP_S, design

        profile = maneuver.build(cfg)
        t = np.arange(0.0, cfg.sim.duration_s + REFERENCE_STEP_S / 2, REFERENCE_STEP_S)
        return design(cfg, controller, (t, profile.angle(t), profile.rate(t)))
    return PztFeedback.from_config(cfg, controller)


def optimal_hook(cfg, law, profile, model):
    """The per-step hook that runs an optimal ``law`` on ``model`` (:mod:`flexsim.run.hooks`)."""
    from ..linear.design import state_map
    from .hooks import StateFeedbackLoop

    T, Cm = state_map(cfg, model)
    return StateFeedbackLoop(law, profile, T, Cm)


def simulate(cfg, controller="composite", model="mujoco", *, timestep_s=None, duration_s=None,
             progress=False, scenario="ideal") -> Result:
    """Run one slew; see the module docstring. Raises ValueError on a bad controller/model.

    ``scenario="experiment"`` (MuJoCo only) runs the experiment of section 5.2 instead: the slew
    of ``actuation.slew_time_s`` (:func:`flexsim.run.scenarios.experiment_config`) under the
    sampled ShapeTape chain, amplifier and hub motor limits (:mod:`flexsim.experiment.sensor_chain`)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario = {scenario!r}: must be one of {', '.join(SCENARIOS)}")
    if scenario == "experiment":
        if model != "mujoco":
            raise ValueError(f"scenario = 'experiment' needs model = 'mujoco', not {model!r}")
        from .scenarios import experiment_config

        cfg = experiment_config(cfg)
    if model not in MODELS:
        raise ValueError(f"model = {model!r}: must be one of {', '.join(MODELS)}")
    if isinstance(controller, str) and controller not in ALL_CONTROLLERS:
        raise ValueError(f"controller = {controller!r}: must be one of {', '.join(ALL_CONTROLLERS)}")
    optimal = not isinstance(controller, PztFeedback) and (
        controller in OPTIMAL or hasattr(controller, "K"))
    if optimal and (scenario != "ideal" or cfg.maneuver.mode != "pd"):
        raise ValueError(f"controller = {getattr(controller, 'name', controller)!r} runs in the "
                         f"ideal scenario with maneuver.mode = 'pd' only")
    sim = cfg.sim
    if timestep_s is not None or duration_s is not None:
        sim = _replace(sim, timestep_s=timestep_s or sim.timestep_s,
                       duration_s=duration_s or sim.duration_s)
        cfg = _replace(cfg, sim=sim)
    law = law_for(cfg, controller)
    check_run(cfg, law, model)
    profile = maneuver.build(cfg)
    extra = {}
    run_law = law
    if optimal:
        hook = optimal_hook(cfg, law, profile, model)
        run_law = hook.internal_law
        extra["sampled" if model == "mujoco" else "hook"] = (
            hook if model == "mujoco" else hook.fe_voltages)
    if scenario == "experiment":
        from .experiment_loop import ExperimentLoop

        extra["sampled"] = ExperimentLoop(cfg, law, profile)
    if model == "mujoco":
        from . import mujoco_run as backend
    else:
        from . import fe_run as backend
    n_steps = int(round(sim.duration_s / sim.timestep_s))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_steps, desc=f"{model} {law.name}", unit="step", file=sys.stderr,
                   leave=False, mininterval=0.5)
    try:
        with interrupt.stoppable():  # a signal now stops the loop at its next chunk
            raw = backend.run(cfg, run_law, profile, progress=bar.update if bar else None,
                              **extra)
    finally:
        if bar is not None:
            bar.close()
    return _result(cfg, law, model, profile, raw)


# Floats kept per step beyond the state: the logged forces, V_L, hub qacc and the ~20 series
# of a Result (hub, tip, energies, powers; A, L, V and force per patch), with NumPy's
# temporaries while they are derived (a factor 2, measured on the default run's peak).
_SERIES_PER_STEP = 20
_PER_PATCH_PER_STEP = 6
_TEMPORARIES = 2.0


def run_bytes(cfg, model: str) -> float:
    """Estimated peak memory (bytes) of one run's series: steps x (state + series) x 8 bytes."""
    n_steps = cfg.sim.duration_s / cfg.sim.timestep_s + 1
    p = len(cfg.patches)
    if model == "mujoco":
        state = 2 * (cfg.sim.bodies + 1) + 1 + p  # qpos, qvel, actuator forces
    else:
        # kept modes (0: every DOF of the mesh) + one residual shape per patch and the hub
        state = 2 * ((cfg.sim.fe_modes or 2 * cfg.sim.fe_elements + 2) + p + 2)
    return _TEMPORARIES * 8.0 * n_steps * (state + _SERIES_PER_STEP + _PER_PATCH_PER_STEP * p)


def check_run(cfg, law: PztFeedback, model: str) -> None:
    """Refuse, with one :class:`~flexsim.config.ConfigError` line, a run that cannot mean what
    it says: a PZT law on a link without patches (it would run the hub-only slew under the
    law's name), or a window whose series would not fit in memory
    (:func:`flexsim.config.limits.check_memory`)."""
    if law.name != "hub" and not cfg.patches:
        raise ConfigError(f"patches = []: the {law.name} controller needs at least one PZT patch "
                          f"(use --controller hub for the bare link)")
    need = run_bytes(cfg, model)
    steps = cfg.sim.duration_s / cfg.sim.timestep_s
    fits = cfg.sim.duration_s * memory_limit_bytes() / need
    check_memory(need, f"sim.duration_s = {cfg.sim.duration_s:g} at sim.timestep_s = "
                       f"{cfg.sim.timestep_s:g} ({steps:.3g} steps, {model} model)",
                 f"use sim.duration_s <= {fits:.3g} s at this step")


def _result(cfg, law, model, profile, raw: Trajectory) -> Result:
    volt = np.asarray(raw.voltage_v, float).reshape(len(raw.t_s), -1)
    metrics = compute(raw.t_s, raw.tip_deflection_m, volt, profile.end_s,
                      cfg.sim.settle_band_m, law.v_max)
    stable, message, held = bool(raw.stable), raw.message, ()
    if stable and volt.size and saturated_at_end(raw.t_s, volt, law.v_max):
        balance = energy_balance(raw.t_s, raw.lyapunov_j, profile.end_s)
        saturated = (f"a PZT voltage is still saturated at +-{law.v_max:g} V over the last "
                     f"{END_WINDOW_FRACTION:.0%} of the run")
        if decaying(balance):
            fall, length, ratio = balance[0]
            held = (f"{saturated}, but the link's energy is still falling there "
                    f"({100 * fall:.2g} % over the last {length:.3g} s, {_ratio_text(ratio)}): "
                    f"a decay at the amplifier limit, not a limit cycle; a longer "
                    f"sim.duration_s would show it settle",)
        else:
            stable = False
            message = (f"{saturated}: the loop is unstable, held by the amplifier limit; "
                       + _balance_text(balance))
    a_sig = np.asarray(raw.a_signal_rad_s).reshape(volt.shape)
    if not stable and not raw.interrupted and volt.size:
        message += _instability_detail(raw.t_s, volt, a_sig, law.v_max)
    warnings = (held + _saturation_warnings(cfg, law, model, raw, metrics)
                + _deflection_warnings(cfg, raw))
    if stable and not raw.interrupted:  # a failed run says one line: why it failed
        warnings += _window_warnings(cfg, profile)
    return Result(
        warnings=warnings, controller=law.name, model=model, timestep_s=cfg.sim.timestep_s,
        duration_s=cfg.sim.duration_s, t_s=raw.t_s, hub_angle_rad=raw.hub_angle_rad,
        hub_rate_rad_s=raw.hub_rate_rad_s, hub_ref_rad=raw.hub_ref_rad,
        hub_torque_nm=raw.hub_torque_nm, tip_deflection_m=raw.tip_deflection_m,
        voltage_v=volt, force_n=block_force_per_volt(cfg) * volt,
        a_signal_rad_s=a_sig,
        l_signal_m_s=np.asarray(raw.l_signal_m_s).reshape(volt.shape),
        kinetic_j=raw.kinetic_j, strain_j=raw.strain_j, hub_spring_j=raw.hub_spring_j,
        hub_power_w=raw.hub_power_w, pzt_power_w=raw.pzt_power_w,
        hub_spring_rate_w=raw.hub_spring_rate_w, frame_t_s=raw.frame_t_s,
        frame_nodes_hub_m=raw.frame_nodes_hub_m, patch_spans_m=list(raw.patch_spans_m),
        metrics=metrics, stable=stable, message=message, info=dict(raw.info),
        scenario="experiment" if raw.sensed else "ideal", sensed=raw.sensed,
        interrupted=raw.interrupted,
    )


def saturated_at_end(t, volt, v_max: float) -> bool:
    """Whether a voltage that acted over a step of the last :data:`END_WINDOW_FRACTION` of the
    run is at the limit. The last sample's voltage is left out: it would act over the step after
    the window (the FE model logs it without its end-of-step check, so a dissipative run's
    last sample can be at the limit although no step of the run was)."""
    end = t[:-1] >= (1.0 - END_WINDOW_FRACTION) * t[-1]
    return bool(np.any(np.abs(volt[:-1][end]) >= v_max * (1 - 1e-9)))


def energy_balance(t, energy, slew_end_s: float):
    """How the link's energy ``energy`` (J, the Lyapunov function (2.36): kinetic + strain + hub
    spring) moves at the end of the run, over two windows after the slew: the last
    :data:`END_WINDOW_FRACTION` of the run, and the second half of the time after the slew
    (which spans a slow mode's period where the short one may not). Per window ``(fall,
    length_s, ratio)``: the energy's fall over the window as a share of its value at the
    window's start, the window's length, and ``ratio`` = loss / gain, the sum of the steps'
    falls over the sum of their rises (inf if it never rose, nan if it never moved). None if
    the run ends before the slew does or a window holds fewer than 10 finite samples."""
    t, energy = np.asarray(t, float), np.asarray(energy, float)
    if not len(t) or t[-1] <= slew_end_s:
        return None
    out = []
    for start in (max((1.0 - END_WINDOW_FRACTION) * t[-1], slew_end_s),
                  0.5 * (slew_end_s + t[-1])):
        e = energy[t >= start]
        if len(e) < 10 or not np.all(np.isfinite(e)):
            return None
        d = np.diff(e)
        gain, loss = d[d > 0].sum(), -d[d < 0].sum()
        ratio = loss / gain if gain > 0 else (np.inf if loss > 0 else np.nan)
        out.append((float((e[0] - e[-1]) / e[0]) if e[0] else 0.0, float(t[-1] - start),
                    float(ratio)))
    return tuple(out)


def decaying(balance) -> bool:
    """Whether a run saturated at the end is decaying rather than held in a limit cycle: in
    both windows of :func:`energy_balance` the link loses at least :data:`DECAY_RATIO` times
    the energy it gains. A limit cycle gains what it loses (a relay at the step's Nyquist
    frequency at every step, a clipped A-type channel held over the step included); a law that
    takes energy out over every step (``dissipative``) only loses, but for the integrator's
    round-off."""
    return balance is not None and all(r >= DECAY_RATIO for _, _, r in balance)


def _ratio_text(ratio: float) -> str:
    if np.isnan(ratio):
        return "never moving"
    return "never rising" if np.isinf(ratio) else f"losing {ratio:.3g} times what it gains"


def _balance_text(balance) -> str:
    if balance is None:
        return "the run is too short after the slew to tell whether its energy still falls"
    return ("the link's energy is not falling there (" + ", ".join(
        f"over the last {length:.3g} s it moved by {-100 * fall:+.2g} %, {_ratio_text(ratio)}"
        for fall, length, ratio in balance)
        + f"; a decay loses at least {DECAY_RATIO:g} times what it gains)")


def _window_warnings(cfg, profile) -> tuple[str, ...]:
    """One line if the window ends before the slew does (a window shorter than one step is
    refused by the configuration): the run goes (a divergence in it is still a failed run, exit
    1), but it has no post-slew part, so those metrics are null (README, ``sim.duration_s``)."""
    if cfg.sim.duration_s >= profile.end_s:
        return ()
    return (f"sim.duration_s = {cfg.sim.duration_s:g} ends before the slew does (t = "
            f"{profile.end_s:g} s): tip_peak_after_slew_m, tip_rms_after_slew_m and "
            f"settling_time_s are null; use sim.duration_s > {profile.end_s:g} for them",)


def _saturation_warnings(cfg, law, model, raw: Trajectory, metrics) -> tuple[str, ...]:
    """One line if the run saturated (a sample at the limit: ``metrics.saturated_fraction``)
    at a resolution that docs/saturation.md found not converged for saturated runs: FE with
    more than :data:`SATURATED_FE_MODES` modes. (The MuJoCo chain, whose step clips at its end
    with the L part's sensitivity measured where the link is, is converged on those slews from
    the default step: none.)"""
    if not any(f > 0.0 for f in metrics.saturated_fraction):
        return ()
    if model == "fe" and int(raw.info.get("fe_modes", 0)) > SATURATED_FE_MODES:
        return (f"the PZT voltage saturated; with sim.fe_modes = {raw.info['fe_modes']} the "
                f"FE model's undamped high modes can decide a saturated run's verdict (fast "
                f"slews are not converged at 20-80 modes with a 1 ms step, held at the limit "
                f"at 90 degrees, but are at {SATURATED_FE_MODES} and the default 6): check "
                f"with sim.fe_modes <= {SATURATED_FE_MODES} "
                f"(docs/saturation.md)",)
    return ()


def _deflection_warnings(cfg, raw: Trajectory) -> tuple[str, ...]:
    """One line if |tip deflection| exceeded :data:`LINEAR_DEFLECTION_FRACTION` of the link's
    length: the FE model is linear in the deflection (small rotations, the hub-frame
    transverse displacement) while the MuJoCo chain is not, so there they part."""
    tip = np.abs(np.asarray(raw.tip_deflection_m, float))
    tip = tip[np.isfinite(tip)]
    length = cfg.beam.length_m
    if not tip.size or tip.max() <= LINEAR_DEFLECTION_FRACTION * length:
        return ()
    i = int(np.argmax(np.abs(np.nan_to_num(raw.tip_deflection_m, nan=0.0))))
    return (f"|tip deflection| reached {tip.max():.3g} m at t = {raw.t_s[i]:.3g} s, "
            f"{100 * tip.max() / length:.0f} % of the link length {length:g} m (beyond "
            f"{100 * LINEAR_DEFLECTION_FRACTION:.0f} %): the FE model is linear in the "
            f"deflection there while the MuJoCo chain is not, so the models part",)


def _instability_detail(t, volt, a_sig, v_max: float) -> str:
    """What a run that lost stability shows (issue 12, item 4): the first patch to reach the
    amplifier limit, and the frequency of the growing motion, the largest peak of the Hann-
    windowed spectrum of that patch's A signal (the relative rotation rate of its ends) over the
    last quarter of the run (at least 10 samples; refined between bins by a parabola). "" if no
    patch saturated and the trace is too short to say."""
    parts = []
    hit = np.abs(volt) >= v_max * (1 - 1e-9)
    patch = None
    if hit.any():
        first = np.where(hit.any(axis=0), hit.argmax(axis=0), len(t))
        patch = int(np.argmin(first))
        parts.append(f"patch {patch + 1} saturated first, at t = {t[first[patch]]:.4g} s")
    else:
        patch = int(np.argmax(np.abs(a_sig).max(axis=0)))
    tail = slice(max(0, len(t) - max(10, len(t) // 4)), len(t))
    y = a_sig[tail, patch] - a_sig[tail, patch].mean()
    if len(y) >= 10 and np.any(y):
        dt = float(t[1] - t[0])
        spec = np.abs(np.fft.rfft(y * np.hanning(len(y))))
        k = int(np.argmax(spec[1:])) + 1
        if 1 <= k < len(spec) - 1:
            a, b, c = np.log(spec[k - 1:k + 2] + 1e-300)
            k = k + 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c != 0 else k
        parts.append(f"its motion grows at about {k / (len(y) * dt):.3g} Hz (patch "
                     f"{patch + 1}'s A signal over the last {len(y) * dt:.3g} s)")
    return ("; " + "; ".join(parts)) if parts else ""
