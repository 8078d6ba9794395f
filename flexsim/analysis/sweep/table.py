"""A sweep's files: ``results.parquet`` (one row per run, :func:`schema`), the per-batch parts it
is merged from (``parts/``, written atomically as batches finish, so a killed sweep keeps every
finished run) and ``sweep.toml`` (what the sweep was: the resolved configuration, the SPECs, the
seed, the drawn values, the versions).

Columns: ``run_id``, one per varied key (named by the key: ``patches.0.start_m``), ``controller``,
``model``, ``scenario``, every key of ``flexsim simulate --json`` but ``case`` (lists as list
columns, ``info`` as a JSON string), ``warnings`` (a list of strings), ``status`` (``ok``,
``unstable``, ``diverged``, ``error``), ``error`` (one line, empty unless ``status`` is
``error``), ``wall_s`` (the run's wall time on its worker) and ``worker`` (its address).
"""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import toml_value

RESULTS = "results.parquet"
PARTS = "parts"
SWEEP_TOML = "sweep.toml"
STATUSES = ("ok", "unstable", "diverged", "error")

# The keys of Result.to_json() (but "case", which repeats the controller) and their types.
METRICS = {
    "timestep_s": pa.float64(), "duration_s": pa.float64(), "simulated_s": pa.float64(),
    "tip_peak_m": pa.float64(), "tip_peak_after_slew_m": pa.float64(),
    "tip_rms_after_slew_m": pa.float64(), "settling_time_s": pa.float64(),
    "settle_band_m": pa.float64(), "slew_end_s": pa.float64(),
    "max_voltage_v": pa.list_(pa.float64()), "pzt_effort_v2s": pa.list_(pa.float64()),
    "saturated_fraction": pa.list_(pa.float64()),
    "stable": pa.bool_(), "message": pa.string(), "interrupted": pa.bool_(), "info": pa.string(),
}
TAIL = {"warnings": pa.list_(pa.string()), "status": pa.string(), "error": pa.string(),
        "wall_s": pa.float64(), "worker": pa.string()}
# Columns that differ between two identical sweeps (where and how fast a run ran).
VOLATILE = ("wall_s", "worker")


def _value_type(values) -> pa.DataType:
    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def schema(plan) -> pa.Schema:
    """The table's schema for the runs of ``plan`` (:class:`~.spec.Plan`)."""
    fields = [("run_id", pa.int64())]
    for key in plan.keys:
        fields.append((key, _value_type([r.values[key] for r in plan.runs])))
    fields += [("controller", pa.string()), ("model", pa.string()), ("scenario", pa.string())]
    fields += list(METRICS.items()) + list(TAIL.items())
    return pa.schema(fields)


def _cast(value, t: pa.DataType):
    if value is None:
        return None
    if t == pa.float64():
        return float(value)
    if t == pa.string() and not isinstance(value, str):
        return str(value)
    return value


def to_table(rows: list[dict], sch: pa.Schema) -> pa.Table:
    """Rows (dicts of :func:`flexsim.analysis.sweep.engine.run_one`) as a table of ``sch``."""
    cols = {f.name: [_cast(r.get(f.name), f.type) for r in rows] for f in sch}
    return pa.table(cols, schema=sch)


def write_part(out: Path, rows: list[dict], sch: pa.Schema) -> Path:
    """One finished batch as ``out/parts/part-<first run id>-<uuid>.parquet``, written to a
    temporary name and renamed, so a killed sweep never leaves half a part."""
    folder = Path(out) / PARTS
    folder.mkdir(parents=True, exist_ok=True)
    first = min(r["run_id"] for r in rows)
    path = folder / f"part-{first:07d}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = path.with_suffix(".tmp")
    pq.write_table(to_table(rows, sch), tmp)
    os.replace(tmp, path)
    return path


def _pieces(out: Path) -> list[Path]:
    out = Path(out)
    files = sorted((out / PARTS).glob("part-*.parquet")) if (out / PARTS).is_dir() else []
    if (out / RESULTS).exists():
        files.insert(0, out / RESULTS)
    return files


def read_all(out: Path, sch: pa.Schema) -> pa.Table:
    """Every run on disk (the merged table and the parts), one row per run id, sorted."""
    tables = [pq.read_table(f).cast(sch) for f in _pieces(out)]
    if not tables:
        return sch.empty_table()
    table = pa.concat_tables(tables)
    ids = table.column("run_id").to_pylist()
    first = {}
    for i, rid in enumerate(ids):
        first.setdefault(rid, i)
    order = sorted(first.values(), key=lambda i: ids[i])
    return table.take(pa.array(order, pa.int64()))


def done_ids(out: Path, sch: pa.Schema) -> set[int]:
    """The run ids already on disk."""
    return set(read_all(out, sch).column("run_id").to_pylist())


def merge(out: Path, sch: pa.Schema, *, drop_parts: bool) -> pa.Table:
    """Write ``results.parquet`` from everything on disk; with ``drop_parts`` remove the parts
    it now holds (when the sweep is complete)."""
    out = Path(out)
    table = read_all(out, sch)
    parts = [p for p in _pieces(out) if p.name != RESULTS]
    tmp = out / (RESULTS + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, out / RESULTS)
    if drop_parts:
        for p in parts:
            p.unlink()
        if (out / PARTS).is_dir() and not any((out / PARTS).iterdir()):
            (out / PARTS).rmdir()
    return table


def read(out) -> pa.Table:
    """A sweep's ``results.parquet``."""
    return pq.read_table(Path(out) / RESULTS)


# --- sweep.toml: a small TOML writer for the tables a sweep records.

def _toml_scalar(v) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    return toml_value(v)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def toml_dumps(table: dict, prefix: str = "") -> str:
    """``table`` (nested dicts; lists of dicts as arrays of tables) as TOML text."""
    lines, subs = [], []
    for k, v in table.items():
        if isinstance(v, dict):
            subs.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            subs.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_toml_scalar(v)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in subs:
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict):
            text += f"\n[{name}]\n" + toml_dumps(v, name + ".")
        else:
            for item in v:
                text += f"\n[[{name}]]\n" + toml_dumps(item, name + ".")
    return text


def write_sweep_toml(out: Path, record: dict) -> Path:
    path = Path(out) / SWEEP_TOML
    path.write_text(toml_dumps(record))
    return path
