"""The one place that imports MuJoCo: it sets ``MUJOCO_GL=egl`` first (offscreen rendering
without a display) unless the environment already chose a backend. Every MuJoCo user in flexsim
writes ``from flexsim._mujoco import mujoco`` (or ``from .._mujoco import mujoco``)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

__all__ = ["mujoco"]
