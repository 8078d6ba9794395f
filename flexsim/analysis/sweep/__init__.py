"""Sweeps over any configuration key (``flexsim sweep``): the SPECs and the plan of runs
(:mod:`.spec`), the engine on Dask distributed (:mod:`.engine`) and the results table with its
parts and ``sweep.toml`` (:mod:`.table`)."""

from .spec import Plan, Run, Vary, parse_vary, plan

__all__ = ["Plan", "Run", "Vary", "parse_vary", "plan"]
