"""Loading a configuration: TOML files and presets merged over the defaults, then ``--set``.

A user file may set only some keys; the rest come from ``defaults.toml`` beside this module. A
``[[patches]]`` list, when given, replaces the default list; ``patches = []`` gives the bare beam.
``--set section.key=value`` overrides are applied last, with the value parsed as TOML
(``--set patches=[]``, ``--set sim.bodies=30``,
``--set 'patches=[{start_m=0.95, k_L=7000.0, k_A=0.0}]'``).

Presets are package data (``flexsim/config/presets/*.toml``, found with
:mod:`importlib.resources`, so they work from an installed wheel): ``load("ltype_tip")`` and
``--config ltype_tip`` take a preset by its bare name when no file of that name exists.

A relative ``maneuver.file`` (the CSV of ``profile = "table"``) in a TOML file is read from that
file's folder, so a preset can ship its table beside it (``presets/kane_spinup.csv``, package
data) and a user file can name a CSV next to it; in ``--set`` it is relative to the working
directory.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import MISSING, fields
from importlib import resources
from pathlib import Path
from typing import Any

from .files import read_text
from .schema import (LIST_SECTIONS, SECTIONS, Config, ConfigError, _check_layout, _check_rules,
                     _snap_edges)

_PACKAGE = resources.files(__package__)
DEFAULTS = _PACKAGE / "defaults.toml"
PRESETS = _PACKAGE / "presets"


def presets() -> list[str]:
    """Names of the shipped presets (``--config NAME``), sorted."""
    return sorted(f.name.removesuffix(".toml") for f in PRESETS.iterdir()
                  if f.name.endswith(".toml"))


def preset_path(name: str):
    """The preset ``name`` (bare, no ``.toml``) as an importlib.resources Traversable."""
    if name not in presets():
        raise ConfigError(f"--config {name!r}: no such preset; presets: {', '.join(presets())}")
    return PRESETS / f"{name}.toml"




def _suggest(key: str, known) -> str:
    known = list(known)
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
    close = close or [k for k in known if k.startswith(key) or key.startswith(k.split("_")[0])]
    return f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(sorted(known))}"


def _coerce(where: str, f, value: Any) -> Any:
    """Type-check one value against the dataclass field ``f``; ints are accepted for floats."""
    t = f.type if isinstance(f.type, str) else f.type.__name__
    if t == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        value = float(value)
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
    elif t == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
    elif t == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
    allowed = f.metadata["check"](value)
    if allowed is not None:
        raise ConfigError(f"{where} = {value!r}: must be {allowed}")
    return value


def _build(cls: type, where: str, table: Any) -> Any:
    if not isinstance(table, dict):
        raise ConfigError(f"{where} = {table!r}: expected a table of keys")
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            raise ConfigError(f"{where}.{key}: unknown key{_suggest(key, known)}")
    kwargs = {}
    for name, f in known.items():
        if name in table:
            kwargs[name] = _coerce(f"{where}.{name}", f, table[name])
        elif f.default is MISSING and f.default_factory is MISSING:
            raise ConfigError(f"{where}.{name}: missing (required)")
    return cls(**kwargs)


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value  # lists (patches) replace, never merge
    return out


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string: --set maneuver.profile=cycloidal


def apply_override(data: dict, assignment: str) -> dict:
    """Apply one ``section.key=value`` (or ``patches=[...]``, ``patches.1.k_A=...``)."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected section.key=value")
    path, text = assignment.split("=", 1)
    keys = path.strip().split(".")
    value = _parse_value(text.strip())
    data = _merge(data, {})
    node: Any = data
    if any(not k.strip() for k in keys):
        raise ConfigError(f"--set {assignment!r}: expected section.key=value (an empty name)")
    for i, key in enumerate(keys):
        here = ".".join(keys[: i + 1])
        last = i == len(keys) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError(f"--set {path}: {here} is not a patch index "
                                  + (f"(0..{len(node) - 1})" if node else "(there are no patches)"))
            if last:
                if not isinstance(value, dict):
                    raise ConfigError(f"--set {path}={text.strip()}: a patch is a table of keys, "
                                      f"such as {{start_m = 0.5, k_A = 1000.0}}")
                node[int(key)] = value
            else:
                node[int(key)] = dict(node[int(key)])
                node = node[int(key)]
        elif isinstance(node, dict):
            if last:
                node[key] = value
            elif key not in node:
                known = list(SECTIONS) + list(LIST_SECTIONS)
                raise ConfigError(f"--set {path}: unknown section '{here}'{_suggest(key, known)}")
            else:
                node[key] = list(node[key]) if isinstance(node[key], list) else \
                    dict(node[key]) if isinstance(node[key], dict) else node[key]
                node = node[key]
        else:
            parent = ".".join(keys[:i])
            raise ConfigError(f"--set {path}: {parent} is a value ({node!r}), not a section; "
                              f"use --set {parent}=VALUE")
    return data


