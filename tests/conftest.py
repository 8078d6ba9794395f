import flexsim._mujoco  # noqa: F401  (sets MUJOCO_GL before any test module imports mujoco)
