"""Speed of the full car against its baseline, measured in one process.

    python bench/bench_full_car.py [--repeat 5] [--duration 20]

The ISO 8608 class C road at 60 km/h (isotropic tracks) at the default step:

1. the real-time factor of the full car with four DSSA dampers through
   the engine plugin (the simulation loop alone, as ``metrics.json``'s
   ``wall_s``): target at least 40x;
2. its ratio against the same car with linear joint dampers in bare MuJoCo
   (``dof_damping`` on the four stroke joints, the tires as linear tendon
   springs with the road force precomputed as controls, stepped by
   ``mujoco.rollout`` in C): target at most 1.5x.  The same loop with
   linear dampers through the plugin is printed too, to separate the loop's
   cost from the DSSA's.

3. the engine alone, like for like: the car with its four dampers on the
   plugin (DSSA, and linear) in ``mujoco.rollout``, its tires' controls
   precomputed as in 2 (always in contact; no recording, no trapezoidal
   explicit forces), against the bare car of 2: target at most 1.4x.

Every run steps without MuJoCo's stage timers (the bindings' ``mjcb_time``),
as the project's stepper does (``dssa_mujoco.mj.timers``).

Prints medians over rounds, each round timing them back to back (these
machines are noisy; only ratios within one run mean anything).
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from dssa_mujoco.mj import timers
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.vehicles import full_car
from dssa_mujoco.vehicles.full_car_model import build
from dssa_mujoco.vehicles.full_car_params import CORNERS

C_LINEAR = 1500.0


def ride_state(m: mujoco.MjModel) -> np.ndarray:
    """The full physics state at the model's ride keyframe."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return state


def road(scn, m: mujoco.MjModel):
    """(heights, rates) under each wheel at each step and zero controls."""
    dt = scn.scenario.timestep_s
    n = int(round(scn.scenario.duration_s / dt))
    zr, vr = full_car.road_inputs(scn, n, dt)
    return zr, vr, np.zeros((n, m.nu))


def bare_linear_car(scn):
    """(model, initial state, controls): linear joint dampers, linear tires
    driven by the precomputed road force ``k_t z_r + c_t z_r'``."""
    dt = scn.scenario.timestep_s
    car = build(scn.vehicle, dict.fromkeys(CORNERS, 0.0), dt, plugin=False)
    m = car.model
    zr, vr, ctrl = road(scn, m)
    for i, c in enumerate(CORNERS):
        p = scn.vehicle.corner(c)
        t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f'{c}_tire')
        m.tendon_stiffness[t] = p.tire_k_N_per_m
        m.tendon_damping[t] = p.tire_c_Ns_per_m
        m.tendon_lengthspring[t] = (car.loads[c].tire_N / p.tire_k_N_per_m,) * 2
        m.dof_damping[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT,
                                                      f'{c}_stroke')]] = C_LINEAR
        ctrl[:, car.act_tire[i, 0]] = p.tire_k_N_per_m * zr[i] + p.tire_c_Ns_per_m * vr[i]
    return m, ride_state(m), ctrl


