"""The ``flexsim`` command line.

Each subcommand is a module in :mod:`flexsim.commands` (``export_mjcf`` becomes ``export-mjcf``)
defining ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; modules are
found at start-up, so a new command needs no edit here. Every command takes ``--config FILE``
and repeatable ``--set section.key=value``. A bad input prints one line on stderr and exits 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

from . import commands  # noqa: E402
from .config import Config, ConfigError, load  # noqa: E402


class UsageError(ValueError):
    """A user error outside the configuration (a bad flag value, a missing file)."""


def add_config_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="TOML configuration (missing keys: defaults)")
    p.add_argument("--set", dest="overrides", metavar="SECTION.KEY=VALUE", action="append",
                   default=[], help="override one key (repeatable), value in TOML syntax")


# The thesis's L-type case (Table 4.2, L-type column): one patch pair at the tip. Its A-type and
# composite cases are the three patches of the defaults, where L-type feedback alone is unstable
# (docs/simulation.md), so without --config the L controller runs on this layout.
L_TYPE_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "ltype_tip.toml"


def config_from_args(args: argparse.Namespace, controller: str | None = None) -> Config:
    """The configuration of ``--config`` and ``--set``; for ``controller == "L"`` without
    ``--config``, :data:`L_TYPE_CONFIG` (the same ``--set`` apply), with a note on stderr."""
    if controller == "L" and not args.config:
        if not L_TYPE_CONFIG.exists():
            raise UsageError(f"--controller L without --config uses the thesis's L-type layout "
                             f"{str(L_TYPE_CONFIG)!r}, which is missing: pass --config")
        print(f"flexsim: --controller L runs the thesis's L-type case, one patch at the tip "
              f"({L_TYPE_CONFIG.relative_to(L_TYPE_CONFIG.parents[1])}); give --config to run "
              f"it on another layout", file=sys.stderr)
        return load(L_TYPE_CONFIG, args.overrides)
    return load(args.config, args.overrides)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flexsim",
        description="Slewing flexible link with PZT vibration control: MuJoCo chain and FE model.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        p = sub.add_parser(info.name.replace("_", "-"), help=module.HELP, description=module.HELP)
        add_config_arguments(p)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except (ConfigError, UsageError) as e:
        print(f"flexsim {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
