"""The picture of a MuJoCo vehicle of the user's own (``kind = "mjcf"``) for
``dssa render``: the model itself, posed frame by frame.

The time series of such a run holds its corners and sites, not the model's
joints, so the scene runs the (deterministic) simulation again and keeps
``qpos`` and the posts' heights at every sample.  The free camera looks at
the model's centre from the front left, far enough to see all of it; the
panel under the picture shows the first corner's damper force and the first
comfort site's acceleration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .render_scene import load_run


class PostRigScene:
    """One post-rig run's model and renderer (``render_scene.Scene``'s interface)."""

    def __init__(self, run: Path, width: int, height: int):
        import mujoco

        from ..scenario import build
        from ..vehicles import post_rig
        self.cols, self.table = load_run(run)
        scn = build(self.table, str(run / 'scenario.resolved.toml'))
        vehicle, self.qpos, self.post_z = post_rig.poses(scn)
        self.model = vehicle.model
        self.data = mujoco.MjData(self.model)
        self.model.vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(self.model, height, width)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self.renderer.scene.flags[flag] = 0
        self.mocap = [c.actuators[0] for c in vehicle.corners]
        # The free camera on the moving bodies (not a floor or scenery).
        d = self.data
        mujoco.mj_resetDataKeyframe(self.model, d, self.model.key(post_rig.RIDE_KEY).id)
        mujoco.mj_forward(self.model, d)
        moving = [b for b in range(1, self.model.nbody) if self.model.body_weldid[b] != 0]
        xyz = d.xpos[moving] if moving else d.xpos[1:]
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = xyz.mean(axis=0)
        spread = float(np.max(np.ptp(xyz, axis=0))) if len(xyz) > 1 else 1.0
        self.camera.distance = max(2.0, 2.2 * spread)
        self.camera.azimuth, self.camera.elevation = 120.0, -12.0
        first, site = vehicle.names[0], scn.vehicle.comfort_sites[0]
        self.cols['damper_force_N'] = self.cols[f'{first}_damper_force_N']
        self.cols['body_acc_mps2'] = self.cols[f'{site}_acc_mps2']
        self.labels = (f'{first} damper', f'{site} acc.')
        self.speed = float(scn.road.speed_mps)
        self.mode = scn.damper.mode
        self.hydraulic = self.mode in ('dssa', 'passive', 'soft', 'hard')

    def frame(self, k: int) -> np.ndarray:
        import mujoco
        d = self.data
        d.qpos[:] = self.qpos[k]
        for i, mocap in enumerate(self.mocap):
            d.mocap_pos[mocap, 2] = self.post_z[k, i]
        mujoco.mj_forward(self.model, d)
        self.renderer.update_scene(d, camera=self.camera)
        return self.renderer.render()
