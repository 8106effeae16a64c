"""Off-screen videos: decodable, the right size and length, not blank, moving."""

import numpy as np
import pytest

from dssa_mujoco.cli import main
from dssa_mujoco.render import NoBackend, render_dir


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


def test_single_run_video(bump_runs):
    run = bump_runs / 'dssa'
    path = _render_or_skip(run, fps=20, size='320x240', start=0.2, end=1.0)
    meta, frames = _decode(path)
    assert meta['codec'] == 'h264'
    assert frames.shape == (16, 240, 320, 3)
    assert frames.std() > 20, 'frames are blank'
    # the car moves over the bump: the scene changes between frames
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5


def test_side_by_side_has_both_panels(bump_runs):
    path = _render_or_skip(bump_runs, fps=10, size='480x240', start=0.4, end=0.8,
                           strip=False)
    _, frames = _decode(path)
    assert frames.shape[1:] == (240, 480, 3)
    left, right = frames[:, :, :240], frames[:, :, 240:]
    assert left.std() > 20 and right.std() > 20


def test_render_refuses_to_overwrite_and_checks_options(bump_runs, capsys):
    run = bump_runs / 'passive'
    (run / 'video.mp4').write_bytes(b'old')
    assert main(['render', str(run), '--quiet']) == 2
    assert (run / 'video.mp4').read_bytes() == b'old'
    assert main(['render', str(run), '--size', 'big', '--force', '--quiet']) == 2
    assert main(['render', str(run.parent.parent), '--quiet']) == 2
