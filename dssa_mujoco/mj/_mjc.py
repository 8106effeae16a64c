"""MuJoCo's own ``mj_step``, callable from compiled code.

The simulation loop runs compiled (numba) and calls ``mj_step`` of the very
library that the ``mujoco`` Python package loaded, with the addresses of the
model and data the package created.  Compiled, ``mj_step`` is an external
symbol (so the loop can be cached on disk); interpreted (``DSSA_NO_JIT``), a
ctypes function.
"""

import ctypes
import glob
import os

import mujoco

from .._jit import ENABLED


def library_path() -> str:
    here = os.path.dirname(mujoco.__file__)
    for pattern in ('libmujoco.so*', 'libmujoco*.dylib', 'mujoco.dll'):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return found[0]
    raise ImportError(f'MuJoCo library not found in {here}')


if ENABLED:
    import llvmlite.binding
    from numba import types

    llvmlite.binding.load_library_permanently(library_path())
    mj_step = types.ExternalFunction('mj_step', types.void(types.intp, types.intp))
else:
    mj_step = ctypes.CDLL(library_path()).mj_step
    mj_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    mj_step.restype = None
