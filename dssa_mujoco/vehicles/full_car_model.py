"""The full car's MuJoCo model (``models/full_car.xml``) with a scenario's parameters.

``build`` sets masses, inertias, corner positions, stiffness, damping and the
static preloads of every corner from a ``FullCarParams``, in static
equilibrium on a flat road: each corner is the quarter car of its share of
the sprung weight (``FullCarParams.sprung_share_kg``), whose element forces
``vehicle.static_loads`` gives.  ``FullCar`` answers questions about the
compiled model by name.

Coordinates (``qpos``, all zero at the ride pose): ``heave`` (m), ``pitch``
(rad, nose down), ``roll`` (rad, left side up), then per corner ``mount``,
``stroke``, ``bush`` (m), each as in the quarter car.  At the ride pose a
point (x, y) of the body is at height ``heave - x pitch + y roll`` (the
small-angle kinematics of the hinges); a corner's piston is ``mount`` below
the body over it, its tube ``stroke`` below the piston, its wheel ``bush``
below the tube.  ``heights`` holds these maps as a matrix.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from ..mj.models import set_tendon, load_spec, plain_force_actuator, strip_to_mechanics
from .full_car_params import CORNERS, FullCarParams
from .vehicle import static_loads

BODY_DOFS = ('heave', 'pitch', 'roll')
CORNER_JOINTS = ('mount', 'stroke', 'bush')
# Rows of ``FullCar.heights`` per corner, and the whole body's after them.
CORNER_PARTS = ('wheel', 'tube', 'piston', 'body')
N_CORNER_ROWS = len(CORNERS) * len(CORNER_PARTS)
CG, DRIVER = N_CORNER_ROWS, N_CORNER_ROWS + 1


def corner_heights(v: FullCarParams, corner: str, nq: int, q: dict) -> np.ndarray:
    """Rows ``wheel, tube, piston, body`` over the corner: heights = rows @ qpos.

    ``q`` maps joint names to qpos addresses.
    """
    x, y = v.position(corner)
    rows = np.zeros((len(CORNER_PARTS), nq))
    body = np.zeros(nq)
    body[[q['heave'], q['pitch'], q['roll']]] = (1.0, -x, y)
    rows[3] = body
    below = body.copy()
    for part, joint in zip(('piston', 'tube', 'wheel'), CORNER_JOINTS):
        below[q[f'{corner}_{joint}']] = -1.0
        rows[CORNER_PARTS.index(part)] = below
    return rows


@functools.cache
def _mechanics_xml() -> str:
    """``full_car.xml`` stripped to its mechanics (``models.strip_to_mechanics``;
    the drawn coils first), as MJCF, parsed once per process."""
    spec = load_spec('full_car')
    for t in [t for t in spec.tendons if t.name.endswith('_coil')]:
        spec.delete(t)
    strip_to_mechanics(spec)
    return spec.to_xml()


def build(v: FullCarParams, damper_tension_N: dict, timestep_s: float, *,
          dampers: dict | None = None, plugin: bool = True) -> 'FullCar':
    """Compile the full car's mechanics in static equilibrium.

    Args:
      v: the full car's parameters.
      damper_tension_N: static rod force (the gas force) of each corner's damper.
      timestep_s: physics step.
      dampers: corner -> its damper (anything ``DamperPlugin.prepare`` takes);
        default: the model file's own (the DSSA).
      plugin: False makes the damper actuators ``<c>_damper`` plain force
        actuators (gain 1) without the engine plugin, for benchmarks.
    """
    spec = mujoco.MjSpec.from_string(_mechanics_xml())
    spec.option.timestep = timestep_s
    g = -spec.option.gravity[2]
    body = spec.body('body')
    body.mass = v.body_mass_kg
    # Yaw is no degree of freedom; Ixx + Iyy satisfies the triangle inequality.
    body.inertia = (v.body_roll_inertia_kg_m2, v.body_pitch_inertia_kg_m2,
                    v.body_roll_inertia_kg_m2 + v.body_pitch_inertia_kg_m2)
    loads = {}
    for c in CORNERS:
        p = v.corner(c)
        qc = v.quarter(c)
        ld = static_loads(qc, damper_tension_N[c], g)
        loads[c] = ld
        x, y = v.position(c)
        spec.body(f'{c}_piston').pos = (x, y, 0.0)
        for part in ('piston', 'tube', 'wheel'):
            spec.body(f'{c}_{part}').mass = getattr(p, f'{part}_mass_kg')
        k_w = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
        set_tendon(spec, f'{c}_spring', p.spring_k_N_per_m, 0.0, ld.spring_N)
        for side in ('upper', 'lower'):
            k = getattr(p, f'washer_{side}_k_N_per_m')
            set_tendon(spec, f'{c}_washer_{side}', k, getattr(p, f'washer_{side}_c_Ns_per_m'),
                        ld.washers_N * k / k_w)
        set_tendon(spec, f'{c}_bush', p.bush_k_N_per_m, p.bush_c_Ns_per_m, ld.bush_N)
        # The tire's tendon: the wheel's height, with this car's lever arms.
        spec.delete(spec.tendon(f'{c}_tire'))
        t = spec.add_tendon(name=f'{c}_tire')
        for joint, coef in (('heave', 1.0), ('pitch', -x), ('roll', y), (f'{c}_mount', -1.0),
                            (f'{c}_stroke', -1.0), (f'{c}_bush', -1.0)):
            t.wrap_joint(joint, coef)
    for axle in ('front', 'rear'):
        t = spec.tendon(f'arb_{axle}')
        t.stiffness[0] = v.anti_roll_k_N_per_m(axle)
        t.springlength[:] = (0.0, 0.0)
    if not plugin:
        for c in CORNERS:
            plain_force_actuator(spec, f'{c}_damper')
    elif dampers is not None:
        from ..mj.plugin import DamperPlugin
        from ..damper import end_stops
        DamperPlugin.prepare(spec, {f'{c}_damper': dampers[c] for c in CORNERS},
                             end_stops={f'{c}_damper': end_stops.of(v.corner(c))
                                        for c in CORNERS})
    model = spec.compile()
    return FullCar(model, v, loads, dict(damper_tension_N))


@dataclass
class FullCar:
    """A compiled full car and named access to what the simulation needs."""

    model: mujoco.MjModel
    params: FullCarParams
    loads: dict          # corner -> vehicle.StaticLoads
    damper_N: dict       # corner -> static damper force, N

    def __post_init__(self):
        m = self.model

        def qadr(name):
            return int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])

        names = list(BODY_DOFS) + [f'{c}_{j}' for c in CORNERS for j in CORNER_JOINTS]
        self.q = {n: qadr(n) for n in names}
        self.q_stroke = np.array([self.q[f'{c}_stroke'] for c in CORNERS], dtype=np.int64)

        def act(name):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        self.act_damper = np.array([act(f'{c}_damper') for c in CORNERS], dtype=np.int64)
        # Per corner: the tire's force, stiffness and damping actuators.
        self.act_tire = np.array([[act(f'{c}_tire{s}') for s in ('', '_stiffness', '_damping')]
                                  for c in CORNERS], dtype=np.int64)
        v = self.params
        h = np.zeros((N_CORNER_ROWS + 2, m.nq))
        for i, c in enumerate(CORNERS):
            h[4 * i:4 * i + 4] = corner_heights(v, c, m.nq, self.q)
        h[CG, self.q['heave']] = 1.0
        h[DRIVER, [self.q['heave'], self.q['pitch'], self.q['roll']]] = (
            1.0, -v.driver_x_m, v.driver_y_m)
        self.heights = h


__all__ = ['build', 'FullCar', 'corner_heights', 'BODY_DOFS', 'CORNER_JOINTS', 'CORNER_PARTS']
