"""Size limits: work that would need more memory than a stated share of this machine is refused
before it starts, with one line naming the setting, the estimate and the limit (a run of
``sim.duration_s = 1e6`` would otherwise preallocate ~170 GiB and die with a MemoryError, or
swap for hours)."""

from __future__ import annotations

import os

from .schema import ConfigError

MEMORY_SHARE = 0.5  # one run or map may use at most this share of the machine's memory


def machine_memory_bytes() -> int:
    """Physical memory of this machine (bytes); 8 GiB where the OS does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (OSError, ValueError, AttributeError):
        return 8 * 2**30


def memory_limit_bytes() -> int:
    return int(MEMORY_SHARE * machine_memory_bytes())


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_memory(need_bytes: float, setting: str, hint: str = "") -> None:
    """Raise :class:`ConfigError` if ``need_bytes`` exceeds :func:`memory_limit_bytes`.

    ``setting`` names the key(s) and value(s) to blame (``"sim.duration_s = 1e+06"``); ``hint``
    what would fit (``"at most 6.8e+04 s at this step"``)."""
    limit = memory_limit_bytes()
    if need_bytes > limit:
        raise ConfigError(
            f"{setting}: needs about {_gib(need_bytes)} of memory, more than "
            f"{MEMORY_SHARE:.0%} of this machine's {_gib(machine_memory_bytes())} (the limit "
            f"for one job)" + (f"; {hint}" if hint else ""))
