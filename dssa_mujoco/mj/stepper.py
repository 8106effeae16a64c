"""One stepper for every vehicle: MuJoCo steps it, the road moves its corners.

A vehicle is a compiled model with ``dssa.damper`` actuators and corners;
each corner stands on a tire (a unilateral spring-damper to the road through
three actuators: force, stiffness, damping, set through their controls), is
driven through one input actuator (the rig's base), or stands on a post: a
mocap body that the road moves vertically, carrying the wheel through the
model's own contacts and tendons (``Base.POST``; the virtual post rig of
``vehicles.post_rig``).  ``Stepper`` runs the
compiled loop of ``_native/dssa_rig.c``: before each step it sets the road's
input and the explicit half of the linear elements' trapezoidal forces
(``trapezoidal_model``), calls ``mj_step`` (the dampers step inside it), and
records the raw state every ``every`` steps (MuJoCo's stage timers
suspended: ``timers``).  The vehicle turns those samples into its columns;
the shared ``MjModel`` is never written, and the loop runs without Python's
lock, so runs on threads step in parallel.

The step
--------
Every linear element (springs, mounts, bush, tire) steps by the trapezoidal
rule inside MuJoCo's ``implicitfast`` step and the damper by the mean of its
force at the two ends of the step, implicit in the end-of-step velocity
(``plugin``): second-order accurate, unconditionally stable for the linear
part.
"""

from __future__ import annotations

import copy
import ctypes
import enum
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from ..damper.hydraulics import W_CAV
from . import library, timers
from .plugin import B_W, DamperPlugin
from .status import Status

# The head of a damper's plugin-state block that a sample keeps (dssa_rig.c,
# B_RECORDED): its fields B_* and the workspace's W_PC .. W_CAV.
RECORDED_BLOCK = B_W + W_CAV + 1

NK = 8      # a corner's constants (dssa_rig.c K_*)
K_KT, K_CT, K_CT_I, K_CT_E, K_DELTA0, K_KD, K_CD, K_Z0 = range(NK)


class Base(enum.IntEnum):
    """What a corner stands on (dssa_rig.c C_*)."""

    TIRE = 0      # the project's tire: a unilateral spring-damper to the road
    INPUT = 1     # an input actuator driven by the road (the rig's base)
    POST = 2      # a mocap post the road moves; the model's contacts and tendons carry the wheel


@dataclass(frozen=True)
class Corner:
    """A corner of a vehicle on its road.

    ``damper``: the name of its damper actuator.  On a tire (``Base.TIRE``):
    ``actuators`` are the tire's (force, stiffness, damping) actuators,
    ``wheel_row`` gives the wheel's height ``wheel_row @ qpos`` (m); the
    tire's stiffness ``tire_k_N_per_m``, damping ``tire_c_Ns_per_m``, its
    trapezoidal split (``tire_c_implicit_Ns_per_m``,
    ``tire_c_explicit_Ns_per_m``) and its static deflection
    ``tire_deflection_m``.  Driven (``Base.INPUT``): ``actuators[0]`` is the
    input actuator, whose control is ``input_k_N_per_m z + input_c_Ns_per_m v``.
    On a post (``Base.POST``): ``actuators`` are (the post's mocap index, its
    body id, -1) and ``post_z0_m`` its height in the ride pose; the road's
    height is added to it before each step.
    """

    damper: str
    actuators: tuple[int, int, int]
    base: Base
    wheel_row: np.ndarray
    tire_k_N_per_m: float = 0.0
    tire_c_Ns_per_m: float = 0.0
    tire_c_implicit_Ns_per_m: float = 0.0
    tire_c_explicit_Ns_per_m: float = 0.0
    tire_deflection_m: float = 0.0
    input_k_N_per_m: float = 0.0
    input_c_Ns_per_m: float = 0.0
    post_z0_m: float = 0.0

    def constants(self) -> list[float]:
        return [self.tire_k_N_per_m, self.tire_c_Ns_per_m, self.tire_c_implicit_Ns_per_m,
                self.tire_c_explicit_Ns_per_m, self.tire_deflection_m, self.input_k_N_per_m,
                self.input_c_Ns_per_m, self.post_z0_m]


