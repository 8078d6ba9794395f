"""What every study shares: where the published pages are, and the one command line.

A study module has ``run(quick=False, fig_dir=None) -> <Study>Results`` (a frozen dataclass of
the computed numbers, tables and figure paths), ``blocks(results) -> {name: body}`` (the text of
the page's generated blocks) and ``write(results, docs_dir)`` (fills those blocks through
``scripts/_docs.py``, the one marker-block writer). The prose around the blocks is hand-written
Markdown in ``docs/``. :func:`main` gives each study the same flags:

- no flag: the full study, written into the published page under ``docs/``;
- ``--quick``: short runs (to check the study itself), written into ``--out DIR`` (default
  ``out/studies/<name>``): the published page is copied there first and its blocks filled, so
  the quick numbers never land in ``docs/``;
- ``--check`` (studies whose blocks are deterministic): recompute and exit 1 if a block of the
  published page differs.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from typing import Callable

import _docs

ROOT = _docs.ROOT
DOCS = ROOT / "docs"


def page(docs_dir: Path | None, name: str) -> Path:
    """The page ``name`` under ``docs_dir`` (default ``docs/``); a page outside ``docs/`` starts as
    a copy of the published one, so the hand-written prose and the block markers are there."""
    docs_dir = DOCS if docs_dir is None else Path(docs_dir)
    path = docs_dir / name
    if path.resolve() != (DOCS / name).resolve() and not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(DOCS / name if (DOCS / name).exists() else ROOT / name, path)
    return path


def fig_dir(docs_dir: Path | None, topic: str) -> Path:
    """``<docs_dir>/figures/<topic>``, created (the published pages link figures so)."""
    path = (DOCS if docs_dir is None else Path(docs_dir)) / "figures" / topic
    path.mkdir(parents=True, exist_ok=True)
    return path


def is_published(docs_dir: Path | None) -> bool:
    return docs_dir is None or Path(docs_dir).resolve() == DOCS.resolve()


def main(argv, name: str, doc: str, run: Callable, write: Callable,
         check: Callable[[], list[str]] | None = None) -> int:
    """The command line of study ``name`` (see the module docstring). ``check()`` returns the
    stale ``file:block`` names of the published pages (empty: current)."""
    ap = argparse.ArgumentParser(prog=f"scripts/studies/{name}.py",
                                 description=doc.strip().splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="short runs, written into --out (never over docs/)")
    ap.add_argument("--out", metavar="DIR", help="where --quick writes its page and figures "
                    f"(default out/studies/{name})")
    if check is not None:
        ap.add_argument("--check", action="store_true",
                        help="exit 1 if a generated block of the published page is stale")
    args = ap.parse_args(argv)
    if getattr(args, "check", False):
        if args.quick or args.out:
            ap.error("--check compares the full study with docs/: it takes no --quick or --out")
        bad = check()
        if bad:
            print(f"stale: {', '.join(bad)} (run scripts/studies/{name}.py)", file=sys.stderr)
            return 1
        print(f"{name}: every checked block is current")
        return 0
    if args.out and not args.quick:
        ap.error("--out is for --quick runs; the full study writes docs/")
    out = None
    if args.quick:
        out = Path(args.out) if args.out else ROOT / "out" / "studies" / name
        if is_published(out):
            ap.error(f"--out {out}: --quick never writes over the published docs/; "
                     "give another folder")
    results = run(quick=args.quick, fig_dir=None if out is None else fig_dir(out, name))
    written = write(results, out)
    print("wrote " + ", ".join(str(p) for p in written))
    return 0



def pyplot():
    """matplotlib's pyplot on the Agg backend (files only, never a window)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
