"""Thin entry point: the experiment study lives in scripts/studies/experiment.py (same flags)."""

import sys

from studies.experiment import main

if __name__ == "__main__":
    sys.exit(main())
