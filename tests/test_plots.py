"""The plots' layout: nothing overlaps or is cut, every curve has its own style."""

import numpy as np
import pytest

from dssa_mujoco.analysis import plots as P
from dssa_mujoco.analysis import transmissibility as T


@pytest.fixture
def keep_figure(monkeypatch):
    """Draw the figure as ``save_figure`` would, and keep it for inspection."""
    kept = []

    def save(fig, path):
        fig.canvas.draw()
        kept.append(fig)
        return path
    monkeypatch.setattr(P, 'save_figure', save)
    yield kept
    import matplotlib.pyplot as plt
    for fig in kept:
        plt.close(fig)


def _box(artist, fig):
    return artist.get_window_extent(fig.canvas.get_renderer())


def _inside(box, fig):
    frame = fig.bbox
    return (box.x0 >= frame.x0 - 0.5 and box.x1 <= frame.x1 + 0.5
            and box.y0 >= frame.y0 - 0.5 and box.y1 <= frame.y1 + 0.5)


def test_zone_legend_does_not_cover_the_axis_label(keep_figure, tmp_path):
    P.zone_occupancy({'passive': (0.43, 0.23, 0.34), 'dssa': (0.42, 0.24, 0.34)},
                     tmp_path / 'z.png', 'where the piston was')
    fig = keep_figure[0]
    ax = fig.axes[0]
    legend = fig.legends[0] if fig.legends else ax.get_legend()
    label, leg = _box(ax.xaxis.label, fig), _box(legend, fig)
    assert not label.overlaps(leg)
    assert _inside(leg, fig) and _inside(label, fig)
    for tick in ax.get_xticklabels():
        assert not _box(tick, fig).overlaps(leg)


def test_transmissibility_titles_fit_the_figure(keep_figure, tmp_path):
    f = np.linspace(0.1, 40, 400)
    tr = T.Transmissibility(f, 1 / (1 + 1j * f), 1 / (1 + 1j * f), np.ones_like(f))
    P.transmissibility({'passive': tr, 'dssa': tr}, tmp_path / 't.png', 'a road (H1)')
    fig = keep_figure[0]
    titles = [a.title for a in fig.axes if a.get_title()]
    assert len(titles) == 2
    for t in titles:
        assert _inside(_box(t, fig), fig), t.get_text()
    left, right = (_box(t, fig) for t in titles)
    assert not left.overlaps(right)


class _Test:
    def __init__(self, a, v):
        self.amplitude_m, self.peak_vel_mps = a, v
        self.force_N = np.array([-800 * v, 1700 * v])
        self.energy_per_cycle_J = 4 * a * 1200 * v


def test_every_energy_and_characteristic_curve_has_its_own_style(keep_figure, tmp_path):
    tests = [_Test(a, v) for a in (0.005, 0.012, 0.025, 0.05)
             for v in (0.05, 0.13, 0.26, 0.52, 1.04, 1.5)]
    P.dyno_characteristic({'dssa': tests, 'passive': tests}, tmp_path / 'c.png', 'series')
    fig = keep_figure[0]
    characteristic, energy = fig.axes

    def style(line):
        return line.get_color(), str(line._dash_pattern), line.get_marker()
    # the characteristic: one labelled curve per (mode, amplitude) for
    # rebound; its compression branch repeats that curve's style, unlabelled
    named = [ln for ln in characteristic.get_lines() if not ln.get_label().startswith('_')]
    assert len(named) == 8 and len({style(ln) for ln in named}) == 8
    curves = [ln for ln in characteristic.get_lines() if ln.get_marker() != 'None']
    assert len({style(ln) for ln in curves}) == 8
    # energy per cycle: one curve per (mode, velocity), every one its own style
    assert len(energy.get_lines()) == 12
    assert len({style(ln) for ln in energy.get_lines()}) == 12


def test_coinciding_tradeoff_points_share_one_label(monkeypatch, tmp_path):
    """hard is the passive damper by default: one label, "passive = hard"."""
    from dssa_mujoco.analysis import plots_compare as PC, tradeoff
    kept = []

    def save(fig, path):
        fig.canvas.draw()
        kept.append(fig)
        return path
    monkeypatch.setattr(PC, 'save_figure', save)
    m = {'passive': {tradeoff.X_KEY: 800.0, tradeoff.Y_KEY: 0.9},
         'hard': {tradeoff.X_KEY: 800.0, tradeoff.Y_KEY: 0.9},
         'soft': {tradeoff.X_KEY: 900.0, tradeoff.Y_KEY: 0.8},
         'dssa': {tradeoff.X_KEY: 850.0, tradeoff.Y_KEY: 0.84}}
    PC.tradeoff(tradeoff.analyse(m), tmp_path / 't.png', 'test')
    texts = [t.get_text() for t in kept[0].axes[0].texts]
    assert 'passive = hard' in texts and 'passive' not in texts and 'hard' not in texts
    assert 'soft' in texts and 'dssa' in texts
    import matplotlib.pyplot as plt
    plt.close(kept[0])
