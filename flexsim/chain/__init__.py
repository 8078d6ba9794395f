"""The MuJoCo link: a chain of hinged rigid bodies tuned to the FE model (see :mod:`.mjcf` for
the model's names, frames and units).

- :mod:`.geometry`: node positions, segment inertias, hinge regions, L-signal lever arms;
- :mod:`.stiffness`: hinge stiffnesses and PZT tendon weights from the link's compliance;
- :mod:`.tuning`: stiffnesses tuned to the FE frequencies, :class:`ChainParams` (cached per link);
- :mod:`.mjcf`: the MJCF builder and the compiled model, the scene that includes it;
- :mod:`.signals`: :class:`ChainSignals`, the sensors as arrays;
- :mod:`.linear`: frequencies and damped eigenvalues of the chain linearised at rest.
"""

from .geometry import (LAYOUTS, SegmentInertia, hinge_regions, lever_arms, segment_inertia,
                       segment_nodes)
from .linear import (chain_frequencies, damped_eigenvalues, fd_frequencies,
                     mass_matrix_frequencies)
from .mjcf import ChainInfo, build_mjcf, build_model, link_xml, model_key, scene_xml
from .signals import ChainSignals
from .stiffness import bar_chain_stiffness, patch_hinges, patch_weights
from .tuning import ChainParams, chain_params, tune_stiffness

__all__ = [
    "LAYOUTS", "ChainInfo", "ChainParams", "ChainSignals", "SegmentInertia",
    "bar_chain_stiffness", "build_mjcf", "build_model", "chain_frequencies", "chain_params",
    "damped_eigenvalues", "fd_frequencies", "hinge_regions", "lever_arms", "link_xml",
    "mass_matrix_frequencies", "model_key", "patch_hinges", "patch_weights", "scene_xml", "segment_inertia",
    "segment_nodes", "tune_stiffness",
]
