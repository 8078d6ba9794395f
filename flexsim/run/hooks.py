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
