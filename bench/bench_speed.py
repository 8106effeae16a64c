"""Speed of dssa_mujoco against its baselines, measured in one process.

    python bench/bench_speed.py [--repeat 5]

Prints medians and ratios (these machines are noisy; only ratios within one
run mean anything):

1. one run, 60 s of the ISO class C road at 60 km/h with the DSSA at the
   default step, against the same quarter car with a linear damper applied
   the cheapest way MuJoCo allows (tendon damping, tire force precomputed,
   stepped by ``mujoco.rollout`` in C): target at most 2x, and at least 100x
   faster than real time; and the whole ``dssa run`` process: target < 10 s;
2. against the same equations integrated by ``scipy.integrate.solve_ivp``
   (``reference_ode.py``) at equal accuracy (1 % in body acceleration rms):
   target at least 50x faster;
3. batched: variants stepped together on threads, in simulation steps per
   second, against ``mujoco.rollout`` of the bare linear-damper model on the
   same threads: target at least half its throughput.

The bare car steps without MuJoCo's stage timers (the bindings'
``mjcb_time``), as the project's stepper does (``dssa_mujoco.mj.timers``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

sys.path.insert(0, str(Path(__file__).parent))
from bench_plugin import median_time, quarter_car, report  # noqa: E402
from reference_ode import solve  # noqa: E402

from dssa_mujoco.mj import timers  # noqa: E402
from dssa_mujoco.vehicles.kinds import simulate  # noqa: E402
from dssa_mujoco.vehicles.quarter_car import simulate_many  # noqa: E402
from dssa_mujoco.scenario import load_scenario  # noqa: E402

C_LINEAR = 1700.0


def bare_linear_car(scn):
    """The quarter car with a linear tendon damper and a precomputed tire force."""
    return quarter_car(scn, C_LINEAR)[:3]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--batch', type=int, default=8)
    a = ap.parse_args(argv)
    threads = os.cpu_count() or 1
    results = []
    print(f'dssa_mujoco speed, {threads} cores, MuJoCo {mujoco.__version__}, '
          f'medians of {a.repeat}')

    # 1. One run against the mechanical floor.
    scn, _ = load_scenario('iso8608_C_60kmh')
    simulate(scn)   # compile and warm caches
    dssa = statistics.median(simulate(scn).wall_s for _ in range(a.repeat))
    lin_scn, _ = load_scenario('iso8608_C_60kmh', damper_mode='linear')
    linear = statistics.median(simulate(lin_scn).wall_s for _ in range(a.repeat))
    m, s0, ctrl = bare_linear_car(scn)
    datas = [mujoco.MjData(m) for _ in range(threads)]
    rollout.rollout(m, datas[0], s0, ctrl[None, :10])
    with timers.suspended():    # as the project's stepper runs
        floor = median_time(lambda: rollout.rollout(m, datas[0], s0, ctrl[None]), a.repeat)
    steps = ctrl.shape[0]
    dt_ms = 1000 * scn.scenario.timestep_s
    print(f'1. one run: 60 s ISO C road at 60 km/h, default {dt_ms:g} ms step')
    print(f'     dssa loop {dssa:.3f} s ({1e6 * dssa / steps:.2f} us/step), linear damper in the '
          f'same loop {linear:.3f} s, bare linear car in mujoco.rollout {floor:.3f} s '
          f'({1e6 * floor / steps:.2f} us/step)')
    results.append(report('dssa loop / bare linear-damper MuJoCo', f'{dssa / floor:.2f}x',
                          '<= 2x', dssa / floor <= 2.0))
    results.append(report('real-time factor of the dssa run', f'{60.0 / dssa:.0f}x', '>= 100x',
                          60.0 / dssa >= 100))
    with tempfile.TemporaryDirectory() as tmp:
        def cli():
            subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'run', 'iso8608_C_60kmh',
                            '--out', str(Path(tmp) / 'run'), '--force', '--quiet'],
                           check=True, stdout=subprocess.DEVNULL)
        cli()
        whole = median_time(cli, max(1, a.repeat // 2))
    results.append(report('whole `dssa run` process (start-up, outputs, plots)',
                          f'{whole:.1f} s', '< 10 s', whole < 10))

    # 2. Against solve_ivp at equal accuracy.
    short, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=5.0'])
    rec = simulate(short)
    t0 = time.perf_counter()
    ref, nfev = solve(short, method='LSODA', rtol=1e-5)
    t_ref = time.perf_counter() - t0
    ours = statistics.median(simulate(short).wall_s for _ in range(a.repeat))
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    err = rms(rec['body_acc_mps2']) / rms(ref['body_acc_mps2']) - 1
    print(f'2. 5 s of the same road: solve_ivp (LSODA, rtol 1e-5, {nfev} evaluations) '
          f'{t_ref:.2f} s, dssa_mujoco {ours:.4f} s; body acceleration rms differs by '
          f'{100 * err:+.2f} %')
    results.append(report('solve_ivp / dssa_mujoco at 1 % agreement', f'{t_ref / ours:.0f}x',
                          '>= 50x', t_ref / ours >= 50 and abs(err) < 0.01))

    # 3. Batched throughput.
    batch_scn = [load_scenario('iso8608_C_60kmh', overrides=[
        'scenario.duration_s=20.0', f'scenario.seed={i + 1}'])[0] for i in range(a.batch)]
    simulate_many(batch_scn[:threads], threads=threads)
    t_ours = median_time(lambda: simulate_many(batch_scn, threads=threads), max(1, a.repeat // 2))
    n_steps = int(round(20.0 / batch_scn[0].scenario.timestep_s)) * a.batch
    m20, s20, c20 = bare_linear_car(batch_scn[0])
    ctrls = np.repeat(c20[None], a.batch, axis=0)
    rollout.rollout(m20, datas, np.repeat(s20[None], a.batch, axis=0), ctrls[:, :10])
    with timers.suspended():
        t_bare = median_time(lambda: rollout.rollout(
            m20, datas, np.repeat(s20[None], a.batch, axis=0), ctrls), max(1, a.repeat // 2))
    print(f'3. {a.batch} variants x 20 s on {threads} threads: dssa_mujoco '
          f'{n_steps / t_ours / 1e3:.0f} k steps/s (setup and metrics included), bare '
          f'rollout {n_steps / t_bare / 1e3:.0f} k steps/s')
    results.append(report('batched throughput / bare MuJoCo batch', f'{t_bare / t_ours:.2f}',
                          '>= 0.5', t_bare / t_ours >= 0.5))
    print(f'{sum(results)} of {len(results)} targets met')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
