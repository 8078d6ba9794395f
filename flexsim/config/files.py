"""Reading the user's input files (configuration TOML, the maneuver's CSV table): every way a
file can fail to be read becomes one :class:`~flexsim.config.ConfigError` line naming the
setting and the path, never a traceback or a hang."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .schema import ConfigError

MAX_INPUT_BYTES = 16 * 2**20  # an input file larger than this is not a configuration or a table


def read_text(path, where: str, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of the file at ``path`` (a path, or an importlib.resources Traversable).

    ``where`` names the setting in the message (``"--config 'x.toml'"``). Refused, with
    :class:`ConfigError`: a missing file, an empty name, a folder or any other non-regular file
    (a device or a FIFO could block or never end), a file over ``max_bytes``, one that cannot be
    read (permissions, a symlink loop, an I/O error) and one that is not UTF-8."""
    if not isinstance(path, (str, os.PathLike)):  # a package resource (presets)
        data = path.read_bytes()
    else:
        if str(path) == "":
            raise ConfigError(f"{where}: an empty path names no file")
        p = Path(path)
        try:
            st = p.stat()
            if not stat.S_ISREG(st.st_mode):
                kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
                raise ConfigError(f"{where}: {kind}; must be a file")
            if st.st_size > max_bytes:
                raise ConfigError(f"{where}: {st.st_size} bytes; an input file must be at most "
                                  f"{max_bytes // 2**20} MiB")
            with p.open("rb") as fh:
                data = fh.read(max_bytes + 1)
        except FileNotFoundError:
            raise ConfigError(f"{where}: no such file") from None
        except OSError as e:
            raise ConfigError(f"{where}: cannot be read ({e.strerror or e})") from None
        if len(data) > max_bytes:
            raise ConfigError(f"{where}: larger than {max_bytes // 2**20} MiB; an input file "
                              f"must be at most that")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{where}: not UTF-8 text (byte {e.start}: {data[e.start:e.start + 1]!r})"
                          ) from None
