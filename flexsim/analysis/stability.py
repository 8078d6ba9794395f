"""Whether a PZT law can destabilise the link: the growth rate of the linearised slewing system."""

from __future__ import annotations

import numpy as np

from ..fe.slewing import slewing_eigenvalues


def law_growth_rate(cfg, law) -> float:
    """The largest real part (1/s) of the linearised slewing system's eigenvalues under ``law``
    (:func:`flexsim.fe.slewing.slewing_eigenvalues`); <= 0 when it cannot destabilise the link.
    Collocated A-type feedback never can (tests/controllers/test_controllers.py), and a prescribed hub has
    no PD loop to linearise: both return 0 without solving."""
    if cfg.maneuver.mode != "pd" or not np.any(law.k_L):
        return 0.0
    return float(slewing_eigenvalues(cfg, law).real.max())
