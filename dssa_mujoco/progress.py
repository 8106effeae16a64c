"""A small progress bar on stderr for work that takes more than a moment.

The bar redraws itself with carriage returns, which only a terminal shows
as intended: on a stream that is not a terminal (a redirected log, a pipe)
it stays silent.
"""

from __future__ import annotations

import sys
import time


def is_terminal(stream) -> bool:
    """Whether ``stream`` is an interactive terminal (false for files, pipes
    and streams without ``isatty``, or closed ones)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class Progress:
    """Shows ``label [#####.....] 52% 3.1 s left`` once the work has run 1 s.

    ``Progress(total, label, enabled=False)`` is silent (``--quiet``), and
    so is a bar whose stream is not a terminal (``is_terminal``).
    """

    def __init__(self, total: float, label: str, *, enabled: bool = True, unit: str = '',
                 stream=None, delay_s: float = 1.0):
        self.total = max(total, 1e-12)
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stderr
        self.enabled = enabled and is_terminal(self.stream)
        self.delay_s = delay_s
        self.start = time.perf_counter()
        self._shown = False
        self._last = 0.0

    def update(self, done: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        elapsed = now - self.start
        if elapsed < self.delay_s or now - self._last < 0.2:
            return
        self._last = now
        frac = min(done / self.total, 1.0)
        left = elapsed * (1 - frac) / frac if frac > 0 else float('inf')
        bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
        rate = f' {done / elapsed:.3g} {self.unit}/s' if self.unit else ''
        self.stream.write(f'\r{self.label} [{bar}] {100 * frac:3.0f}%{rate} {left:5.1f} s left ')
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self._shown:
            self.stream.write('\r' + ' ' * 79 + '\r')
            self.stream.flush()
            self._shown = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
