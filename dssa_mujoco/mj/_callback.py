"""MuJoCo's control callback slot, served by compiled damper code.

One native function serves every ``DamperPlugin`` of the process: MuJoCo
calls it as ``mjcb_control(m, d)`` inside ``mj_forward``/``mj_step``, after
the velocity stage (``actuator_length`` and ``actuator_velocity`` are
current) and before the actuator forces.  It looks the model's address up in
a small table of the installed plugins (``REGISTRY``) and, for a model it
knows, steps each damper's state kept in ``d->userdata`` and writes the two
controls that carry the damper's force; for any other model it does nothing.

Compiled (the default), the function is a numba ``cfunc`` handed to
``mujoco.set_mjcb_control`` as a ctypes function pointer, so MuJoCo calls it
directly, without Python's lock, from any thread (``mujoco.rollout``).  It
finds the registry through an external symbol that this module binds to
the registry's address at import, so the compiled function is cached on
disk like the rest.  Interpreted (``DSSA_NO_JIT=1``) the same ``dispatch``
runs as a Python callable.

The callback reads ``mjData`` fields by their byte offsets in the C struct,
found once per process by locating, in a probe ``mjData``, the values the
Python bindings expose (``field_offsets``) and checked on a second one.

Layouts
-------
``REGISTRY`` (int64): the ``mjData`` offsets ``R_*``, then ``MAX_PLUGINS``
slots of (model address, configuration address, configuration length).

A plugin's configuration (float64, integers and addresses stored exactly):
header ``H_*``, then one record ``D_*`` per damper.

A damper's block in ``userdata`` (float64, ``BLOCK`` values): ``B_*``, the
damper's workspace (``dampers`` module) last.
"""

from __future__ import annotations

import ctypes
import threading

import mujoco
import numpy as np

from .._jit import ENABLED, jit
from ..damper import hydraulics as hy
from ..damper.dampers import damper_step, rest_state

# Registry: mjData byte offsets, then the slots.
R_TIME, R_CTRL, R_LENGTH, R_VELOCITY, R_USERDATA = range(5)
R_SLOTS = 8
MAX_PLUGINS = 64
REGISTRY_SIZE = R_SLOTS + 3 * MAX_PLUGINS

# Configuration header, then per damper.
H_N, H_DT, H_NU, H_NUSERDATA = range(4)
H_SIZE = 4
(D_ACT, D_TANGENT, D_BLOCK, D_KIND, D_L0, D_LO, D_HI, D_CARR, D_A, D_NA, D_TV, D_TF,
 D_NT) = range(13)
D_SIZE = 13

# A damper's block in userdata.
B_LIVE, B_T, B_X, B_V, B_F0, B_C, B_FORCE, B_STATUS = range(8)
B_W = 8
BLOCK = B_W + hy.WORKSPACE
# Values of B_STATUS.
LIVE, BOTTOMED, SOLVER = 0, 1, 2


# The registry lives as long as the process; compiled code finds it through
# the symbol REGISTRY_SYMBOL, so the callback can be cached on disk.
REGISTRY = np.zeros(REGISTRY_SIZE, dtype=np.int64)
REGISTRY_SYMBOL = 'dssa_mujoco_control_registry'

if ENABLED:
    import llvmlite.binding
    from llvmlite import ir
    from numba import carray, cfunc, types
    from numba.core import cgutils
    from numba.extending import intrinsic

    llvmlite.binding.add_symbol(REGISTRY_SYMBOL, REGISTRY.ctypes.data)

    @intrinsic
    def _registry(typingctx):
        """The registry's address (the external symbol ``REGISTRY_SYMBOL``)."""
        def codegen(context, builder, signature, args):
            gv = cgutils.add_global_variable(builder.module, ir.IntType(64), REGISTRY_SYMBOL)
            gv.linkage = 'external'
            return builder.ptrtoint(gv, ir.IntType(64))
        return types.intp(), codegen

    @intrinsic
    def _pointer(typingctx, address):
        """An integer address as a ``void*``."""
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], cgutils.voidptr_t)
        return types.voidptr(address), codegen

    @jit
    def f64_at(address, n):
        """The ``n`` doubles at ``address``, as an array (no copy)."""
        return carray(_pointer(address), (n,), np.float64)

    @jit
    def i64_at(address, n):
        return carray(_pointer(address), (n,), np.int64)

    @jit
    def constants_at(address):
        """The hydraulic constants record at ``address``, as a 1-element array."""
        return carray(_pointer(address), (1,), hy.CONSTANTS)
else:
    def f64_at(address, n):
        return np.ctypeslib.as_array((ctypes.c_double * int(n)).from_address(int(address)))

    def i64_at(address, n):
        return np.ctypeslib.as_array((ctypes.c_int64 * int(n)).from_address(int(address)))

    def constants_at(address):
        raw = (ctypes.c_char * hy.CONSTANTS.itemsize).from_address(int(address))
        return np.frombuffer(raw, dtype=hy.CONSTANTS).view(np.recarray)


