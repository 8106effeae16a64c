"""The full car's picture for ``dssa render``: a three-quarter view of the car.

The joint coordinates of each frame come from the recorded heights (heave,
pitch and roll of the body; per corner mount = body minus piston, stroke =
piston minus tube, bush = tube minus wheel); the road patch under each
wheel moves to the road's height there; each damper's orifice band is
coloured by the zone its piston is in (green soft, amber transient, red
hard; grey for a damper without the orifice); a road travelled at a speed is
drawn as each track's profile passing under the car, so that a bump is seen
coming.  The panel under the picture shows the front-left damper's force and
the heave acceleration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .render_scene import ROAD_SEGMENTS, ZONE_RGBA, Scene, draw_profile, load_run
from ..vehicles.full_car_params import AXLE_OF, CORNERS, FullCarParams


class FullCarScene(Scene):
    """One full-car run's model and renderer (``render_scene.Scene``'s interface)."""

    labels = ('fl damper', 'heave acc.')

    def __init__(self, run: Path, width: int, height: int):
        import mujoco
        from .. import params as P
        from ..mj.models import load_spec
        self.cols, self.table = load_run(run)
        v = P.load(FullCarParams, self.table.get('vehicle'), where='vehicle', source=str(run))
        spec = load_spec('full_car')
        for c in CORNERS:
            x, y = v.position(c)
            spec.body(f'{c}_piston').pos = (x, y, 0.0)
            spec.body(f'{c}_road').pos = (x, y, 0.0)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.model.vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(self.model, height, width)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self.renderer.scene.flags[flag] = 0
        m, c = self.model, self.cols

        def q(name):
            return m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]
        self.qpos = np.zeros((len(c['t_s']), m.nq))
        self.qpos[:, q('heave')] = c['body_z_m']
        self.qpos[:, q('pitch')] = c['body_pitch_rad']
        self.qpos[:, q('roll')] = c['body_roll_rad']
        for k in CORNERS:
            self.qpos[:, q(f'{k}_mount')] = c[f'{k}_body_z_m'] - c[f'{k}_piston_z_m']
            self.qpos[:, q(f'{k}_stroke')] = c[f'{k}_piston_z_m'] - c[f'{k}_tube_z_m']
            self.qpos[:, q(f'{k}_bush')] = c[f'{k}_tube_z_m'] - c[f'{k}_wheel_z_m']
        self.mocap = [m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f'{k}_road')]
                      for k in CORNERS]
        self.zone_geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f'{k}_orifice_zone')
                           for k in CORNERS]
        damper = self.table['damper']
        self.modes = [damper.get(AXLE_OF[k], damper)['mode'] for k in CORNERS]
        self.orifices = []
        for k in CORNERS:
            o = damper.get(AXLE_OF[k], damper)['hydraulic']['orifice']
            self.orifices.append((o['center_m'], o['soft_half_length_m'], o['taper_length_m']))
        self.orifice = self.orifices[0]
        self.speed = float(self.table.get('road', {}).get('speed_mps', 0.0))
        self.mode = damper['mode']
        self.hydraulic = self.mode in ('dssa', 'passive', 'soft', 'hard')
        self.cam = 'three_quarter'
        # The panel's damper force: the front-left damper.
        self.cols['damper_force_N'] = self.cols['fl_damper_force_N']
        # A road travelled at a speed is drawn as each track's profile, from
        # behind the rear wheels to ahead of the front ones, so that a bump is
        # seen coming; the patches under the wheels go.
        self.tracks = {side: (v.position(c)[1], v.position(c)[0]) for side, c in
                       (('fl', 'fl'), ('fr', 'fr'))}
        self.rear_x = v.position('rl')[0]
        self.profile = self.speed > 0
        if self.profile:
            for k in CORNERS:
                g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f'{k}_road_patch')
                m.geom_rgba[g, 3] = 0.0

    def _zone(self, i: int, stroke: float) -> int:
        c, z1, z2 = self.orifices[i]
        d = abs(stroke - c)
        return 0 if d <= z1 else (1 if d < z1 + z2 else 2)

    def frame(self, k: int) -> np.ndarray:
        import mujoco
        m, d, c = self.model, self.data, self.cols
        d.qpos[:] = self.qpos[k]
        for i, corner in enumerate(CORNERS):
            d.mocap_pos[self.mocap[i], 2] = c[f'{corner}_road_m'][k]
            mode = self.modes[i]
            if mode == 'dssa':
                rgba = ZONE_RGBA[self._zone(i, c[f'{corner}_damper_stroke_m'][k])]
            elif mode in ('passive', 'soft', 'hard'):
                rgba = ZONE_RGBA[0 if mode == 'soft' else 2]
            else:
                rgba = (0.4, 0.4, 0.45, 1.0)
            m.geom_rgba[self.zone_geoms[i]] = rgba
        mujoco.mj_forward(m, d)
        self.renderer.update_scene(d, camera=self.cam)
        if self.profile:
            t = c['t_s'][k]
            for corner, (y, x_front) in self.tracks.items():
                # the height each point of the track meets the front wheel at
                x = np.linspace(self.rear_x - 1.5, x_front + 3.0, 2 * ROAD_SEGMENTS + 1)
                z = np.interp(t + (x - x_front) / self.speed, c['t_s'], c[f'{corner}_road_m'])
                draw_profile(self.renderer.scene, x, z, y, 0.16, self.speed * t)
        return self.renderer.render()
