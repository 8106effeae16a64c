"""Throughput of a sweep: variants per second against the floor, in one process.

    python bench/bench_sweep.py [--repeat 1] [--variants 100] [--workers 0]

Runs the bundled orifice grid (``sweeps/orifice_grid.toml``: the quarter car
with the DSSA on the class C road, 30 s a variant) through ``run_sweep`` on
local processes and on threads of this process, the metrics accumulated as
each variant runs and its row written to ``results.csv``, as ``dssa sweep``
does.  The floor is the same number of steps of the bare quarter car (a
linear tendon damper, no plugin, the road precomputed) in ``mujoco.rollout``
on the same number of threads, without MuJoCo's stage timers as the
project's stepper runs (``dssa_mujoco.mj.timers``): what MuJoCo alone needs
to step every variant.  Prints medians of ``--repeat`` rounds, the ratios to the floor and
the cost per variant beyond its steps (model, road, metrics, the row).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from bench_plugin import C_LINEAR, quarter_car
from dssa_mujoco.apps.sweep import load_sweep, run_sweep, variant_overrides
from dssa_mujoco.mj import timers
from dssa_mujoco.scenario import load_scenario

GRID = Path(__file__).resolve().parent.parent / 'sweeps' / 'orifice_grid.toml'


def sweep_wall(sweep, workers: int, threads: bool) -> float:
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        rows = run_sweep(sweep, Path(out), workers=workers, threads=threads, quiet=True)
        wall = time.perf_counter() - t
    failed = [k for k, r in rows.items() if r['status'] != 'ok']
    if failed:
        raise SystemExit(f'{len(failed)} variants failed: {rows[failed[0]]["error"]}')
    return wall


def floor_wall(base: str, overrides: list[str], variants: int, threads: int) -> tuple[float, int]:
    """Seconds for ``mujoco.rollout`` of the bare car, ``variants`` rollouts of
    one variant's steps on ``threads`` threads, and the steps of one."""
    scn, _ = load_scenario(base, overrides=overrides)
    m, s0, ctrl, _ = quarter_car(scn, C_LINEAR)
    states = np.repeat(s0[None], variants, axis=0)
    ctrls = np.repeat(ctrl[None], variants, axis=0)
    datas = [mujoco.MjData(m) for _ in range(threads)]
    rollout.rollout(m, datas, states[:threads], ctrls[:threads, :10])     # warm up
    with timers.suspended():    # as the project's stepper runs
        t = time.perf_counter()
        rollout.rollout(m, datas, states, ctrls)
        wall = time.perf_counter() - t
    return wall, ctrl.shape[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=1)
    ap.add_argument('--variants', type=int, default=0,
                    help='the first N variants of the grid (default: all)')
    ap.add_argument('--workers', type=int, default=0, help='default: one per core')
    a = ap.parse_args(argv)
    workers = a.workers or os.cpu_count() or 1
    sweep = load_sweep(GRID)
    if a.variants:
        sweep = dataclasses.replace(sweep, variants=sweep.variants[:a.variants])
    n = len(sweep.variants)
    overrides = variant_overrides(sweep, sweep.variants[0])
    walls: dict[str, list[float]] = {'processes': [], 'threads': [], 'floor': []}
    for _ in range(a.repeat):
        walls['processes'].append(sweep_wall(sweep, workers, threads=False))
        walls['threads'].append(sweep_wall(sweep, workers, threads=True))
        floor, steps = floor_wall(sweep.base, overrides, n, workers)
        walls['floor'].append(floor)
    wall = {k: statistics.median(v) for k, v in walls.items()}
    rate = {k: n / v for k, v in wall.items()}
    print(f'sweep {GRID.name}: {n} variants x {steps} steps, {workers} workers, '
          f'MuJoCo {mujoco.__version__}, medians of {a.repeat}')
    print(f'  floor: bare car in mujoco.rollout on {workers} threads   '
          f'{rate["floor"]:7.1f} variants/s  ({wall["floor"]:.2f} s)')
    for k in ('processes', 'threads'):
        extra_ms = 1e3 * workers * (wall[k] - wall['floor']) / n
        print(f'  dssa sweep on {k:9s}                           {rate[k]:7.1f} variants/s  '
              f'({wall[k]:.2f} s)  {rate[k] / rate["floor"]:.2f} of the floor, '
              f'{extra_ms:.0f} ms a variant beyond the floor')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
