"""The simulation: MuJoCo mechanics + damper model + road input.

The step
--------
Every linear element (springs, mounts, bush, tire) steps by the trapezoidal
rule inside MuJoCo's ``implicitfast`` step (``trapezoidal_model``), and the
damper by the mean of its force at the two ends of the step.  The damper is
a ``DamperPlugin`` (module ``plugin``) on the actuator ``damper``: inside
every ``mj_step`` MuJoCo's control callback reads the stroke ``x`` and its
velocity ``v`` (MuJoCo's ``qvel`` is the velocity over the last step) and
asks the damper for its force ``F_n`` after committing the step just taken,
the predicted force ``F_pred`` over the coming one and ``c = dF_pred/dv``
(``dampers`` module).  It sets::

    ctrl[damper] = -((F_n + F_pred) / 2 - (c / 2) v),
    ctrl[damper:dssa_tangent] = -c / 2   (force = ctrl * stroke velocity)

(the actuators push the stroke apart, the damper force is tension
positive), so the force applied over the step is ``(F_n + F_pred) / 2 +
(c / 2) (v' - v)``, implicit in the end-of-step velocity ``v'``: however
stiff the damper, MuJoCo integrates it implicitly with the masses.  The
models are chains of relative joints so that MuJoCo's implicit update sees
the stroke velocity at all (docs/quarter_car.md).  The scheme is
second-order accurate and unconditionally stable for the linear part.

This loop only sets the road input before each step (the tire's, or the
rig base's, force and its stiffness and damping through the controls of
the actuators ``tire``, ``tire_stiffness`` and ``tire_damping``) and the
explicit half of the linear elements (``qfrc_applied``), and records.  All
of it is per ``MjData``; the shared ``MjModel`` is never written, so runs in
threads cannot interfere.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .._jit import ENABLED as JIT, jit
from ..damper import hydraulics as hy
from ..damper.dampers import make_damper
from ..errors import Interrupted, SimulationError
from ..progress import Progress
from . import _callback as cb
from ._mjc import mj_step
from .models import PARTS, Vehicle, build
from .plugin import DamperPlugin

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
    vehicle = build(scn.model_name, scn.vehicle, damper.static_force(), dt)
    n_steps = int(round(scn.scenario.duration_s / dt))
    t = np.arange(n_steps) * dt
    zr, vr = scn.road_profile(n_steps * dt).evaluate(t)
    return run_loop(vehicle, damper, zr, vr, dt, sample_every(dt, scn.output.sample_hz),
                    progress=progress, on_chunk=on_chunk, should_stop=should_stop)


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
# Per-loop indices: joints' qpos addresses, actuators, has tire, the damper's
# block in userdata, whether it is hydraulic.
I_QW, I_QS, I_INPUT, I_TIRE_K, I_TIRE_C, I_HAS_TIRE, I_BLOCK, I_HYDRAULIC = range(8)
# Steps between returns to Python: tens of milliseconds compiled, and
# interpreted (``DSSA_NO_JIT``) too.
CHUNK_STEPS = 10000 if JIT else 100


@jit
def _matvec(a, x, out):
    for i in range(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += a[i, j] * x[j]
        out[i] = s


@jit
def _loop(mp, dp, n0, n1, every, idx, c, io, road, carr, mats, scratch, rec, state):
    """Steps n0 .. n1-1 of the coupled simulation, compiled.

    ``idx`` the indices ``I_*``; ``c`` the constants ``C_*``; ``io`` the
    data's (qpos, qvel, qfrc_applied, ctrl, userdata); ``road`` the road's
    (heights, rates) per step; ``carr`` the damper's hydraulic constants;
    ``mats`` = (``heights``, mapping joint coordinates to the heights of
    ``models.PARTS``; ``explicit``, the explicit half of the linear elements'
    trapezoidal forces, ``trapezoidal_model``); ``scratch`` (4, max(nv, 4))
    holds the velocities at the start of a step and the parts' heights and
    rates; ``state`` = (unused, damper energy, rows written to ``rec``,
    stroke at the stop).  Calls MuJoCo's ``mj_step`` directly; the damper
    plugin's callback steps the damper inside it.  Returns (status, steps
    done).
    """
    qpos, qvel, qfrc, ctrl, userdata = io
    zr, vr = road
    heights, explicit = mats
    qw, qs, ai = idx[I_QW], idx[I_QS], idx[I_INPUT]
    has_tire = idx[I_HAS_TIRE]
    b = userdata[idx[I_BLOCK]:idx[I_BLOCK] + cb.BLOCK]
    w = b[cb.B_W:]
    dt = c[C_DT]
    kt, ct, delta0 = c[C_KT], c[C_CT], c[C_DELTA0]
    hydraulic = idx[I_HYDRAULIC] == 1
    p_vap = carr[0].p_vap
    nv = len(qvel)
    v0, z, vz0, vz1 = scratch[0, :nv], scratch[1], scratch[2], scratch[3]
    k = int(state[2])
    for n in range(n0, n1):
        z_road, v_road = zr[n], vr[n]
        in_contact = False
        if has_tire:
            in_contact = kt * (z_road - qpos[qw] + delta0) + ct * (v_road - qvel[qw]) > 0.0
            if in_contact:
                ctrl[ai] = kt * (z_road + delta0) + ct * v_road - c[C_TIRE_E] * qvel[qw]
                ctrl[idx[I_TIRE_K]] = -kt
                ctrl[idx[I_TIRE_C]] = -c[C_TIRE_I]
            else:
                ctrl[ai] = ctrl[idx[I_TIRE_K]] = ctrl[idx[I_TIRE_C]] = 0.0
        else:
            ctrl[ai] = c[C_KD] * z_road + c[C_CD] * v_road
        for i in range(nv):
            v0[i] = qvel[i]
        _matvec(explicit, v0, qfrc)
        record = n % every == 0
        if record:
            _matvec(heights, qpos, z)
        mj_step(mp, dp)
        if b[cb.B_STATUS] != cb.LIVE:
            state[2] = k
            state[3] = b[cb.B_X]
            return BOTTOMED if b[cb.B_STATUS] == cb.BOTTOMED else SOLVER, n
        # Diverging: non-finite, or speeds and excursions no vehicle reaches
        # (caught before MuJoCo's own bad-acceleration check resets the state).
        for j in range(nv):
            if not (abs(qvel[j]) < MAX_SPEED and abs(qpos[j]) < MAX_EXCURSION):
                state[2] = k
                state[3] = b[cb.B_X]
                return DIVERGED, n
        x, v, v1 = b[cb.B_X], b[cb.B_V], qvel[qs]
        f_applied = b[cb.B_F0] + 0.5 * b[cb.B_C] * (v1 - v)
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
    """The recorded rows as named columns (``cavitating`` boolean)."""
    columns = {name: rows[:, i].copy() for i, name in enumerate(COLUMNS)}
    columns['cavitating'] = columns['cavitating'] > 0.5
    return columns


def run_loop(vehicle: Vehicle, damper, zr: np.ndarray, vr: np.ndarray, dt: float,
             every: int = 1, *, progress: bool = False, on_chunk=None,
             should_stop=None) -> Record:
    """Step the vehicle over the road heights ``zr`` and rates ``vr`` (one per step).

    The loop runs in chunks of ``CHUNK_STEPS`` steps (tens of milliseconds of
    wall time).

    Args:
      on_chunk: if given, called after each chunk with that chunk's samples,
        ``{column: 1-D array}`` for every column of ``COLUMNS``; the returned
        ``Record``'s columns are then empty, and memory does not grow with
        the duration.
      should_stop: if given, called after each chunk while steps remain; if
        it returns True the run stops, with ``failure`` ``Interrupted``.
    """
    m, explicit = trapezoidal_model(vehicle.model)
    plugin = DamperPlugin(m, {'damper': damper})
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    p = vehicle.params
    loads = vehicle.loads
    n_steps = len(zr)
    chunk = CHUNK_STEPS
    n_rows = (chunk + every - 1) // every + 1 if on_chunk else (n_steps + every - 1) // every
    rec = np.full((n_rows, len(COLUMNS)), np.nan)
    idx = np.zeros(8, dtype=np.int64)
    idx[[I_QW, I_QS, I_INPUT, I_TIRE_K, I_TIRE_C, I_HAS_TIRE, I_BLOCK, I_HYDRAULIC]] = (
        vehicle.q_wheel, vehicle.q_stroke, vehicle.act_input, vehicle.act_tire_k,
        vehicle.act_tire_c, vehicle.has_tire, plugin.blocks['damper'], damper.hydraulic)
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
    state = np.zeros(4)
    road = (np.ascontiguousarray(zr, dtype=float), np.ascontiguousarray(vr, dtype=float))
    carr = damper.constants
    mats = (vehicle.heights, explicit)
    scratch = np.zeros((4, max(m.nv, len(PARTS))))

    def io(data):
        return data.qpos, data.qvel, data.qfrc_applied, data.ctrl, data.userdata
    # Compile (or load from the cache) outside the timed loop, on a scratch copy.
    d2 = mujoco.MjData(m)
    _loop(m._address, d2._address, 0, 0, every, idx, c, io(d2), road, carr, mats,
          scratch.copy(), rec[:0], state.copy())
    failure = None
    n = 0
    with plugin.installed(), Progress(n_steps, 'simulating', enabled=progress) as bar:
        wall0 = time.perf_counter()
        while n < n_steps:
            status, n = _loop(m._address, d._address, n, min(n + chunk, n_steps), every, idx, c,
                              io(d), road, carr, mats, scratch, rec, state)
            if status == OK and d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                status = WARNED     # a backstop: reported at the end of the chunk
            if on_chunk is not None:
                on_chunk(_columns(rec[:int(state[2])]))
                state[2] = 0
            if status != OK:
                failure = SimulationError(n * dt, REASONS[status].format(
                    x=state[3], lo=c[C_LO], hi=c[C_HI]))
                break
            bar.update(n)
            if should_stop is not None and n < n_steps and should_stop():
                failure = Interrupted(n * dt)
                break
        wall = time.perf_counter() - wall0
    columns = _columns(rec[:int(state[2])])
    return Record(columns, dt, dt * every, n_steps if failure is None else n, wall, failure,
                  static={'tire_N': loads.tire_N, 'damper_N': damper.static_force(),
                          'spring_N': loads.spring_N, 'washers_N': loads.washers_N},
                  damper_energy_J=float(state[1]))
