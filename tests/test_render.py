"""Off-screen videos: decodable, the right size and length, not blank, moving."""

from pathlib import Path

import numpy as np
import pytest

from dssa_mujoco.apps import render as R
from dssa_mujoco.apps.cli import main
from dssa_mujoco.apps.render import NoBackend, render_dir


def _decode(path):
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta['size']
    return meta, np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])


def _render_or_skip(run_dir, **kw):
    try:
        return render_dir(run_dir, quiet=True, **kw)
    except NoBackend as e:
        pytest.skip(f'no OpenGL backend on this machine: {e}')


@pytest.fixture(scope='module')
def bump_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp('render') / 'cmp'
    assert main(['compare', 'bump_30kmh', '--dampers', 'passive,dssa', '--out', str(out),
                 '--quiet', '--set', 'scenario.duration_s=1.2']) == 0
    return out


@pytest.mark.slow
def test_single_run_video(bump_runs):
    run = bump_runs / 'dssa'
    path = _render_or_skip(run, fps=20, size='320x240', start=0.2, end=1.0)
    meta, frames = _decode(path)
    assert meta['codec'] == 'h264'
    assert frames.shape == (16, 240, 320, 3)
    assert frames.std() > 20, 'frames are blank'
    # the car moves over the bump: the scene changes between frames
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5


@pytest.mark.slow
def test_side_by_side_has_both_panels(bump_runs):
    # 480 px wide holds one 480 px tile a row: the two runs stack, the frame grows
    path = _render_or_skip(bump_runs, fps=10, size='480x240', start=0.4, end=0.8,
                           strip=False)
    _, frames = _decode(path)
    assert frames.shape[1:] == (480, 480, 3)
    top, bottom = frames[:, :240], frames[:, 240:]
    assert top.std() > 20 and bottom.std() > 20
    # each tile opens with its title bar: light background, dark letters
    bar = frames[0, 2:10, :, :].astype(int)
    assert bar.mean() > 200 and bar.min() < 80


@pytest.mark.parametrize('n, size, grid, tile_w, frame', [
    (1, (320, 240), (1, 1), 320, (240, 320)),
    (2, (960, 540), (2, 1), 480, (540, 960)),
    (4, (960, 540), (2, 2), 480, (1080, 960)),
    (3, (1280, 720), (2, 2), 640, (1440, 1280)),
    (2, (640, 360), (1, 2), 640, (720, 640)),
    (2, (320, 240), (1, 2), 480, (480, 480)),
])
def test_tiles_are_at_least_480_px_wide_and_the_frame_grows(n, size, grid, tile_w, frame):
    g = R.layout(n, *size)
    assert (g['cols'], g['rows']) == grid and g['tile_w'] == tile_w and g['frame'] == frame
    assert g['title_h'] + g['scene_h'] + g['panel_h'] == g['tile_h']
    if n > 1:
        assert g['tile_w'] >= R.MIN_TILE_W


def _columns(n=500):
    t = np.arange(n) / 100.0
    return {'t_s': t, 'road_m': 0.01 * np.sin(t), 'damper_force_N': -12345.0 + 0 * t,
            'body_acc_mps2': -12.34 + np.sin(5 * t)}


@pytest.mark.parametrize('width, height', [(480, 135), (640, 180), (960, 135), (480, 60)])
def test_panel_text_fits_and_does_not_overlap_the_strip_chart(width, height):
    cols = _columns()
    panel = R.Panel(cols, width, height, 0.0, 4.99, True, 16.7)
    if height >= 100:
        assert panel.strip_top is not None
    if panel.strip_top is not None:      # too low a panel drops the chart, not the text
        assert panel.text_bottom <= panel.strip_top, 'the text runs into the strip chart'
    for line in panel.text(3).splitlines():
        assert panel.origin[0] + panel.font.getlength(line) <= width
    frame = panel.frame(3)
    assert frame.shape == (height, width, 3)


def test_title_bar_holds_its_text():
    bar = R.Title('piecewise (linear damper)', 480, 30).image
    dark = np.argwhere(bar.min(axis=2) < 100)
    assert dark.size and dark[:, 1].min() > 0 and dark[:, 1].max() < 479
    assert R.tile_title(Path('dssa'), 'dssa', True) == 'dssa damper'
    assert R.tile_title(Path('my_run'), 'hard', True) == 'my_run (hard damper)'


def test_the_road_is_drawn_as_the_profile_the_tire_meets():
    from types import SimpleNamespace
    cols = _columns()
    scene = SimpleNamespace(cols=cols, speed=10.0)
    x = np.array([-2.0, 0.0, 1.5])
    z = R.Scene.road_heights(scene, 2.0, x)
    # the height under the tire now, and what it met 0.2 s ago and meets in 0.15 s
    np.testing.assert_allclose(z, 0.01 * np.sin(np.array([1.8, 2.0, 2.15])), atol=1e-9)


def test_every_render_option_has_a_help_line():
    flags = [flag for flag, _ in R.OPTIONS]
    expected = {'run_dir', '--fps', '--size', '--start', '--end', '--no-strip', '--quiet'}
    assert expected <= set(flags)
    assert all(kw.get('help') for _, kw in R.OPTIONS)


def test_render_refuses_to_overwrite_and_checks_options(bump_runs, capsys):
    run = bump_runs / 'passive'
    (run / 'video.mp4').write_bytes(b'old')
    assert main(['render', str(run), '--quiet']) == 2
    assert (run / 'video.mp4').read_bytes() == b'old'
    assert main(['render', str(run), '--size', 'big', '--force', '--quiet']) == 2
    assert main(['render', str(run.parent.parent), '--quiet']) == 2
