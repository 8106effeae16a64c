"""Two builds of the C core against each other, alternating, in one process.

    python bench/bench_core_ab.py BASELINE.so [CANDIDATE.so] [--rounds 15] [--steps 100000]

For a change to ``dssa_core.c``: copy the built ``dssa_mujoco/_native/_core*.so``
aside (the baseline), change and rebuild, then run this with the copy.  Each
round drives each hydraulic mode through the road-like stroke of
``bench_damper_step.py`` with the baseline and then the candidate (default:
the package's own build), so that both see the same load of a shared machine;
prints the median ratio of their times over the rounds, and the largest
difference of their forces.  The two libraries must share the layout of
``dssa_damper`` (``damper/_core.py``).
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from bench_damper_step import stroke
from dssa_mujoco._native import library_path
from dssa_mujoco.damper.damper_params import DamperParams
from dssa_mujoco.damper.dampers import make_damper


def drive(lib, damper, x: np.ndarray) -> tuple[float, np.ndarray]:
    """(seconds, force) of the stroke x at 1 ms through ``lib``'s dssa_drive_stroke."""
    n = len(x)
    out = [np.empty(n) for _ in range(5)]
    done = ctypes.c_int64()
    t = time.perf_counter()
    ok = lib.dssa_drive_stroke(ctypes.c_void_p(damper.record.ctypes.data),
                               ctypes.c_void_p(x.ctypes.data), ctypes.c_int64(n),
                               ctypes.c_double(1e-3),
                               *(ctypes.c_void_p(a.ctypes.data) for a in out),
                               ctypes.byref(done))
    wall = time.perf_counter() - t
    if not ok:
        raise SystemExit(f'a pressure solve failed at sample {done.value}')
    return wall, out[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('baseline')
    ap.add_argument('candidate', nargs='?', default=None)
    ap.add_argument('--rounds', type=int, default=15)
    ap.add_argument('--steps', type=int, default=100000)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        # distinct file names: the loader would hand back one library for one path
        paths = [Path(tmp) / 'baseline.so', Path(tmp) / 'candidate.so']
        shutil.copy(a.baseline, paths[0])
        shutil.copy(a.candidate or library_path('_core'), paths[1])
        base, cand = (ctypes.CDLL(str(p)) for p in paths)
        x = stroke(a.steps)
        print(f'C core, candidate against baseline, {a.steps} damper-steps at 1 ms, '
              f'{a.rounds} alternating rounds:')
        for mode in ('dssa', 'passive', 'hard'):
            damper = make_damper(DamperParams(), mode)
            ratios, walls = [], []
            for _ in range(a.rounds):
                t0, f0 = drive(base, damper, x)
                t1, f1 = drive(cand, damper, x)
                ratios.append(t1 / t0)
                walls.append(t0)
            print(f'  {mode:8s} candidate/baseline {statistics.median(ratios):.3f} '
                  f'(baseline {1e9 * statistics.median(walls) / a.steps:.0f} ns a step), '
                  f'forces within {np.max(np.abs(f1 - f0)):.1e} N')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
