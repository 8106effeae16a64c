"""The quarter car and the seed's rig: one corner on its road.

The models (``models/quarter_car.xml``, ``models/absorber_rig.xml``) are
chains of vertical slide joints; ``build`` loads one's mechanics with
``MjSpec``, sets masses, stiffnesses, damping and the static preloads from
the ``[vehicle]`` table, prepares the actuator ``damper`` for the
``DamperPlugin`` and compiles it.  ``Vehicle`` answers questions about the
compiled model by name, so the simulation never indexes ``qpos`` by number.

The step
--------
Every linear element (springs, mounts, bush, tire) steps by the trapezoidal
rule inside MuJoCo's ``implicitfast`` step (``stepper.trapezoidal_model``),
and the damper by the mean of its force at the two ends of the step.  The
damper is the engine plugin ``dssa.damper`` (``mj.plugin``) on the actuator
``damper``: inside every ``mj_step`` it reads the stroke ``x`` and its
velocity ``v`` (MuJoCo's ``qvel`` is the velocity over the last step) and
asks the damper for its force ``F_n`` after committing the step just taken,
the predicted force ``F_pred`` over the coming one and ``c = dF_pred/dv``
(the C core).  It sets::

    actuator_force[damper] = -(F_n + F_pred) / 2,   ctrl[damper] = -c / 2

(the actuator pushes the stroke apart, the damper force is tension
positive; the actuator's affine gain makes ``ctrl`` its velocity
derivative), so the force applied over the step is ``(F_n + F_pred) / 2 +
(c / 2) (v' - v)``, implicit in the end-of-step velocity ``v'``: however
stiff the damper, MuJoCo integrates it implicitly with the masses.  The
models are chains of relative joints so that MuJoCo's implicit update sees
the stroke velocity at all (docs/quarter_car.md).  The scheme is
second-order accurate and unconditionally stable for the linear part.

The compiled stepper (``mj.stepper``) only sets the road input before each
step (the tire's, or the rig base's, force and its stiffness and damping
through the controls of the actuators ``tire``, ``tire_stiffness`` and
``tire_damping``) and the explicit half of the linear elements
(``qfrc_applied``), and records the raw state; this module turns it into
the columns.  All of it is per ``MjData``; the shared ``MjModel`` is never
written, so runs in threads cannot interfere.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from ..damper import end_stops
from ..damper.dampers import make_damper
from ..mj import plugin as pl
from ..mj.driver import CHUNK_STEPS, drive
from ..mj.models import load_spec, plain_force_actuator, set_tendon, strip_to_mechanics
from ..mj.plugin import DamperPlugin
from ..mj.record import Record, damper_columns, hydraulic_columns, sample_every
from ..mj.status import message
from ..mj.stepper import Base, Corner, Samples, Stepper, trapezoidal_model, trapezoidal_split
from .vehicle import StaticLoads, VehicleParams, static_loads

COLUMNS = ('t_s', 'road_m', 'body_z_m', 'body_acc_mps2', 'wheel_z_m', 'tube_z_m', 'piston_z_m',
           'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
           'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
           'top_mount_force_N', 'body_vel_mps', 'wheel_vel_mps', 'road_vel_mps', 'cavitating',
           'tube_vel_mps', 'piston_vel_mps', 'end_stop_force_N')
WHEEL, TUBE, PISTON, BODY = range(4)     # rows of ``Vehicle.heights`` (PARTS)

BODY_MASS = {'wheel': 'wheel_mass_kg', 'tube': 'tube_mass_kg',
             'piston': 'piston_mass_kg', 'body': 'body_mass_kg'}


@functools.cache
def _mechanics_xml(name: str) -> str:
    """Model ``name`` stripped to its mechanics, as MJCF (parsed once per process)."""
    spec = load_spec(name)
    strip_to_mechanics(spec)
    return spec.to_xml()


def build(name: str, v: VehicleParams, damper_tension_N: float,
          timestep_s: float, *, damper=None, plugin: bool = True) -> 'Vehicle':
    """Compile model ``name``'s mechanics in static equilibrium for these parameters.

    Args:
      name: ``quarter_car`` or ``absorber_rig``.
      v: vehicle parameters.
      damper_tension_N: static rod force of the damper (its gas force).
      timestep_s: physics step.
      damper: the damper of the actuator ``damper`` (anything
        ``DamperPlugin.prepare`` takes); default: the model file's own.
      plugin: False makes the actuator ``damper`` a plain force actuator
        without the engine plugin, for benchmarks.
    """
    spec = mujoco.MjSpec.from_string(_mechanics_xml(name))
    spec.option.timestep = timestep_s
    g = -spec.option.gravity[2]
    loads = static_loads(v, damper_tension_N, g)
    for body, key in BODY_MASS.items():
        b = spec.body(body)
        if b is not None:
            b.mass = getattr(v, key)
    k_w = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    set_tendon(spec, 'spring', v.spring_k_N_per_m, 0.0, loads.spring_N)
    for side in ('upper', 'lower'):
        k = getattr(v, f'washer_{side}_k_N_per_m')
        set_tendon(spec, f'washer_{side}', k, getattr(v, f'washer_{side}_c_Ns_per_m'),
                    loads.washers_N * k / k_w)
    if spec.tendon('bush') is not None:
        set_tendon(spec, 'bush', v.bush_k_N_per_m, v.bush_c_Ns_per_m, loads.bush_N)
    else:
        # The rig: the bush ties the tube to the moving base, a joint spring
        # on the tube's height plus the base force kd x0 + cd x0' (actuator).
        j = spec.joint('tube_z')
        j.stiffness[0] = v.bush_k_N_per_m
        j.damping[0] = v.bush_c_Ns_per_m
        j.springref = loads.bush_N / v.bush_k_N_per_m
    if not plugin:
        plain_force_actuator(spec, 'damper')
    elif damper is not None:
        DamperPlugin.prepare(spec, {'damper': damper}, end_stops={'damper': end_stops.of(v)})
    model = spec.compile()
    return Vehicle(name, model, v, loads)


# The parts whose heights the simulation records, bottom to top.
PARTS = ('wheel', 'tube', 'piston', 'body')


def heights_matrix(m: mujoco.MjModel) -> np.ndarray:
    """``H`` with heights = ``H @ qpos`` (and rates = ``H @ qvel``) of ``PARTS``.

    The models are chains of vertical slide joints, so a part's height from
    its static pose is the sum of the joint coordinates on its path to the
    world.  A part the model lacks (the rig has no wheel) has a zero row.
    """
    h = np.zeros((len(PARTS), m.nq))
    for row, name in enumerate(PARTS):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        while b > 0:
            for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                h[row, m.jnt_qposadr[j]] = m.jnt_axis[j][2]
            b = m.body_parentid[b]
    return h


@dataclass
class Vehicle:
    """A compiled model and named access to what the simulation needs."""

    name: str
    model: mujoco.MjModel
    params: VehicleParams
    loads: StaticLoads

    def __post_init__(self):
        m = self.model

        def jnt(n):
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
            return -1 if j < 0 else int(m.jnt_qposadr[j])

        self.q_wheel, self.q_stroke = jnt('wheel_z'), jnt('stroke')
        self.heights = heights_matrix(m)
        def act(n):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n)

        self.act_damper = act('damper')
        self.act_input = act('tire' if self.q_wheel >= 0 else 'base')
        # The tire's stiffness and damping: force = ctrl * length, ctrl * rate.
        self.act_tire_k, self.act_tire_c = act('tire_stiffness'), act('tire_damping')

    def with_damper(self, damper) -> 'Vehicle':
        """The same vehicle with another damper (a ``dampers.Damper``), in the
        static equilibrium of that damper's gas force."""
        return build(self.name, self.params, damper.static_force(), self.model.opt.timestep,
                     damper=damper)

    @property
    def has_tire(self) -> bool:
        return self.q_wheel >= 0


