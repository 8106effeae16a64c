"""The full car's simulation: four corners, four tires, four dampers via ``DamperPlugin``.

The step is the quarter car's (``simulation`` module): every linear element
(springs, mounts, bushes, anti-roll bars) steps by the trapezoidal rule
inside MuJoCo's ``implicitfast`` step (``simulation.trapezoidal_model``,
with the explicit half applied as ``qfrc_applied``); each tire is an affine
actuator on its wheel-height tendon, a unilateral spring-damper against the
road under that wheel, stepped by the trapezoidal rule
(``simulation.trapezoidal_split``).  The dampers are ``DamperPlugin``'s: its
compiled control callback steps each corner's damper inside ``mj_step`` and
applies ``(F_n + F_pred) / 2 + (c / 2) (v' - v)``, implicit in the
end-of-step stroke rate.  The loop below sets the tires before each step,
reads back what the dampers did from their blocks in ``userdata``, and
records; it runs compiled, calling MuJoCo's ``mj_step`` directly.

Signs ISO 8855 (x forward, y left, z up): pitch positive nose down, roll
positive left side up.  Columns (``COLUMNS``): the body's heave, rates and
angles at its centre of mass, the driver's seat point, and per corner
``fl_``, ``fr_``, ``rl_``, ``rr_`` every per-corner column of the quarter
car (``<c>_body_z_m`` is the body above that corner).
"""

from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace

import mujoco
import numpy as np

from .. import errors
from .._jit import jit
from ..damper import hydraulics as hy
from ..damper.dampers import HYDRAULIC, make_damper
from ..errors import SimulationError
from ..mj import _callback as cb
from ..mj._mjc import mj_step
from ..mj.plugin import DamperPlugin
from ..mj.simulation import (MAX_EXCURSION, MAX_SPEED, REASONS, Record, sample_every,
                             trapezoidal_model, trapezoidal_split)
from ..progress import Progress
from .full_car_model import CG, DRIVER, FullCar, build
from .full_car_params import AXLE_OF, CORNERS

BODY_COLUMNS = ('t_s', 'body_z_m', 'body_vel_mps', 'body_acc_mps2', 'body_pitch_rad',
                'body_roll_rad', 'body_pitch_rate_radps', 'body_roll_rate_radps', 'driver_z_m',
                'driver_acc_mps2')
CORNER_COLUMNS = ('road_m', 'road_vel_mps', 'wheel_z_m', 'wheel_vel_mps', 'tube_z_m',
                  'tube_vel_mps', 'piston_z_m', 'piston_vel_mps', 'body_z_m', 'body_vel_mps',
                  'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
                  'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
                  'top_mount_force_N', 'cavitating')
HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')
COLUMNS = BODY_COLUMNS + tuple(f'{c}_{k}' for c in CORNERS for k in CORNER_COLUMNS)
NB, NC = len(BODY_COLUMNS), len(CORNER_COLUMNS)
(R_ROAD, R_ROAD_V, R_WHEEL, R_WHEEL_V, R_TUBE, R_TUBE_V, R_PISTON, R_PISTON_V, R_BODY,
 R_BODY_V, R_DEFL, R_STROKE, R_VEL, R_FORCE, R_TIRE, R_PC, R_PR, R_PA, R_AREA, R_TOP,
 R_CAV) = range(NC)
# Per-corner constants of the loop.
K_KT, K_CT, K_CT_I, K_CT_E, K_DELTA0, K_KW, K_CW, K_TOP0 = range(8)
# ``idx``: qpos addresses of heave, pitch, roll.
I_HEAVE, I_PITCH, I_ROLL = range(3)
OK, BOTTOMED, SOLVER, DIVERGED, WARNED = range(5)
PLUGIN_STATUS = {cb.BOTTOMED: BOTTOMED, cb.SOLVER: SOLVER}


@jit
def _dot(row, x):
    s = 0.0
    for j in range(len(x)):
        s += row[j] * x[j]
    return s


