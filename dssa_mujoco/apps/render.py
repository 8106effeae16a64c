"""Off-screen videos of finished runs (``dssa render``, ``--video``).

Rendering reads a run folder's ``timeseries.csv`` (every joint coordinate is
in it) and ``scenario.resolved.toml``, so it never slows a simulation and can
be done later.  The OpenGL backend is chosen at MuJoCo import time, so each
video is drawn in a child process: ``MUJOCO_GL=egl`` first (Mesa's software
renderer where there is no GPU), then ``osmesa``; the user's own
``MUJOCO_GL`` is respected.  A folder of ``dssa compare`` gives one video
with the dampers side by side, synchronised and labelled.

The picture, one tile per run: a title bar (the run's name and damper), the
side camera with the road drawn as its profile along the view (the heights
the tire has met behind it and will meet ahead, ``z(x) = road(t + x / v)``,
light and dark stretches scrolling at the driving speed; a rig's base plate
moves as the base), the spring, tube and rod moving, the orifice band on the
tube coloured by the zone the piston is in (green soft, amber transient, red
hard), and under it the time, speed, damper force and body acceleration over
a strip chart of body acceleration.  Runs of a comparison go into a grid of
tiles at least ``MIN_TILE_W`` pixels wide: as many columns as ``--size``'s
width holds, as many rows as needed (the frame grows).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from .full_car_render import FullCarScene
from .post_rig_render import PostRigScene
from .render_scene import Scene, frames_for

BACKENDS = ('egl', 'osmesa')
MIN_TILE_W = 480              # px: the narrowest tile of a comparison

def layout(n: int, width: int, height: int, strip: bool = True) -> dict:
    """Tile grid and pixel sizes for ``n`` runs at ``--size`` ``width x height``.

    One run: one tile of the given size.  Several: ``cols = max(1, width //
    MIN_TILE_W)`` columns (at most n), tiles ``max(width // cols, MIN_TILE_W)``
    wide and ``height`` tall, rows as needed.  Each tile: a title bar, the
    scene, the text and strip panel under it.  Sizes are even (H.264).
    """
    cols = 1 if n == 1 else min(n, max(1, width // MIN_TILE_W))
    rows = -(-n // cols)
    tile_w = (width if n == 1 else max(width // cols, MIN_TILE_W)) // 2 * 2
    height = height // 2 * 2
    title_h = max(18, height // 18) // 2 * 2
    panel_h = (height // 4 if strip else max(40, height // 9)) // 2 * 2
    scene_h = height - title_h - panel_h
    return {'cols': cols, 'rows': rows, 'tile_w': tile_w, 'tile_h': height,
            'title_h': title_h, 'scene_h': scene_h, 'panel_h': panel_h,
            'frame': (rows * height, cols * tile_w)}


def _fit_font(path: str, lines: list[str], width: int, height: int):
    """The largest font at ``path`` (at most ``height`` px a line) whose widest
    line of ``lines`` fits in ``width`` px."""
    from PIL import ImageFont
    size = max(6, height)
    while True:
        font = ImageFont.truetype(path, size=size)
        if size <= 6 or max(font.getlength(s) for s in lines) <= width:
            return font
        size -= 1


class NoBackend(RuntimeError):
    pass


def _runs(run_dir: Path) -> list[Path]:
    from ..files import has_run_table
    if has_run_table(run_dir):
        return [run_dir]
    runs = sorted(p for p in run_dir.iterdir() if p.is_dir() and has_run_table(p))
    if not runs:
        raise InputError(f'{run_dir}: not a run folder (no timeseries.csv or .parquet) nor '
                         'a comparison')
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
    args = [sys.executable, '-m', 'dssa_mujoco.apps.render', str(run_dir)]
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

class Title:
    """The bar over a tile: the run's name, centred, bold."""

    def __init__(self, text: str, width: int, height: int):
        from matplotlib import font_manager
        from PIL import Image, ImageDraw
        bold = font_manager.findfont(font_manager.FontProperties(weight='bold'))
        font = _fit_font(bold, [text], width - 8, int(0.8 * height))
        image = Image.new('RGB', (width, height), (235, 235, 238))
        ImageDraw.Draw(image).text((width // 2, height // 2), text, font=font, fill=(0, 0, 0),
                                   anchor='mm')
        self.image = np.array(image)


# The scene of each kind of ``vehicles.kinds.KINDS`` that has a vehicle.
SCENES = {'road': Scene, 'rig': Scene, 'full_car': FullCarScene, 'mjcf': PostRigScene}


def _scene(run: Path, width: int, height: int):
    """The scene of a run folder, by its kind (``SCENES``)."""
    from ..scenario import read_toml
    kind = read_toml(run / 'scenario.resolved.toml')['scenario']['kind']
    return SCENES[kind](run, width, height)


class Panel:
    """Text and a strip chart of body acceleration under a scene.

    Top down: two lines of text (time and speed; damper force and body
    acceleration), their font the largest that fits the tile's width, then
    the strip chart in the space left below them, so that nothing overlaps.
    matplotlib draws the strip chart once; each frame then only copies it,
    writes the text with Pillow and draws the time cursor as a pixel column.
    """

    TEMPLATE = ('t = {t:6.2f} s   v = {v:5.1f} km/h',
                '{force} {f:7.0f} N   {acc} {a:6.2f} m/s²')

    def __init__(self, cols, width: int, height: int, t0: float, t1: float,
                 strip: bool, speed: float, labels=('damper force', 'body acc.')):
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        from matplotlib import font_manager
        dpi = 100
        self.cols, self.speed = cols, speed
        self.labels = {'force': labels[0], 'acc': labels[1]}
        mono = font_manager.findfont(font_manager.FontProperties(family='monospace'))
        widest = [line.format(t=-999.99, v=-999.9, f=-99999.0, a=-99.99, **self.labels)
                  for line in self.TEMPLATE]
        margin = max(2, round(0.01 * width))
        line_h = max(9, (height // 6 if strip else height // 2 - 2))
        self.font = _fit_font(mono, widest, width - 2 * margin, line_h)
        ascent, descent = self.font.getmetrics()
        self.spacing = 2
        text_bottom = margin + 2 * (ascent + descent) + self.spacing
        self.origin = (margin, margin)
        self.text_bottom, self.strip_top = text_bottom, None
        fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        fig.patch.set_facecolor('white')
        self.cursor = None
        # the strip chart from below the text to the tick labels at the bottom,
        # where there is room for one (24 px of axes)
        room = height - (text_bottom + 6) - 16
        if strip and room >= 24:
            ax = fig.add_axes([0.1, 16 / height, 0.88, room / height])
            m = (cols['t_s'] >= t0) & (cols['t_s'] <= t1)
            ax.plot(cols['t_s'][m], cols['body_acc_mps2'][m], lw=0.7, color='#dd5f32')
            ax.set_xlim(t0, t1)
            ax.set_ylabel('m/s²', fontsize=6, labelpad=1)
            ax.tick_params(labelsize=6, pad=1)
            ax.grid(alpha=0.3)
            fig.canvas.draw()
            # the time axis in image pixels: columns for t0, t1; rows of the axes
            (x0, y0), (x1, y1) = ax.transData.transform([(t0, ax.get_ylim()[0]),
                                                        (t1, ax.get_ylim()[1])])
            self.cursor = (t0, t1, x0, x1, int(round(height - y1)), int(round(height - y0)))
            # the axes' top edge, tick labels included, in image rows
            box = ax.get_tightbbox(fig.canvas.get_renderer())
            self.strip_top = int(np.floor(height - box.y1))
        fig.canvas.draw()
        self.background = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        plt.close(fig)

    def text(self, k: int) -> str:
        c = self.cols
        return '\n'.join(self.TEMPLATE).format(t=c['t_s'][k], v=3.6 * self.speed,
                                               f=c['damper_force_N'][k],
                                               a=c['body_acc_mps2'][k], **self.labels)

    def frame(self, k: int) -> np.ndarray:
        from PIL import Image, ImageDraw
        c = self.cols
        image = Image.fromarray(self.background)
        ImageDraw.Draw(image).multiline_text(self.origin, self.text(k), font=self.font,
                                             fill=(0, 0, 0), spacing=self.spacing)
        out = np.array(image)
        if self.cursor is not None:
            t0, t1, x0, x1, top, bottom = self.cursor
            col = int(round(x0 + (c['t_s'][k] - t0) / (t1 - t0) * (x1 - x0)))
            out[top:bottom, max(col, 0):col + 1] = 0
        return out


def tile_title(run: Path, mode: str, several: bool) -> str:
    """A tile's title: the damper, and the run's folder where that differs."""
    return f'{run.name} damper' if several and run.name == mode else (
        f'{run.name} ({mode} damper)' if several else f'{mode} damper')


def use_bundled_ffmpeg() -> None:
    """Point mediapy at imageio-ffmpeg's binary when no ffmpeg is on the PATH."""
    import shutil

    import mediapy
    if shutil.which('ffmpeg') is None:
        import imageio_ffmpeg
        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


# The options of ``dssa render`` (and of this module's child process), with
# their help lines: ``cli.py`` may build its parser from the same list.
OPTIONS = (
    ('run_dir', dict(help='a run folder (with timeseries.csv) or a comparison folder '
                          '(one video, the runs side by side)')),
    ('--fps', dict(type=int, metavar='N',
                   help='frames per second (default: output.fps of the run, 30)')),
    ('--size', dict(metavar='WxH',
                    help='pixels of one run\'s picture (default: output.size, 960x540); a '
                         f'comparison puts its runs in a grid of tiles at least {MIN_TILE_W} '
                         'px wide, as many columns as W holds, and the frame grows by rows')),
    ('--start', dict(type=float, metavar='S', help='first second to show (default: 0)')),
    ('--end', dict(type=float, metavar='S',
                   help='last second to show (default: the end of the run)')),
    ('--no-strip', dict(action='store_true',
                        help='no strip chart of body acceleration under the scene')),
    ('--quiet', dict(action='store_true', help='no progress bar')),
)


def _child(argv) -> int:
    import argparse
    try:
        import mujoco  # noqa: F401 - the GL backend is picked here
    except Exception as e:  # noqa: BLE001 - e.g. PyOpenGL without libOSMesa
        print(f'note: no OpenGL with MUJOCO_GL={os.environ.get("MUJOCO_GL")} '
              f'({type(e).__name__}: {e})', file=sys.stderr)
        return 3
    ap = argparse.ArgumentParser(prog='dssa_mujoco.apps.render',
                                 description='render video.mp4 of a run or comparison folder')
    for flag, kw in OPTIONS:
        ap.add_argument(flag, **kw)
    a = ap.parse_args(argv)
    run_dir = Path(a.run_dir)
    runs = _runs(run_dir)
    from ..scenario import read_toml
    first = read_toml(runs[0] / 'scenario.resolved.toml')
    fps = a.fps or int(first.get('output', {}).get('fps', 30))
    size = a.size or first.get('output', {}).get('size', '960x540')
    width, height = (int(v) for v in size.lower().split('x'))
    n = len(runs)
    g = layout(n, width, height, strip=not a.no_strip)
    try:
        scenes = [_scene(r, g['tile_w'], g['scene_h']) for r in runs]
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
    titles = [Title(tile_title(r, s.mode, n > 1), g['tile_w'], g['title_h'])
              for r, s in zip(runs, scenes)]
    panels = [Panel(s.cols, g['tile_w'], g['panel_h'], t0, t1, not a.no_strip, s.speed,
                    s.labels) for s in scenes]
    blank = np.full((g['tile_h'], g['tile_w'], 3), 255, dtype=np.uint8)
    import mediapy
    use_bundled_ffmpeg()
    from ..progress import Progress
    out = run_dir / 'video.mp4'
    tmp = run_dir / 'video.tmp.mp4'
    with Progress(len(t_frames), 'rendering', enabled=not a.quiet, unit='frames') as bar, \
            mediapy.VideoWriter(tmp, shape=g['frame'], fps=fps, codec='h264') as writer:
        idx = [frames_for(s.cols, t_frames) for s in scenes]
        for j in range(len(t_frames)):
            tiles = [np.vstack([ti.image, s.frame(idx[i][j]), p.frame(idx[i][j])])
                     for i, (ti, s, p) in enumerate(zip(titles, scenes, panels))]
            tiles += [blank] * (g['rows'] * g['cols'] - n)
            writer.add_image(np.vstack([np.hstack(tiles[r * g['cols']:(r + 1) * g['cols']])
                                        for r in range(g['rows'])]))
            bar.update(j + 1)
    os.replace(tmp, out)
    if not a.quiet:
        print(f'wrote {out} ({len(t_frames)} frames, {g["frame"][1]}x{g["frame"][0]}, '
              f'{fps} fps)', file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(_child(sys.argv[1:]))
