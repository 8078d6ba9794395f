"""Output paths checked before the work, files written whole or not at all (issue 18, item 2)."""

import os
import stat
import threading

import pytest

from flexsim.output import files
from flexsim.output.files import OutputError


def test_check_file_accepts_new_and_existing_files(tmp_path):
    assert files.check_file(tmp_path / "new.csv", "--csv") == tmp_path / "new.csv"
    (tmp_path / "old.csv").write_text("x")
    assert files.check_file(tmp_path / "old.csv", "--csv") == tmp_path / "old.csv"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".flexsim")]  # probe removed


@pytest.mark.parametrize("make, says", [
    (lambda d: "", "empty path"),
    (lambda d: d / "missing" / "x.csv", "does not exist"),
    (lambda d: d, "is a folder"),
    (lambda d: "/dev/null", "not a regular file"),
    (lambda d: d / ("a" * 300), "file name is 300 bytes"),
    (lambda d: "/proc/x.csv", "cannot write in the folder '/proc'"),
])
def test_check_file_refuses_what_cannot_be_written(tmp_path, make, says):
    with pytest.raises(OutputError, match=says) as e:
        files.check_file(make(tmp_path), "--csv")
    assert str(e.value).startswith("--csv ") and "\n" not in str(e.value)


def test_check_file_refuses_a_folder_it_may_not_write(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as a user who may write anywhere (root)")
        with pytest.raises(OutputError, match="cannot write"):
            files.check_file(ro / "x.csv", "--csv")
    finally:
        ro.chmod(0o700)


def test_check_folder_creates_and_refuses(tmp_path):
    assert files.check_folder(tmp_path / "a" / "b", "--out").is_dir()
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        files.check_folder(tmp_path / "f", "--out")
    with pytest.raises(OutputError, match="cannot create"):
        files.check_folder("/proc/flexsim-out", "--out")


def test_check_distinct_refuses_one_file_under_two_flags(tmp_path):
    files.check_distinct({"--csv": tmp_path / "a", "--rrd": tmp_path / "b", "--x": None})
    with pytest.raises(OutputError, match="same file as --csv"):
        files.check_distinct({"--csv": tmp_path / "a", "--rrd": tmp_path / "." / "a"})


def test_atomic_replaces_whole_or_leaves_the_old_file(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    path.chmod(0o640)
    with pytest.raises(RuntimeError):
        with files.atomic(path) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".csv"
            tmp.write_text("half")
            raise RuntimeError("the disk filled up")
    assert path.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["out.csv"]  # no temporary file left behind
    with files.atomic(path) as tmp:
        tmp.write_text("new\n")
        assert path.read_text() == "old\n"  # nothing under the final name until it is whole
    assert path.read_text() == "new\n" and stat.S_IMODE(path.stat().st_mode) == 0o640
    # a new file gets the permissions a plain open() would give it (umask), not mkstemp's 0600
    with files.atomic(tmp_path / "fresh.txt") as tmp:
        tmp.write_text("x")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((tmp_path / "fresh.txt").stat().st_mode) == 0o666 & ~umask


def test_two_writers_on_one_path_leave_one_whole_file(tmp_path):
    """Writer A starts first and finishes last, B writes its whole file in between: the path
    ends as A's complete file, never a mix (with a plain open() both wrote into one file)."""
    path = tmp_path / "same.csv"
    a_started, b_done = threading.Event(), threading.Event()
    rows_a = "".join(f"a,{i}\n" for i in range(20000))
    rows_b = "".join(f"b,{i}\n" for i in range(30000))

    def writer_a():
        with files.atomic(path) as tmp, open(tmp, "w") as fh:
            fh.write(rows_a[: len(rows_a) // 2])
            a_started.set()
            b_done.wait(10)
            fh.write(rows_a[len(rows_a) // 2:])

    def writer_b():
        a_started.wait(10)
        with files.atomic(path) as tmp:
            tmp.write_text(rows_b)
        assert path.read_text() == rows_b
        b_done.set()

    threads = [threading.Thread(target=writer_a), threading.Thread(target=writer_b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert path.read_text() == rows_a
    assert os.listdir(tmp_path) == ["same.csv"]
