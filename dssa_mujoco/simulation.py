"""The simulation: MuJoCo mechanics + damper model + road input.

The step
--------
Every linear element (springs, mounts, bush, tire) steps by the trapezoidal
rule inside MuJoCo's ``implicitfast`` step (``trapezoidal_model``), and the
damper by the mean of its force at the two ends of the step.  Before every
``mj_step`` the loop reads the stroke ``x`` and its velocity ``v`` (MuJoCo's
``qvel`` is the velocity over the last step) and asks the damper for its
force ``F_n`` after committing the step just taken, the predicted force
``F_pred`` over the coming one and ``c = dF_pred/dv`` (``dampers`` module).
The damper actuator is set to the affine law::

    actuator force = ctrl + biasprm[2] * velocity,
    ctrl = -((F_n + F_pred) / 2 - (c / 2) v),  biasprm[2] = -c / 2

(the actuator pushes the stroke apart, the damper force is tension
positive), so the force applied over the step is ``(F_n + F_pred) / 2 +
(c / 2) (v' - v)``, implicit in the end-of-step velocity ``v'``: however
stiff the damper, MuJoCo integrates it implicitly with the masses.  The
models are chains of relative joints so that MuJoCo's implicit update sees
the stroke velocity at all (docs/quarter_car.md).  The scheme is
second-order accurate and unconditionally stable for the linear part.

No callback slot is used: the forces are written into the run's own
``ctrl``, ``actuator_biasprm`` and ``qfrc_applied`` before each step, so
simulations in one process, or in threads, cannot interfere.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from . import hydraulics as hy
from ._jit import jit
from ._mjc import mj_step
from .dampers import HYDRAULIC, damper_step, make_damper
from .errors import Interrupted, SimulationError
from .models import PARTS, Vehicle, build
from .progress import Progress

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
      on_chunk: if given, called after every chunk of steps (each well under
        half a second of wall time) with ``{column: 1-D array}`` of that
        chunk's samples (views, valid during the call) for every name of
        ``COLUMNS``; the returned ``Record``'s columns are then empty, and
        memory does not grow with the run (the road is evaluated chunk by
        chunk).
      should_stop: if given, asked after every chunk; True stops the run with
        ``Record.failure = Interrupted(t)``.

    Returns:
      the ``Record``; if the run diverged, ``complete`` is False, ``error``
      says when and why, and the columns stop there.
    """
    dt = scn.scenario.timestep_s
    damper = make_damper(scn.damper, base_dir=scn.base_dir)
    vehicle = build(scn.model_name, scn.vehicle, damper.static_force(), dt)
    n_steps = int(round(scn.scenario.duration_s / dt))
    road = scn.road_profile(n_steps * dt)
    zr, vr = np.empty(n_steps), np.empty(n_steps)

    def fill(n0, n1):   # the road under the chunk of steps n0 .. n1-1
        zr[n0:n1], vr[n0:n1] = road.evaluate(np.arange(n0, n1) * dt)
    return run_loop(vehicle, damper, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
                    progress=progress, fill=fill, on_chunk=on_chunk, should_stop=should_stop)


# Status codes of the compiled loop.
OK, BOTTOMED, SOLVER, DIVERGED, WARNED = range(5)
REASONS = {
    BOTTOMED: 'damper stroke {x:.4g} m is beyond its travel ({lo:.3g} to {hi:.3g} m): '
              'the damper bottomed out',
    SOLVER: 'the hydraulic pressure solve did not converge (stroke {x:.4g} m)',
    DIVERGED: 'the state diverged (non-finite, or a body beyond 100 m/s or 10 m)',
    WARNED: 'MuJoCo reported a bad acceleration and reset the state (the simulation diverged)',
}
WHEEL, TUBE, PISTON, BODY = range(4)     # rows of ``Vehicle.heights`` (models.PARTS)
MAX_SPEED = 100.0       # m/s of any body: beyond it the run has diverged
MAX_EXCURSION = 10.0    # m from the static pose, likewise
# Per-loop constants, in this order (see ``_loop``).
(C_KT, C_CT, C_KD, C_CD, C_DELTA0, C_KW, C_CW, C_TOP0, C_LO, C_HI, C_DT, C_TIRE_I,
 C_TIRE_E) = range(13)


