"""Peak memory and wall time of `dssa run` against the length of the run.

Each run is a fresh child process (``python -m dssa_mujoco run ...``), so
its peak resident memory (``ru_maxrss`` from ``os.wait4``) is its own: the
whole process, imports, simulation, output and plots.  Streaming keeps the
peak flat: the 600 s and 1200 s runs should sit within a few per cent of the
60 s one.

    python bench/bench_memory.py                       # 60, 600, 1200 s
    python bench/bench_memory.py --durations 60 1200 --format parquet
    python bench/bench_memory.py --scenario full_car_iso8608_C_60kmh --durations 60 600
    python bench/bench_memory.py --baseline OTHER_TREE   # the same runs with
        # another checkout of the package first on PYTHONPATH, side by side

Not a unit test: a 1200 s run writes about 350 MB of CSV (a full car's,
about 1.4 GB).  What still grows is the road under the wheels, computed for
the whole run before it starts (16 bytes a step, 64 for a full car).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(tree: Path, duration_s: float, scenario: str, fmt: str | None, folder: Path):
    """(peak resident MiB, wall s, output MiB) of one run in a child process."""
    out = folder / f'run_{duration_s:g}'
    cmd = [sys.executable, '-m', 'dssa_mujoco', 'run', scenario, '--out', str(out), '--force',
           '--quiet', '--set', f'scenario.duration_s={duration_s}']
    if fmt:
        cmd += ['--set', f'output.format="{fmt}"']
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    # from the scratch folder: `python -m` puts the working directory first on
    # sys.path, which would shadow PYTHONPATH's tree
    proc = subprocess.Popen(cmd, env=env, cwd=folder, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f'{" ".join(cmd)} failed:\n{err}')
    size = sum(p.stat().st_size for p in out.rglob('*') if p.is_file())
    return usage.ru_maxrss / 1024.0, wall, size / 2 ** 20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--durations', type=float, nargs='+', default=[60.0, 600.0, 1200.0])
    ap.add_argument('--scenario', default='iso8608_C_60kmh')
    ap.add_argument('--format', choices=('csv', 'parquet'), help='output.format')
    ap.add_argument('--baseline', type=Path, help='another checkout to run side by side')
    a = ap.parse_args()
    trees = {'this tree': ROOT}
    if a.baseline:
        trees['baseline'] = a.baseline.resolve()
    print(f'{a.scenario}, output {a.format or "csv"}; one child process per run')
    print(f'{"tree":10s} {"duration s":>10s} {"peak MiB":>9s} {"vs first":>8s} '
          f'{"wall s":>7s} {"s per sim-min":>13s} {"output MiB":>10s}')
    with tempfile.TemporaryDirectory() as tmp:
        for name, tree in trees.items():
            run(tree, 1.0, a.scenario, a.format, Path(tmp))   # compile / load caches
            first = None
            for d in a.durations:
                peak, wall, size = run(tree, d, a.scenario, a.format, Path(tmp))
                first = first or peak
                print(f'{name:10s} {d:10.0f} {peak:9.0f} {peak / first:8.2f} {wall:7.1f} '
                      f'{60 * wall / d:13.2f} {size:10.1f}', flush=True)
                for p in sorted(Path(tmp).rglob('*'), reverse=True):   # free the disk
                    p.unlink() if p.is_file() else p.rmdir()


if __name__ == '__main__':
    main()
