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
import functools
import os
import threading
from collections.abc import Iterator

from . import library

_lock = threading.Lock()
_depth = 0              # runs inside suspended() now
_saved: int | None = None


def _after_fork_in_child() -> None:
    """A child forked inside a run starts with no run of its own: a fresh
    lock (the parent's may have been held), the callback as it was."""
    global _lock, _depth
    _lock = threading.Lock()
    if _depth:
        _depth = 0
        _lib().dssa_set_timer_callback(_saved)


if hasattr(os, 'register_at_fork'):
    os.register_at_fork(after_in_child=_after_fork_in_child)


@functools.cache
def _lib() -> ctypes.CDLL:
    lib = library.load()        # links MuJoCo: its mjcb_time on every platform
    lib.dssa_timer_callback.restype = ctypes.c_void_p
    lib.dssa_timer_callback.argtypes = []
    lib.dssa_set_timer_callback.restype = None
    lib.dssa_set_timer_callback.argtypes = [ctypes.c_void_p]
    return lib


def callback() -> int | None:
    """The address of MuJoCo's ``mjcb_time`` now (None: no timing)."""
    return _lib().dssa_timer_callback()


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """No stage timing inside; the callback as it was once the last
    overlapping ``suspended()`` ends."""
    global _depth, _saved
    lib = _lib()
    with _lock:
        if _depth == 0:
            _saved = lib.dssa_timer_callback()
            lib.dssa_set_timer_callback(None)
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            if _depth > 0:      # 0: a forked child leaving its parent's run
                _depth -= 1
                if _depth == 0:
                    lib.dssa_set_timer_callback(_saved)
