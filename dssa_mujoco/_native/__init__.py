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
_core: list = []


def library_path(stem: str) -> Path:
    """The built library ``stem`` (``_core`` or ``_plugin``)."""
    found = [p for pattern in (f'{stem}.*.so', f'{stem}*.dylib', f'{stem}*.pyd')
             for p in sorted(HERE.glob(pattern))]
    if not found:
        raise ImportError(f'the compiled core {stem} is not built in {HERE}: install the '
                          'package with pip (pip install -e .), which compiles it')
    return found[0]


def sosfilt(sos, x, zi):
    """``scipy.signal.sosfilt(sos, x, zi=zi)`` (``zi`` updated in place), in C:
    the package's filters run in every run, and importing ``scipy.signal``
    costs more than a second."""
    import numpy as np
    sos = np.ascontiguousarray(sos, dtype=float)
    x = np.ascontiguousarray(x, dtype=float)
    if zi.dtype != np.float64 or not zi.flags.c_contiguous or zi.shape != (len(sos), 2):
        raise ValueError(f'zi must be a contiguous float array of shape ({len(sos)}, 2)')
    y = np.empty_like(x)
    _core_lib().dssa_sosfilt(sos.ctypes.data, len(sos), x.ctypes.data, len(x), zi.ctypes.data,
                             y.ctypes.data)
    return y


def _core_lib():
    if not _core:
        lib = ctypes.CDLL(str(library_path('_core')))
        lib.dssa_sosfilt.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_void_p,
                                     ctypes.c_int64, ctypes.c_void_p, ctypes.c_void_p]
        lib.dssa_sosfilt.restype = None
        _core.append(lib)
    return _core[0]


def load_plugin() -> None:
    """Registers ``dssa.damper`` with MuJoCo (the library's constructor does it).

    For the entry point: MuJoCo's own library must be loaded already, as it
    is when ``import mujoco`` calls its entry points.
    """
    if not _loaded:
        _loaded.append(ctypes.CDLL(str(library_path('_plugin'))))
