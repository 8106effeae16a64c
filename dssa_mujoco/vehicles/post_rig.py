"""A MuJoCo vehicle of the user's own on a virtual post rig (``kind = "mjcf"``).

The laboratory's four-poster, for N posts: each wheel of the model stands on
a post, a mocap body that the road moves vertically.  The model carries its
wheels on the posts as its author built it: MuJoCo contact between a wheel
and its post, or a spring tendon from the wheel to the post.  A vehicle is
its MJCF file, its corners (for each, the damper actuator and the post), its
comfort sites and its ride pose::

    [vehicle]
    model = "half_car.xml"            # relative to the scenario file
    comfort_sites = ["seat"]          # the first one is the body_acc_* metrics'
    ride_keyframe = "ride"            # optional: the start of the static solve
    [vehicle.corners.front]
    damper = "front_damper"           # a slide or hinge joint or a fixed tendon
    post = "front_post"               # a mocap body under the wheel
    track = "left"                    # optional: by the sign of the post's y

The ride pose is the static equilibrium on the posts at the road's start
(``static_pose``), solved from the keyframe (or ``qpos0``): the dampers'
strokes are measured from it, and each post carries its static load there.
Each post follows the road at its own x, ``(x_front_most - x_post) / speed``
behind the front-most one, on its side's track (ISO 8855: y left).

A post carries the vertical force of the model's contacts with it and of the
springs and dampers of the spatial tendons that end on it (``post_load``, in
the compiled stepper).  A mocap body has no velocity in MuJoCo: damping
between wheel and post (a tendon's damping, a contact's) acts on the wheel's
velocity alone, not on the road's rate.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from .. import params as P
from ..damper import end_stops
from ..damper.damper_params import DamperParams, load_groups
from ..damper.end_stops import EndStopParams
from ..errors import InputError
from ..mj.plugin import DamperPlugin
from ..mj.driver import CHUNK_STEPS
from ..mj.status import message
from ..mj.stepper import Base, Corner, post_load
from .roads import Post

RIDE_KEY = 'dssa_ride'      # the keyframe of the solved ride pose
NAME = re.compile(r'^[a-z][a-z0-9_]*$')


@dataclass(frozen=True, kw_only=True)
class PostCorner(EndStopParams):
    """One wheel of the vehicle: its damper actuator, the post under it, and
    the bump and rebound stops the damper's plugin applies
    (``EndStopParams``)."""

    damper: str
    post: str
    # The road track the post runs on; empty: by the sign of the post's y.
    track: str = field(default='', metadata={'choices': ('', 'left', 'right')})


@dataclass(frozen=True)
class MjcfVehicleParams:
    """The ``[vehicle]`` table of ``kind = "mjcf"``."""

    model: str
    comfort_sites: tuple[str, ...] = ()
    ride_keyframe: str = ''
    corners: dict = field(default_factory=dict)      # name -> PostCorner

    def model_path(self, base_dir: Path | None) -> Path:
        path = Path(self.model)
        return path if path.is_absolute() or base_dir is None else base_dir / path


@dataclass(frozen=True)
class _Top:
    model: str
    comfort_sites: tuple[str, ...] = ()
    ride_keyframe: str = ''


def load_vehicle(table: dict | None, source, base_dir: Path | None) -> MjcfVehicleParams:
    """Validate the ``[vehicle]`` table of a post-rig vehicle against its model.

    Raises:
      InputError: naming the key and value: a model that does not load, a
        corner whose actuator or post the model lacks, a comfort site it lacks.
    """
    table = dict(table or {})
    corners_table = table.pop('corners', {})
    top = P.load(_Top, table, where='vehicle', source=source)
    where = P.source_for(source, 'vehicle.model')
    if not isinstance(corners_table, dict) or not corners_table:
        raise InputError(f'{P.source_for(source, "vehicle.corners")}: a post-rig vehicle needs '
                         'at least one [vehicle.corners.NAME] table (damper = ACTUATOR, post = '
                         'MOCAP_BODY)')
    corners = {}
    for name, sub in corners_table.items():
        key = f'vehicle.corners.{name}'
        if not NAME.match(name):
            raise InputError(f'{P.source_for(source, key)}: corner name {name!r} must be '
                             'lower-case letters, digits and _ (it prefixes the columns)')
        corners[name] = P.load(PostCorner, sub, where=key, source=source)
    if not top.comfort_sites:
        raise InputError(f'{P.source_for(source, "vehicle.comfort_sites")}: name at least one '
                         'site of the model (the first one is the body_acc_* metrics)')
    params = MjcfVehicleParams(top.model, top.comfort_sites, top.ride_keyframe, corners)
    path = params.model_path(base_dir)
    if not path.is_file():
        raise InputError(f'{where}: vehicle.model = {top.model!r}: no such file ({path})')
    try:
        model = mujoco.MjSpec.from_file(str(path)).compile()
    except ValueError as e:
        raise InputError(f'{where}: vehicle.model = {top.model!r}: MuJoCo: '
                         f'{str(e).splitlines()[0]}') from None
    for name, c in corners.items():
        key = f'vehicle.corners.{name}'
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, c.damper)
        if act < 0:
            raise InputError(f'{P.source_for(source, key + ".damper")}: {key}.damper = '
                             f'{c.damper!r} is not an actuator of {top.model}')
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, c.post)
        if body < 0 or model.body_mocapid[body] < 0:
            why = 'is not a body' if body < 0 else 'is not a mocap body (mocap="true")'
            raise InputError(f'{P.source_for(source, key + ".post")}: {key}.post = {c.post!r} '
                             f'{why} of {top.model}')
    for i, site in enumerate(top.comfort_sites):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) < 0:
            raise InputError(f'{P.source_for(source, "vehicle.comfort_sites")}: '
                             f'vehicle.comfort_sites[{i}] = {site!r} is not a site of {top.model}')
    if top.ride_keyframe and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY,
                                               top.ride_keyframe) < 0:
        raise InputError(f'{P.source_for(source, "vehicle.ride_keyframe")}: '
                         f'vehicle.ride_keyframe = {top.ride_keyframe!r} is not a keyframe of '
                         f'{top.model}')
    return params


def load_dampers(table: dict | None, corners, source) -> tuple[DamperParams, dict]:
    """The ``[damper]`` table: (all corners, {corner: DamperParams}); a
    ``[damper.NAME]`` table overrides any key for corner NAME
    (``damper_params.load_groups``)."""
    return load_groups(table, corners, source)


def valid_keys(params: MjcfVehicleParams | None) -> list[str]:
    keys = P.valid_keys(_Top, 'vehicle')
    for name in (params.corners if params is not None else {}):
        keys += P.valid_keys(PostCorner, f'vehicle.corners.{name}')
        keys += P.valid_keys(DamperParams, f'damper.{name}')
    return keys


def to_table(params: MjcfVehicleParams) -> dict:
    t = {'model': params.model, 'comfort_sites': list(params.comfort_sites),
         'ride_keyframe': params.ride_keyframe}
    t['corners'] = {name: P.to_table(c) for name, c in params.corners.items()}
    return t


# -- The vehicle on its posts --------------------------------------------------

@dataclass
class PostRigVehicle:
    """A compiled post-rig vehicle at its ride pose.

    ``model`` has the dampers of the scenario and the ride keyframe
    ``RIDE_KEY``; ``corners`` are the stepper's, in the order of
    ``names``; ``sites`` the comfort sites' ids and ``site_z0_m`` their
    heights in the ride pose; ``posts`` where each post meets the road;
    ``static_load_N`` what each post carries at rest; ``pose_change`` how
    far the static solve moved the start pose (max |dq|, m or rad).
    """

    params: MjcfVehicleParams
    model: mujoco.MjModel
    names: tuple[str, ...]
    corners: list[Corner]
    sites: tuple[int, ...]
    site_z0_m: tuple[float, ...]
    posts: dict[str, Post]
    track_m: float
    static_load_N: dict[str, float]
    damper_static_N: dict[str, float]
    total_mass_kg: float
    pose_change: float
    residual_mps2: float


def static_pose(model: mujoco.MjModel, data: mujoco.MjData, forces: np.ndarray, *,
                tol: float = 1e-10, iterations: int = 60) -> tuple[np.ndarray, float]:
    """The static equilibrium near ``data.qpos``: Newton's method on
    ``qacc(q) = 0`` at rest, with the generalized forces ``forces`` added
    (the dampers' static forces) and the actuators off.

    The Jacobian ``d qacc / dq`` is taken by central differences in the
    tangent space (``mj_integratePos``, so free and ball joints are fine);
    each step solves it in the least-squares sense, which leaves directions
    without stiffness (e.g. a free body's x) where they are.  Returns (the
    pose, the largest |qacc| left, m/s^2 or rad/s^2).
    """
    nv = model.nv
    d = data
    d.qvel[:] = 0.0
    d.qfrc_applied[:] = forces
    saved = model.opt.disableflags
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION

    def qacc(q):
        d.qpos[:] = q
        mujoco.mj_forward(model, d)
        return d.qacc.copy()
    try:
        q = d.qpos.copy()
        r = qacc(q)
        eps = 1e-6
        for _ in range(iterations):
            if np.max(np.abs(r)) < tol:
                break
            jac = np.empty((nv, nv))
            for j in range(nv):
                dq = np.zeros(nv)
                dq[j] = eps
                qp, qm = q.copy(), q.copy()
                mujoco.mj_integratePos(model, qp, dq, 1.0)
                mujoco.mj_integratePos(model, qm, -dq, 1.0)
                jac[:, j] = (qacc(qp) - qacc(qm)) / (2 * eps)
            step = np.linalg.lstsq(jac, -r, rcond=1e-12)[0]
            mujoco.mj_integratePos(model, q, step, 1.0)
            r = qacc(q)
        return q, float(np.max(np.abs(r))) if nv else 0.0
    finally:
        model.opt.disableflags = saved
        d.qfrc_applied[:] = 0.0


def _post_geometry(params: MjcfVehicleParams, model, data) -> tuple[dict[str, Post], float]:
    """Where each post meets the road, and the distance between the tracks."""
    xy = {}
    for name, c in params.corners.items():
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, c.post)
        xy[name] = data.xpos[body, :2].copy()
    front = max(p[0] for p in xy.values())
    posts, sides = {}, {'left': [], 'right': []}
    for name, c in params.corners.items():
        side = c.track or ('left' if xy[name][1] >= 0 else 'right')
        posts[name] = Post(float(front - xy[name][0]), side)
        sides[side].append(xy[name][1])
    track = (float(np.mean(sides['left']) - np.mean(sides['right']))
             if sides['left'] and sides['right'] else 0.0)
    return posts, track


def build(params: MjcfVehicleParams, dampers: dict, *, base_dir: Path | None,
          timestep_s: float | None) -> PostRigVehicle:
    """Compile the vehicle with each corner's damper (``dampers``: corner ->
    ``dampers.Damper``), solve its ride pose and find its posts and sites."""
    spec = mujoco.MjSpec.from_file(str(params.model_path(base_dir)))
    if timestep_s is not None:
        spec.option.timestep = timestep_s
    names = tuple(params.corners)
    acts = {params.corners[c].damper: dampers[c] for c in names}
    DamperPlugin.prepare(spec, acts)
    model = spec.compile()
    data = mujoco.MjData(model)
    if params.ride_keyframe:
        mujoco.mj_resetDataKeyframe(model, data, model.key(params.ride_keyframe).id)
    plugin = DamperPlugin(model, dict.fromkeys(acts))
    # A damper at rest pulls its ends together with its static (gas) force.
    forces = np.zeros(model.nv)
    static = {}
    for c in names:
        act = params.corners[c].damper
        static[c] = float(dampers[c].static_force())
        forces -= plugin.rows[act] * static[c]
    q, residual = static_pose(model, data, forces)
    start = data.qpos.copy() if not params.ride_keyframe else \
        model.key(params.ride_keyframe).qpos.copy()
    change = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, change, 1.0, start, q)
    # The ride pose as a keyframe: the dampers' strokes are measured from it.
    key = spec.add_key(name=RIDE_KEY, qpos=q, time=0.0)
    if model.nmocap:
        key.mpos = data.mocap_pos.ravel().copy()
        key.mquat = data.mocap_quat.ravel().copy()
    stops = {params.corners[c].damper: end_stops.of(params.corners[c]) for c in names}
    DamperPlugin.prepare(spec, acts, ride_keyframe=RIDE_KEY, end_stops=stops)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(RIDE_KEY).id)
    data.qfrc_applied[:] = forces
    saved = model.opt.disableflags
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    mujoco.mj_forward(model, data)
    model.opt.disableflags = saved
    corners, loads = [], {}
    for c in names:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, params.corners[c].post)
        mocap = int(model.body_mocapid[body])
        loads[c] = post_load(model, data, body)
        corners.append(Corner(params.corners[c].damper, (mocap, body, -1), Base.POST,
                              np.zeros(model.nv), post_z0_m=float(data.mocap_pos[mocap, 2])))
    sites = tuple(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s)
                  for s in params.comfort_sites)
    posts, track = _post_geometry(params, model, data)
    # What the posts carry: every body that moves (not welded to the world).
    mass = float(sum(model.body_mass[b] for b in range(1, model.nbody)
                     if model.body_weldid[b] != 0))
    return PostRigVehicle(params, model, names, corners, sites,
                          tuple(float(data.site_xpos[s, 2]) for s in sites), posts, track,
                          loads, static, mass, float(np.max(np.abs(change), initial=0.0)),
                          residual)



# -- A run ---------------------------------------------------------------------

CORNER_COLUMNS = ('road_m', 'road_vel_mps', 'damper_stroke_m', 'damper_vel_mps',
                  'damper_force_N', 'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa',
                  'ds_orifice_area_m2', 'cavitating', 'end_stop_force_N')
SITE_COLUMNS = ('z_m', 'vel_mps', 'acc_mps2')


def columns_of(params: MjcfVehicleParams) -> tuple[str, ...]:
    """The time series' columns: ``t_s``, each corner's, each comfort site's."""
    return (('t_s',) + tuple(f'{c}_{k}' for c in params.corners for k in CORNER_COLUMNS)
            + tuple(f'{s}_{k}' for s in params.comfort_sites for k in SITE_COLUMNS))


