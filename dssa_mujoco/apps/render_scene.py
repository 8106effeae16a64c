"""The picture of one run for ``dssa render``: its model posed frame by frame.

``Scene`` draws the quarter car and the rig from their recorded heights,
with the road's profile passing under the tire; ``full_car_render`` and
``post_rig_render`` draw the other vehicles with the same interface
(``cols``, ``mode``, ``speed``, ``frame(k)``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ZONE_RGBA = ((0.2, 0.8, 0.3, 1.0), (0.95, 0.7, 0.1, 1.0), (0.85, 0.15, 0.1, 1.0))
CHECKER_PERIOD_M = 0.75       # road texture period along x (texrepeat 8 over 6 m)
ROAD_HALF_LENGTH_M = 3.0      # the drawn road reaches this far either side of the tire
ROAD_SEGMENTS = 120           # straight pieces of the drawn profile
ROAD_RGBA = ((0.32, 0.32, 0.34, 1.0), (0.26, 0.26, 0.28, 1.0))
ROAD_EDGE_RGBA = (0.95, 0.85, 0.3, 1.0)
PROFILE_LINE_Y_M = 0.0        # the profile line: in the tire's plane, met at its contact


def load_run(run: Path):
    """A run folder's time series and its resolved scenario table."""
    from ..scenario import read_toml
    from ..files import read_run_table
    return read_run_table(run), read_toml(run / 'scenario.resolved.toml')


def frames_for(cols, t_frames):
    idx = np.searchsorted(cols['t_s'], t_frames).clip(0, len(cols['t_s']) - 1)
    return idx


class Scene:
    """One run's model and renderer.  ``labels``: the panel's names of the
    damper force and the acceleration it shows (the corner's, the site's)."""

    labels = ('damper force', 'body acc.')

    def __init__(self, run: Path, width: int, height: int):
        import mujoco
        from ..mj.models import load_spec
        from ..vehicles.quarter_car import PARTS, heights_matrix
        from ..vehicles.kinds import get
        self.cols, self.table = load_run(run)
        self.model = load_spec(get(self.table['scenario']['kind']).model).compile()
        self.data = mujoco.MjData(self.model)
        # Software renderers (Mesa llvmpipe) are 15x faster without
        # multisampling, shadows and reflections; the picture stays readable.
        self.model.vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(self.model, height, width)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self.renderer.scene.flags[flag] = 0
        m = self.model

        # joint coordinates of every frame, from the recorded heights
        heights = heights_matrix(m)
        rows = [i for i in range(len(PARTS)) if heights[i].any()]
        z = np.stack([self.cols[f'{PARTS[i]}_z_m'] for i in rows])
        self.qpos = np.linalg.solve(heights[rows], z).T
        self.zone_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'orifice_zone')
        o = self.table['damper']['hydraulic']['orifice']
        self.orifice = (o['center_m'], o['soft_half_length_m'], o['taper_length_m'])
        self.speed = float(self.table.get('road', {}).get('speed_mps', 0.0))
        self.road_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'road_surface')
        # a road travelled at a speed is drawn as its profile; the flat box goes
        self.profile = self.road_geom >= 0 and self.speed > 0
        if self.profile:
            m.geom_rgba[self.road_geom, 3] = 0.0
        self.mode = self.table['damper']['mode']
        self.hydraulic = self.mode in ('dssa', 'passive', 'soft', 'hard')
        self.cam = 'side'

    def zone(self, stroke: float) -> int:
        c, z1, z2 = self.orifice
        d = abs(stroke - c)
        return 0 if d <= z1 else (1 if d < z1 + z2 else 2)

    def frame(self, k: int) -> np.ndarray:
        import mujoco
        m, d, c = self.model, self.data, self.cols
        d.qpos[:] = self.qpos[k]
        d.mocap_pos[0, 2] = c['road_m'][k]
        d.mocap_pos[0, 0] = -((self.speed * c['t_s'][k]) % CHECKER_PERIOD_M)
        if self.zone_geom >= 0:
            if self.mode == 'dssa':
                m.geom_rgba[self.zone_geom] = ZONE_RGBA[self.zone(c['damper_stroke_m'][k])]
            elif self.hydraulic:
                m.geom_rgba[self.zone_geom] = ZONE_RGBA[0 if self.mode == 'soft' else 2]
            else:
                m.geom_rgba[self.zone_geom] = (0.4, 0.4, 0.45, 1.0)
        mujoco.mj_forward(m, d)
        self.renderer.update_scene(d, camera=self.cam)
        if self.profile:
            self._draw_road(c['t_s'][k])
        return self.renderer.render()

    def road_heights(self, t: float, x: np.ndarray) -> np.ndarray:
        """Road height (m) at distance ``x`` (m, + ahead) from the tire at time t:
        the height the tire meets at ``t + x / v`` (held at the run's ends)."""
        c = self.cols
        return np.interp(t + x / self.speed, c['t_s'], c['road_m'])

    def _draw_road(self, t: float) -> None:
        """The profile passing under the tire (``draw_profile``)."""
        x = np.linspace(-ROAD_HALF_LENGTH_M, ROAD_HALF_LENGTH_M, ROAD_SEGMENTS + 1)
        draw_profile(self.renderer.scene, x, self.road_heights(t, x), PROFILE_LINE_Y_M, 0.6,
                     self.speed * t)


def draw_profile(scn, x: np.ndarray, z: np.ndarray, y: float, half_width: float,
                 travelled_m: float) -> None:
    """A road profile ``z(x)`` (m) into the scene ``scn`` at ``y``: boxes between
    neighbouring points, 0.05 m deep under the surface and ``2 half_width``
    wide, their shade changing every ``CHECKER_PERIOD_M`` of road (after
    ``travelled_m``) so that the road is seen to pass, and the profile as a
    line on top."""
    import mujoco
    depth = 0.05
    for i in range(len(x) - 1):
        if scn.ngeom >= scn.maxgeom:
            break
        dx, dz = x[i + 1] - x[i], z[i + 1] - z[i]
        length = float(np.hypot(dx, dz))
        a = np.arctan2(dz, dx)
        # the box's x axis along the segment, z along its normal
        rot = np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])
        centre = np.array([0.5 * (x[i] + x[i + 1]), y, 0.5 * (z[i] + z[i + 1])])
        centre -= depth * rot[:, 2]
        shade = int(np.floor((0.5 * (x[i] + x[i + 1]) + travelled_m) / CHECKER_PERIOD_M)) % 2
        mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_BOX,
                            np.array([0.5 * length + 1e-3, half_width, depth]), centre,
                            rot.ravel(), np.array(ROAD_RGBA[shade], dtype=np.float32))
        scn.ngeom += 1
        if scn.ngeom < scn.maxgeom:    # the profile as a line
            g = scn.geoms[scn.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                                np.eye(3).ravel(), np.array(ROAD_EDGE_RGBA, np.float32))
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.006,
                                 np.array([x[i], y, z[i] + 0.006]),
                                 np.array([x[i + 1], y, z[i + 1] + 0.006]))
            scn.ngeom += 1
