"""Subcommands of the ``flexsim`` command line, one module each (see :mod:`flexsim.cli`)."""
