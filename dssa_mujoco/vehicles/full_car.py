"""The full car's simulation: four corners, four tires, four dampers via ``DamperPlugin``.

The step is the quarter car's (``simulation`` module): every linear element
(springs, mounts, bushes, anti-roll bars) steps by the trapezoidal rule
inside MuJoCo's ``implicitfast`` step (``simulation.trapezoidal_model``,
with the explicit half applied as ``qfrc_applied``); each tire is an affine
actuator on its wheel-height tendon, a unilateral spring-damper against the
road under that wheel, stepped by the trapezoidal rule
(``simulation.trapezoidal_split``).  The dampers are the engine plugin
``dssa.damper``: MuJoCo steps each corner's damper inside ``mj_step`` and
applies ``(F_n + F_pred) / 2 + (c / 2) (v' - v)``, implicit in the
end-of-step stroke rate.  The compiled stepper (``mj.stepper``) sets the
tires before each step and records the raw state; this module turns it into
the columns, reading what the dampers did from their ``plugin_state``.

Signs ISO 8855 (x forward, y left, z up): pitch positive nose down, roll
positive left side up.  Columns (``COLUMNS``): the body's heave, rates and
angles at its centre of mass, the driver's seat point, and per corner
``fl_``, ``fr_``, ``rl_``, ``rr_`` every per-corner column of the quarter
car (``<c>_body_z_m`` is the body above that corner).
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import mujoco
import numpy as np

from ..damper.dampers import make_damper
from ..mj.plugin import DamperPlugin
from ..mj.driver import CHUNK_STEPS, drive
from ..mj.record import Record, damper_columns, hydraulic_columns, sample_every
from ..mj.status import message
from ..mj.stepper import Base, Corner, Samples, Stepper, trapezoidal_model, trapezoidal_split
from .full_car_model import CG, DRIVER, FullCar, build
from .full_car_params import AXLE_OF, CORNERS

BODY_COLUMNS = ('t_s', 'body_z_m', 'body_vel_mps', 'body_acc_mps2', 'body_pitch_rad',
                'body_roll_rad', 'body_pitch_rate_radps', 'body_roll_rate_radps', 'driver_z_m',
                'driver_acc_mps2')
CORNER_COLUMNS = ('road_m', 'road_vel_mps', 'wheel_z_m', 'wheel_vel_mps', 'tube_z_m',
                  'tube_vel_mps', 'piston_z_m', 'piston_vel_mps', 'body_z_m', 'body_vel_mps',
                  'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
                  'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
                  'top_mount_force_N', 'cavitating', 'end_stop_force_N')
HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')
COLUMNS = BODY_COLUMNS + tuple(f'{c}_{k}' for c in CORNERS for k in CORNER_COLUMNS)
PARTS = ('wheel', 'tube', 'piston', 'body')     # each corner's rows of ``FullCar.heights``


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
    car = build(scn.vehicle, {c: d.static_force() for c, d in dampers.items()}, dt,
                dampers=dampers)
    n_steps = int(round(scn.scenario.duration_s / dt))
    zr, vr = road_inputs(scn, n_steps, dt)
    return run(car, dampers, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
               progress=progress, on_chunk=on_chunk, should_stop=should_stop)


def corners(car: FullCar, dt: float) -> list[Corner]:
    """The car's four corners on the road: each wheel on its tire."""
    out = []
    for i, c in enumerate(CORNERS):
        p = car.params.corner(c)
        implicit, explicit = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)
        out.append(Corner(f'{c}_damper', tuple(int(a) for a in car.act_tire[i]), Base.TIRE,
                          car.heights[4 * i], tire_k_N_per_m=p.tire_k_N_per_m,
                          tire_c_Ns_per_m=p.tire_c_Ns_per_m, tire_c_implicit_Ns_per_m=implicit,
                          tire_c_explicit_Ns_per_m=explicit,
                          tire_deflection_m=car.loads[c].tire_N / p.tire_k_N_per_m))
    return out


