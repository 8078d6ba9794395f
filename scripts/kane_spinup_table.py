"""Thin entry point (the old interface): ``python scripts/kane_spinup_table.py [WS_RAD_S] [OUT.csv]``
writes the Kane spin-up table; the study is scripts/studies/kane_spinup.py."""

import sys

from studies import kane_spinup

if __name__ == "__main__":
    ws = float(sys.argv[1]) if len(sys.argv) > 1 else kane_spinup.WS
    out = sys.argv[2] if len(sys.argv) > 2 else None
    kane_spinup.write(kane_spinup.run(ws=ws), out)
