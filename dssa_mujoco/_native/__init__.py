"""The compiled core: its C sources and, once built (``setup.py``), its two
shared libraries, ``_core`` (the damper's physics) and ``_plugin`` (the same
physics, the MuJoCo engine plugin ``dssa.damper`` and the stepper).

This module imports nothing of the package, so that MuJoCo's Python package
can call ``load_plugin`` (the ``mujoco.plugins`` entry point) while it is
itself being imported, whichever of the two a program imports first.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

HERE = Path(__file__).resolve().parent
_loaded: list = []


def library_path(stem: str) -> Path:
    """The built library ``stem`` (``_core`` or ``_plugin``)."""
    found = [p for pattern in (f'{stem}.*.so', f'{stem}*.dylib', f'{stem}*.pyd')
             for p in sorted(HERE.glob(pattern))]
    if not found:
        raise ImportError(f'the compiled core {stem} is not built in {HERE}: install the '
                          'package with pip (pip install -e .), which compiles it')
    return found[0]


def load_plugin() -> None:
    """Registers ``dssa.damper`` with MuJoCo (the library's constructor does it).

    For the entry point: MuJoCo's own library must be loaded already, as it
    is when ``import mujoco`` calls its entry points.
    """
    if not _loaded:
        _loaded.append(ctypes.CDLL(str(library_path('_plugin'))))
