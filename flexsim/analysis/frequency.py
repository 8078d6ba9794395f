"""Frequency responses of the linearised plants and a sine-sweep check of them on the
nonlinear MuJoCo run.

- :func:`responses`: ``G(i omega)`` of :func:`flexsim.linear.plant` for each model (tip
  deflection per hub input and per patch volt), open or closed PZT loop.
- :func:`sine_sweep`: the nonlinear MuJoCo run (:func:`flexsim.run.mujoco_run.run`, hub PD and
  the PZT law in the loop) driven by a multisine on one input, started smoothly (a raised-cosine
  envelope over ``ramp_s``); the tip trace is fitted by least squares with the drive's
  frequencies plus the free motion the start leaves (the plant's own poles: decaying
  sinusoids of its first oscillatory modes and its real poles), so a run of a few seconds
  gives the steady-state response although the open link barely damps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import linear
from ..run import maneuver, mujoco_run
from ..run.hooks import Drive
from ..run.simulate import law_for

FREE_MODES = 8   # oscillatory modes of the plant in the fit's free-motion basis


def responses(cfg, models=("fe", "mujoco"), controller=None, omega=None) -> dict:
    """``{model: (outputs, inputs, len(omega)) complex}`` and ``"omega"``, ``"inputs"``,
    ``"outputs"``: the frequency response of each model's plant at ``omega`` (rad/s; default
    400 points from 0.1 to 2000 rad/s)."""
    omega = np.geomspace(0.1, 2000.0, 400) if omega is None else np.asarray(omega, float)
    out = {"omega": omega}
    for m in models:
        G = linear.plant(cfg, m, controller)
        out[m] = G(1j * omega)
        out["inputs"], out["outputs"] = list(G.input_labels), list(G.output_labels)
    return out


@dataclass(frozen=True)
class Sweep:
    """A sine sweep's result: ``input`` (a plant input name), ``frequency_hz`` (K,), ``gain``
    (K,) complex tip deflection per unit input (m/V or m per hub unit), ``linear_gain`` (K,)
    the MuJoCo plant's at the same frequencies, ``controller`` (None: PZT loop open),
    ``duration_s``, ``fit_residual_m`` (RMS of the fit's residual)."""

    input: str
    frequency_hz: np.ndarray
    gain: np.ndarray
    linear_gain: np.ndarray
    controller: str | None
    duration_s: float
    fit_residual_m: float


def sine_sweep(cfg, input: str = "v_pzt1", frequency_hz=(0.8, 1.4, 2.6, 4.1),
               controller=None, amplitude: float | None = None, duration_s: float = 6.0,
               ramp_s: float = 1.0, timestep_s: float | None = None) -> Sweep:
    """Drive the nonlinear MuJoCo run with ``amplitude * sum_k sin(2 pi f_k t + phase_k)`` on
    ``input`` (``v_pzt<i>``: volts added to that patch's; the hub input: the PD's reference, a
    torque in "prescribed" mode is not supported) and fit the tip trace (module docstring).
    ``amplitude``: default 20 V on a patch, 0.002 rad on the hub."""
    if cfg.maneuver.mode != "pd":
        raise ValueError("sine_sweep drives the hub through the PD's reference: maneuver.mode "
                         f"must be 'pd', not {cfg.maneuver.mode!r}")
    G = linear.plant(cfg, "mujoco", controller)
    names = list(G.input_labels)
    if input not in names:
        raise ValueError(f"input = {input!r}: must be one of {', '.join(names)}")
    j = names.index(input)
    f = np.asarray(frequency_hz, float)
    amp = amplitude if amplitude is not None else (0.002 if j == 0 else 20.0)
    phase = np.linspace(0.0, np.pi, len(f), endpoint=False)   # spread the multisine's peaks

    def signal(t):
        env = 0.5 * (1.0 - np.cos(np.pi * min(t / ramp_s, 1.0)))
        return env * amp * np.sum(np.sin(2 * np.pi * f * t + phase))

    law = law_for(cfg, controller or "hub")
    p = law.n_patches
    if j == 0:
        drive = Drive(law, maneuver.build(cfg), hub=signal)
    else:
        e = np.zeros(p)
        e[j - 1] = 1.0
        drive = Drive(law, maneuver.build(cfg), hub=lambda t: 0.0, volts=lambda t: e * signal(t))
    tr = mujoco_run.run(cfg, law, maneuver.build(cfg), duration_s=duration_s,
                        timestep_s=timestep_s, sampled=drive)
    t, y = np.asarray(tr.t_s), np.asarray(tr.tip_deflection_m)
    keep = t >= ramp_s          # the drive is a plain multisine from here on
    t, y = t[keep], y[keep]
    w = 2 * np.pi * f
    cols = [np.cos(np.outer(t, w)), np.sin(np.outer(t, w))]
    lam = np.asarray(G.poles(), complex)
    osc = lam[lam.imag > 0]
    osc = osc[np.argsort(osc.imag)][:FREE_MODES]
    real = lam[np.abs(lam.imag) < 1e-9 * np.maximum(1.0, np.abs(lam))]
    real = real[real.real * (t[-1] - t[0]) > -30.0]     # those still alive after the ramp
    tau = t - t[0]
    for z in osc:
        env = np.exp(z.real * tau)
        cols += [(env * np.cos(z.imag * tau))[:, None], (env * np.sin(z.imag * tau))[:, None]]
    for z in real:
        cols.append(np.exp(z.real * tau)[:, None])
    cols.append(np.ones((len(t), 1)))
    X = np.hstack(cols)
    scale = np.linalg.norm(X, axis=0)
    coef, *_ = np.linalg.lstsq(X / scale, y, rcond=None)
    coef /= scale
    k = len(f)
    a, b = coef[:k], coef[k:2 * k]
    # y = a cos + b sin = Re((a - i b) e^{i(wt)}) from u = amp sin(wt + phase) = Re(-i amp e^{i phase} e^{iwt})
    gain = (a - 1j * b) / (-1j * amp * np.exp(1j * phase))
    resid = y - X @ coef
    return Sweep(input=input, frequency_hz=f, gain=gain, linear_gain=G(1j * w)[0, j],
                 controller=controller, duration_s=float(duration_s),
                 fit_residual_m=float(np.sqrt(np.mean(resid**2))))