@jit
def tick(kind, carr, a, tv, tf, lo, hi, b, t, x, v, dt):
    """Bring one damper's block ``b`` to time ``t``; stroke ``x``, rate ``v``.

    Idempotent in ``t``: a second call at the same time changes nothing.
    One step later (``t`` in (t_last, t_last + 1.5 dt]) the step from the
    last stroke to ``x`` is committed and the next predicted
    (``dampers.damper_step``).  A block not yet live, or a time that went
    back or jumped, restarts the damper at rest at ``x``.  Beyond its travel
    or when its pressure solve fails the damper stops (status ``BOTTOMED`` or
    ``SOLVER``, no force) until it is restarted.
    """
    t_last = b[B_T]
    f_now = f_pred = dfdv = 0.0
    if b[B_LIVE] == 0.0 or t < t_last or t > t_last + 1.5 * dt:
        rest_state(kind, carr, b[B_W:], x)
        b[B_LIVE], b[B_X], b[B_STATUS] = 1.0, x, LIVE
    elif t == t_last:
        return
    b[B_T] = t
    if b[B_STATUS] == LIVE:
        if not (lo < x < hi):
            b[B_STATUS] = BOTTOMED
        else:
            f_now, f_pred, dfdv, ok = damper_step(kind, carr, b[B_W:], a, tv, tf, b[B_X], x, v,
                                                  dt)
            if not ok:
                b[B_STATUS] = SOLVER
    b[B_X], b[B_V] = x, v
    if b[B_STATUS] != LIVE:
        b[B_F0] = b[B_C] = b[B_FORCE] = 0.0
        return
    # The force over the coming step: the mean of its value now and at the
    # step's end, implicit in the end-of-step velocity (module simulation).
    b[B_F0], b[B_C], b[B_FORCE] = 0.5 * (f_now + f_pred), dfdv, f_now


@jit
def serve(cfg, d, reg):
    """Step the dampers of configuration ``cfg`` on the ``mjData`` at ``d``."""
    t = f64_at(d + reg[R_TIME], 1)[0]
    nu, nud = int(cfg[H_NU]), int(cfg[H_NUSERDATA])
    ctrl = f64_at(i64_at(d + reg[R_CTRL], 1)[0], nu)
    length = f64_at(i64_at(d + reg[R_LENGTH], 1)[0], nu)
    velocity = f64_at(i64_at(d + reg[R_VELOCITY], 1)[0], nu)
    userdata = f64_at(i64_at(d + reg[R_USERDATA], 1)[0], nud)
    dt = cfg[H_DT]
    for i in range(int(cfg[H_N])):
        r = cfg[H_SIZE + i * D_SIZE:H_SIZE + (i + 1) * D_SIZE]
        act, tangent, o = int(r[D_ACT]), int(r[D_TANGENT]), int(r[D_BLOCK])
        b = userdata[o:o + BLOCK]
        tick(int(r[D_KIND]), constants_at(int(r[D_CARR])), f64_at(int(r[D_A]), int(r[D_NA])),
             f64_at(int(r[D_TV]), int(r[D_NT])), f64_at(int(r[D_TF]), int(r[D_NT])),
             r[D_LO], r[D_HI], b, t, length[act] - r[D_L0], velocity[act], dt)
        # Actuator force = ctrl (the damper pushes the stroke apart, tension
        # positive) plus the tangent actuator's ctrl times the stroke rate,
        # which MuJoCo's implicit step takes at the step's end.
        ctrl[act] = -(b[B_F0] - 0.5 * b[B_C] * b[B_V])
        ctrl[tangent] = -0.5 * b[B_C]


@jit
def dispatch(reg_address, m, d):
    """The callback's body: serve model ``m`` if a plugin is installed for it."""
    reg = i64_at(reg_address, REGISTRY_SIZE)
    for s in range(MAX_PLUGINS):
        o = R_SLOTS + 3 * s
        if reg[o] == m:
            serve(f64_at(reg[o + 1], reg[o + 2]), d, reg)
            return


if ENABLED:
    @cfunc(types.void(types.intp, types.intp), nopython=True, cache=True)
    def control(m, d):
        """``mjcb_control``: MuJoCo calls it with the model's and data's addresses."""
        dispatch(_registry(), m, d)

    CALLBACK = ctypes.cast(control.address,
                           ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p))
else:
    def CALLBACK(m, d):
        dispatch(REGISTRY.ctypes.data, m._address, d._address)


