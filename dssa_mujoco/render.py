"""Off-screen videos of finished runs (``dssa render``, ``--video``).

Rendering reads a run folder's ``timeseries.csv`` (every joint coordinate is
in it) and ``scenario.resolved.toml``, so it never slows a simulation and can
be done later.  The OpenGL backend is chosen at MuJoCo import time, so each
video is drawn in a child process: ``MUJOCO_GL=egl`` first (Mesa's software
renderer where there is no GPU), then ``osmesa``; the user's own
``MUJOCO_GL`` is respected.  A folder of ``dssa compare`` gives one video
with the dampers side by side, synchronised and labelled.

The picture: the side camera, the road moving under the tire (its height is
the profile, its texture scrolls at the driving speed), the spring, tube and
rod moving, the orifice band on the tube coloured by the zone the piston is in
(green soft, amber transient, red hard), and a panel with time, speed, damper
force and body acceleration over a strip chart of body acceleration.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from .errors import InputError

BACKENDS = ('egl', 'osmesa')
ZONE_RGBA = ((0.2, 0.8, 0.3, 1.0), (0.95, 0.7, 0.1, 1.0), (0.85, 0.15, 0.1, 1.0))
CHECKER_PERIOD_M = 0.75       # road texture period along x (texrepeat 8 over 6 m)


class NoBackend(RuntimeError):
    pass


def _runs(run_dir: Path) -> list[Path]:
    if (run_dir / 'timeseries.csv').is_file():
        return [run_dir]
    runs = sorted(p.parent for p in run_dir.glob('*/timeseries.csv'))
    if not runs:
        raise InputError(f'{run_dir}: not a run folder (no timeseries.csv) nor a comparison')
    order = ['passive', 'dssa', 'soft', 'hard', 'linear', 'piecewise', 'table']
    return sorted(runs, key=lambda p: order.index(p.name) if p.name in order else 99)


def render_dir(run_dir, *, fps=None, size=None, start=None, end=None, strip=True,
               quiet=False) -> Path:
    """Render ``run_dir`` to ``run_dir/video.mp4`` in a child process.

    Raises:
      InputError: bad folder or options.
      NoBackend: neither EGL nor OSMesa could make a context.
    """
    run_dir = Path(run_dir)
    _runs(run_dir)
    args = [sys.executable, '-m', 'dssa_mujoco.render', str(run_dir)]
    for flag, value in (('--fps', fps), ('--size', size), ('--start', start), ('--end', end)):
        if value is not None:
            args += [flag, str(value)]
    if not strip:
        args.append('--no-strip')
    if quiet:
        args.append('--quiet')
    backends = [os.environ['MUJOCO_GL']] if os.environ.get('MUJOCO_GL') else BACKENDS
    tried = []
    for backend in backends:
        env = dict(os.environ, MUJOCO_GL=backend)
        if backend == 'osmesa':
            env.setdefault('PYOPENGL_PLATFORM', 'osmesa')
        r = subprocess.run(args, env=env)
        if r.returncode == 0:
            return run_dir / 'video.mp4'
        if r.returncode == 2:
            raise InputError(f'{run_dir}: bad rendering options (see above)')
        if r.returncode != 3:   # failed for another reason than the GL context
            raise RuntimeError(f'rendering {run_dir} failed (status {r.returncode})')
        tried.append(backend)
    raise NoBackend('no OpenGL backend for off-screen rendering (tried '
                    + '; '.join(tried) + '): install Mesa\'s EGL (Debian: libegl1 '
                    'libgl1-mesa-dri) or OSMesa (libosmesa6)')


# ----------------------------------------------------------------------------
# The child process: MUJOCO_GL is set, mujoco may be imported.

def _load(run: Path):
    from .outputs import read_csv
    from .scenario import read_toml
    return read_csv(run / 'timeseries.csv'), read_toml(run / 'scenario.resolved.toml')


def _frames_for(cols, t_frames):
    idx = np.searchsorted(cols['t_s'], t_frames).clip(0, len(cols['t_s']) - 1)
    return idx


class Scene:
    """One run's model and renderer."""

    def __init__(self, run: Path, width: int, height: int):
        import mujoco
        from .models import PARTS, heights_matrix, load_spec
        from .scenario import MODEL_OF_KIND
        self.cols, self.table = _load(run)
        kind = self.table['scenario']['kind']
        self.model = load_spec(MODEL_OF_KIND[kind]).compile()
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
        return self.renderer.render()


def _scene(run: Path, width: int, height: int) -> Scene:
    from .scenario import read_toml
    if read_toml(run / 'scenario.resolved.toml')['scenario']['kind'] == 'full_car':
        from .full_car_render import FullCarScene
        return FullCarScene(run, width, height)
    return Scene(run, width, height)