def simulate(scn, model: str, *, progress: bool = False, on_chunk=None,
             should_stop=None) -> Record:
    """Run a quarter-car or rig scenario.

    Args:
      scn: a validated ``Scenario`` (kind ``road`` or ``rig``).
      model: its model, ``quarter_car`` or ``absorber_rig``.
      progress: show a progress bar for long runs.
      on_chunk, should_stop: see ``run_loop``.

    Returns:
      the ``Record``; if the run diverged, ``complete`` is False, ``error``
      says when and why, and the columns stop there.
    """
    dt = scn.scenario.timestep_s
    damper = make_damper(scn.damper, base_dir=scn.base_dir)
    vehicle = build(model, scn.vehicle, damper.static_force(), dt, damper=damper)
    n_steps = int(round(scn.scenario.duration_s / dt))
    t = np.arange(n_steps) * dt
    zr, vr = scn.road_profile(n_steps * dt).evaluate(t)
    return run_loop(vehicle, damper, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
                    progress=progress, on_chunk=on_chunk, should_stop=should_stop)


def simulate_many(scenarios, *, threads: int = 0) -> list[Record]:
    """Simulate several quarter-car or rig scenarios at once on threads.

    The compiled loop holds no Python lock, so the runs step in parallel on
    all cores within one process (no pickling, shared compiled code).
    """
    import os
    from concurrent.futures import ThreadPoolExecutor
    threads = threads or os.cpu_count() or 1
    models = {'road': 'quarter_car', 'rig': 'absorber_rig'}
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(lambda s: simulate(s, models[s.scenario.kind]), scenarios))


