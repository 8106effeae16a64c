"""The first `dssa run` against the next ones, each in a fresh process.

    python bench/bench_cold_start.py [--repeat 3] [--scenario iso8608_C_60kmh]

"Cold" is a process with an empty bytecode cache (PYTHONPYCACHEPREFIX set to
a new folder, as on a fresh clone); "warm" reuses the cache of the cold run.
Nothing of the physics is compiled at run time (the C core is built at
install), so the two differ by Python's own byte-compilation.  Prints the
medians and their ratio; target: cold at most 1.5x warm.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def timed_run(scenario: str, out: str, cache: str) -> float:
    env = dict(os.environ, PYTHONPYCACHEPREFIX=cache)
    t = time.perf_counter()
    subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'run', scenario, '--out', out,
                    '--force', '--quiet'], env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--scenario', default='iso8608_C_60kmh')
    a = ap.parse_args(argv)
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.repeat):
            cache = os.path.join(tmp, f'pycache{i}')
            cold.append(timed_run(a.scenario, os.path.join(tmp, 'run'), cache))
            warm.append(timed_run(a.scenario, os.path.join(tmp, 'run'), cache))
    c, w = statistics.median(cold), statistics.median(warm)
    print(f'dssa run {a.scenario}, {a.repeat} rounds, each in a new process: '
          f'cold (empty bytecode cache) {c:.2f} s, warm {w:.2f} s median')
    print(f'  cold / warm {c / w:.2f}x   target <= 1.5x {"met" if c / w <= 1.5 else "NOT MET"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
