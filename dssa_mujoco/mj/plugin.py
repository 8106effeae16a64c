"""The damper in any MuJoCo model: the engine plugin ``dssa.damper`` and its
Python front, ``DamperPlugin``.

A model declares its dampers (``docs/plugin.md``)::

    <extension><plugin plugin="dssa.damper">
      <instance name="front_left"><config key="mode" value="dssa"/></instance>
    </plugin></extension>
    <actuator>
      <plugin name="fl_damper" plugin="dssa.damper" instance="front_left" joint="fl_susp"
              class="dssa"/>
    </actuator>

and MuJoCo runs them inside every ``mj_step``, with each ``MjData``'s state
in its ``plugin_state``.  ``DamperPlugin.prepare`` adds the same to an
``MjSpec`` from Python::

    spec = mujoco.MjSpec.from_file('my_car.xml')
    DamperPlugin.prepare(spec, {'front_left': 'dssa', 'front_right': 'passive'})
    model = spec.compile()
    plugin = DamperPlugin(model)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    plugin.read(data)['front_left']['force_N']

Each damper actuator's transmission (a slide or hinge joint, or a fixed
tendon) is the damper's stroke, extension positive, from its length in the
ride pose.  Over each step the actuator applies the damper's force by the
trapezoidal rule, ``(F_n + F_pred) / 2 + (c / 2) (v' - v)``: the explicit part
is the actuator's force, the tangent ``-c/2`` its ``ctrl``, which MuJoCo's
``implicitfast`` and ``implicit`` integrators take implicitly through the
actuator's affine gain ``gainprm = (0, 0, 1)``.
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
from ..damper import damper_keys
from ..damper.damper_params import MODES, DamperParams
from ..damper.dampers import TABLE, Damper, make_damper
from ..damper.end_stops import plugin_config as stop_config
from ..errors import InputError
from . import library
from .status import Status, message

INSTANCE_PREFIX = 'dssa:'           # the plugin instance of actuator NAME is 'dssa:NAME'
DEFAULT_CLASS = 'dssa_damper'       # the MJCF default class of the damper actuators
INTEGRATORS = (int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
               int(mujoco.mjtIntegrator.mjINT_IMPLICIT))
READ_KEYS = ('stroke_m', 'vel_mps', 'force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa',
             'cavitating')
# A damper's block of plugin_state (dssa_plugin.c), the workspace last.
B_LIVE, B_T, B_X, B_V, B_F0, B_C, B_FORCE, B_STATUS, B_STOP, B_STOP_C = range(10)
B_W = 10
# Config keys of the end stops (dssa_plugin.c): not part of the damper.
STOP_PREFIXES = ('bump_stop.', 'rebound_stop.')
# Values of B_STATUS: status.Status (OK while the damper works).

_ACT = mujoco.mjtObj.mjOBJ_ACTUATOR


def damper_of(config, name: str) -> Damper:
    """A damper from a mode name, a ``[damper]`` table, a TOML file, a
    ``DamperParams`` or a ``Damper``."""
    if isinstance(config, Damper):
        return config
    if isinstance(config, DamperParams):
        return make_damper(config)
    base_dir = None
    if isinstance(config, (str, PathLike)) and str(config) in MODES:
        table = {'mode': str(config)}
    elif isinstance(config, str) and not config.endswith('.toml'):
        raise InputError(f'damper {name!r}: mode {config!r} is not a damper mode '
                         f'({", ".join(MODES)}) nor a .toml file')
    elif isinstance(config, (str, PathLike)):
        path = Path(config)
        try:
            with open(path, 'rb') as f:
                table = tomllib.load(f).get('damper')
        except OSError as e:
            raise InputError(f'{path}: cannot read damper file: {e.strerror}') from None
        except tomllib.TOMLDecodeError as e:
            raise InputError(f'{path}: TOML syntax: {e}') from None
        if table is None:
            raise InputError(f'{path}: has no [damper] table (damper {name!r})')
        base_dir = path.parent
    elif isinstance(config, Mapping):
        table = dict(config)
    else:
        raise ValueError(f'{name!r}: a damper is a mode name ({", ".join(MODES)}), a [damper] '
                         f'table, a TOML file or a DamperParams, not {config!r}')
    p = P.load(DamperParams, table, where='damper', source=f'damper {name!r}')
    return make_damper(p, base_dir=base_dir)


def _compiled_damper(config: dict[str, str], name: str) -> Damper:
    """The damper of a plugin instance's configuration."""
    compiled = damper_keys.from_config(config, f'dssa.damper instance of {name!r}')
    if compiled.mode != 'table':
        return make_damper(compiled)
    # a table from the model: its points are in the configuration
    tv = [float(v) for v in config['table.vel_mps'].split()]
    tf = [float(v) for v in config['table.force_N'].split()]
    return Damper('table', 3, table=(tv, tf), params=compiled.table, source=compiled)


