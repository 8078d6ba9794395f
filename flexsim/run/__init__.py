"""Running a slew: the hub maneuver (:mod:`.maneuver`), the two backends (:mod:`.mujoco_run`,
with its compiled kernels in :mod:`._kernels`, and :mod:`.fe_run`), the experiment's sampled loop
(:mod:`.experiment_loop`) and scenarios (:mod:`.scenarios`), the metrics (:mod:`.metrics`) and
the one dispatcher :func:`simulate` that returns a :class:`Result`.

    from flexsim import config
    from flexsim.run.simulate import simulate
    res = simulate(config.load(), controller="composite", model="mujoco")
"""

from .result import Result, Trajectory

__all__ = ["Result", "Trajectory"]
