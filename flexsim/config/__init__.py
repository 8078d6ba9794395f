"""The configuration layer: the schema (:mod:`.schema`), the one file of defaults
(``defaults.toml``), the shipped presets (``presets/``) and loading with overrides (:mod:`.loading`).

    from flexsim import config
    cfg = config.load()                      # the defaults: the thesis's link (Tables 4.1, 4.2)
    cfg = config.load("ltype_tip", ["sim.duration_s=20"])   # a preset by name, one override
"""

from .loading import (DEFAULTS, PRESETS, apply_override, from_dict, load, load_table,
                      preset_path, presets, read_toml)
from .schema import (LIST_SECTIONS, SECTIONS, Actuation, Beam, Chain, Config, ConfigError, Hub,
                     Maneuver, Patch, Pzt, Sensing, Sim)


def defaults() -> Config:
    """The default configuration (``defaults.toml``)."""
    return load()


__all__ = ["DEFAULTS", "PRESETS", "LIST_SECTIONS", "SECTIONS", "Actuation", "Beam", "Chain",
           "Config", "ConfigError", "Hub", "Maneuver", "Patch", "Pzt", "Sensing", "Sim",
           "apply_override", "defaults", "from_dict", "load", "load_table", "preset_path",
           "presets", "read_toml"]
