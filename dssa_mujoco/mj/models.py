"""MuJoCo models from ``models/*.xml``, with the scenario's parameters.

The MJCF files define the mechanism; ``build`` loads one with ``MjSpec``, sets
masses, stiffnesses, damping and the static preloads from the parameters,
prepares the actuator ``damper`` for the ``DamperPlugin`` and compiles it.
``Vehicle`` then answers questions about the compiled model by name, so the
simulation never indexes ``qpos`` by number.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from ..resources import model_path
from ..vehicles.vehicle import StaticLoads, VehicleParams, static_loads
from .plugin import DamperPlugin

BODY_MASS = {'wheel': 'wheel_mass_kg', 'tube': 'tube_mass_kg',
             'piston': 'piston_mass_kg', 'body': 'body_mass_kg'}


def set_tendon(spec, name, k, c, preload_N):
    """Set tendon ``name`` of ``spec``: stiffness ``k``, damping ``c``, and
    the spring length that makes its force ``preload_N`` at zero length."""
    t = spec.tendon(name)
    t.stiffness[0] = k
    t.damping[0] = c
    # Tendon spring force -k (L - L0) equals the preload at L = 0.
    length = preload_N / k
    t.springlength[:] = (length, length)


def load_spec(name: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(model_path(name)))


def plain_force_actuator(spec: mujoco.MjSpec, name: str) -> None:
    """Make the damper actuator ``name`` a plain force actuator (gain 1, force =
    ctrl) without the engine plugin: for a bench that applies a given force,
    or a baseline without the damper."""
    act = spec.actuator(name)
    if act.plugin.active:
        instance = spec.plugin(act.plugin.name)
        act.plugin.active = False
        if instance is not None and not any(a.plugin.active and a.plugin.name == instance.name
                                            for a in spec.actuators):
            spec.delete(instance)
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.gainprm[:3] = (1.0, 0.0, 0.0)
    act.biastype = mujoco.mjtBias.mjBIAS_NONE


def strip_to_mechanics(spec: mujoco.MjSpec) -> None:
    """Leave out what only draws or reports: geoms (none collide, inertias are
    explicit), sites, the drawn spatial tendon, sensors, textures, materials,
    lights and cameras; and skip collision and the constraint stage (there
    are no contacts).  The simulation reads its signals from the state; the
    renderer compiles the whole model.  (Compiling the textures alone took
    8 of the 9 ms of a build.)"""
    coil = [t for t in spec.tendons if t.name == 'coil']
    for group in (spec.sensors, spec.geoms, coil, spec.sites, spec.textures, spec.materials,
                  spec.lights, spec.cameras):
        for element in list(group):
            spec.delete(element)
    spec.option.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT
                                 | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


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
        DamperPlugin.prepare(spec, {'damper': damper})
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