@jit
def _loop(mp, dp, n0, n1, every, idx, act_tire, blocks, kinds, carrs, k, qpos, qvel, qfrc,
          ctrl, userdata, zr, vr, heights, explicit, scratch, rec, state):
    """Steps n0 .. n1-1, compiled; returns (status, steps done).

    ``act_tire[i]`` are corner i's tire actuators (force, stiffness,
    damping: their controls are set, the model is never written);
    ``heights`` (``FullCar.heights``) maps joint coordinates to the heights of
    each corner's wheel, tube, piston and body and of the centre of mass and
    driver's seat; ``k[i]`` are corner i's constants ``K_*``; ``blocks[i]``
    the offset of its damper's block in ``userdata``; ``explicit`` the
    explicit half of the linear elements (``trapezoidal_model``).
    ``scratch`` (4, max(nv, rows)) holds the start-of-step velocities and the
    heights and rates; ``state`` = (samples written, corner that stopped,
    then each corner's dissipated energy, the step).
    """
    nv = len(qvel)
    nh = heights.shape[0]
    dt = state[6]
    v0, z, vz0, vz1 = scratch[0, :nv], scratch[1, :nh], scratch[2, :nh], scratch[3, :nh]
    s = int(state[0])
    contact = np.zeros(4, dtype=np.bool_)
    pitch = roll = 0.0
    for n in range(n0, n1):
        for i in range(4):
            w = heights[4 * i]
            zw, vw = _dot(w, qpos), _dot(w, qvel)
            kt, ct = k[i, K_KT], k[i, K_CT]
            z_road, v_road = zr[i, n], vr[i, n]
            a = act_tire[i]
            contact[i] = kt * (z_road - zw + k[i, K_DELTA0]) + ct * (v_road - vw) > 0.0
            if contact[i]:
                ctrl[a[0]] = kt * (z_road + k[i, K_DELTA0]) + ct * v_road - k[i, K_CT_E] * vw
                ctrl[a[1]] = -kt
                ctrl[a[2]] = -k[i, K_CT_I]
            else:
                ctrl[a[0]] = ctrl[a[1]] = ctrl[a[2]] = 0.0
        for j in range(nv):
            v0[j] = qvel[j]
        for j in range(nv):
            qfrc[j] = _dot(explicit[j], v0)
        record = n % every == 0
        if record:
            for r in range(nh):
                z[r] = _dot(heights[r], qpos)
            pitch, roll = qpos[idx[I_PITCH]], qpos[idx[I_ROLL]]
        mj_step(mp, dp)
        for i in range(4):
            b = blocks[i]
            st = userdata[b + cb.B_STATUS]
            if st != cb.LIVE:
                state[0] = s
                state[1] = i
                return (BOTTOMED if st == cb.BOTTOMED else SOLVER), n
        for j in range(nv):
            if not (abs(qvel[j]) < MAX_SPEED and abs(qpos[j]) < MAX_EXCURSION):
                state[0] = s
                return DIVERGED, n
        for i in range(4):
            b = blocks[i]
            v1 = _dot(heights[4 * i + 2], qvel) - _dot(heights[4 * i + 1], qvel)
            f = userdata[b + cb.B_F0] + 0.5 * userdata[b + cb.B_C] * (v1 - userdata[b + cb.B_V])
            state[2 + i] += f * v1 * dt
        if record:
            for r in range(nh):
                vz0[r] = _dot(heights[r], v0)
                vz1[r] = _dot(heights[r], qvel)
            row = rec[s]
            row[0] = n * dt
            row[1] = z[CG]
            row[2] = 0.5 * (vz0[CG] + vz1[CG])
            row[3] = (vz1[CG] - vz0[CG]) / dt
            row[4] = pitch
            row[5] = roll
            row[6] = 0.5 * (v0[idx[I_PITCH]] + qvel[idx[I_PITCH]])
            row[7] = 0.5 * (v0[idx[I_ROLL]] + qvel[idx[I_ROLL]])
            row[8] = z[DRIVER]
            row[9] = (vz1[DRIVER] - vz0[DRIVER]) / dt
            for i in range(4):
                o = NB + NC * i
                h = 4 * i
                b = blocks[i]
                row[o + R_ROAD] = zr[i, n]
                row[o + R_ROAD_V] = vr[i, n]
                for part in range(4):     # wheel, tube, piston, body
                    row[o + R_WHEEL + 2 * part] = z[h + part]
                    row[o + R_WHEEL_V + 2 * part] = 0.5 * (vz0[h + part] + vz1[h + part])
                row[o + R_DEFL] = z[h + 3] - z[h]
                x = userdata[b + cb.B_X]
                v_end = vz1[h + 2] - vz1[h + 1]
                row[o + R_STROKE] = x
                row[o + R_VEL] = 0.5 * (userdata[b + cb.B_V] + v_end)
                row[o + R_FORCE] = (userdata[b + cb.B_F0]
                                    + 0.5 * userdata[b + cb.B_C] * (v_end - userdata[b + cb.B_V]))
                row[o + R_TIRE] = ((ctrl[act_tire[i, 0]] - k[i, K_KT] * z[h]
                                    - k[i, K_CT_I] * vz1[h]) if contact[i] else 0.0)
                if kinds[i] == HYDRAULIC:
                    wk = b + cb.B_W
                    p_vap = carrs[i][0].p_vap
                    row[o + R_PC] = max(userdata[wk + hy.W_PC], p_vap)
                    row[o + R_PR] = max(userdata[wk + hy.W_PR], p_vap)
                    row[o + R_PA] = userdata[wk + hy.W_PA]
                    row[o + R_AREA] = hy.ds_area(carrs[i][0], x)[0]
                    row[o + R_CAV] = userdata[wk + hy.W_CAV]
                else:
                    row[o + R_CAV] = 0.0
                vb, vp = row[o + R_BODY_V], row[o + R_PISTON_V]
                row[o + R_TOP] = (k[i, K_TOP0] + k[i, K_KW] * (z[h + 2] - z[h + 3])
                                  + k[i, K_CW] * (vp - vb))
            s += 1
    state[0] = s
    return OK, n1


