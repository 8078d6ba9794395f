"""Thin entry point: the chain study lives in scripts/studies/chain.py (same flags)."""

import sys

from studies.chain import main

if __name__ == "__main__":
    sys.exit(main())