def corner(vehicle: Vehicle, dt: float) -> Corner:
    """The quarter car's (or the rig's) one corner on the road."""
    p, loads = vehicle.params, vehicle.loads
    if vehicle.has_tire:
        wheel = np.zeros(vehicle.model.nv)
        wheel[vehicle.q_wheel] = 1.0
        implicit, explicit = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)
        return Corner('damper', (vehicle.act_input, vehicle.act_tire_k, vehicle.act_tire_c),
                      Base.TIRE, wheel, tire_k_N_per_m=p.tire_k_N_per_m,
                      tire_c_Ns_per_m=p.tire_c_Ns_per_m, tire_c_implicit_Ns_per_m=implicit,
                      tire_c_explicit_Ns_per_m=explicit,
                      tire_deflection_m=loads.tire_N / p.tire_k_N_per_m)
    return Corner('damper', (vehicle.act_input, -1, -1), Base.INPUT, np.zeros(vehicle.model.nv),
                  input_k_N_per_m=p.bush_k_N_per_m, input_c_Ns_per_m=p.bush_c_Ns_per_m)


def columns(s: Samples, steps: np.ndarray, vehicle: Vehicle, damper, zr: np.ndarray,
            vr: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The recorded columns (``COLUMNS``) of the samples at ``steps``.

    The state at t_n: the positions at the step's start; velocities the mean
    of the steps before and after t_n (the trapezoidal rule's), the
    acceleration their difference, the forces those the step applied.
    """
    p, loads = vehicle.params, vehicle.loads
    z, vz0, vz1 = s.row_q, s.row_v0, s.row_v1     # of vehicle.heights, recorded by the stepper
    b = s.block[:, 0]
    v1 = s.qvel1[:, vehicle.q_stroke]
    n = len(s)
    nan = np.full(n, np.nan)
    col = dict.fromkeys(COLUMNS)
    col['t_s'] = steps * dt
    col['road_m'] = zr[steps]
    col['body_z_m'] = z[:, BODY]
    col['body_acc_mps2'] = (vz1[:, BODY] - vz0[:, BODY]) / dt
    col['tube_z_m'] = z[:, TUBE]
    col['piston_z_m'] = z[:, PISTON]
    col.update(damper_columns(b, v1))
    if vehicle.has_tire:
        c_i = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)[0]
        col['wheel_z_m'] = z[:, WHEEL]
        col['susp_defl_m'] = z[:, BODY] - z[:, WHEEL]
        col['tire_force_N'] = np.where(
            s.contact[:, 0],
            s.tire_ctrl[:, 0] - p.tire_k_N_per_m * z[:, WHEEL] - c_i * s.qvel1[:, vehicle.q_wheel],
            0.0)
        col['wheel_vel_mps'] = 0.5 * (vz0[:, WHEEL] + vz1[:, WHEEL])
    else:
        col['wheel_z_m'] = col['tire_force_N'] = col['wheel_vel_mps'] = nan
        col['susp_defl_m'] = z[:, BODY] - zr[steps]
    col.update(hydraulic_columns(b, damper))
    vb, vp = 0.5 * (vz0[:, BODY] + vz1[:, BODY]), 0.5 * (vz0[:, PISTON] + vz1[:, PISTON])
    k_w = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
    c_w = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
    col['top_mount_force_N'] = (-loads.washers_N + k_w * (z[:, PISTON] - z[:, BODY])
                                + c_w * (vp - vb))
    col['body_vel_mps'] = vb
    col['road_vel_mps'] = vr[steps]
    col['tube_vel_mps'] = 0.5 * (vz0[:, TUBE] + vz1[:, TUBE])
    col['piston_vel_mps'] = vp
    return col


def _empty() -> dict[str, np.ndarray]:
    out = {name: np.empty(0) for name in COLUMNS}
    out['cavitating'] = np.empty(0, dtype=bool)
    return out


def run_loop(vehicle: Vehicle, damper, zr: np.ndarray, vr: np.ndarray, dt: float,
             every: int = 1, *, progress: bool = False, on_chunk=None,
             should_stop=None) -> Record:
    """Step the vehicle over the road heights ``zr`` and rates ``vr`` (one per step).

    The run is ``driver.drive``'s: in chunks of tens of milliseconds of wall
    time, streamed, interruptible.

    Args:
      vehicle: the model (``build``); rebuilt with ``damper`` if it was
        compiled with another one.
      on_chunk: if given, called after each chunk with that chunk's samples,
        ``{column: 1-D array}`` for every column of ``COLUMNS``; the returned
        ``Record``'s columns are then empty, and memory does not grow with
        the duration.
      should_stop: if given, called after each chunk while steps remain; if
        it returns True the run stops, with ``failure`` ``Interrupted``.
    """
    try:
        DamperPlugin(vehicle.model, {'damper': damper})
    except ValueError:
        vehicle = vehicle.with_damper(damper)
    m, explicit = trapezoidal_model(vehicle.model)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    loads = vehicle.loads
    zr = np.ascontiguousarray(zr, dtype=float)
    vr = np.ascontiguousarray(vr, dtype=float)
    stepper = Stepper(m, explicit, [corner(vehicle, dt)], zr[None, :], vr[None, :], every,
                      CHUNK_STEPS, dampers={'damper': damper}, rows=vehicle.heights)

    def reason(status, _corner):
        x = d.plugin_state[stepper.plugin.blocks['damper'] + pl.B_X]
        return message(status, x, damper.travel)
    run = drive(stepper, d, lambda s, steps: columns(s, steps, vehicle, damper, zr, vr, dt),
                reason, progress=progress, on_chunk=on_chunk, should_stop=should_stop)
    return Record(run.columns or _empty(), dt, dt * every, run.steps, run.wall_s, run.failure,
                  static={'tire_N': loads.tire_N, 'damper_N': damper.static_force(),
                          'spring_N': loads.spring_N, 'washers_N': loads.washers_N},
                  damper_energy_J=float(stepper.energy_J[0]))
