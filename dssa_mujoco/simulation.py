"""The simulation: MuJoCo mechanics + damper model + road input.

Coupling
--------
Before every ``mj_step`` the loop reads the stroke ``x`` and stroke velocity
``v`` of the state at t_n and asks the damper for its force over the coming
step and the derivative of that force with respect to the stroke velocity at
the end of the step (``dampers`` module).  The damper actuator is set to the
affine law::

    actuator force = ctrl + biasprm[2] * velocity,
    ctrl = -(F_pred - c v),  biasprm[2] = -c,  c = dF/dv

(the actuator pushes the stroke apart, the damper force is tension
positive).  MuJoCo's ``implicitfast`` integrator includes actuator velocity
derivatives in its implicit update, so the damper, however stiff, is
integrated implicitly together with the masses: the scheme is a linearly
implicit (one Newton step) coupling, stable at any step and first-order
accurate.  After the step, the damper commits the stroke MuJoCo actually took.
The tire uses the same affine law with its stiffness and damping while in
contact (and zero force off the road).

No callback slot is used: the force is written into ``ctrl`` and the model's
``actuator_biasprm`` before each step, so simulations in one process, or in
threads, cannot interfere.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .dampers import make_damper
from .errors import SimulationError
from .models import Vehicle, build
from .progress import Progress
from .roads import profile

COLUMNS = ('t_s', 'road_m', 'body_z_m', 'body_acc_mps2', 'wheel_z_m', 'tube_z_m', 'piston_z_m',
           'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
           'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
           'top_mount_force_N', 'body_vel_mps', 'wheel_vel_mps', 'road_vel_mps', 'cavitating')
HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')

THETA = 0.55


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


def simulate(scn, *, progress: bool = False) -> Record:
    """Run a road or rig scenario.

    Args:
      scn: a validated ``Scenario`` (kind ``road`` or ``rig``).
      progress: show a progress bar for long runs.

    Returns:
      the ``Record``; if the run diverged, ``complete`` is False, ``error``
      says when and why, and the columns stop there.
    """
    dt = scn.scenario.timestep_s
    damper = make_damper(scn.damper, base_dir=scn.base_dir)
    vehicle = build(scn.model_name, scn.vehicle, damper.static_force(), dt)
    n_steps = int(round(scn.scenario.duration_s / dt))
    t = np.arange(n_steps) * dt
    road = profile(scn.road, duration_s=n_steps * dt, seed=scn.scenario.seed,
                   base_dir=scn.base_dir)
    zr, vr = road.evaluate(t)
    return run_loop(vehicle, damper, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
                    progress=progress)


def run_loop(vehicle: Vehicle, damper, zr: np.ndarray, vr: np.ndarray, dt: float,
             every: int = 1, *, progress: bool = False) -> Record:
    """Step the vehicle over the road heights ``zr`` and rates ``vr`` (one per step)."""
    m = vehicle.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    p = vehicle.params
    loads = vehicle.loads
    n_steps = len(zr)
    n_samples = (n_steps + every - 1) // every
    rec = np.full((n_samples, len(COLUMNS)), np.nan)
    col = {c: i for i, c in enumerate(COLUMNS)}

    qw, qt, qp, qb = vehicle.q_wheel, vehicle.q_tube, vehicle.q_piston, vehicle.q_body
    has_tire = vehicle.has_tire
    ad, ai = vehicle.act_damper, vehicle.act_input
    s_acc, g = vehicle.s_acc, vehicle.gravity
    biasprm, ctrl = m.actuator_biasprm, d.ctrl
    qpos, qvel, sensordata = d.qpos, d.qvel, d.sensordata
    mocap = d.mocap_pos
    kt, ct = p.tire_k_N_per_m, p.tire_c_Ns_per_m
    kd, cd = p.bush_k_N_per_m, p.bush_c_Ns_per_m
    delta0 = loads.tire_N / kt
    kw = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
    cw = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
    top0 = -loads.washers_N
    travel = getattr(damper, 'travel', (-np.inf, np.inf))
    lo, hi = travel
    state = damper.new_state()
    theta = THETA
    hydraulic = damper.hydraulic
    x_prev = 0.0
    energy = 0.0
    warn_badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    failure = None
    damper.step(damper.new_state(), 0.0, 0.0, 0.0, dt)  # compile/load kernels untimed
    bar = Progress(n_steps, 'simulating', enabled=progress)
    wall0 = time.perf_counter()
    n = 0
    k = 0
    try:
        for n in range(n_steps):
            x = qpos[qp] - qpos[qt]
            v = qvel[qp] - qvel[qt]
            if not lo < x < hi:
                raise SimulationError(n * dt, f'damper stroke {x:.4g} m is beyond its travel '
                                      f'({lo:.3g} to {hi:.3g} m): the damper bottomed out')
            f_now, f_pred, dfdv = damper.step(state, x_prev, x, v, dt)
            energy += f_now * v * dt
            x_prev = x
            # theta-weighted force over the step (module docstring)
            ctrl[ad] = -((1.0 - theta) * f_now + theta * (f_pred - dfdv * v))
            biasprm[ad, 2] = -theta * dfdv
            z_road, v_road = zr[n], vr[n]
            if has_tire:
                f_tire = kt * (z_road - qpos[qw] + delta0) + ct * (v_road - qvel[qw])
                if f_tire > 0.0:
                    ctrl[ai] = kt * (z_road + delta0) + ct * v_road
                    biasprm[ai, 1] = -kt
                    biasprm[ai, 2] = -ct
                else:
                    f_tire = 0.0
                    ctrl[ai] = 0.0
                    biasprm[ai, 1] = 0.0
                    biasprm[ai, 2] = 0.0
            else:
                f_tire = np.nan
                ctrl[ai] = kd * z_road + cd * v_road
            mocap[0, 2] = z_road
            if n % every == 0:
                row = rec[k]
                row[0] = n * dt
                row[1] = z_road
                row[2] = qpos[qb]
                row[4] = qpos[qw] if has_tire else np.nan
                row[5] = qpos[qt]
                row[6] = qpos[qp]
                row[7] = qpos[qb] - (qpos[qw] if has_tire else z_road)
                row[8] = x
                row[9] = v
                row[10] = f_now
                row[11] = f_tire
                if hydraulic:
                    row[12], row[13], row[14] = damper.pressures(state)
                    row[15] = damper.orifice_area(x)
                    row[20] = damper.cavitating(state)
                else:
                    row[20] = 0.0
                row[16] = top0 + kw * (qpos[qp] - qpos[qb]) + cw * (qvel[qp] - qvel[qb])
                row[17] = qvel[qb]
                row[18] = qvel[qw] if has_tire else np.nan
                row[19] = v_road
            mujoco.mj_step(m, d)
            if n % every == 0:
                rec[k, 3] = sensordata[s_acc] - g
                k += 1
            if n & 255 == 0:
                if d.warning[warn_badqacc].number or not np.isfinite(qacc_sum(d)):
                    raise SimulationError(n * dt, 'MuJoCo reported a non-finite or bad '
                                          'acceleration (the state diverged)')
                bar.update(n)
    except SimulationError as e:
        failure = e
    except FloatingPointError as e:
        failure = SimulationError(n * dt, str(e))
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    if failure is not None:
        rec = rec[:k]
    columns = {c: rec[:, i] for c, i in col.items()}
    columns['cavitating'] = columns['cavitating'] > 0.5
    return Record(columns, dt, dt * every, n_steps if failure is None else n, wall, failure,
                  static={'tire_N': loads.tire_N, 'damper_N': damper.static_force(),
                          'spring_N': loads.spring_N, 'washers_N': loads.washers_N},
                  damper_energy_J=energy)


def qacc_sum(d) -> float:
    return float(np.sum(d.qacc)) + float(np.sum(d.qpos))