def corner_dampers(scn) -> dict:
    """Each corner's ``dampers.Damper`` from its axle's ``[damper]`` table."""
    return {c: make_damper(scn.axle_dampers[AXLE_OF[c]], base_dir=scn.base_dir)
            for c in CORNERS}


def road_inputs(scn, n_steps: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(heights, rates) under each wheel at every step, shape (4, n_steps).

    The tracks are the mean of the front and rear track apart (the wheels of
    both axles run on the same two lines of the road).
    """
    from .roads import track_profiles
    v = scn.vehicle
    profiles = track_profiles(
        scn.road, wheelbase_m=v.wheelbase_m, track_m=0.5 * (v.track_front_m + v.track_rear_m),
        duration_s=n_steps * dt, seed=scn.scenario.seed, base_dir=scn.base_dir,
        contact_length_m=(v.front.tire_contact_length_m, v.rear.tire_contact_length_m))
    t = np.arange(n_steps) * dt
    zr, vr = np.zeros((4, n_steps)), np.zeros((4, n_steps))
    for i, c in enumerate(CORNERS):
        zr[i], vr[i] = profiles[c].evaluate(t)
    return zr, vr


def road_description(scn) -> str:
    """The road in words, e.g. for a report's summary."""
    from .roads import track_profiles
    v = scn.vehicle
    p = track_profiles(scn.road, wheelbase_m=v.wheelbase_m, track_m=v.track_front_m,
                       duration_s=scn.scenario.duration_s, seed=scn.scenario.seed,
                       base_dir=scn.base_dir)['fl']
    side = getattr(scn.road, 'side', 'both')
    return p.description + ('' if side == 'both' else f', {side} side only')


def simulate(scn, *, progress: bool = False, on_chunk=None, should_stop=None) -> Record:
    """Run a full-car scenario.

    Args:
      scn: a validated ``Scenario`` of kind ``full_car``.
      progress: show a progress bar for long runs.
      on_chunk: if given, called with each chunk's columns (a dict of
        arrays) as it is simulated; the returned ``Record`` then has empty
        columns.
      should_stop: if given, asked after each chunk; True stops the run with
        ``Record.failure`` an ``errors.Interrupted`` at the time reached.

    Returns:
      the ``Record``; if the run stopped early, ``complete`` is False and
      ``error`` says when and why.
    """
    dt = scn.scenario.timestep_s
    dampers = corner_dampers(scn)
    car = build(scn.vehicle, {c: d.static_force() for c, d in dampers.items()}, dt)
    n_steps = int(round(scn.scenario.duration_s / dt))
    zr, vr = road_inputs(scn, n_steps, dt)
    return run(car, dampers, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
               progress=progress, on_chunk=on_chunk, should_stop=should_stop)


def _constants(car: FullCar, dt: float) -> np.ndarray:
    k = np.zeros((4, 8))
    for i, c in enumerate(CORNERS):
        p = car.params.corner(c)
        k[i, K_KT], k[i, K_CT] = p.tire_k_N_per_m, p.tire_c_Ns_per_m
        k[i, K_CT_I], k[i, K_CT_E] = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)
        k[i, K_DELTA0] = car.loads[c].tire_N / p.tire_k_N_per_m
        k[i, K_KW] = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
        k[i, K_CW] = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
        k[i, K_TOP0] = -car.loads[c].washers_N
    return k


def _columns(rec: np.ndarray) -> dict:
    cols = {name: rec[:, i].copy() for i, name in enumerate(COLUMNS)}
    for c in CORNERS:
        cols[f'{c}_cavitating'] = cols[f'{c}_cavitating'] > 0.5
    return cols


