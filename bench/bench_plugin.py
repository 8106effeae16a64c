"""Speed of the damper as MuJoCo's engine plugin dssa.damper, measured in one process.

    python bench/bench_plugin.py [--repeat 5] [--batch 8] [--pairs 40] [--segment 5]

Prints medians of the times of ``--repeat`` rounds of the whole road, and
each ratio as the median of runs made back to back, with its interquartile
range: the one-thread and batched rollouts' from ``--pairs`` rounds of the
road's first ``--segment`` seconds, each round running every car in turn in a
rotating order (this machine's speed drifts between runs and within one, so
only runs that share its load compare; the short rounds keep them close):

1. 60 s of the ISO class C road at 60 km/h against the quarter car with a
   linear tendon damper and no plugin (the cheapest damper MuJoCo has),
   stepped by ``mujoco.rollout`` on one thread: the project's recorded run
   (``simulation.simulate``, the DSSA in the engine): target at most 1.5x;
   and the car with the DSSA plugin in ``mujoco.rollout``: target at most
   1.15x; the linear damper on the plugin shows what the plugin itself costs;
2. batched: ``mujoco.rollout`` of several variants on all cores with the
   plugin, in steps per second, against the bare car's batched rollout on
   the same threads: target at least 0.85 of its throughput; and each car's
   speed-up of the batch over one thread (equal speed-ups: the threads lose
   nothing to each other, the batched ratio is the single-thread cost).

MuJoCo's Python bindings time each stage of a step (``mjcb_time``); the
project's stepper suspends those timers (``dssa_mujoco.mj.timers``), so the
recorded run is compared with the bare car stepped without them, and the
plugin's ratio is printed both ways.

Every rollout writes into output arrays allocated once (rollout allocates
them on each call otherwise, and the first touch of a fresh array's pages
costs more for the plugin's larger state: 43 numbers a step against 9).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from dssa_mujoco.damper.dampers import make_damper
from dssa_mujoco.mj import timers
from dssa_mujoco.vehicles.kinds import simulate
from dssa_mujoco.vehicles.quarter_car import build
from dssa_mujoco.scenario import load_scenario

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
    tendon's (0: the plugin's damper alone; else no plugin)."""
    damper = make_damper(scn.damper)
    v = build('quarter_car', scn.vehicle, damper.static_force() if not damping else 0.0,
              scn.scenario.timestep_s, damper=damper, plugin=not damping)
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