@jit
def _matvec(a, x, out):
    for i in range(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += a[i, j] * x[j]
        out[i] = s


@jit
def _loop(mp, dp, n0, n1, every, idx, c, qpos, qvel, qfrc, ctrl, biasprm, zr, vr,
          kind, carr, w, a, tv, tf, heights, explicit, scratch, rec, state):
    """Steps n0 .. n1-1 of the coupled simulation, compiled.

    ``idx`` = (wheel and stroke qpos addresses, damper and input actuators,
    has tire); ``c`` the constants ``C_*``; ``heights`` maps joint
    coordinates to the heights of ``models.PARTS``; ``explicit`` is the
    explicit half of the linear elements' trapezoidal forces
    (``trapezoidal_model``); ``scratch`` (4, max(nv, 4)) holds the
    velocities at the start of a step and the parts' heights and rates;
    ``state`` = (previous stroke, damper energy, samples written, stroke at
    the stop).  Calls MuJoCo's ``mj_step`` directly.  Returns (status,
    steps done).
    """
    qw, qs, ad, ai, has_tire = idx[0], idx[1], idx[2], idx[3], idx[4]
    dt = c[C_DT]
    kt, ct, delta0 = c[C_KT], c[C_CT], c[C_DELTA0]
    hydraulic = kind == HYDRAULIC
    p_vap = carr[0].p_vap
    nv = len(qvel)
    v0, z, vz0, vz1 = scratch[0, :nv], scratch[1], scratch[2], scratch[3]
    k = int(state[2])
    for n in range(n0, n1):
        x = qpos[qs]
        v = qvel[qs]
        if not (c[C_LO] < x < c[C_HI]):
            state[3] = x
            return BOTTOMED, n
        f_now, f_pred, dfdv, ok = damper_step(kind, carr, w, a, tv, tf, state[0], x, v, dt)
        if not ok:
            state[3] = x
            return SOLVER, n
        state[0] = x
        # The damper force over the step: the mean of its value now and its
        # value at the end of the step, implicit in the end-of-step velocity.
        f0 = 0.5 * (f_now + f_pred)
        ctrl[ad] = -(f0 - 0.5 * dfdv * v)
        biasprm[ad, 2] = -0.5 * dfdv
        z_road, v_road = zr[n], vr[n]
        in_contact = False
        if has_tire:
            in_contact = kt * (z_road - qpos[qw] + delta0) + ct * (v_road - qvel[qw]) > 0.0
            if in_contact:
                ctrl[ai] = kt * (z_road + delta0) + ct * v_road - c[C_TIRE_E] * qvel[qw]
                biasprm[ai, 1] = -kt
                biasprm[ai, 2] = -c[C_TIRE_I]
            else:
                ctrl[ai] = 0.0
                biasprm[ai, 1] = 0.0
                biasprm[ai, 2] = 0.0
        else:
            ctrl[ai] = c[C_KD] * z_road + c[C_CD] * v_road
        for i in range(nv):
            v0[i] = qvel[i]
        _matvec(explicit, v0, qfrc)
        record = n % every == 0
        if record:
            _matvec(heights, qpos, z)
        mj_step(mp, dp)
        # Diverging: non-finite, or speeds and excursions no vehicle reaches
        # (caught before MuJoCo's own bad-acceleration check resets the state).
        for j in range(nv):
            if not (abs(qvel[j]) < MAX_SPEED and abs(qpos[j]) < MAX_EXCURSION):
                state[2] = k
                state[3] = x
                return DIVERGED, n
        v1 = qvel[qs]
        f_applied = f0 + 0.5 * dfdv * (v1 - v)
        state[1] += f_applied * v1 * dt
        if record:
            # The state at t_n: the positions at the step's start; velocities
            # the mean of the steps before and after t_n (the trapezoidal
            # rule's), the acceleration their difference, the forces those
            # the step applied.
            _matvec(heights, v0, vz0)
            _matvec(heights, qvel, vz1)
            row = rec[k]
            row[0] = n * dt
            row[1] = z_road
            row[2] = z[BODY]
            row[3] = (vz1[BODY] - vz0[BODY]) / dt
            row[5] = z[TUBE]
            row[6] = z[PISTON]
            row[8] = x
            row[9] = 0.5 * (v + v1)
            row[10] = f_applied
            if has_tire:
                row[4] = z[WHEEL]
                row[7] = z[BODY] - z[WHEEL]
                row[11] = ((ctrl[ai] - kt * z[WHEEL] - c[C_TIRE_I] * qvel[qw]) if in_contact
                           else 0.0)
                row[18] = 0.5 * (vz0[WHEEL] + vz1[WHEEL])
            else:
                row[7] = z[BODY] - z_road
            if hydraulic:
                row[12] = max(w[hy.W_PC], p_vap)
                row[13] = max(w[hy.W_PR], p_vap)
                row[14] = w[hy.W_PA]
                row[15] = hy.ds_area(carr[0], x)[0]
                row[20] = w[hy.W_CAV]
            else:
                row[20] = 0.0
            vb, vp = 0.5 * (vz0[BODY] + vz1[BODY]), 0.5 * (vz0[PISTON] + vz1[PISTON])
            row[16] = c[C_TOP0] + c[C_KW] * (z[PISTON] - z[BODY]) + c[C_CW] * (vp - vb)
            row[17] = vb
            row[19] = v_road
            row[21] = 0.5 * (vz0[TUBE] + vz1[TUBE])
            row[22] = vp
            k += 1
    state[2] = k
    return OK, n1


def trapezoidal_split(k: float, c: float, h: float) -> tuple[float, float]:
    """(implicit, explicit) damping of a spring-damper stepped by the
    trapezoidal rule: its force is ``-k q_n - implicit v_n+1 - explicit v_n``
    (``trapezoidal_model``)."""
    return c / 2 + k * h / 4, c / 2 - k * h / 4


def trapezoidal_model(m: mujoco.MjModel) -> tuple[mujoco.MjModel, np.ndarray]:
    """A copy of ``m`` whose linear elements step by the trapezoidal rule.

    MuJoCo's ``implicitfast`` step applies a spring's force at the start of
    the step and a damper's at its end, ``-k q_n - c v_n+1`` (q_n+1 = q_n +
    h v_n+1): the damping is evaluated half a step late, which acts like an
    added mass ``c h / 2`` and makes the step first-order accurate.  The
    trapezoidal rule (Newmark's average acceleration) evaluates both centred
    at t_n, ``-k (q_n-1 + 2 q_n + q_n+1) / 4 - c (q_n+1 - q_n-1) / (2 h)``, and
    is second-order accurate and unconditionally stable.  In MuJoCo's form
    that is

        -k q_n - (c/2 + k h/4) v_n+1 - (c/2 - k h/4) v_n,

    so each spring-damper (stiff tendon or joint) gets the implicit damping
    ``c/2 + k h/4`` in the copy, and the loop applies the explicit part as
    ``qfrc_applied = E v_n`` with the returned ``nv x nv`` matrix ``E``.
    """
    h = m.opt.timestep
    m = copy.copy(m)
    explicit = np.zeros((m.nv, m.nv))
    for t in range(m.ntendon):
        k, c = float(m.tendon_stiffness[t]), float(m.tendon_damping[t])
        if k == 0.0 and c == 0.0:
            continue
        jac = np.zeros(m.nv)
        adr, num = m.tendon_adr[t], m.tendon_num[t]
        for i in range(adr, adr + num):
            if m.wrap_type[i] != mujoco.mjtWrap.mjWRAP_JOINT:
                raise ValueError('only fixed tendons may have stiffness or damping')
            jac[m.jnt_dofadr[m.wrap_objid[i]]] += m.wrap_prm[i]
        m.tendon_damping[t], e = trapezoidal_split(k, c, h)
        explicit -= e * np.outer(jac, jac)
    for j in range(m.njnt):
        k, dof = float(m.jnt_stiffness[j]), m.jnt_dofadr[j]
        c = float(m.dof_damping[dof])
        if k == 0.0 and c == 0.0:
            continue
        m.dof_damping[dof], e = trapezoidal_split(k, c, h)
        explicit[dof, dof] -= e
    return m, explicit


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


def _columns(rows: np.ndarray) -> dict[str, np.ndarray]:
    columns = {name: rows[:, i] for i, name in enumerate(COLUMNS)}
    columns['cavitating'] = columns['cavitating'] > 0.5
    return columns


def run_loop(vehicle: Vehicle, damper, zr: np.ndarray, vr: np.ndarray, dt: float,
             every: int = 1, *, progress: bool = False, fill=None, on_chunk=None,
             should_stop=None) -> Record:
    """Step the vehicle over the road heights ``zr`` and rates ``vr`` (one per step).

    ``fill(n0, n1)``, if given, writes ``zr``, ``vr`` of steps n0 .. n1-1 just
    before they are stepped; ``on_chunk`` and ``should_stop`` as in ``simulate``.
    """
    m, explicit = trapezoidal_model(vehicle.model)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    p = vehicle.params
    loads = vehicle.loads
    n_steps = len(zr)
    chunk = 10000 if on_chunk else max(1000, n_steps // 100)
    chunk = max(every, chunk // every * every)   # every chunk starts on a sample
    n_samples = (min(chunk, n_steps) if on_chunk else n_steps) + every - 1
    rec = np.full((n_samples // every, len(COLUMNS)), np.nan)
    idx = np.array([vehicle.q_wheel, vehicle.q_stroke, vehicle.act_damper, vehicle.act_input,
                    vehicle.has_tire], dtype=np.int64)
    c = np.zeros(13)
    c[C_KT], c[C_CT] = p.tire_k_N_per_m, p.tire_c_Ns_per_m
    c[C_KD], c[C_CD] = p.bush_k_N_per_m, p.bush_c_Ns_per_m
    c[C_DELTA0] = loads.tire_N / p.tire_k_N_per_m
    c[C_KW] = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
    c[C_CW] = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
    c[C_TOP0] = -loads.washers_N
    c[C_LO], c[C_HI] = damper.travel
    c[C_DT] = dt
    c[C_TIRE_I], c[C_TIRE_E] = trapezoidal_split(p.tire_k_N_per_m, p.tire_c_Ns_per_m, dt)
    w = damper.new_state()
    state = np.zeros(4)
    kind, carr, a, tv, tf = damper.kernel
    zr = np.ascontiguousarray(zr, dtype=float)
    vr = np.ascontiguousarray(vr, dtype=float)
    scratch = np.zeros((4, max(m.nv, len(PARTS))))
    args = (every, idx, c, d.qpos, d.qvel, d.qfrc_applied, d.ctrl, m.actuator_biasprm, zr, vr,
            kind, carr, w, a, tv, tf, vehicle.heights, explicit, scratch, rec, state)
    # Compile (or load from the cache) outside the timed loop, on a scratch copy.
    d2 = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d2, 0)
    _loop(m._address, d2._address, 0, 0, every, idx, c, d2.qpos, d2.qvel, d2.qfrc_applied,
          d2.ctrl, m.actuator_biasprm.copy(), zr, vr, kind, carr, w.copy(), a, tv, tf,
          vehicle.heights, explicit, scratch.copy(), rec[:0], state.copy())
    failure = None
    n = 0
    wall0 = time.perf_counter()
    aside = 0.0     # wall time of the callbacks, not the loop's
    with Progress(n_steps, 'simulating', enabled=progress) as bar:
        while n < n_steps:
            t0 = time.perf_counter()
            if fill is not None:
                fill(n, min(n + chunk, n_steps))
            aside += time.perf_counter() - t0
            status, n = _loop(m._address, d._address, n, min(n + chunk, n_steps), *args)
            if status == OK and d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                status = WARNED     # a backstop: reported at the end of the chunk
            if on_chunk is not None:
                t0 = time.perf_counter()
                on_chunk(_columns(rec[:int(state[2])]))
                state[2] = 0
                aside += time.perf_counter() - t0
            if status != OK:
                failure = SimulationError(n * dt, REASONS[status].format(
                    x=state[3], lo=c[C_LO], hi=c[C_HI]))
                break
            if should_stop is not None and n < n_steps and should_stop():
                failure = Interrupted(n * dt)
                break
            bar.update(n)
    wall = time.perf_counter() - wall0 - aside
    columns = _columns(rec[:int(state[2])])
    return Record(columns, dt, dt * every, n_steps if failure is None else n, wall, failure,
                  static={'tire_N': loads.tire_N, 'damper_N': damper.static_force(),
                          'spring_N': loads.spring_N, 'washers_N': loads.washers_N},
                  damper_energy_J=float(state[1]))