def columns(s: Samples, steps: np.ndarray, car: FullCar, dampers: dict, zr: np.ndarray,
            vr: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The recorded columns (``COLUMNS``) of the samples at ``steps``: positions
    at each step's start, velocities the mean over the steps before and after,
    accelerations their difference (as the quarter car's)."""
    z, vz0, vz1 = s.row_q, s.row_v0, s.row_v1     # of car.heights, recorded by the stepper
    q_pitch, q_roll = car.q['pitch'], car.q['roll']
    col = {'t_s': steps * dt, 'body_z_m': z[:, CG], 'body_vel_mps': 0.5 * (vz0[:, CG] + vz1[:, CG]),
           'body_acc_mps2': (vz1[:, CG] - vz0[:, CG]) / dt,
           'body_pitch_rad': s.qpos[:, q_pitch], 'body_roll_rad': s.qpos[:, q_roll],
           'body_pitch_rate_radps': 0.5 * (s.qvel0[:, q_pitch] + s.qvel1[:, q_pitch]),
           'body_roll_rate_radps': 0.5 * (s.qvel0[:, q_roll] + s.qvel1[:, q_roll]),
           'driver_z_m': z[:, DRIVER], 'driver_acc_mps2': (vz1[:, DRIVER] - vz0[:, DRIVER]) / dt}
    for i, c in enumerate(CORNERS):
        p, damper = car.params.corner(c), dampers[c]
        r = 4 * i
        out = {'road_m': zr[i, steps], 'road_vel_mps': vr[i, steps]}
        for j, part in enumerate(PARTS):
            out[f'{part}_z_m'] = z[:, r + j]
            out[f'{part}_vel_mps'] = 0.5 * (vz0[:, r + j] + vz1[:, r + j])
        out['susp_defl_m'] = z[:, r + 3] - z[:, r]
        b = s.block[:, i]
        out.update(damper_columns(b, vz1[:, r + 2] - vz1[:, r + 1]))
        c_i = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)[0]
        out['tire_force_N'] = np.where(
            s.contact[:, i], s.tire_ctrl[:, i] - p.tire_k_N_per_m * z[:, r] - c_i * vz1[:, r], 0.0)
        out.update(hydraulic_columns(b, damper))
        k_w = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
        c_w = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
        out['top_mount_force_N'] = (-car.loads[c].washers_N + k_w * (z[:, r + 2] - z[:, r + 3])
                                    + c_w * (out['piston_vel_mps'] - out['body_vel_mps']))
        col.update({f'{c}_{k}': out[k] for k in CORNER_COLUMNS})
    return {k: col[k] for k in COLUMNS}


def _empty() -> dict:
    cols = {name: np.empty(0) for name in COLUMNS}
    for c in CORNERS:
        cols[f'{c}_cavitating'] = np.empty(0, dtype=bool)
    return cols


def run(car: FullCar, dampers: dict, zr: np.ndarray, vr: np.ndarray, dt: float,
        every: int = 1, *, progress: bool = False, on_chunk=None, should_stop=None) -> Record:
    """Step the car over the road under each wheel, ``zr`` and ``vr`` of shape (4, steps).

    ``dampers``: corner -> ``dampers.Damper``; the car is rebuilt with them if
    it was compiled with others.
    """
    names = {c: f'{c}_damper' for c in CORNERS}
    try:
        DamperPlugin(car.model, {names[c]: dampers[c] for c in CORNERS})
    except ValueError:
        car = build(car.params, {c: dampers[c].static_force() for c in CORNERS}, dt,
                    dampers=dampers)
    m, explicit = trapezoidal_model(car.model)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    zr = np.ascontiguousarray(zr, dtype=float)
    vr = np.ascontiguousarray(vr, dtype=float)
    stepper = Stepper(m, explicit, corners(car, dt), zr, vr, every, CHUNK_STEPS,
                      dampers={names[c]: dampers[c] for c in CORNERS}, rows=car.heights)

    def reason(status, corner):
        if corner < 0:
            return message(status)
        name = names[CORNERS[corner]]
        return f'{name[:2]} damper: {stepper.plugin.status(d, name)}'
    run = drive(stepper, d, lambda s, steps: columns(s, steps, car, dampers, zr, vr, dt),
                reason, progress=progress, on_chunk=on_chunk, should_stop=should_stop)
    cols, failure = run.columns or _empty(), run.failure
    energy = {c: float(stepper.energy_J[i]) for i, c in enumerate(CORNERS)}
    return Record(cols, dt, dt * every, run.steps, run.wall_s, failure,
                  static={'tire_N': {c: car.loads[c].tire_N for c in CORNERS},
                          'damper_N': dict(car.damper_N),
                          'spring_N': {c: car.loads[c].spring_N for c in CORNERS},
                          'washers_N': {c: car.loads[c].washers_N for c in CORNERS},
                          'bush_N': {c: car.loads[c].bush_N for c in CORNERS},
                          'damper_energy_J': energy},
                  damper_energy_J=sum(energy.values()))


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
