"""The damper in any MuJoCo model: ``DamperPlugin``, a control callback.

Usage (``docs/plugin.md``)::

    spec = mujoco.MjSpec.from_file('my_car.xml')
    DamperPlugin.prepare(spec, ['front_left', 'front_right'])
    model = spec.compile()
    plugin = DamperPlugin(model, {'front_left': 'dssa', 'front_right': 'passive'})
    data = mujoco.MjData(model)
    with plugin.installed():
        mujoco.mj_step(model, data)
    plugin.read(data)['front_left']['force_N']

Each named actuator's transmission (a slide or hinge joint, or a fixed
tendon) is a damper's stroke, extension positive, measured from its length
in the ride pose.  Over each step the actuator applies the damper's force by
the trapezoidal rule, ``(F_n + F_pred) / 2 + (c / 2) (v' - v)``, with
``c = dF_pred/dv`` taken implicitly at the end-of-step stroke rate ``v'``
through a companion actuator ``gaintype="affine" gainprm="0 0 1"`` on the
same transmission whose ``ctrl`` is ``-c / 2`` (its force ``ctrl * v`` is
what MuJoCo's ``implicitfast`` and ``implicit`` integrators treat
implicitly).  The force is ``ctrl`` of the named actuator and the tangent
``ctrl`` of its companion, both per ``MjData``; the model is never written.

Each damper's state lives in ``data.userdata`` (a block per damper, added
by ``prepare``), so it belongs to its ``MjData``: ``mj_copyData``,
``mj_getState``/``mj_setState`` with ``mjSTATE_USERDATA`` and
``mujoco.rollout``'s per-thread data carry it, and no two threads share it.
"""

from __future__ import annotations

import contextlib
import math
import tomllib
from collections.abc import Mapping
from os import PathLike
from pathlib import Path

import mujoco
import numpy as np

from .. import params as P
from ..damper.damper_params import MODES, DamperParams
from ..damper.dampers import Damper, make_damper
from . import _callback as cb

TANGENT_SUFFIX = ':dssa_tangent'    # the companion actuator of actuator NAME
BLOCK_PREFIX = 'dssa_damper:'       # custom numeric: NAME's block offset in userdata
INTEGRATORS = (int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
               int(mujoco.mjtIntegrator.mjINT_IMPLICIT))
READ_KEYS = ('stroke_m', 'vel_mps', 'force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa',
             'cavitating')

_ACT = mujoco.mjtObj.mjOBJ_ACTUATOR


def _is(value, enum) -> bool:
    return int(value) == int(enum)


def _damper(config, name: str) -> Damper:
    """A damper from a mode name, a ``[damper]`` table, a TOML file or a ``Damper``."""
    if isinstance(config, Damper):
        return config
    base_dir = None
    if isinstance(config, (str, PathLike)) and str(config) in MODES:
        table = {'mode': str(config)}
    elif isinstance(config, (str, PathLike)):
        path = Path(config)
        with open(path, 'rb') as f:
            table = tomllib.load(f).get('damper')
        if table is None:
            raise ValueError(f'{name!r}: {path} has no [damper] table')
        base_dir = path.parent
    elif isinstance(config, Mapping):
        table = dict(config)
    else:
        raise ValueError(f'{name!r}: a damper is a mode name ({", ".join(MODES)}), a [damper] '
                         f'table or a TOML file, not {config!r}')
    p = P.load(DamperParams, table, where='damper', source=f'damper {name!r}')
    return make_damper(p, base_dir=base_dir)


def _velocity_row(m: mujoco.MjModel, act: int, name: str) -> np.ndarray:
    """``J`` with actuator rate ``J @ qvel``: the actuator's length must be a
    fixed linear function of the joint coordinates (a slide or hinge joint,
    or a fixed tendon)."""
    row = np.zeros(m.nv)
    gear = float(m.actuator_gear[act, 0])
    trn, target = int(m.actuator_trntype[act]), int(m.actuator_trnid[act, 0])
    scalar = (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))
    if trn == mujoco.mjtTrn.mjTRN_JOINT and int(m.jnt_type[target]) in scalar:
        row[m.jnt_dofadr[target]] = gear
        return row
    if trn == mujoco.mjtTrn.mjTRN_TENDON:
        adr, num = m.tendon_adr[target], m.tendon_num[target]
        if all(int(m.wrap_type[i]) == mujoco.mjtWrap.mjWRAP_JOINT for i in range(adr, adr + num)):
            for i in range(adr, adr + num):
                row[m.jnt_dofadr[m.wrap_objid[i]]] += gear * m.wrap_prm[i]
            return row
        raise ValueError(f'actuator {name!r}: its tendon is spatial; a damper needs a scalar '
                         'length: a slide or hinge joint or a fixed tendon')
    what = mujoco.mjtTrn(trn).name
    if trn == mujoco.mjtTrn.mjTRN_JOINT:
        what += f', a {mujoco.mjtJoint(m.jnt_type[target]).name} joint'
    raise ValueError(f'actuator {name!r}: its transmission ({what}) is not a scalar length; '
                     'a damper needs a slide or hinge joint or a fixed tendon')


