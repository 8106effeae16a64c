"""Ctrl-C (SIGINT) and SIGTERM as a request to stop, polled between chunks.

A long run or sweep asks ``stop()`` after every chunk of work; while
``installed``, the first signal only sets the request, so that the run ends
at the next chunk (well within a second) and writes what it has.  A second
signal interrupts at once (``KeyboardInterrupt``).
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """A callable that is True once SIGINT or SIGTERM arrived."""

    def __init__(self):
        self.signum: int | None = None

    def __call__(self) -> bool:
        return self.signum is not None

    def _handle(self, signum, frame):
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    @contextmanager
    def installed(self):
        """The handlers of ``SIGNALS`` for the duration (main thread only;
        elsewhere a no-op); the previous handlers come back on exit."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {s: signal.signal(s, self._handle) for s in SIGNALS}
        try:
            yield self
        finally:
            for s, h in previous.items():
                signal.signal(s, h)
