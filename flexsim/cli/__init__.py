"""The ``flexsim`` command line.

Each subcommand is a module in :mod:`flexsim.cli.commands` (``export_mjcf`` becomes ``export-mjcf``)
defining ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; modules are
found at start-up, so a new command needs no edit here. Every command takes ``--config FILE``
and repeatable ``--set section.key=value`` (:mod:`.args`). Commands parse arguments and print;
the work is done by the library below. A bad input prints one line on stderr and exits 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..config import ConfigError
from . import commands
from .args import UsageError, add_config_arguments, config_from_args

__all__ = ["UsageError", "add_config_arguments", "build_parser", "config_from_args", "main"]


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
