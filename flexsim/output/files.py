"""Writing output files safely: paths checked before the work that fills them, and every file
written to a temporary name in its own folder and renamed into place.

A run can take minutes; an output path that cannot be written (a missing folder, a folder given
as the file, a device, a name too long, a read-only place) must fail before the run, with one
line naming the flag, not after it with a traceback (:func:`check_file`, :func:`check_folder`,
:func:`check_distinct`). :func:`atomic` makes each write all-or-nothing: the file appears under
its final name only once complete (``os.replace`` within one folder is atomic on POSIX), so an
interrupted write, a full disk or a second process writing the same path never leaves a partial
or mixed file there: of two writers, the last to finish wins, whole.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path


class OutputError(ValueError):
    """An output path that cannot be written; the message is one line naming the flag."""


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _probe(folder: Path, flag: str, shown: str) -> None:
    """Create and remove a temporary file in ``folder``: the one test of writability that holds
    for every file system (/proc, read-only mounts, root on a folder it may not write)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".flexsim-probe-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise OutputError(f"{flag} {shown}: cannot write in the folder {str(folder)!r} "
                          f"({e.strerror or e})") from None


def check_file(path, flag: str) -> Path:
    """``path`` as a :class:`Path` if a file can be written there, else :class:`OutputError`.

    Allowed: a new name, or an existing regular file (replaced), in an existing folder that
    can be written. ``flag`` (``"--csv"``) names the setting in the message."""
    shown = repr(str(path))
    if str(path) == "":
        raise OutputError(f"{flag} '': an empty path names no file")
    p = Path(path)
    if os.path.lexists(p):
        try:
            mode = p.stat().st_mode
        except OSError as e:
            raise OutputError(f"{flag} {shown}: cannot be used ({e.strerror or e})") from None
        if stat.S_ISDIR(mode):
            raise OutputError(f"{flag} {shown}: is a folder; give a file name")
        if not stat.S_ISREG(mode):
            raise OutputError(f"{flag} {shown}: exists and is not a regular file")
    folder = p.parent
    if not folder.is_dir():
        what = "does not exist" if not os.path.lexists(folder) else "is not a folder"
        raise OutputError(f"{flag} {shown}: the folder {str(folder)!r} {what}")
    limit = _name_max(folder)
    if len(os.fsencode(p.name)) > limit:
        raise OutputError(f"{flag} {shown[:40]}...: the file name is {len(os.fsencode(p.name))} "
                          f"bytes long; this file system allows {limit}")
    _probe(folder, flag, shown)
    return p


def check_folder(path, flag: str) -> Path:
    """``path`` as a :class:`Path` of a folder that exists (created, with its parents, if
    missing) and can be written, else :class:`OutputError`."""
    shown = repr(str(path))
    if str(path) == "":
        raise OutputError(f"{flag} '': an empty path names no folder")
    p = Path(path)
    if os.path.lexists(p) and not p.is_dir():
        raise OutputError(f"{flag} {shown}: exists and is not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{flag} {shown}: cannot create the folder ({e.strerror or e})") from None
    _probe(p, flag, shown)
    return p


def check_distinct(paths: dict[str, Path | None]) -> None:
    """Refuse two flags naming one file (``--csv out --rrd out`` would keep only one)."""
    seen: dict[str, str] = {}
    for flag, p in paths.items():
        if p is None:
            continue
        key = os.path.realpath(p)
        if key in seen:
            raise OutputError(f"{flag} {str(p)!r}: the same file as {seen[key]}; give each "
                              f"output its own path")
        seen[key] = flag


def _new_file_mode() -> int:
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic(path):
    """``with atomic(path) as tmp: write(tmp)``: the writer fills a temporary file in the same
    folder (same suffix, so writers that go by it still can), which then replaces ``path`` in
    one rename; on any exception (a full disk, a signal) it is removed and ``path`` is left as
    it was. The file gets the permissions a plain write would give it (an existing file's, or
    the umask's)."""
    path = Path(path)
    try:
        mode = stat.S_IMODE(path.stat().st_mode)
    except OSError:
        mode = _new_file_mode()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem[:64]}.",
                               suffix=".part" + path.suffix[:16])
    os.close(fd)
    try:
        os.chmod(tmp, mode)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
