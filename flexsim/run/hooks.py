"""Per-step hooks for :func:`flexsim.run.mujoco_run.run` (its ``sampled=`` argument, the path
the sampled experiment loop uses) and :func:`flexsim.run.fe_run.run` (its ``hook=``): laws and
drives that the compiled kernel does not know, called in Python at every physics step.

A MuJoCo hook has ``internal_law`` (the PZT law wired into the model: its A part as the
actuator velocity term, its L part by the loop's backward-Euler correction), ``attach(model,
signals, hub_qpos)``, ``control(t, data) -> (hub_ctrl, voltages)`` (the voltages are the PZT
``ctrl``, to which the internal law's output adds) and ``series()``. An FE hook is
``voltages(t, x) -> (p,)`` with ``x = [q, q']`` the FE run's modal state, added to the internal
law's voltages before the saturation.
"""

from __future__ import annotations

import numpy as np


class Drive:
    """An external drive on top of a PZT law: ``hub(t)`` (rad, the PD's reference; None: the
    maneuver's profile) and ``volts(t)`` ((p,) V added to the law's output), for frequency
    response checks. ``law``: the :class:`controllers.PztFeedback` left in the loop."""

    def __init__(self, law, profile, hub=None, volts=None):
        self.internal_law = law
        self._profile = profile
        self._hub = hub
        self._volts = volts
        self._zero = np.zeros(law.n_patches)

    def attach(self, model, signals, hub_qpos) -> None:
        return None

    def control(self, t: float, data) -> tuple[float, np.ndarray]:
        hub = self._profile.angle(t) if self._hub is None else self._hub(t)
        return float(hub), (self._zero if self._volts is None else np.asarray(self._volts(t), float))

    def series(self) -> dict:
        return {}


class StateFeedbackLoop:
    """An optimal law of :mod:`controllers.state_feedback` on either model: every step the
    design state ``T x`` (LQR) or the Kalman estimate fed by ``Cm x`` (LQG) gives the voltages,
    held over the step. ``T``, ``Cm``: :func:`flexsim.linear.design.state_map` of the model.

    MuJoCo: the hook of ``mujoco_run.run(sampled=...)`` (``x = [qpos, qvel]``, hub ``ctrl`` =
    the maneuver's reference). FE: ``fe_voltages`` is the hook of ``fe_run.run(hook=...)``."""

    def __init__(self, law, profile, T, Cm, pd_mode: bool = True):
        from controllers import PztFeedback

        self.law, self._profile = law, profile
        self._T, self._Cm = np.asarray(T, float), np.asarray(Cm, float)
        p = law.n_patches
        self.internal_law = PztFeedback(law.name, np.zeros(p), np.zeros(p), law.v_max)
        self._x_hat = np.zeros(self._T.shape[0])
        self._pd = pd_mode
        self._estimate = hasattr(law, "update")

    def attach(self, model, signals, hub_qpos) -> None:
        return None

    def _voltages(self, t: float, x: np.ndarray) -> np.ndarray:
        if not self._estimate:
            return self.law.output(self._T @ x)
        v = self.law.output(self._x_hat)
        hub_in = self._profile.angle(t) if self._pd else 0.0
        self._x_hat = self.law.update(self._x_hat, np.r_[hub_in, v], self._Cm @ x)
        return v

    def control(self, t: float, data) -> tuple[float, np.ndarray]:
        x = np.concatenate([data.qpos, data.qvel])
        return float(self._profile.angle(t)), self._voltages(t, x)

    def fe_voltages(self, t: float, x: np.ndarray) -> np.ndarray:
        return self._voltages(t, x)

    def series(self) -> dict:
        return {}
