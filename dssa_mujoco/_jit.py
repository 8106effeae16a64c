"""Compile the scalar physics kernels with numba when it is available.

One implementation of the physics: the same Python functions run compiled
(the default) or interpreted (``DSSA_NO_JIT=1``, for debugging).  Compiled
code is cached on disk, so only the first run on a machine pays for it.
"""

import os

if os.environ.get('DSSA_NO_JIT'):
    def jit(f):
        return f
    ENABLED = False
else:
    from numba import njit
    jit = njit(cache=True, nogil=True)
    ENABLED = True
