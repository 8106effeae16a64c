"""The simulation: MuJoCo mechanics + damper model + road input.

The step
--------
Every linear element (springs, mounts, bush, tire) steps by the trapezoidal
rule inside MuJoCo's ``implicitfast`` step (``trapezoidal_model``), and the
damper by the mean of its force at the two ends of the step.  The damper is
the engine plugin ``dssa.damper`` (module ``plugin``) on the actuator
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

The loop (``stepper.Stepper``, compiled) only sets the road input before
each step (the tire's, or the rig base's, force and its stiffness and
damping through the controls of the actuators ``tire``, ``tire_stiffness``
and ``tire_damping``) and the explicit half of the linear elements
(``qfrc_applied``), and records the raw state; this module turns it into
the columns.  All of it is per ``MjData``; the shared ``MjModel`` is never
written, so runs in threads cannot interfere.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..damper import hydraulics as hy
from ..damper.dampers import make_damper
from ..errors import Interrupted, SimulationError
from ..progress import Progress
from . import plugin as pl
from .models import Vehicle, build
from .plugin import DamperPlugin
from .status import Status, message
from .stepper import Base, Corner, Samples, Stepper, trapezoidal_model, trapezoidal_split

COLUMNS = ('t_s', 'road_m', 'body_z_m', 'body_acc_mps2', 'wheel_z_m', 'tube_z_m', 'piston_z_m',
           'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
           'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
           'top_mount_force_N', 'body_vel_mps', 'wheel_vel_mps', 'road_vel_mps', 'cavitating',
           'tube_vel_mps', 'piston_vel_mps')
HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')



@dataclass
class Record:
    """What a run recorded: one array per column, and facts about the run."""

    columns: dict[str, np.ndarray]
    timestep_s: float
    sample_dt_s: float
    steps: int
    wall_s: float
    failure: SimulationError | None = None
    static: dict = field(default_factory=dict)
    damper_energy_J: float = 0.0       # sum of F v dt over every step

    def __getitem__(self, key: str) -> np.ndarray:
        return self.columns[key]

    @property
    def complete(self) -> bool:
        return self.failure is None

    @property
    def error(self) -> str | None:
        return None if self.failure is None else str(self.failure)


def sample_every(timestep_s: float, sample_hz: float) -> int:
    """Steps between output samples: every step up to ``sample_hz``."""
    return max(1, int(round(1.0 / (timestep_s * sample_hz))))


def simulate(scn, *, progress: bool = False, on_chunk=None, should_stop=None) -> Record:
    """Run a road or rig scenario.

    Args:
      scn: a validated ``Scenario`` (kind ``road`` or ``rig``).
      progress: show a progress bar for long runs.
      on_chunk, should_stop: see ``run_loop``.

    Returns:
      the ``Record``; if the run diverged, ``complete`` is False, ``error``
      says when and why, and the columns stop there.
    """
    dt = scn.scenario.timestep_s
    damper = make_damper(scn.damper, base_dir=scn.base_dir)
    vehicle = build(scn.model_name, scn.vehicle, damper.static_force(), dt, damper=damper)
    n_steps = int(round(scn.scenario.duration_s / dt))
    t = np.arange(n_steps) * dt
    zr, vr = scn.road_profile(n_steps * dt).evaluate(t)
    return run_loop(vehicle, damper, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
                    progress=progress, on_chunk=on_chunk, should_stop=should_stop)


WARNED = 'MuJoCo reported a bad acceleration and reset the state (the simulation diverged)'
WHEEL, TUBE, PISTON, BODY = range(4)     # rows of ``Vehicle.heights`` (models.PARTS)
# Steps between returns to Python: tens of milliseconds.
CHUNK_STEPS = 10000


def simulate_many(scenarios, *, threads: int = 0) -> list[Record]:
    """Simulate several scenarios at once on threads.

    The compiled loop holds no Python lock, so the runs step in parallel on
    all cores within one process (no pickling, shared compiled code).
    """
    import os
    from concurrent.futures import ThreadPoolExecutor
    threads = threads or os.cpu_count() or 1
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(simulate, scenarios))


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


def hydraulic_columns(block: np.ndarray, damper) -> dict[str, np.ndarray]:
    """The pressures (a cavity at vapour pressure), the orifice's area and the
    cavitation flag of each sample, from the damper's plugin-state blocks
    (samples x block, ``plugin.B_*``); NaN and False without hydraulics."""
    n = len(block)
    if not damper.hydraulic:
        return dict.fromkeys(HYDRAULIC_COLUMNS, np.full(n, np.nan)) | {
            'cavitating': np.zeros(n, dtype=bool)}
    w, p_vap = block[:, pl.B_W:], damper.params.vapour_pressure_Pa
    return {'p_comp_Pa': np.maximum(w[:, hy.W_PC], p_vap),
            'p_reb_Pa': np.maximum(w[:, hy.W_PR], p_vap), 'p_res_Pa': w[:, hy.W_PA],
            'ds_orifice_area_m2': hy.ds_areas(damper.constants, block[:, pl.B_X]),
            'cavitating': w[:, hy.W_CAV] > 0.5}


def columns(s: Samples, steps: np.ndarray, vehicle: Vehicle, damper, zr: np.ndarray,
            vr: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The recorded columns (``COLUMNS``) of the samples at ``steps``.

    The state at t_n: the positions at the step's start; velocities the mean
    of the steps before and after t_n (the trapezoidal rule's), the
    acceleration their difference, the forces those the step applied.
    """
    p, loads = vehicle.params, vehicle.loads
    h = vehicle.heights
    z, vz0, vz1 = s.qpos @ h.T, s.qvel0 @ h.T, s.qvel1 @ h.T
    b = s.block[:, 0]
    x, v = b[:, pl.B_X], b[:, pl.B_V]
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
    col['damper_stroke_m'] = x
    col['damper_vel_mps'] = 0.5 * (v + v1)
    col['damper_force_N'] = b[:, pl.B_F0] + 0.5 * b[:, pl.B_C] * (v1 - v)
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
    col['top_mount_force_N'] = -loads.washers_N + k_w * (z[:, PISTON] - z[:, BODY]) + c_w * (vp - vb)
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

    The loop runs in chunks of ``CHUNK_STEPS`` steps (tens of milliseconds of
    wall time).

    Args:
      vehicle: the model (``models.build``); rebuilt with ``damper`` if it was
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
    n_steps = len(zr)
    zr = np.ascontiguousarray(zr, dtype=float)
    vr = np.ascontiguousarray(vr, dtype=float)
    stepper = Stepper(m, explicit, [corner(vehicle, dt)], zr[None, :], vr[None, :], every,
                      CHUNK_STEPS)
    parts: list[dict] = []
    failure = None
    n = 0
    with Progress(n_steps, 'simulating', enabled=progress) as bar:
        wall0 = time.perf_counter()
        while n < n_steps:
            n0 = n
            status, n, _, samples = stepper.run(d, n0, min(n0 + CHUNK_STEPS, n_steps))
            first = -(-n0 // every) * every
            steps = np.arange(first, first + every * len(samples), every)
            chunk = columns(samples, steps, vehicle, damper, zr, vr, dt)
            if on_chunk is not None:
                on_chunk(chunk)
            else:
                parts.append(chunk)
            if status != Status.OK:
                x = d.plugin_state[stepper.plugin.blocks['damper'] + pl.B_X]
                failure = SimulationError(n * dt, message(status, x, damper.travel))
                break
            if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                failure = SimulationError(n * dt, WARNED)   # a backstop, at the chunk's end
                break
            bar.update(n)
            if should_stop is not None and n < n_steps and should_stop():
                failure = Interrupted(n * dt)
                break
        wall = time.perf_counter() - wall0
    if on_chunk is not None or not parts:
        cols = _empty()
    else:
        cols = {k: np.concatenate([c[k] for c in parts]) for k in COLUMNS}
    return Record(cols, dt, dt * every, n_steps if failure is None else n, wall, failure,
                  static={'tire_N': loads.tire_N, 'damper_N': damper.static_force(),
                          'spring_N': loads.spring_N, 'washers_N': loads.washers_N},
                  damper_energy_J=float(stepper.energy_J[0]))