def road_inputs(scn, vehicle: PostRigVehicle, n_steps: int,
                dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(heights, rates) under each post at every step, shape (corners, n_steps)."""
    from .roads import post_profiles
    profiles = post_profiles(scn.road, vehicle.posts, track_m=vehicle.track_m,
                             duration_s=n_steps * dt, seed=scn.scenario.seed,
                             base_dir=scn.base_dir)
    t = np.arange(n_steps) * dt
    zr, vr = np.zeros((len(vehicle.names), n_steps)), np.zeros((len(vehicle.names), n_steps))
    for i, c in enumerate(vehicle.names):
        zr[i], vr[i] = profiles[c].evaluate(t)
    return zr, vr


def columns(s, steps: np.ndarray, vehicle: PostRigVehicle, plugin: DamperPlugin,
            zr: np.ndarray, vr: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The columns of the samples at ``steps``: positions at each step's start,
    velocities the mean over the steps before and after, accelerations their
    difference (as the bundled vehicles'); each post's load from the forces
    the step applied."""
    from ..mj.record import damper_columns, hydraulic_columns
    col = {'t_s': steps * dt}
    for i, c in enumerate(vehicle.names):
        act = vehicle.corners[i].damper
        b = s.block[:, i]
        col[f'{c}_road_m'] = zr[i, steps]
        col[f'{c}_road_vel_mps'] = vr[i, steps]
        for k, x in damper_columns(b, s.stroke_rate1[:, i]).items():
            col[f'{c}_{k}'] = x
        col[f'{c}_tire_force_N'] = s.tire_ctrl[:, i]
        for k, x in hydraulic_columns(b, plugin.dampers[act]).items():
            col[f'{c}_{k}'] = x
    for j, site in enumerate(vehicle.params.comfort_sites):
        col[f'{site}_z_m'] = s.site_z[:, j]
        col[f'{site}_vel_mps'] = 0.5 * (s.site_vz0[:, j] + s.site_vz1[:, j])
        col[f'{site}_acc_mps2'] = (s.site_vz1[:, j] - s.site_vz0[:, j]) / dt
    return col


def _setup(scn):
    """(vehicle, stepper, data at the ride pose, road heights, rates) of a run."""
    from ..damper.dampers import make_damper
    from ..mj.record import sample_every
    from ..mj.stepper import Stepper
    dampers = {c: make_damper(d, base_dir=scn.base_dir) for c, d in scn.axle_dampers.items()}
    vehicle = build(scn.vehicle, dampers, base_dir=scn.base_dir,
                    timestep_s=scn.scenario.timestep_s)
    m = vehicle.model
    dt = m.opt.timestep
    n_steps = int(round(scn.scenario.duration_s / dt))
    zr, vr = road_inputs(scn, vehicle, n_steps, dt)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(RIDE_KEY).id)
    every = sample_every(dt, scn.output.sample_hz)
    stepper = Stepper(m, np.zeros((m.nv, m.nv)), vehicle.corners, zr, vr, every,
                      CHUNK_STEPS, sites=vehicle.sites, site_z0_m=vehicle.site_z0_m)
    return vehicle, stepper, d, zr, vr