def run(car: FullCar, dampers: dict, zr: np.ndarray, vr: np.ndarray, dt: float,
        every: int = 1, *, progress: bool = False, on_chunk=None, should_stop=None) -> Record:
    """Step the car over the road under each wheel, ``zr`` and ``vr`` of shape (4, steps).

    ``dampers``: corner -> ``dampers.Damper``, driven by ``DamperPlugin``.
    """
    m, explicit = trapezoidal_model(car.model)
    names = [f'{c}_damper' for c in CORNERS]
    plugin = DamperPlugin(m, {f'{c}_damper': dampers[c] for c in CORNERS})
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    n_steps = zr.shape[1]
    chunk = 10000 if on_chunk else max(1000, n_steps // 100)
    chunk = max(every, chunk - chunk % every)
    n_rows = ((chunk if on_chunk else n_steps) + every - 1) // every + 1
    rec = np.full((n_rows, len(COLUMNS)), np.nan)
    idx = np.array([car.q['heave'], car.q['pitch'], car.q['roll']], dtype=np.int64)
    blocks = np.array([plugin.blocks[n] for n in names], dtype=np.int64)
    kinds = np.array([dampers[c].kind for c in CORNERS], dtype=np.int64)
    carrs = tuple(dampers[c].constants for c in CORNERS)
    k = _constants(car, dt)
    state = np.zeros(7)
    state[6] = dt
    zr = np.ascontiguousarray(zr, dtype=float)
    vr = np.ascontiguousarray(vr, dtype=float)
    heights = np.ascontiguousarray(car.heights)
    scratch = np.zeros((4, max(m.nv, heights.shape[0])))
    args = (every, idx, car.act_tire, blocks, kinds, carrs, k, d.qpos, d.qvel, d.qfrc_applied,
            d.ctrl, d.userdata, zr, vr, heights, explicit, scratch)
    # Compile (or load from the cache) outside the timed loop.
    _loop(m._address, d._address, 0, 0, *args, rec[:0], state.copy())
    failure = None
    n = 0
    wall = 0.0
    with plugin.installed(), Progress(n_steps, 'simulating', enabled=progress) as bar:
        while n < n_steps:
            t0 = time.perf_counter()
            status, n = _loop(m._address, d._address, n, min(n + chunk, n_steps), *args, rec,
                              state)
            wall += time.perf_counter() - t0
            if status == OK and d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                status = WARNED
            if status != OK:
                failure = SimulationError(n * dt, _reason(status, plugin, d, names, state))
            if on_chunk is not None:
                on_chunk(_columns(rec[:int(state[0])]))
                state[0] = 0
            if failure is not None:
                break
            bar.update(n)
            if should_stop is not None and n < n_steps and should_stop():
                interrupted = getattr(errors, 'Interrupted', None)
                failure = (interrupted(n * dt) if interrupted is not None
                           else SimulationError(n * dt, 'interrupted'))
                break
    columns = _columns(rec[:int(state[0])]) if on_chunk is None else _columns(rec[:0])
    energy = {c: float(state[2 + i]) for i, c in enumerate(CORNERS)}
    return Record(columns, dt, dt * every, n_steps if failure is None else n, wall, failure,
                  static={'tire_N': {c: car.loads[c].tire_N for c in CORNERS},
                          'damper_N': dict(car.damper_N),
                          'spring_N': {c: car.loads[c].spring_N for c in CORNERS},
                          'washers_N': {c: car.loads[c].washers_N for c in CORNERS},
                          'bush_N': {c: car.loads[c].bush_N for c in CORNERS},
                          'damper_energy_J': energy},
                  damper_energy_J=sum(energy.values()))


def _reason(status: int, plugin, d, names, state) -> str:
    if status in (BOTTOMED, SOLVER):
        name = names[int(state[1])]
        return f'{name[:2]} damper: {plugin.status(d, name)}'
    return REASONS[status]


def corner_columns(columns: dict, corner: str) -> dict:
    """One corner's columns of a record or chunk, prefix stripped, with the
    body's heave acceleration at the centre of mass (``body_acc_mps2``)."""
    cols = {k: columns[f'{corner}_{k}'] for k in CORNER_COLUMNS}
    cols['body_acc_mps2'] = columns['body_acc_mps2']
    return cols


def corner_scenario(scn, corner: str):
    """The scenario of one corner as the quarter car's metrics read it."""
    return SimpleNamespace(scenario=SimpleNamespace(name=scn.scenario.name, kind='road',
                                                    seed=scn.scenario.seed),
                           damper=scn.axle_dampers[AXLE_OF[corner]], road=scn.road,
                           base_dir=scn.base_dir)


def corner_view(rec, scn, corner: str):
    """(record, scenario) of one corner as the quarter car's metrics read them."""
    view = dataclasses.replace(
        rec, columns=corner_columns(rec.columns, corner),
        damper_energy_J=rec.static['damper_energy_J'][corner],
        static={'tire_N': rec.static['tire_N'][corner],
                'damper_N': rec.static['damper_N'][corner]})
    return view, corner_scenario(scn, corner)