class DamperPlugin:
    """Dampers on actuators of one compiled model, as MuJoCo's control callback.

    Args:
      model: compiled from a spec that ``DamperPlugin.prepare`` edited.
      dampers: actuator name -> damper: a mode name (``dssa``, ``passive``,
        ``soft``, ``hard``, ``linear``, ``piecewise``, ``table``) with
        default parameters, a ``[damper]`` table (dict), the path of a TOML
        file with a ``[damper]`` table, or a ``dampers.Damper``.
      ride_keyframe: name of the keyframe of the ride pose from which strokes
        are measured (default: the model's ``qpos0``).

    Raises:
      ValueError: a name that is not an actuator, a transmission that is not
        a scalar length, an integrator other than ``implicitfast`` or
        ``implicit``, or a model compiled without ``prepare``.
    """

    def __init__(self, model: mujoco.MjModel, dampers: Mapping, *,
                 ride_keyframe: str | None = None):
        if int(model.opt.integrator) not in INTEGRATORS:
            raise ValueError(
                f'integrator {mujoco.mjtIntegrator(model.opt.integrator).name}: the damper '
                'needs implicitfast or implicit (its tangent is applied implicitly; RK4 and '
                'Euler would call it several times a step or treat it explicitly)')
        if not dampers:
            raise ValueError('no dampers given')
        if getattr(model, 'nout', model.nu) != model.nu:
            raise ValueError('actuators with several force outputs are not supported')
        self.model = model
        self.names = list(dampers)
        ride = mujoco.MjData(model)
        if ride_keyframe is not None:
            key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, ride_keyframe)
            if key < 0:
                raise ValueError(f'ride_keyframe {ride_keyframe!r} is not a keyframe of the model')
            mujoco.mj_resetDataKeyframe(model, ride, key)
        mujoco.mj_fwdPosition(model, ride)
        self.dampers: dict[str, Damper] = {}
        self.actuators: dict[str, tuple[int, int]] = {}
        self.blocks: dict[str, int] = {}
        self.rows: dict[str, np.ndarray] = {}
        self.config = np.zeros(cb.H_SIZE + cb.D_SIZE * len(self.names))
        self.config[[cb.H_N, cb.H_DT, cb.H_NU, cb.H_NUSERDATA]] = (
            len(self.names), model.opt.timestep, model.nu, model.nuserdata)
        self._keep = []      # arrays whose addresses the configuration holds
        for i, name in enumerate(self.names):
            act = mujoco.mj_name2id(model, _ACT, name)
            if act < 0:
                known = [mujoco.mj_id2name(model, _ACT, a) for a in range(model.nu)]
                known = ', '.join(a for a in known if a and TANGENT_SUFFIX not in a)
                raise ValueError(f'{name!r} is not an actuator of the model (its actuators: '
                                 f'{known or "none"})')
            self.rows[name] = _velocity_row(model, act, name)
            tangent = mujoco.mj_name2id(model, _ACT, name + TANGENT_SUFFIX)
            numeric = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, BLOCK_PREFIX + name)
            plain = (tangent >= 0 and numeric >= 0
                     and _is(model.actuator_gaintype[act], mujoco.mjtGain.mjGAIN_FIXED)
                     and model.actuator_gainprm[act, 0] == 1.0
                     and _is(model.actuator_biastype[act], mujoco.mjtBias.mjBIAS_NONE)
                     and _is(model.actuator_gaintype[tangent], mujoco.mjtGain.mjGAIN_AFFINE)
                     and list(model.actuator_gainprm[tangent, :3]) == [0.0, 0.0, 1.0])
            if not plain:
                raise ValueError(f'actuator {name!r}: the model lacks what the damper needs '
                                 '(its tangent actuator and userdata block); call '
                                 'DamperPlugin.prepare(spec, names) before compiling')
            block = int(model.numeric_data[model.numeric_adr[numeric]])
            damper = _damper(dampers[name], name)
            self.dampers[name] = damper
            self.actuators[name] = (act, tangent)
            self.blocks[name] = block
            kind, carr, a, tv, tf = damper.kernel
            self._keep += [carr, a, tv, tf]
            r = self.config[cb.H_SIZE + i * cb.D_SIZE:cb.H_SIZE + (i + 1) * cb.D_SIZE]
            r[cb.D_ACT], r[cb.D_TANGENT], r[cb.D_BLOCK], r[cb.D_KIND] = act, tangent, block, kind
            r[cb.D_L0] = ride.actuator_length[act]
            r[cb.D_LO], r[cb.D_HI] = damper.travel
            r[cb.D_CARR] = carr.ctypes.data
            r[cb.D_A], r[cb.D_NA] = a.ctypes.data, len(a)
            r[cb.D_TV], r[cb.D_TF], r[cb.D_NT] = tv.ctypes.data, tf.ctypes.data, len(tv)

    @staticmethod
    def prepare(spec: mujoco.MjSpec, names) -> None:
        """Edit ``spec`` so that the actuators ``names`` can carry dampers.

        Each named actuator becomes a plain force actuator (gain 1, no bias,
        no dynamics, unlimited; its transmission and gear kept); a companion
        actuator ``NAME:dssa_tangent`` on the same transmission, with
        ``gaintype="affine" gainprm="0 0 1"``, carries the damper's implicit
        tangent; ``userdata`` grows by a block per damper, whose offset the
        custom numeric ``dssa_damper:NAME`` records.  Calling it again for
        a prepared name changes nothing.
        """
        for name in names:
            act = spec.actuator(name)
            if act is None:
                raise ValueError(f'{name!r} is not an actuator of the spec')
            if spec.numeric(BLOCK_PREFIX + name) is not None:
                continue
            for a in (act, spec.add_actuator()):
                a.dyntype = mujoco.mjtDyn.mjDYN_NONE
                a.biastype = mujoco.mjtBias.mjBIAS_NONE
                a.biasprm = np.zeros(len(a.biasprm))
                a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
                a.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
                a.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE
                if a is not act:
                    a.name = name + TANGENT_SUFFIX
                    a.trntype, a.target, a.gear = act.trntype, act.target, act.gear
                    a.gaintype = mujoco.mjtGain.mjGAIN_AFFINE
                    a.gainprm = np.zeros(len(a.gainprm))
                    a.gainprm[2] = 1.0
                else:
                    a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
                    a.gainprm = np.zeros(len(a.gainprm))
                    a.gainprm[0] = 1.0
            spec.add_numeric(name=BLOCK_PREFIX + name, data=[float(spec.nuserdata)])
            spec.nuserdata += cb.BLOCK

    @contextlib.contextmanager
    def installed(self):
        """MuJoCo's control callback serves this plugin's model inside the block.

        Other models are left alone; the callback that was installed before
        the first plugin comes back when the last one leaves.
        """
        s = cb.slot()
        slot = s.add(self.model._address, self.config)
        try:
            yield self
        finally:
            s.remove(slot)

    def _block(self, data: mujoco.MjData, name: str) -> np.ndarray:
        o = self.blocks[name]
        return data.userdata[o:o + cb.BLOCK]

    def reset(self, data: mujoco.MjData) -> None:
        """Every damper restarts at rest at the data's stroke at its next step."""
        for name in self.names:
            self._block(data, name)[:] = 0.0

    def status(self, data: mujoco.MjData, name: str) -> str | None:
        """Why damper ``name`` stopped (None while it works)."""
        b = self._block(data, name)
        lo, hi = self.dampers[name].travel
        return {cb.BOTTOMED: f'damper stroke {b[cb.B_X]:.4g} m is beyond its travel '
                             f'({lo:.3g} to {hi:.3g} m): the damper bottomed out',
                cb.SOLVER: f'the hydraulic pressure solve did not converge (stroke '
                           f'{b[cb.B_X]:.4g} m)'}.get(int(b[cb.B_STATUS]))

    def read(self, data: mujoco.MjData) -> dict[str, dict[str, float]]:
        """Each damper over the last step it took (from ``t - dt`` to ``t``).

        ``stroke_m`` at the step's start, ``vel_mps`` the mean stroke rate
        over it, ``force_N`` the force it applied (tension positive), the
        pressures at the step's start (NaN for non-hydraulic modes).
        """
        out = {}
        for name in self.names:
            b = self._block(data, name)
            damper = self.dampers[name]
            if b[cb.B_LIVE] == 0.0:
                out[name] = dict.fromkeys(READ_KEYS, math.nan) | {'cavitating': False}
                continue
            v_end = float(self.rows[name] @ data.qvel)
            w = b[cb.B_W:]
            p_c, p_r, p_a = damper.pressures(w)
            out[name] = {'stroke_m': float(b[cb.B_X]),
                         'vel_mps': float(0.5 * (b[cb.B_V] + v_end)),
                         'force_N': float(b[cb.B_F0] + 0.5 * b[cb.B_C] * (v_end - b[cb.B_V])),
                         'p_comp_Pa': p_c, 'p_reb_Pa': p_r, 'p_res_Pa': p_a,
                         'cavitating': damper.cavitating(w)}
        return out

