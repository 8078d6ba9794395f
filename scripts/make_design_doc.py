"""Thin entry point: the design study lives in scripts/studies/design.py (same flags)."""

import sys

from studies.design import main

if __name__ == "__main__":
    sys.exit(main())
