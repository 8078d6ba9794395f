"""SIGINT and SIGTERM on the command line: a stop at the next chunk inside a run, a clean exit
elsewhere, never a traceback.

While a run loop is going (:func:`flexsim.run.interrupt.stoppable`) the first signal asks it to
stop (:func:`flexsim.run.interrupt.request`); the loop returns what it has simulated, and the
command writes that and exits with :func:`exit_status`. Any other signal (outside a run, or a
second one) raises :class:`Interrupted`, which unwinds the command (an output file being written
is dropped whole, :func:`flexsim.output.files.atomic`) and :func:`flexsim.cli.main` prints one
line and exits with the same status: 128 + the signal number (130 for SIGINT, 143 for SIGTERM),
as a shell reports a process that a signal stopped.
"""

from __future__ import annotations

import contextlib
import signal
import threading

from ..run import interrupt

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A signal stopped the command. A KeyboardInterrupt (so that no ``except Exception``
    swallows it, and code that already stops cleanly on Ctrl-C, as ``flexsim sweep`` keeping
    its finished parts, does so on SIGTERM too); ``signum`` says which signal."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)

    def __str__(self) -> str:
        return f"interrupted ({signal.Signals(self.signum).name})"


def exit_status(signum: int) -> int:
    return 128 + int(signum)


def _handler(signum, frame) -> None:
    if interrupt.in_run() and interrupt.requested() is None:
        interrupt.request(signum)
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def handled():
    """Install the handlers for the duration of a command (main thread only; elsewhere, as
    under a test runner's worker thread, the process keeps its own)."""
    interrupt.clear()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        interrupt.clear()