def _reason(vehicle, stepper, d):
    def reason(status, corner):
        if corner >= 0:
            return (f'{vehicle.names[corner]} damper: '
                    f'{stepper.plugin.status(d, vehicle.corners[corner].damper)}')
        return message(status)
    return reason


def simulate(scn, *, progress: bool = False, on_chunk=None, should_stop=None):
    """Run a post-rig scenario (``kind = "mjcf"``): the model's own dynamics,
    the posts moved by the road, the dampers inside MuJoCo.

    Returns the ``record.Record``: its ``static`` holds each post's load at
    rest (``tire_N``), each damper's static force (``damper_N``) and its
    dissipated energy (``damper_energy_J``), by corner, and the weight the
    posts carry (``weight_N``).
    """
    from ..mj.driver import drive
    from ..mj.record import Record
    vehicle, stepper, d, zr, vr = _setup(scn)
    dt, every = vehicle.model.opt.timestep, stepper.every
    plugin = stepper.plugin
    run = drive(stepper, d, lambda s, steps: columns(s, steps, vehicle, plugin, zr, vr, dt),
                _reason(vehicle, stepper, d), progress=progress, on_chunk=on_chunk,
                should_stop=should_stop)
    cols = run.columns or {k: np.empty(0) for k in columns_of(scn.vehicle)}
    energy = {c: float(stepper.energy_J[i]) for i, c in enumerate(vehicle.names)}
    weight = vehicle.total_mass_kg * float(np.linalg.norm(vehicle.model.opt.gravity))
    return Record(cols, dt, dt * every, run.steps, run.wall_s, run.failure,
                  static={'tire_N': dict(vehicle.static_load_N),
                          'damper_N': dict(vehicle.damper_static_N),
                          'damper_energy_J': energy, 'total_mass_kg': vehicle.total_mass_kg,
                          'weight_N': weight, 'ride_pose_change': vehicle.pose_change,
                          'ride_residual_mps2': vehicle.residual_mps2},
                  damper_energy_J=sum(energy.values()))


def poses(scn) -> tuple[PostRigVehicle, np.ndarray, np.ndarray]:
    """The run again, for its pictures: (the vehicle, ``qpos`` and the posts'
    heights at every output sample, shapes (samples, nq) and (samples,
    corners))."""
    from ..mj.driver import drive
    vehicle, stepper, d, zr, _ = _setup(scn)
    z0 = np.array([c.post_z0_m for c in vehicle.corners])
    run = drive(stepper, d, lambda s, steps: {'qpos': s.qpos, 'post_z': (zr[:, steps].T + z0)},
                _reason(vehicle, stepper, d))
    return vehicle, run.columns['qpos'], run.columns['post_z']
