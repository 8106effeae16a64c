"""The damper test bench in MuJoCo: the load cell and a programme's run.

The programme, its strokes and its tables are ``damper.dyno``'s; here the
damper model is driven through each stroke (``dampers.run_stroke``) and the
force it gives is read by the load cell of ``models/damper_dyno.xml``: with
the rod's weight tared, the damper force, tension positive, N.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..damper.dampers import make_damper, run_stroke
from ..damper.dyno import DynoParams, Test, cases, measured
from .models import load_spec, plain_force_actuator


class LoadCell:
    """The MuJoCo bench: stroke and damper force in, load-cell reading out."""

    def __init__(self, timestep_s: float):
        spec = load_spec('damper_dyno')
        spec.option.timestep = timestep_s
        plain_force_actuator(spec, 'damper')     # the force run_stroke gave, applied
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.q_stroke = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT,
                                                            'stroke_z')])
        self.s_force = int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR,
                                                          'damper_on_rod')])

    def read(self, stroke_m: np.ndarray, vel_mps: np.ndarray, force_N: np.ndarray) -> np.ndarray:
        """Load-cell force (tension positive, rod weight tared) for each sample."""
        m, d = self.model, self.data
        out = np.empty(len(stroke_m))
        for k in range(len(stroke_m)):
            d.qpos[self.q_stroke] = -stroke_m[k]      # the ram moves down in extension
            d.qvel[self.q_stroke] = -vel_mps[k]
            d.ctrl[0] = -force_N[k]                   # actuator pushes the stroke apart
            mujoco.mj_forward(m, d)
            out[k] = -d.sensordata[self.s_force]
        return out


def run_dyno(scn, mode: str | None = None) -> list[Test]:
    """Every test of the scenario's programme with one damper mode."""
    p: DynoParams = scn.dyno
    base_dt = scn.scenario.timestep_s
    damper = make_damper(scn.damper, mode, base_dir=scn.base_dir)
    cell = LoadCell(base_dt)    # a static reading: the bench's step does not enter it
    static = float(cell.read(np.zeros(1), np.zeros(1), np.array([damper.static_force()]))[0])
    tests = []
    for a, q, dt, (t, x, rec) in cases(p, base_dt, scn.scenario.seed):
        r = run_stroke(damper, x, dt)
        force = cell.read(x[rec], r['vel_mps'][rec], r['force_N'][rec])
        tests.append(measured(p, a, q, t, x, rec, r, force, static))
    return tests