def from_dict(data: dict) -> Config:
    """Validate a full configuration table (defaults already merged) into a :class:`Config`."""
    for key in data:
        if key not in SECTIONS and key not in LIST_SECTIONS:
            known = list(SECTIONS) + list(LIST_SECTIONS)
            raise ConfigError(f"[{key}]: unknown section{_suggest(key, known)}")
    kwargs: dict[str, Any] = {}
    for name, cls in SECTIONS.items():
        kwargs[name] = _build(cls, name, data.get(name, {}))
    for name, cls in LIST_SECTIONS.items():
        items = data.get(name, [])
        if not isinstance(items, list):
            raise ConfigError(f"{name} = {items!r}: expected a list of tables ([[{name}]])")
        kwargs[name] = tuple(_build(cls, f"{name}[{i}]", t) for i, t in enumerate(items))
    cfg = _snap_edges(Config(**kwargs))
    _check_layout(cfg)
    _check_rules(cfg)
    return cfg


def _resolve(path):
    """A file path as given, or a preset's bare name when no such file exists."""
    if isinstance(path, (str, Path)) and not Path(path).exists() and str(path) in presets():
        return preset_path(str(path))
    return path


def read_toml(path) -> dict:
    """The TOML table of the file (or resource) at ``path``; any unreadable file, bad encoding
    or bad TOML is one :class:`ConfigError` line (:func:`flexsim.config.files.read_text`)."""
    where = f"--config {str(path)!r}"
    try:
        text = read_text(path, where)
    except ConfigError as e:
        if "no such file" in str(e):
            raise ConfigError(f"{where}: no such file, nor a preset of that name "
                              f"(presets: {', '.join(presets())})") from None
        raise
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{where}: not valid TOML ({e})") from None


def _anchor_files(table: dict, source) -> dict:
    """``table`` with a relative ``maneuver.file`` made relative to the folder of the TOML file
    ``source`` it came from, so a file (or a preset shipped in the package) can name a CSV
    beside it whatever the working directory. ``--set`` values stay relative to the working
    directory."""
    name = table.get("maneuver", {}).get("file") if isinstance(table.get("maneuver"), dict) else None
    if not isinstance(name, str) or not name or Path(name).is_absolute():
        return table
    folder = Path(str(source)).absolute().parent  # a preset: resources.files gives a real folder
    return _merge(table, {"maneuver": {"file": str(folder / name)}})


def load_table(path: str | Path | None = None,
               overrides: list[str] | tuple[str, ...] = ()) -> dict:
    """The merged table that :func:`load` validates: defaults, the file, the overrides (not
    yet checked; ``from_dict(load_table(p, o))`` is ``load(p, o)``)."""
    data = read_toml(DEFAULTS)
    if path is not None:
        source = _resolve(path)
        data = _merge(data, _anchor_files(read_toml(source), source))
    for assignment in overrides:
        data = apply_override(data, assignment)
    return data


def load(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Defaults, then the file at ``path`` (if any; a preset's bare name, such as
    ``"ltype_tip"``, when no such file exists), then each ``section.key=value`` override.
    A relative ``maneuver.file`` in the file is relative to the file's own folder."""
    return from_dict(load_table(path, overrides))
