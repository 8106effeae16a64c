"""The DSSA in a model of your own: two corners of an axle whose model file carries its dampers.

    python examples/two_corner_dssa.py [--out damper_force.png] [--viewer]

The model (``two_corner.xml``, next to this file) is not one of the
project's: a chassis with heave and roll, two wheels on suspension slide
joints, sphere tires on the ground.  It declares its two dampers as MuJoCo's
engine plugin ``dssa.damper``: the displacement-sensitive damper on the left
and a conventional passive one on the right.  ``import dssa_mujoco`` loads
the plugin; MuJoCo runs the dampers inside ``mj_step``, and ``DamperPlugin``
only reads them.  The chassis is dropped 40 mm and rolled; a headless loop
records each damper's force and plots it.  With ``--viewer`` and a display,
``mujoco.viewer.launch_passive`` shows the same model in real time (skipped
without a display); so does ``python -m mujoco.viewer --mjcf=two_corner.xml``
with the plugin library in MuJoCo's plugin folder (docs/plugin.md).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import mujoco
import numpy as np

from dssa_mujoco import DamperPlugin    # also loads the engine plugin dssa.damper

MODEL = Path(__file__).with_name('two_corner.xml')
DAMPERS = {'damper_left': 'dssa', 'damper_right': 'passive'}


def load() -> tuple[mujoco.MjModel, DamperPlugin]:
    model = mujoco.MjModel.from_xml_path(str(MODEL))   # the file declares its dampers
    return model, DamperPlugin(model, DAMPERS)


def start(model: mujoco.MjModel, plugin: DamperPlugin) -> mujoco.MjData:
    """Dropped 40 mm and rolling at 1 rad/s, every damper at rest."""
    data = mujoco.MjData(model)
    data.qpos[model.jnt_qposadr[model.joint('heave').id]] = 0.04
    data.qvel[model.jnt_dofadr[model.joint('roll').id]] = 1.0
    plugin.reset(data)
    return data


def headless(model, plugin, duration_s: float = 3.0) -> dict[str, np.ndarray]:
    """Step without a viewer; each damper's force over every step."""
    data = start(model, plugin)
    n = int(round(duration_s / model.opt.timestep))
    out = {'t_s': np.arange(n) * model.opt.timestep}
    out |= {name: np.empty(n) for name in DAMPERS}
    for k in range(n):
        mujoco.mj_step(model, data)
        for name, r in plugin.read(data).items():
            out[name][k] = r['force_N']
    return out


def plot(series, path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, mode in DAMPERS.items():
        ax.plot(series['t_s'], series[name], label=f'{name} ({mode})')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('damper force, tension positive (N)')
    ax.set_title('Two corners dropped 40 mm and rolled')
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def view(model, plugin, duration_s: float = 10.0) -> None:
    """The same model in MuJoCo's viewer, in real time."""
    import mujoco.viewer
    data = start(model, plugin)
    with mujoco.viewer.launch_passive(model, data) as viewer:
        wall0 = time.perf_counter()
        while viewer.is_running() and data.time < duration_s:
            mujoco.mj_step(model, data)
            viewer.sync()
            lag = data.time - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--out', type=Path, default=Path('damper_force.png'))
    ap.add_argument('--viewer', action='store_true', help='also open the viewer')
    a = ap.parse_args(argv)
    model, plugin = load()
    series = headless(model, plugin)
    plot(series, a.out)
    for name in DAMPERS:
        print(f'{name}: peak force {np.abs(series[name]).max():.0f} N')
    print(f'plot: {a.out}')
    if a.viewer:
        if os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'):
            view(model, plugin)
        else:
            print('no display: viewer skipped')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