PROBE_XML = """
<mujoco>
  <size nuserdata="3"/>
  <worldbody><body><joint name="j" type="slide"/>
    <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
  <actuator><motor joint="j"/><motor joint="j"/></actuator>
</mujoco>"""
POINTERS = {R_CTRL: 'ctrl', R_LENGTH: 'actuator_length', R_VELOCITY: 'actuator_velocity',
            R_USERDATA: 'userdata'}


def _find(d: mujoco.MjData, time_s: float) -> dict[int, int]:
    """Byte offsets in ``d``'s C struct of ``time`` and the ``POINTERS``.

    The struct is read up to its last field, ``signature``.  An empty array
    has the same address as the array after it, so of the fields holding
    an array's address the last is the array's own.
    """
    d.time = time_s
    want = {k: getattr(d, name).ctypes.data for k, name in POINTERS.items()}
    found: dict[int, int] = {}
    page, offset, end = 4096, 0, None
    while end is None and offset < 1 << 24:
        raw = ctypes.string_at(d._address + offset, page)
        words, values = np.frombuffer(raw, np.uint64), np.frombuffer(raw, np.float64)
        hit = np.flatnonzero(words == np.uint64(d.signature))
        last = int(hit[0]) if len(hit) else len(words)
        for k, value in want.items():
            hits = np.flatnonzero(words[:last] == np.uint64(value))
            if len(hits):
                found[k] = offset + 8 * int(hits[-1])
        hits = np.flatnonzero(values[:last] == time_s)
        if R_TIME not in found and len(hits):
            found[R_TIME] = offset + 8 * int(hits[0])
        if len(hit):
            end = offset + 8 * last
        offset += page
    return found


CHECK_XML = """
<mujoco>
  <size nuserdata="5"/>
  <worldbody><body><joint name="a" type="slide"/><joint name="b" type="hinge"/>
    <geom size="0.1" mass="1"/><site name="s"/></body></worldbody>
  <tendon><fixed name="t"><joint joint="a" coef="1"/></fixed></tendon>
  <actuator><motor joint="a"/><motor tendon="t"/><position joint="b"/></actuator>
  <sensor><jointpos joint="a"/></sensor>
</mujoco>"""


def field_offsets() -> dict[int, int]:
    """Offsets of the ``mjData`` fields the callback reads, checked on other data."""
    m = mujoco.MjModel.from_xml_string(PROBE_XML)
    found = _find(mujoco.MjData(m), 1234.5678912345)
    check = mujoco.MjData(mujoco.MjModel.from_xml_string(CHECK_XML))
    check.time = 8765.4321987654
    ok = len(found) == len(POINTERS) + 1
    for k, offset in found.items():
        raw = ctypes.string_at(check._address + offset, 8)
        ok &= (np.frombuffer(raw, np.float64)[0] == check.time if k == R_TIME else
               np.frombuffer(raw, np.uint64)[0] == getattr(check, POINTERS[k]).ctypes.data)
    if not ok:
        raise RuntimeError('cannot locate the fields of mjData that the damper callback reads '
                           f'(MuJoCo {mujoco.__version__})')
    return found


class Slot:
    """MuJoCo's ``mjcb_control``, shared by every installed plugin.

    The first plugin installed puts the damper callback in the slot and
    keeps what was there; the last one removed puts it back.  Thread-safe:
    runs on several threads may install and remove plugins at any time.
    """

    def __init__(self):
        self.registry = REGISTRY
        for k, offset in field_offsets().items():
            self.registry[k] = offset
        self.lock = threading.Lock()
        self.configs: dict[int, np.ndarray] = {}   # slot -> configuration kept alive
        self.previous = None

    def add(self, model_address: int, config: np.ndarray) -> int:
        with self.lock:
            if any(self.registry[R_SLOTS + 3 * s] == model_address for s in self.configs):
                raise ValueError('a DamperPlugin for this model is installed already')
            free = next((s for s in range(MAX_PLUGINS) if s not in self.configs), None)
            if free is None:
                raise RuntimeError(f'more than {MAX_PLUGINS} damper plugins installed at once')
            o = R_SLOTS + 3 * free
            self.configs[free] = config
            # The model address last: a callback never sees half a slot.
            self.registry[o + 1], self.registry[o + 2] = config.ctypes.data, len(config)
            self.registry[o] = model_address
            if len(self.configs) == 1:
                self.previous = mujoco.get_mjcb_control()
                mujoco.set_mjcb_control(CALLBACK)
            return free

    def remove(self, slot: int) -> None:
        with self.lock:
            self.registry[R_SLOTS + 3 * slot] = 0
            del self.configs[slot]
            if not self.configs:
                mujoco.set_mjcb_control(self.previous)
                self.previous = None


_slot: Slot | None = None
_slot_lock = threading.Lock()


def slot() -> Slot:
    """The process's callback slot (made on first use)."""
    global _slot
    with _slot_lock:
        if _slot is None:
            _slot = Slot()
        return _slot
