"""``flexsim sweep`` on real Dask clusters (FE model, 3 s windows so each run takes a fraction of a
second): the embedded cluster's table equals the same runs made one by one with
``flexsim simulate``; a ``dask scheduler`` and two ``dask worker`` processes started here give the
identical table; a sweep stopped by SIGINT or by SIGKILL of its process and then resumed gives the
identical table; a run that raises becomes an error row and the sweep goes on.

Tables are compared on every column but ``wall_s`` and ``worker`` (where and how fast a run ran).
The workers run one BLAS thread each (Dask's nanny sets ``OMP_NUM_THREADS=1``), so the one-by-one
runs are made under ``threadpool_limits(1)``: the FE model's eigen-solutions differ in the last
bits between BLAS thread counts.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

from flexsim.analysis.sweep import table as tbl
from flexsim.cli import main

pytestmark = pytest.mark.slow

WINDOW = ["--set", "sim.duration_s=3", "--set", "maneuver.rise_time_s=2",
          "--set", "maneuver.angle_deg=3"]  # a short, gentle slew: no PZT saturates
GRID = ["--vary", "patches.0.k_A=[4000, 7500, 11000]", "--vary", "hub.inertia_kg_m2=[0.01, 0.02]",
        "--controller", "A,composite", "--model", "fe", *WINDOW]
N_RUNS = 12


def _rows(out) -> list[dict]:
    rows = tbl.read(out).to_pylist()
    for r in rows:
        for k in tbl.VOLATILE:
            r.pop(k)
    return rows


def _flexsim(*argv) -> list[str]:
    return [sys.executable, "-m", "flexsim", *argv]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The grid through the embedded local cluster, uninterrupted."""
    out = tmp_path_factory.mktemp("sweep") / "ref"
    assert main(["sweep", *GRID, "--workers", "2", "--out", str(out), "--json"]) == 0
    return out


def test_embedded_cluster_equals_simulate_one_by_one(reference, capsys):
    capsys.readouterr()
    rows = tbl.read(reference).to_pylist()
    assert [r["run_id"] for r in rows] == list(range(N_RUNS))
    assert {r["status"] for r in rows} == {"ok"}
    assert len({r["worker"] for r in rows}) >= 1 and all(r["wall_s"] > 0 for r in rows)
    for r in rows:
        argv = ["simulate", "--model", "fe", "--controller", r["controller"], *WINDOW,
                "--set", f"patches.0.k_A={r['patches.0.k_A']}",
                "--set", f"hub.inertia_kg_m2={r['hub.inertia_kg_m2']!r}", "--json"]
        with threadpool_limits(1):
            assert main(argv) == 0
        one = json.loads(capsys.readouterr().out)
        assert json.loads(r["info"]) == one.pop("info")
        one.pop("case")
        assert {k: r[k] for k in one} == one  # every metric, to the last bit


def test_results_sweep_toml_and_figure(reference):
    import tomllib

    with open(reference / tbl.SWEEP_TOML, "rb") as fh:
        rec = tomllib.load(fh)
    assert rec["sweep"]["vary"] == ["patches.0.k_A=[4000, 7500, 11000]",
                                    "hub.inertia_kg_m2=[0.01, 0.02]"]
    assert rec["config"]["sim"]["duration_s"] == 3.0 and rec["versions"]["mujoco"]
    assert (reference / "heatmap.png").stat().st_size > 0
    assert not (reference / tbl.PARTS).exists()  # merged, parts removed


def test_real_scheduler_and_two_workers_give_the_identical_table(reference, tmp_path):
    dask = shutil.which("dask") or str(Path(sys.executable).with_name("dask"))
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--dashboard-address", "127.0.0.1:0",
                               "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                 "--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        address = json.loads(sched_file.read_text())["address"]
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=90)
        out = tmp_path / "remote"
        done = subprocess.run(_flexsim("sweep", *GRID, "--scheduler", address, "--out", str(out),
                                       "--json"), capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        assert _rows(out) == _rows(reference)
        assert len({r["worker"] for r in tbl.read(out).to_pylist()}) == 2
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_a_killed_sweep_resumed_gives_the_identical_table(reference, tmp_path, sig):
    out = tmp_path / "killed"
    argv = _flexsim("sweep", *GRID, "--workers", "1", "--batch", "1", "--out", str(out), "--json")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            parts = list((out / tbl.PARTS).glob("part-*.parquet")) if (out / tbl.PARTS).is_dir() \
                else []
            if len(parts) >= 3:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    # the embedded cluster says where it is, on 127.0.0.1 only
    assert "scheduler tcp://127.0.0.1:" in err and "dashboard http://127.0.0.1:" in err
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err
        assert "--resume" in err
        kept = tbl.read(out).num_rows
    else:
        assert proc.returncode == -signal.SIGKILL
        kept = len(list((out / tbl.PARTS).glob("part-*.parquet")))
    assert 3 <= kept < N_RUNS
    again = subprocess.run(argv + ["--resume"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["ran_now"] == N_RUNS - kept
    assert _rows(out) == _rows(reference)


def test_a_failing_run_is_an_error_row_and_the_sweep_goes_on(tmp_path, capsys):
    out = tmp_path / "err"
    # profile "table" with no file passes the schema but raises when the run builds its profile
    rc = main(["sweep", "--vary", 'maneuver.profile=["quintic", "table", "cycloidal"]',
               "--controller", "A", *WINDOW, "--workers", "1", "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == {"ok": 2, "unstable": 0, "diverged": 0, "error": 1}
    rows = {r["maneuver.profile"]: r for r in tbl.read(out).to_pylist()}
    assert rows["table"]["status"] == "error" and "maneuver.file" in rows["table"]["error"]
    assert "\n" not in rows["table"]["error"] and rows["table"]["tip_peak_m"] is None
    assert rows["quintic"]["status"] == rows["cycloidal"]["status"] == "ok"


def test_resume_refuses_another_sweep_and_a_new_one_refuses_a_used_folder(reference, capsys):
    assert main(["sweep", *GRID, "--out", str(reference)]) == 2
    assert "--resume" in capsys.readouterr().err
    other = [a.replace("11000", "12000") for a in GRID]
    assert other != GRID
    assert main(["sweep", *other, "--out", str(reference), "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "another sweep" in err
