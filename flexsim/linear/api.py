"""``plant(cfg, model, controller)``: the entry point of :mod:`flexsim.linear` (see
:mod:`.plants` for the plants and their signals, :mod:`.design` for the optimal laws)."""

from __future__ import annotations

import control

from controllers import CONTROLLERS, PztFeedback
from controllers.state_feedback import OPTIMAL, StateFeedback

from .design import closed_loop
from .plants import MODELS, fe_plant, mujoco_plant, with_velocity_feedback


def plant(cfg, model: str = "fe", controller=None) -> control.StateSpace:
    """The linearised plant of ``cfg`` (:mod:`flexsim.linear.plants`). ``controller``: None (PZT
    loop open), a PZT law's name or :class:`controllers.PztFeedback`, or a designed optimal
    law (``flexsim.run.simulate.law_for(cfg, "lqr")``, ``"lqr_vmax"``, ``"lqg"``: the design
    needs the maneuver, which the run layer builds). Raises ValueError on a bad ``model`` or
    ``controller``."""
    if model not in MODELS:
        raise ValueError(f"model = {model!r}: must be one of {', '.join(MODELS)}")
    if isinstance(controller, str) and controller in OPTIMAL:
        raise ValueError(f"controller = {controller!r} needs its design, which needs the "
                         f"maneuver: pass flexsim.run.simulate.law_for(cfg, {controller!r})")
    if not (controller is None or isinstance(controller, (PztFeedback, StateFeedback))
            or controller in CONTROLLERS):
        raise ValueError(f"controller = {controller!r}: must be one of "
                         f"{', '.join(CONTROLLERS + OPTIMAL)}")
    G = fe_plant(cfg) if model == "fe" else mujoco_plant(cfg)
    if controller is None:
        return G
    if isinstance(controller, StateFeedback):
        return closed_loop(cfg, G, model, controller)
    law = controller if isinstance(controller, PztFeedback) else PztFeedback.from_config(cfg, controller)
    return with_velocity_feedback(G, law)
