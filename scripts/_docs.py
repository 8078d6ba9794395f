"""The one writer of generated blocks in README.md and docs/*.md.

A block is the text between ``<!-- BEGIN name -->`` and ``<!-- END name -->``; the scripts that
compute a block's text hand it here. ``put`` replaces one block's body, ``stale`` lists the
blocks of a file whose body differs from what was computed (the ``--check`` of every script).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- BEGIN {re.escape(name)} -->).*?(<!-- END {re.escape(name)} -->)",
                      re.S)


def put(text: str, name: str, body: str, where: str = "text") -> str:
    """``text`` with block ``name`` holding ``body``; SystemExit if ``text`` has no such block."""
    pattern = _pattern(name)
    if not pattern.search(text):
        raise SystemExit(f"{where} has no block '{name}'")
    return pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)


def stale(path: Path, blocks: dict[str, str]) -> list[str]:
    """``file:block`` for every block of ``blocks`` whose body in ``path`` is not the one given."""
    text = Path(path).read_text()
    return [f"{Path(path).name}:{name}" for name, body in blocks.items()
            if put(text, name, body, Path(path).name) != text]


def write(path: Path, blocks: dict[str, str]) -> bool:
    """Write every block of ``blocks`` into ``path``; True if the file changed."""
    path = Path(path)
    old = path.read_text()
    new = old
    for name, body in blocks.items():
        new = put(new, name, body, path.name)
    if new != old:
        path.write_text(new)
    return new != old
