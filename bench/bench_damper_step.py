"""The cost of one damper step in the C core, in nanoseconds.

    python bench/bench_damper_step.py [--repeat 5] [--steps 200000]

Drives each damper mode through a road-like stroke (a 1.2 Hz body motion of
20 mm with 11 Hz wheel hop of 3 mm and a little noise, 1 ms steps) with the
core's own loop (``dssa_drive_stroke``: commit the step, predict the next,
read the pressures), so only the damper is timed.  Prints the median per
damper-step of each mode and its ratio to the linear damper's (the cost of
the loop and the call).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from dssa_mujoco.damper.damper_params import DamperParams
from dssa_mujoco.damper.dampers import make_damper, run_stroke


def stroke(steps: int, dt: float = 1e-3) -> np.ndarray:
    t = np.arange(steps) * dt
    rng = np.random.default_rng(1)
    return (0.02 * np.sin(2 * np.pi * 1.2 * t) + 0.003 * np.sin(2 * np.pi * 11.0 * t)
            + 0.0005 * np.cumsum(rng.normal(0, 0.02, steps)) * dt ** 0.5)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--steps', type=int, default=200000)
    a = ap.parse_args(argv)
    x = stroke(a.steps)
    ns = {}
    for mode in ('linear', 'passive', 'hard', 'dssa'):
        damper = make_damper(DamperParams(), mode)
        run_stroke(damper, x[:1000], 1e-3)       # warm the caches
        times = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            run_stroke(damper, x, 1e-3)
            times.append(time.perf_counter() - t0)
        ns[mode] = 1e9 * statistics.median(times) / a.steps
    print(f'damper step in the C core, {a.steps} steps of a road-like stroke at 1 ms, '
          f'median of {a.repeat}:')
    for mode, v in ns.items():
        print(f'  {mode:8s} {v:8.0f} ns per damper-step   {v / ns["linear"]:6.1f}x linear')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
