"""MuJoCo's stage timers, suspended while a stepper steps.

MuJoCo times each stage of a step (``data.timer``) through the process-wide
callback ``mjcb_time``, and its Python bindings install a clock there when
they are imported.  Its reads of the clock, some twenty a step, cost a fifth
of the quarter car's step on a virtual machine (a twentieth of the full
car's), and nothing in this package reads ``data.timer``.  ``suspended()``
clears the callback while a stepper runs and puts it back when the last run
that overlaps it ends (runs on several threads count themselves in).  While
it is cleared, MuJoCo steps elsewhere in the process record no stage
durations; their counts still advance.
"""

from __future__ import annotations

import contextlib
import ctypes
import threading
from collections.abc import Iterator

from . import library

_lock = threading.Lock()
_depth = 0              # runs inside suspended() now
_saved: int | None = None


def callback() -> ctypes.c_void_p:
    """MuJoCo's ``mjcb_time`` (through the plugin library, which links MuJoCo)."""
    return ctypes.c_void_p.in_dll(library.load(), 'mjcb_time')


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """No stage timing inside; the callback as it was once the last
    overlapping ``suspended()`` ends."""
    global _depth, _saved
    cb = callback()
    with _lock:
        if _depth == 0:
            _saved = cb.value
            cb.value = None
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                cb.value = _saved