def plugin_config(damper: Damper) -> dict[str, str]:
    """The engine plugin's configuration of a damper (``damper_keys.config``;
    a table damper carries its points)."""
    config = damper_keys.config(damper.source or DamperParams(mode=damper.mode))
    config['mode'] = damper.mode
    if damper.kind == TABLE:   # the points themselves, no file path
        config['table.vel_mps'] = ' '.join(repr(float(v)) for v in damper.tv)
        config['table.force_N'] = ' '.join(repr(float(f)) for f in damper.tf)
    return config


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


def _set_damper_actuator(act) -> None:
    """A plugin actuator whose ctrl is its velocity derivative (the tangent)."""
    act.dyntype = mujoco.mjtDyn.mjDYN_NONE
    act.gaintype = mujoco.mjtGain.mjGAIN_AFFINE
    act.gainprm = np.zeros(len(act.gainprm))
    act.gainprm[2] = 1.0
    act.biastype = mujoco.mjtBias.mjBIAS_NONE
    act.biasprm = np.zeros(len(act.biasprm))
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    act.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE


class DamperPlugin:
    """The ``dssa.damper`` dampers of one compiled model, read from Python.

    Args:
      model: a model whose actuators are ``dssa.damper`` plugin actuators
        (declared in its MJCF, or added by ``DamperPlugin.prepare``).
      dampers: optional, actuator name -> damper (as ``prepare`` takes them):
        each is checked against what the model was compiled with, and only
        these are read; default: every damper of the model.
      ride_keyframe: optional; checked against the instances' ride pose.

    Raises:
      ValueError: a name that is not a damper actuator, a damper that is not
        the one compiled in, an integrator other than ``implicitfast`` or
        ``implicit``.
    """

    def __init__(self, model: mujoco.MjModel, dampers: Mapping | None = None, *,
                 ride_keyframe: str | None = None):
        library.load()
        if int(model.opt.integrator) not in INTEGRATORS:
            raise ValueError(
                f'integrator {mujoco.mjtIntegrator(model.opt.integrator).name}: the damper '
                'needs implicitfast or implicit (its tangent is applied implicitly; RK4 and '
                'Euler would call it several times a step or treat it explicitly)')
        self.model = model
        slot = library.slot()
        found: dict[str, tuple[int, int, int]] = {}    # name -> (actuator, instance, block)
        count: dict[int, int] = {}
        for a in range(model.nu):
            inst = int(model.actuator_plugin[a])
            if inst < 0 or int(model.plugin[inst]) != slot:
                continue
            j = count.get(inst, 0)
            count[inst] = j + 1
            name = mujoco.mj_id2name(model, _ACT, a) or f'actuator {a}'
            found[name] = (a, inst, j)
        if dampers is None:
            names = list(found)
        elif isinstance(dampers, Mapping):
            names = list(dampers)
        else:
            raise ValueError('dampers: a mapping of actuator names to dampers, or None')
        if not names:
            raise ValueError('the model has no dssa.damper actuators: declare them in the MJCF '
                             'or call DamperPlugin.prepare(spec, {actuator: damper}) before '
                             'compiling')
        self.names = names
        self.actuators: dict[str, int] = {}
        self.dampers: dict[str, Damper] = {}
        self.blocks: dict[str, int] = {}
        self.rows: dict[str, np.ndarray] = {}
        self.configs: dict[str, dict[str, str]] = {}
        block = library.block_size()
        for name in names:
            if name not in found:
                act = mujoco.mj_name2id(model, _ACT, name)
                known = ', '.join(found) or 'none'
                why = ('is not an actuator of the model' if act < 0 else
                       'is not a dssa.damper plugin actuator')
                raise ValueError(f'{name!r} {why} (its damper actuators: {known}); call '
                                 'DamperPlugin.prepare(spec, {name: damper}) before compiling')
            a, inst, j = found[name]
            config = library.instance_config(model, inst)
            if dampers is not None and dampers[name] is not None:
                # the damper given, if it is the one compiled in (no need to read it back)
                damper = damper_of(dampers[name], name)
                have = {k: v for k, v in config.items()
                        if k != 'ride_keyframe' and not k.startswith(STOP_PREFIXES)}
                if plugin_config(damper) != have:
                    raise ValueError(
                        f'actuator {name!r}: the model was compiled with another damper '
                        f'({have.get("mode", "dssa")}); the damper is part of the model: pass '
                        'it to DamperPlugin.prepare(spec, {name: damper}) before compiling')
            else:
                damper = _compiled_damper(config, name)
            if ride_keyframe is not None and config.get('ride_keyframe') != ride_keyframe:
                raise ValueError(f'actuator {name!r}: its ride pose is '
                                 f'{config.get("ride_keyframe", "qpos0")!r}, not '
                                 f'{ride_keyframe!r}; pass ride_keyframe to prepare')
            self.actuators[name] = a
            self.dampers[name] = damper
            self.configs[name] = config
            self.blocks[name] = int(model.plugin_stateadr[inst]) + block * j
            self.rows[name] = _velocity_row(model, a, name)
        self.block_size = block

    @staticmethod
    def prepare(spec: mujoco.MjSpec, dampers, *, ride_keyframe: str | None = None,
                end_stops=None) -> None:
        """Make actuators of ``spec`` carry dampers: each becomes a ``dssa.damper``
        plugin actuator (its transmission and gear kept) of its own instance
        ``dssa:NAME``, configured with the damper.

        Args:
          dampers: actuator name -> damper (a mode name, a ``[damper]`` table,
            a TOML file, a ``DamperParams`` or a ``Damper``); a list of names
            gives each the default DSSA.
          ride_keyframe: the keyframe of the ride pose strokes are measured
            from (default: ``qpos0``).
          end_stops: actuator name -> ``end_stops.EndStopParams``: the bump
            and rebound stops the plugin applies with that damper (default:
            none).
        """
        library.load()
        if not isinstance(dampers, Mapping):
            dampers = {name: 'dssa' for name in dampers}
        if ride_keyframe is not None and spec.key(ride_keyframe) is None:
            raise ValueError(f'ride_keyframe {ride_keyframe!r} is not a keyframe of the spec')
        spec.activate_plugin(library.PLUGIN_NAME)
        # The class that keeps the affine gain when the spec is written as MJCF
        # (MuJoCo writes no gain attributes for a plugin actuator).
        cls = spec.find_default(DEFAULT_CLASS) or spec.add_default(DEFAULT_CLASS, spec.default)
        _set_damper_actuator(cls.actuator)
        for name, config in dampers.items():
            act = spec.actuator(name)
            if act is None:
                raise ValueError(f'{name!r} is not an actuator of the spec')
            damper = damper_of(config, name)
            values = plugin_config(damper)
            if ride_keyframe is not None:
                values['ride_keyframe'] = ride_keyframe
            if end_stops is not None and end_stops.get(name) is not None:
                values.update(stop_config(end_stops[name]))
            instance = INSTANCE_PREFIX + name
            before = act.plugin.name if act.plugin.active else ''
            for old in {instance, before} - {''}:
                if spec.plugin(old) is not None and not any(
                        a.plugin.active and a.plugin.name == old
                        for a in spec.actuators if a.name != name):
                    spec.delete(spec.plugin(old))
            plugin = spec.add_plugin(name=instance, plugin_name=library.PLUGIN_NAME, active=True)
            plugin.config = values
            act.plugin.plugin_name = library.PLUGIN_NAME
            act.plugin.name = instance
            act.plugin.active = True
            act.classname = cls
            _set_damper_actuator(act)

    @contextlib.contextmanager
    def installed(self):
        """Kept for scripts of the control-callback era: MuJoCo runs the
        dampers inside ``mj_step`` whether or not this block is entered."""
        yield self

    def _check(self, data: mujoco.MjData) -> None:
        if data.signature != self.model.signature or data.plugin_state.size != \
                self.model.npluginstate:
            raise ValueError('this MjData belongs to another model than the DamperPlugin\'s')

    def _block(self, data: mujoco.MjData, name: str) -> np.ndarray:
        o = self.blocks[name]
        return data.plugin_state[o:o + self.block_size]

    def reset(self, data: mujoco.MjData) -> None:
        """Every damper restarts at rest at the data's stroke at its next step."""
        self._check(data)
        for name in self.names:
            self._block(data, name)[:] = 0.0

    def status(self, data: mujoco.MjData, name: str) -> str | None:
        """Why damper ``name`` stopped (None while it works)."""
        self._check(data)
        b = self._block(data, name)
        status = int(b[B_STATUS])
        if status not in (Status.BOTTOMED, Status.SOLVER):
            return None
        return message(Status(status), b[B_X], self.dampers[name].travel)

    def read(self, data: mujoco.MjData) -> dict[str, dict[str, float]]:
        """Each damper over the last step it took (from ``t - dt`` to ``t``).

        ``stroke_m`` at the step's start, ``vel_mps`` the mean stroke rate
        over it, ``force_N`` the force it applied (tension positive), the
        pressures at the step's start (NaN for non-hydraulic modes).
        """
        self._check(data)
        out = {}
        for name in self.names:
            b = self._block(data, name)
            damper = self.dampers[name]
            if b[B_LIVE] == 0.0:
                out[name] = dict.fromkeys(READ_KEYS, math.nan) | {'cavitating': False}
                continue
            v_end = float(self.rows[name] @ data.qvel)
            w = b[B_W:]
            p_c, p_r, p_a = damper.pressures(w)
            out[name] = {'stroke_m': float(b[B_X]),
                         'vel_mps': float(0.5 * (b[B_V] + v_end)),
                         'force_N': float(b[B_F0] + 0.5 * b[B_C] * (v_end - b[B_V])),
                         'p_comp_Pa': p_c, 'p_reb_Pa': p_r, 'p_res_Pa': p_a,
                         'cavitating': damper.cavitating(w)}
        return out
