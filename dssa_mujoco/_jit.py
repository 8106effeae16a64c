"""Compile the scalar physics kernels with numba when it is available.

One implementation of the physics: the same Python functions run compiled
(the default) or interpreted (``DSSA_NO_JIT=1``, for debugging).  Compiled
code is cached on disk, so only the first run on a machine pays for it.

numba checks a cached function only against its own source file, not
against the constants and functions it inlined from other modules, so a
changed ``hydraulics.py`` could leave ``simulation._loop``'s cache stale.
The cache is therefore dropped whenever any source file of the package
changes (a hash of them, sub-packages included, is kept next to it; the
numba files of every ``__pycache__`` of the package go).
"""

import hashlib
import os
from pathlib import Path


def _drop_stale_cache() -> None:
    package = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(package.rglob('*.py')):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    cache = package / '__pycache__'
    stamp = cache / 'numba-sources.sha1'
    try:
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return
        cache.mkdir(exist_ok=True)
        for old in [*package.rglob('__pycache__/*.nbi'), *package.rglob('__pycache__/*.nbc')]:
            old.unlink()
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass   # a read-only install: numba then caches elsewhere or not at all


if os.environ.get('DSSA_NO_JIT'):
    def jit(f):
        return f
    ENABLED = False
else:
    from numba import njit
    _drop_stale_cache()
    jit = njit(cache=True, nogil=True)
    ENABLED = True