class _SparseRows(ctypes.Structure):
    _fields_ = [('start', ctypes.c_void_p), ('index', ctypes.c_void_p),
                ('value', ctypes.c_void_p)]


class _Rig(ctypes.Structure):
    _fields_ = [('ncorner', ctypes.c_int64), ('every', ctypes.c_int64),
                ('nsteps', ctypes.c_int64), ('explicit', _SparseRows)] + [
        (name, ctypes.c_void_p) for name in ('act', 'type', 'k')] + [
        ('wheel', _SparseRows), ('stroke', _SparseRows)] + [
        (name, ctypes.c_void_p) for name in ('block', 'zr', 'vr')] + [
        ('nsite', ctypes.c_int64), ('site', ctypes.c_void_p), ('site_z0', ctypes.c_void_p),
        ('nrow', ctypes.c_int64), ('rows', _SparseRows)]


@dataclass(frozen=True)
class SparseRows:
    """The non-zero entries of a matrix's rows, in the order of the columns
    (``dssa_rig.c`` ``sparse_rows``): row ``i`` has ``value[k]`` in column
    ``index[k]`` for ``k`` in ``start[i] .. start[i+1]-1``.  Products with it
    equal the dense rows' bit for bit on finite vectors."""

    start: np.ndarray    # (rows + 1,) int64
    index: np.ndarray    # (entries,) int64
    value: np.ndarray    # (entries,) float

    @classmethod
    def of(cls, matrix: np.ndarray) -> SparseRows:
        a = np.asarray(matrix, dtype=float)
        rows, cols = np.nonzero(a)
        start = np.searchsorted(rows, np.arange(a.shape[0] + 1)).astype(np.int64)
        return cls(start, cols.astype(np.int64), np.ascontiguousarray(a[rows, cols]))

    def struct(self) -> _SparseRows:
        return _SparseRows(self.start.ctypes.data, self.index.ctypes.data,
                           self.value.ctypes.data)


def _declare(lib) -> None:
    lib.dssa_rig_recorded_block.restype = ctypes.c_int64
    lib.dssa_rig_recorded_block.argtypes = []
    if lib.dssa_rig_recorded_block() != RECORDED_BLOCK:
        raise RuntimeError(f'the compiled loop records {lib.dssa_rig_recorded_block()} numbers '
                           f'of a damper\'s block, this package reads {RECORDED_BLOCK}: '
                           'rebuild it (pip install -e .)')
    lib.dssa_rig_sample_size.restype = ctypes.c_int64
    lib.dssa_rig_sample_size.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.dssa_rig_run.restype = ctypes.c_int
    p64 = ctypes.POINTER(ctypes.c_int64)
    lib.dssa_rig_run.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                                 ctypes.c_int64, ctypes.c_int64, ctypes.c_void_p,
                                 ctypes.c_int64, p64, ctypes.c_void_p, p64, p64]
    lib.dssa_post_load.restype = ctypes.c_double
    lib.dssa_post_load.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]


