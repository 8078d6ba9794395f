"""The arguments every command shares: ``--config`` (a TOML file or a preset's bare name) and
repeatable ``--set section.key=value``; :class:`UsageError` for bad input outside the schema."""

from __future__ import annotations

import argparse
import sys

from ..config import Config, load, presets


class UsageError(ValueError):
    """A user error outside the configuration (a bad flag value, a missing file)."""


def add_config_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE",
                   help="TOML configuration (missing keys: defaults), or a preset's name: "
                        + ", ".join(presets()))
    p.add_argument("--set", dest="overrides", metavar="SECTION.KEY=VALUE", action="append",
                   default=[], help="override one key (repeatable), value in TOML syntax")


# The thesis's L-type case (Table 4.2, L-type column): one patch pair at the tip. Its A-type and
# composite cases are the three patches of the defaults, where L-type feedback alone is unstable
# (docs/simulation.md), so without --config the L controller runs on this preset.
L_TYPE_PRESET = "ltype_tip"


def config_from_args(args: argparse.Namespace, controller: str | None = None) -> Config:
    """The configuration of ``--config`` and ``--set``; for ``controller == "L"`` without
    ``--config``, the preset :data:`L_TYPE_PRESET` (the same ``--set`` apply), with a note on
    stderr."""
    if controller == "L" and not args.config:
        print(f"flexsim: --controller L runs the thesis's L-type case, one patch at the tip "
              f"(preset {L_TYPE_PRESET!r}); give --config to run it on another layout",
              file=sys.stderr)
        return load(L_TYPE_PRESET, args.overrides)
    return load(args.config, args.overrides)
