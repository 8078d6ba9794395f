"""A stop request for the run loops: set by a signal handler (the command line installs one,
:mod:`flexsim.cli.signals`), read between chunks of steps by :func:`flexsim.run.mujoco_run.run`
and :func:`flexsim.run.fe_run.run`, which then stop and return what they have simulated with
``interrupted = True``. One process-wide flag, because a signal is process-wide; nothing else
is kept here."""

from __future__ import annotations

import contextlib

_requested: int | None = None  # the signal number that asked for a stop, or None
_runs = 0  # run loops going now, which read the request between chunks


def request(signum: int) -> None:
    """Ask the running loop to stop at its next check (called from a signal handler)."""
    global _requested
    _requested = int(signum)


def requested() -> int | None:
    """The signal number of a pending stop request, or None."""
    return _requested


def clear() -> None:
    """Forget a stop request (before a new command starts)."""
    global _requested
    _requested = None


def in_run() -> bool:
    """Whether a run loop that honours :func:`requested` is going."""
    return _runs > 0


@contextlib.contextmanager
def stoppable():
    """Mark a run loop that reads :func:`requested` between chunks (around ``backend.run``
    in :func:`flexsim.run.simulate.simulate`)."""
    global _runs
    _runs += 1
    try:
        yield
    finally:
        _runs -= 1
