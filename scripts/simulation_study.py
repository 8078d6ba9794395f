"""Thin entry point: the simulation study lives in scripts/studies/simulation.py (same flags)."""

import sys

from studies.simulation import main

if __name__ == "__main__":
    sys.exit(main())