def report(name, value, target, ok):
    print(f'  {name:58s} {value:>20s}   target {target:10s} {"met" if ok else "NOT MET"}')
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--batch', type=int, default=8)
    ap.add_argument('--pairs', type=int, default=40)
    ap.add_argument('--segment', type=float, default=5.0)
    a = ap.parse_args(argv)
    scn, _ = load_scenario('iso8608_C_60kmh')
    threads = os.cpu_count() or 1
    results = []
    print(f'dssa_mujoco engine plugin speed, {threads} cores, MuJoCo {mujoco.__version__}, '
          f'medians of {a.repeat} rounds (each round runs every variant once)')
    bare_m, bare_s0, bare_ctrl, _ = quarter_car(scn, C_LINEAR)
    cars = {'bare': (bare_m, bare_s0, bare_ctrl, None)}
    for mode in ('linear', 'dssa'):
        m, s0, ctrl, damper = quarter_car(scn.with_damper_mode(mode), 0.0)
        cars[mode] = (m, s0, ctrl, damper)
    steps = bare_ctrl.shape[0]
    n = a.batch
    q = mujoco.mj_name2id(bare_m, mujoco.mjtObj.mjOBJ_JOINT, 'wheel_z')
    col = 1 + bare_m.nq + bare_m.jnt_dofadr[q]

    def outputs(m, s0, batch):
        """rollout's output arrays, allocated once: a fresh state array per
        call (the plugin's state makes it 43 numbers a step against the bare
        car's 9) would time the page faults of its first touch."""
        return {'state': np.empty((batch, steps, len(s0))),
                'sensordata': np.empty((batch, steps, m.nsensordata))}

    def batch(car):
        """n variants, each starting with another wheel velocity."""
        m, s0, ctrl, _ = car
        states = np.repeat(s0[None], n, axis=0)
        states[:, col] = np.linspace(-0.2, 0.2, n)
        return m, [mujoco.MjData(m) for _ in range(threads)], states, \
            np.repeat(ctrl[None], n, axis=0), outputs(m, s0, n)

    batches = {k: batch(car) for k, car in cars.items()}
    # The ratios: many short segments of the road, each car's back to back in
    # a rotating order, so that the runs compared share the machine's load.
    seg = int(round(a.segment / scn.scenario.timestep_s))
    short = {}
    for k, (m, s0, ctrl, _) in cars.items():
        _, _, states, ctrls, _ = batches[k]
        short[k] = (m, mujoco.MjData(m), s0, np.ascontiguousarray(ctrl[None, :seg]),
                    {'state': np.empty((1, seg, len(s0))),
                     'sensordata': np.empty((1, seg, m.nsensordata))},
                    [mujoco.MjData(m) for _ in range(threads)], states,
                    np.ascontiguousarray(ctrls[:, :seg]),
                    {'state': np.empty((n, seg, len(s0))),
                     'sensordata': np.empty((n, seg, m.nsensordata))})
    single = {k: outputs(m, s0, 1) for k, (m, s0, _, _) in cars.items()}
    one = {k: [] for k in cars}
    quiet = {k: [] for k in cars}     # one thread, MuJoCo's stage timers suspended
    many = {k: [] for k in cars}
    recorded = []
    scn_dssa = scn.with_damper_mode('dssa')
    simulate(scn_dssa)     # warm caches
    for k, (m, s0, ctrl, _) in cars.items():     # warm up
        rollout.rollout(m, mujoco.MjData(m), s0, ctrl[None, :10])
    for _ in range(a.repeat):
        for k, (m, s0, ctrl, _) in cars.items():
            d = mujoco.MjData(m)
            one[k].append(median_time(
                lambda: rollout.rollout(m, d, s0, ctrl[None], **single[k]), 1))
            with timers.suspended():
                quiet[k].append(median_time(
                    lambda: rollout.rollout(m, d, s0, ctrl[None], **single[k]), 1))
            bm, datas, states, ctrls, out = batches[k]
            many[k].append(median_time(
                lambda: rollout.rollout(bm, datas, states, ctrls, **out), 1))
        recorded.append(simulate(scn_dssa).wall_s)
    pair = {k: {'one': [], 'quiet': [], 'many': [], 'serial': []} for k in cars}
    names = list(cars)
    for i in range(a.pairs):
        for k in names[i % len(names):] + names[:i % len(names)]:
            m, d, s0, ctrl, out, datas, states, ctrls, bout = short[k]
            pair[k]['one'].append(median_time(
                lambda: rollout.rollout(m, d, s0, ctrl, **out), 1))
            with timers.suspended():
                pair[k]['quiet'].append(median_time(
                    lambda: rollout.rollout(m, d, s0, ctrl, **out), 1))
            pair[k]['many'].append(median_time(
                lambda: rollout.rollout(m, datas, states, ctrls, **bout), 1))
            pair[k]['serial'].append(median_time(      # the same batch on one thread
                lambda: rollout.rollout(m, datas[:1], states, ctrls, **bout), 1))

    def paired(num, den):
        """The median of the ratios of runs made back to back (sharing the
        machine's load), and their interquartile range (their whole range for
        fewer than 4)."""
        r = sorted(x / y for x, y in zip(num, den))
        if len(r) < 4:
            return statistics.median(r), r[0], r[-1]
        q = statistics.quantiles(r, n=4)
        return statistics.median(r), q[0], q[2]

    ratio_one = paired(pair['dssa']['one'], pair['bare']['one'])
    ratio_linear = paired(pair['linear']['one'], pair['bare']['one'])
    ratio_quiet = paired(pair['dssa']['quiet'], pair['bare']['quiet'])
    ratio_recorded = paired(recorded, quiet['bare'])
    ratio_many = paired(pair['bare']['many'], pair['dssa']['many'])   # throughput: the inverse
    ratio_many_linear = paired(pair['bare']['many'], pair['linear']['many'])
    one = {k: statistics.median(v) for k, v in one.items()}
    quiet = {k: statistics.median(v) for k, v in quiet.items()}
    many = {k: statistics.median(v) for k, v in many.items()}
    recorded = statistics.median(recorded)

    def show(r, unit='x'):
        return f'{r[0]:.2f}{unit} ({r[1]:.2f}-{r[2]:.2f})'
    us = {k: 1e6 * v / steps for k, v in one.items()}
    print(f'1. 60 s ISO C road at 60 km/h, {steps} steps, mujoco.rollout on one thread: '
          f'bare linear tendon damper {us["bare"]:.2f} us/step, linear damper on the plugin '
          f'{us["linear"]:.2f}, DSSA on the plugin {us["dssa"]:.2f}; the recorded '
          f'simulate() run with the DSSA (plugin inside) {1e6 * recorded / steps:.2f} us/step')
    print(f'  ratios: the median of the runs made back to back (the recorded run\'s: of the '
          f'{a.repeat} rounds; the rollouts\': of {a.pairs} rotating rounds of the road\'s '
          f'first {a.segment:g} s), and their interquartile range')
    results.append(report('recorded DSSA run (simulate) / bare, both without timers',
                          show(ratio_recorded), '<= 1.5x', ratio_recorded[0] <= 1.5))
    results.append(report('DSSA plugin in mujoco.rollout / bare',
                          show(ratio_one), '<= 1.15x', ratio_one[0] <= 1.15))
    print(f'  {"linear damper on the plugin / bare (the plugin itself)":58s} '
          f'{show(ratio_linear):>20s}')
    print(f'  without MuJoCo\'s stage timers (as the stepper runs): bare '
          f'{1e6 * quiet["bare"] / steps:.2f} us/step, DSSA on the plugin '
          f'{1e6 * quiet["dssa"] / steps:.2f}')
    print(f'  {"DSSA plugin in mujoco.rollout / bare, without timers":58s} '
          f'{show(ratio_quiet):>20s}')
    rate = {k: n * steps / v / 1e3 for k, v in many.items()}
    print(f'2. {n} variants x 60 s, mujoco.rollout on {threads} threads: bare '
          f'{rate["bare"]:.0f} k steps/s, linear damper on the plugin {rate["linear"]:.0f} k, '
          f'DSSA on the plugin {rate["dssa"]:.0f} k')
    results.append(report('batched throughput, DSSA plugin / bare',
                          show(ratio_many, ''), '>= 0.85', ratio_many[0] >= 0.85))
    print(f'  {"batched throughput, linear damper on the plugin / bare":58s} '
          f'{show(ratio_many_linear, ""):>20s}')
    # What the threads add: the batch's time on one thread over its time on
    # all (the same variants: the DSSA's work depends on the state).  Equal
    # for the bare car and the DSSA, the batched loss is the single-thread
    # cost and nothing else (no shared cache line, lock or dispatch).
    gain = {k: statistics.median(x / y for x, y in zip(pair[k]['serial'], pair[k]['many']))
            for k in cars}
    print(f'  {"speed-up of the batch on " + str(threads) + " threads over one thread":58s} '
          f'bare {gain["bare"]:.2f}, linear plugin {gain["linear"]:.2f}, DSSA {gain["dssa"]:.2f}')
    print(f'{sum(results)} of {len(results)} targets met')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