def plugin_car(scn):
    """(model, initial state, controls): the car with its dampers on the
    plugin, its tires' force, stiffness and damping controls precomputed from
    the road (always in contact)."""
    dt = scn.scenario.timestep_s
    dampers = full_car.corner_dampers(scn)
    car = build(scn.vehicle, {c: d.static_force() for c, d in dampers.items()}, dt,
                dampers=dampers)
    m = car.model
    zr, vr, ctrl = road(scn, m)
    for i, c in enumerate(CORNERS):
        p = scn.vehicle.corner(c)
        force, stiffness, damping = car.act_tire[i]
        delta0 = car.loads[c].tire_N / p.tire_k_N_per_m
        ctrl[:, force] = p.tire_k_N_per_m * (zr[i] + delta0) + p.tire_c_Ns_per_m * vr[i]
        ctrl[:, stiffness] = -p.tire_k_N_per_m
        ctrl[:, damping] = -p.tire_c_Ns_per_m
    return m, ride_state(m), ctrl


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--duration', type=float, default=20.0)
    a = ap.parse_args(argv)
    over = [f'scenario.duration_s={a.duration}']
    scn, _ = load_scenario('full_car_iso8608_C_60kmh', overrides=over)
    lin, _ = load_scenario('full_car_iso8608_C_60kmh', damper_mode='linear', overrides=over)
    full_car.simulate(scn)      # compile and warm the caches
    cars = [bare_linear_car(scn), plugin_car(scn), plugin_car(lin)]
    datas = [mujoco.MjData(m) for m, _, _ in cars]
    for (m, s0, ctrl), d in zip(cars, datas):
        rollout.rollout(m, d, s0, ctrl[None, :10])

    def roll(i):
        (m, s0, ctrl), d = cars[i], datas[i]
        t0 = time.perf_counter()
        with timers.suspended():        # as the project's stepper runs
            state, _ = rollout.rollout(m, d, s0, ctrl[None])
        assert np.all(np.isfinite(state))
        return time.perf_counter() - t0
    # Each round times all five back to back, so that the ratios compare
    # runs under the same load of this shared machine; medians over rounds.
    rounds = [(full_car.simulate(scn).wall_s, full_car.simulate(lin).wall_s, roll(0),
               roll(1), roll(2)) for _ in range(a.repeat)]
    dssa, linear, floor, engine, engine_lin = (statistics.median(r[i] for r in rounds)
                                               for i in range(5))
    ratio = statistics.median(r[0] / r[2] for r in rounds)
    ratio_lin = statistics.median(r[1] / r[2] for r in rounds)
    ratio_engine = statistics.median(r[3] / r[2] for r in rounds)
    ratio_engine_lin = statistics.median(r[4] / r[2] for r in rounds)
    steps = cars[0][2].shape[0]
    print(f'full car, {a.duration:g} s of the ISO C road at 60 km/h, '
          f'{1000 * scn.scenario.timestep_s:g} ms step, MuJoCo {mujoco.__version__}, '
          f'medians of {a.repeat}')
    print(f'  four DSSA through the plugin    {dssa:.3f} s  ({1e6 * dssa / steps:.1f} us/step)')
    print(f'  four linear through the plugin  {linear:.3f} s  ({1e6 * linear / steps:.1f} us/step)')
    print(f'  bare MuJoCo, linear joint dampers (rollout)  {floor:.3f} s  '
          f'({1e6 * floor / steps:.1f} us/step)')
    print(f'  the engine alone (rollout): four DSSA on the plugin {engine:.3f} s  '
          f'({1e6 * engine / steps:.1f} us/step), four linear on the plugin '
          f'{engine_lin:.3f} s ({1e6 * engine_lin / steps:.1f} us/step)')
    rtf = a.duration / dssa
    ok = []
    for name, value, target, met in (
            ('real-time factor, DSSA full car', f'{rtf:.0f}x', '>= 40x', rtf >= 40),
            ('DSSA full car / bare linear MuJoCo', f'{ratio:.2f}x', '<= 1.5x', ratio <= 1.5),
            ('linear through the plugin / bare linear MuJoCo', f'{ratio_lin:.2f}x', '-',
             True),
            ('engine alone: DSSA on the plugin / bare (rollout)', f'{ratio_engine:.2f}x',
             '<= 1.4x', ratio_engine <= 1.4),
            ('engine alone: linear on the plugin / bare (rollout)',
             f'{ratio_engine_lin:.2f}x', '-', True)):
        print(f'  {name:52s} {value:>8s}   target {target:8s} {"met" if met else "NOT MET"}')
        ok.append(met)
    return 0 if all(ok) else 1


if __name__ == '__main__':
    raise SystemExit(main())
