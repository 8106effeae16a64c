"""Speed of the damper as a MuJoCo control callback, measured in one process.

    python bench/bench_plugin.py [--repeat 5] [--batch 8]

Prints medians and ratios (only ratios within one run mean anything):

1. the quarter car with the DSSA on a ``DamperPlugin``, 60 s of the ISO
   class C road at 60 km/h stepped by ``mujoco.rollout`` on one thread,
   against the same car with a linear tendon damper and no callback (the
   cheapest damper MuJoCo has): target at most 1.5x; and the project's own
   recorded run (``simulation.simulate``, the plugin inside) against the
   same floor, for reference;
2. batched: ``mujoco.rollout`` of several variants on all cores with the
   plugin, in steps per second, against the bare car's batched rollout on
   the same threads: target at least 0.8 of its throughput;
3. the interpreted fallback (``DSSA_NO_JIT=1``, a Python callable that MuJoCo
   calls with the interpreter's lock) on a short run, for reference.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

from dssa_mujoco import DamperPlugin
from dssa_mujoco.dampers import make_damper
from dssa_mujoco.models import build
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.simulation import simulate

C_LINEAR = 1700.0


def median_time(fun, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fun()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def quarter_car(scn, damping):
    """The quarter car, tire force and stiffness precomputed as controls.

    Returns (model, initial state, controls); ``damping`` is the damper
    tendon's (0: the plugin's damper alone)."""
    damper = make_damper(scn.damper)
    v = build('quarter_car', scn.vehicle, damper.static_force() if not damping else 0.0,
              scn.scenario.timestep_s)
    m = v.model
    m.tendon_damping[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, 'damper')] = damping
    p = scn.vehicle
    n = int(round(scn.scenario.duration_s / scn.scenario.timestep_s))
    t = np.arange(n) * scn.scenario.timestep_s
    zr, vr = scn.road_profile(n * scn.scenario.timestep_s).evaluate(t)
    ctrl = np.zeros((n, m.nu))
    ctrl[:, v.act_input] = p.tire_k_N_per_m * (zr + v.loads.tire_N / p.tire_k_N_per_m) \
        + p.tire_c_Ns_per_m * vr
    ctrl[:, v.act_tire_k] = -p.tire_k_N_per_m
    ctrl[:, v.act_tire_c] = -p.tire_c_Ns_per_m
    d = mujoco.MjData(m)
    state0 = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return m, state0, ctrl, damper


def fallback_us_per_step(steps: int) -> float:
    """Microseconds per step of the plugin car with ``DSSA_NO_JIT=1`` (a subprocess)."""
    code = (f'import sys; sys.argv = ["x", "--fallback", "{steps}"]; '
            'sys.path.insert(0, "bench"); import bench_plugin; bench_plugin.main()')
    env = dict(os.environ, DSSA_NO_JIT='1')
    out = subprocess.run([sys.executable, '-c', code], env=env, check=True, text=True,
                         capture_output=True, cwd=os.path.dirname(os.path.dirname(
                             os.path.abspath(__file__)))).stdout
    return float(out.split()[-1])


def report(name, value, target, ok):
    print(f'  {name:58s} {value:>10s}   target {target:8s} {"met" if ok else "NOT MET"}')
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--batch', type=int, default=8)
    ap.add_argument('--fallback', type=int, default=0, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    scn, _ = load_scenario('iso8608_C_60kmh')
    if a.fallback:     # inside the DSSA_NO_JIT subprocess of fallback_us_per_step
        short, _ = load_scenario('iso8608_C_60kmh', overrides=[
            f'scenario.duration_s={a.fallback * scn.scenario.timestep_s}'])
        m, s0, ctrl, damper = quarter_car(short, 0.0)
        plugin = DamperPlugin(m, {'damper': damper})
        with plugin.installed():
            wall = median_time(lambda: rollout.rollout(m, mujoco.MjData(m), s0, ctrl[None]), 1)
        print(1e6 * wall / ctrl.shape[0])
        return 0
    threads = os.cpu_count() or 1
    results = []
    print(f'dssa_mujoco DamperPlugin speed, {threads} cores, MuJoCo {mujoco.__version__}, '
          f'medians of {a.repeat}')

    # 1. One run against the bare linear-damper car.
    bare_m, bare_s0, bare_ctrl, _ = quarter_car(scn, C_LINEAR)
    m, s0, ctrl, damper = quarter_car(scn, 0.0)
    plugin = DamperPlugin(m, {'damper': damper})
    datas_bare = [mujoco.MjData(bare_m) for _ in range(threads)]
    datas = [mujoco.MjData(m) for _ in range(threads)]
    steps = ctrl.shape[0]
    with plugin.installed():
        rollout.rollout(m, datas[0], s0, ctrl[None, :10])
        rollout.rollout(bare_m, datas_bare[0], bare_s0, bare_ctrl[None, :10])
        bare = median_time(lambda: rollout.rollout(bare_m, datas_bare[0], bare_s0,
                                                   bare_ctrl[None]), a.repeat)
        dssa = median_time(lambda: rollout.rollout(m, datas[0], s0, ctrl[None]), a.repeat)
    simulate(scn)    # compile and warm caches
    recorded = statistics.median(simulate(scn).wall_s for _ in range(a.repeat))
    print(f'1. 60 s ISO C road at 60 km/h, {steps} steps: bare linear car {bare:.3f} s '
          f'({1e6 * bare / steps:.2f} us/step), DSSA plugin car {dssa:.3f} s '
          f'({1e6 * dssa / steps:.2f} us/step), recorded simulate() {recorded:.3f} s '
          f'({1e6 * recorded / steps:.2f} us/step)')
    results.append(report('DSSA plugin / bare linear-damper MuJoCo (mujoco.rollout)',
                          f'{dssa / bare:.2f}x', '<= 1.5x', dssa / bare <= 1.5))
    print(f'  {"recorded simulate() / bare (reference)":58s} {recorded / bare:>9.2f}x')

    # 2. Batched rollout on all cores.
    n = a.batch
    states = np.repeat(s0[None], n, axis=0)
    bare_states = np.repeat(bare_s0[None], n, axis=0)
    # Variants: each starts with a different wheel velocity.
    q = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, 'wheel_z')
    col = 1 + m.nq + m.jnt_dofadr[q]
    states[:, col] = bare_states[:, col] = np.linspace(-0.2, 0.2, n)
    ctrls, bare_ctrls = np.repeat(ctrl[None], n, axis=0), np.repeat(bare_ctrl[None], n, axis=0)
    with plugin.installed():
        rollout.rollout(m, datas, states, ctrls[:, :10])
        t_bare = median_time(lambda: rollout.rollout(bare_m, datas_bare, bare_states,
                                                     bare_ctrls), max(1, a.repeat // 2))
        t_dssa = median_time(lambda: rollout.rollout(m, datas, states, ctrls),
                             max(1, a.repeat // 2))
    print(f'2. {n} variants x 60 s on {threads} threads: bare {n * steps / t_bare / 1e3:.0f} k '
          f'steps/s, DSSA plugin {n * steps / t_dssa / 1e3:.0f} k steps/s')
    results.append(report('batched throughput, plugin / bare (mujoco.rollout)',
                          f'{t_bare / t_dssa:.2f}', '>= 0.8', t_bare / t_dssa >= 0.8))

    # 3. The interpreted fallback, for reference.
    fallback = fallback_us_per_step(2000)
    print(f'3. DSSA_NO_JIT=1 fallback (Python callable): {fallback:.0f} us/step, '
          f'{fallback / (1e6 * dssa / steps):.0f}x the compiled callback')
    print(f'{sum(results)} of {len(results)} targets met')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