def post_load(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> float:
    """The vertical load (N, downward positive) that ``body`` carries from the
    model's contacts and from the springs and dampers of the spatial tendons
    ending at one of its sites, at the positions of the last ``mj_forward``
    (``dssa_rig.c``)."""
    lib = library.load()
    _declare(lib)
    return float(lib.dssa_post_load(model._address, data._address, int(body)))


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


@dataclass
class Samples:
    """Raw samples of a run of steps, one row per sample.

    ``qpos`` and ``qvel0`` at the step's start, ``qvel1`` at its end; per
    corner ``tire_ctrl`` (the tire's force control; on a post the vertical
    load the post carries, N), ``contact``, ``stroke_rate1`` (the damper's
    stroke rate after the step, m/s) and ``block`` (the head of the damper's
    plugin-state block after the step: the fields ``plugin.B_*`` and the
    workspace's ``hydraulics.W_PC`` to ``W_CAV``, all the columns read); per recorded
    site ``site_z`` (its height from the ride pose, m) and its vertical
    velocity before and after the step, ``site_vz0`` and ``site_vz1`` (m/s);
    per row ``r`` of the stepper's linear outputs ``row_q`` (``r @ qpos``,
    NaN where ``nq != nv``), ``row_v0`` and ``row_v1`` (``r @ qvel`` before
    and after the step), computed in the loop.  The arrays are views of the
    stepper's buffer, which its next run overwrites (``Stepper.keep``).
    """

    qpos: np.ndarray
    qvel0: np.ndarray
    qvel1: np.ndarray
    tire_ctrl: np.ndarray      # (samples, corners)
    contact: np.ndarray        # (samples, corners), bool
    stroke_rate1: np.ndarray   # (samples, corners): the damper's stroke rate after the step
    block: np.ndarray          # (samples, corners, RECORDED_BLOCK)
    site_z: np.ndarray         # (samples, sites)
    site_vz0: np.ndarray
    site_vz1: np.ndarray
    row_q: np.ndarray          # (samples, rows)
    row_v0: np.ndarray
    row_v1: np.ndarray

    def __len__(self) -> int:
        return len(self.qpos)


class Stepper:
    """The compiled loop of a vehicle on its road (``_native/dssa_rig.c``).

    Args:
      model: the vehicle's model after ``trapezoidal_model``, with its dampers.
      explicit: that function's matrix ``E``.
      corners: the vehicle's corners.
      zr, vr: road height (m) and rate (m/s) under each corner at each step,
        shape (corners, steps).
      every: steps between samples.
      chunk: the most steps of one ``run``.
      sites: ids of sites whose height and vertical velocity are recorded,
        with their heights in the ride pose ``site_z0_m``.
      dampers: optional, damper actuator name -> the damper it was compiled
        with (checked; spares reading it back from the model).
      rows: optional (rows, nv): linear outputs recorded with each sample,
        e.g. the heights of the model's parts (``Samples.row_*``).  In the
        loop they cost nothing to speak of; a NumPy product of a chunk would
        wake OpenBLAS's threads, which then spin on every core.
    """

    def __init__(self, model: mujoco.MjModel, explicit: np.ndarray, corners: list[Corner],
                 zr: np.ndarray, vr: np.ndarray, every: int, chunk: int, *,
                 sites: tuple[int, ...] = (), site_z0_m: tuple[float, ...] = (),
                 dampers: Mapping | None = None, rows: np.ndarray | None = None):
        lib = library.load()
        _declare(lib)
        self.lib = lib
        self.model = model
        known = dampers or {}
        self.plugin = DamperPlugin(model, {c.damper: known.get(c.damper) for c in corners})
        nv = model.nv
        self.corners = corners
        explicit = np.asarray(explicit, dtype=float)
        if explicit.shape != (nv, nv):
            raise ValueError(f'explicit matrix of shape {explicit.shape}: ({nv}, {nv}) expected')
        self._explicit = SparseRows.of(explicit)
        self._act = np.array([c.actuators for c in corners], dtype=np.int64)
        self._type = np.array([int(c.base) for c in corners], dtype=np.int64)
        self._k = np.array([c.constants() for c in corners], dtype=float)
        self._wheel = SparseRows.of(np.array(
            [np.broadcast_to(c.wheel_row, (nv,)) for c in corners], dtype=float).reshape(-1, nv))
        self._stroke = SparseRows.of(np.array(
            [self.plugin.rows[c.damper] for c in corners], dtype=float).reshape(-1, nv))
        self._block = np.array([self.plugin.blocks[c.damper] for c in corners], dtype=np.int64)
        self._zr = np.ascontiguousarray(np.atleast_2d(zr), dtype=float)
        self._vr = np.ascontiguousarray(np.atleast_2d(vr), dtype=float)
        if self._zr.shape != (len(corners), self._zr.shape[1]) or self._vr.shape != self._zr.shape:
            raise ValueError(f'road arrays of shape {self._zr.shape} for {len(corners)} corners')
        self.nsteps = self._zr.shape[1]
        self.every = every
        if len(sites) != len(site_z0_m):
            raise ValueError(f'{len(sites)} sites and {len(site_z0_m)} ride heights')
        self._site = np.array(sites, dtype=np.int64).reshape(-1)
        self._site_z0 = np.array(site_z0_m, dtype=float).reshape(-1)
        rows = np.zeros((0, nv)) if rows is None else np.asarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != nv:
            raise ValueError(f'rows of shape {rows.shape}: (rows, nv = {nv}) expected')
        self._nrow = len(rows)
        self._rows = SparseRows.of(rows)
        self.rig = _Rig(len(corners), every, self.nsteps, self._explicit.struct(),
                        *(a.ctypes.data for a in (self._act, self._type, self._k)),
                        self._wheel.struct(), self._stroke.struct(),
                        *(a.ctypes.data for a in (self._block, self._zr, self._vr)),
                        len(sites), self._site.ctypes.data, self._site_z0.ctypes.data,
                        self._nrow, self._rows.struct())
        self.width = int(lib.dssa_rig_sample_size(model._address, ctypes.byref(self.rig)))
        # field by field: each field's samples contiguous (dssa_rig_run)
        self.rows = np.empty((self.width, (chunk + every - 1) // every + 1))
        self.energy_J = np.zeros(len(corners))

    def run(self, data: mujoco.MjData, n0: int, n1: int) -> tuple[Status, int, int, Samples]:
        """Steps ``n0 .. n1-1`` (at most ``chunk``): (status, the step it stopped
        at or n1, the corner whose damper stopped or -1, the samples).

        The samples are views of the stepper's buffer, valid until the next
        run (copy what is kept: ``keep``)."""
        cap = self.rows.shape[1]
        if n1 - n0 > (cap - 1) * self.every:
            raise ValueError(f'at most {(cap - 1) * self.every} steps per run')
        if not 0 <= n0 <= n1 <= self.nsteps:
            raise ValueError(f'steps {n0}..{n1} outside the road of {self.nsteps} steps')
        nrec, stop, corner = ctypes.c_int64(0), ctypes.c_int64(0), ctypes.c_int64(-1)
        with timers.suspended():    # MuJoCo's stage timers: a fifth of a small car's step
            status = self.lib.dssa_rig_run(self.model._address, data._address,
                                           ctypes.byref(self.rig), n0, n1, self.rows.ctypes.data,
                                           cap, ctypes.byref(nrec), self.energy_J.ctypes.data,
                                           ctypes.byref(stop), ctypes.byref(corner))
        return Status(status), stop.value, corner.value, self.samples(nrec.value)

    def keep(self, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``columns`` with those that are views of the buffer copied (the next
        run overwrites the buffer; the others are left as they are)."""
        return {k: v.copy() if np.may_share_memory(v, self.rows) else v
                for k, v in columns.items()}

    def samples(self, n: int) -> Samples:
        m, nc, ns, nr = self.model, len(self.corners), len(self._site), self._nrow
        rows = self.rows[:, :n].T    # views (samples x fields): the next run overwrites them
        start, end = m.nq + 2 * m.nv, self.width - 3 * (ns + nr)
        per = self.rows[start:end, :n].reshape(nc, 3 + RECORDED_BLOCK, n).transpose(2, 0, 1)
        site = self.rows[end:end + 3 * ns, :n].reshape(ns, 3, n).transpose(2, 0, 1)
        out = self.rows[end + 3 * ns:, :n].reshape(nr, 3, n).transpose(2, 0, 1)
        return Samples(qpos=rows[:, :m.nq], qvel0=rows[:, m.nq:m.nq + m.nv],
                       qvel1=rows[:, m.nq + m.nv:m.nq + 2 * m.nv], tire_ctrl=per[:, :, 0],
                       contact=per[:, :, 1] > 0.5, stroke_rate1=per[:, :, 2],
                       block=per[:, :, 3:], site_z=site[:, :, 0],
                       site_vz0=site[:, :, 1], site_vz1=site[:, :, 2], row_q=out[:, :, 0],
                       row_v0=out[:, :, 1], row_v1=out[:, :, 2])