class Panel:
    """Text and a strip chart of body acceleration under a scene.

    matplotlib draws the static part once (label, strip chart); each frame
    then only copies it, writes the text with Pillow and draws the time
    cursor as a pixel column (15 ms a frame with matplotlib blitting, under
    1 ms so).
    """

    def __init__(self, cols, label: str, width: int, height: int, t0: float, t1: float,
                 strip: bool, speed: float):
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        from matplotlib import font_manager
        from PIL import ImageFont
        dpi = 100
        fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        fig.patch.set_facecolor('white')
        self.cols, self.speed = cols, speed
        fig.text(0.99, 0.96, label, va='top', ha='right', fontsize=max(8, height // 12),
                 weight='bold')
        self.cursor = None
        if strip:
            ax = fig.add_axes([0.07, 0.14, 0.9, 0.48])
            m = (cols['t_s'] >= t0) & (cols['t_s'] <= t1)
            ax.plot(cols['t_s'][m], cols['body_acc_mps2'][m], lw=0.7, color='#dd5f32')
            ax.set_xlim(t0, t1)
            ax.set_ylabel('body acc.\n(m/s²)', fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            fig.canvas.draw()
            # the time axis in image pixels: columns for t0, t1; rows of the axes
            (x0, y0), (x1, y1) = ax.transData.transform([(t0, ax.get_ylim()[0]),
                                                        (t1, ax.get_ylim()[1])])
            self.cursor = (t0, t1, x0, x1, int(round(height - y1)), int(round(height - y0)))
        fig.canvas.draw()
        self.background = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        plt.close(fig)
        mono = font_manager.findfont(font_manager.FontProperties(family='monospace'))
        self.font = ImageFont.truetype(mono, size=round(max(7, height // 16) * dpi / 72))
        self.origin = (round(0.01 * width), round(0.04 * height))

    def frame(self, k: int) -> np.ndarray:
        from PIL import Image, ImageDraw
        c = self.cols
        image = Image.fromarray(self.background)
        ImageDraw.Draw(image).multiline_text(
            self.origin,
            f't = {c["t_s"][k]:6.2f} s   v = {3.6 * self.speed:5.1f} km/h\n'
            f'damper force {c["damper_force_N"][k]:7.0f} N   '
            f'body acc. {c["body_acc_mps2"][k]:6.2f} m/s²', font=self.font, fill=(0, 0, 0))
        out = np.array(image)
        if self.cursor is not None:
            t0, t1, x0, x1, top, bottom = self.cursor
            col = int(round(x0 + (c['t_s'][k] - t0) / (t1 - t0) * (x1 - x0)))
            out[top:bottom, max(col, 0):col + 1] = 0
        return out


def use_bundled_ffmpeg() -> None:
    """Point mediapy at imageio-ffmpeg's binary when no ffmpeg is on the PATH."""
    import shutil

    import mediapy
    if shutil.which('ffmpeg') is None:
        import imageio_ffmpeg
        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


def _child(argv) -> int:
    import argparse
    try:
        import mujoco  # noqa: F401 - the GL backend is picked here
    except Exception as e:  # noqa: BLE001 - e.g. PyOpenGL without libOSMesa
        print(f'note: no OpenGL with MUJOCO_GL={os.environ.get("MUJOCO_GL")} '
              f'({type(e).__name__}: {e})', file=sys.stderr)
        return 3
    ap = argparse.ArgumentParser(prog='dssa_mujoco.render')
    ap.add_argument('run_dir')
    ap.add_argument('--fps', type=int)
    ap.add_argument('--size')
    ap.add_argument('--start', type=float)
    ap.add_argument('--end', type=float)
    ap.add_argument('--no-strip', action='store_true')
    ap.add_argument('--quiet', action='store_true')
    a = ap.parse_args(argv)
    run_dir = Path(a.run_dir)
    runs = _runs(run_dir)
    from .scenario import read_toml
    first = read_toml(runs[0] / 'scenario.resolved.toml')
    fps = a.fps or int(first.get('output', {}).get('fps', 30))
    size = a.size or first.get('output', {}).get('size', '960x540')
    width, height = (int(v) for v in size.lower().split('x'))
    n = len(runs)
    panel_w = (width // n) // 2 * 2
    scene_h = (height * 3 // 4) // 2 * 2 if not a.no_strip else (height - 60) // 2 * 2
    panel_h = height - scene_h
    try:
        scenes = [_scene(r, panel_w, scene_h) for r in runs]
    except Exception as e:  # noqa: BLE001 - any failure to make a GL context
        print(f'note: no OpenGL context with MUJOCO_GL={os.environ.get("MUJOCO_GL")} '
              f'({type(e).__name__}: {e})', file=sys.stderr)
        return 3
    t = scenes[0].cols['t_s']
    t0 = a.start if a.start is not None else float(t[0])
    t1 = a.end if a.end is not None else float(t[-1])
    if not t[0] <= t0 < t1 <= t[-1] + 1e-9:
        print(f'error: --start/--end must lie within 0-{t[-1]:.3g} s', file=sys.stderr)
        return 2
    t_frames = np.arange(t0, t1, 1.0 / fps)
    panels = [Panel(s.cols, runs[i].name if n > 1 else s.mode, panel_w, panel_h, t0, t1,
                    not a.no_strip, s.speed) for i, s in enumerate(scenes)]
    import mediapy
    use_bundled_ffmpeg()
    from .progress import Progress
    out = run_dir / 'video.mp4'
    tmp = run_dir / 'video.tmp.mp4'
    with Progress(len(t_frames), 'rendering', enabled=not a.quiet, unit='frames') as bar, \
            mediapy.VideoWriter(tmp, shape=(scene_h + panel_h, panel_w * n), fps=fps,
                                codec='h264') as writer:
        idx = [_frames_for(s.cols, t_frames) for s in scenes]
        for j in range(len(t_frames)):
            tiles = [np.vstack([s.frame(idx[i][j]), p.frame(idx[i][j])])
                     for i, (s, p) in enumerate(zip(scenes, panels))]
            writer.add_image(np.hstack(tiles))
            bar.update(j + 1)
    os.replace(tmp, out)
    if not a.quiet:
        print(f'wrote {out} ({len(t_frames)} frames, {panel_w * n}x{scene_h + panel_h}, '
              f'{fps} fps)', file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(_child(sys.argv[1:]))
