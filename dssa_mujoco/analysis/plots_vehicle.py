"""Plots of a vehicle of several corners (``kinds.Layout``): its comfort
sites, body angles, damper strokes and tire loads, one colour per corner."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import ZONE_COLORS, envelope, psds as plot_psds, pyplot, save_figure

CORNER_COLORS = ('#4c72b0', '#dd5f32', '#55a868', '#8172b2', '#937860', '#da8bc3',
                 '#8c8c8c', '#ccb974')
RUN_STYLES = ('-', '--', ':', '-.')


def plot_columns(layout) -> tuple[str, ...]:
    """The columns these plots read."""
    cols = ['t_s']
    for s in layout.sites:
        cols += [s.z, s.acc]
    cols += list(layout.angles)
    for c in layout.corners:
        cols += [c.column('damper_stroke_m'), c.column('tire_force_N')]
    return tuple(dict.fromkeys(cols))


def time_histories(runs: dict, layout, path: Path, title: str, orifice=None,
                   window_s=None) -> Path:
    """Per run (line style) and corner (colour): the first comfort site's
    height and every site's acceleration, the body angles, each damper's
    stroke (the orifice's zones shaded) and each tire's load."""
    plt = pyplot()
    if window_s is not None:
        runs = {k: {c: np.asarray(v)[(r['t_s'] >= window_s[0]) & (r['t_s'] <= window_s[1])]
                    for c, v in r.items()} for k, r in runs.items()}
        title += f'  ({window_s[0]:g}-{window_s[1]:g} s)'
    panels = [('site', 'height (mm)'), ('acc', 'vertical acceleration (m/s²)')]
    panels += [(a, a.replace('_rad', '').replace('_', ' ') + ' (mrad)') for a in layout.angles]
    panels += [('stroke', 'damper stroke (mm), + extension'), ('tire', 'tire load (kN)')]
    fig, ax = plt.subplots(len(panels), 1, figsize=(10, 2.1 * len(panels) + 0.8), sharex=True,
                           layout='constrained')
    ax = dict(zip((p[0] for p in panels), np.atleast_1d(ax)))
    first = layout.sites[0]
    for i, (label, r) in enumerate(runs.items()):
        t, ls = r['t_s'], RUN_STYLES[i % len(RUN_STYLES)]

        def line(a, y, col, name):
            a.plot(*envelope(t, np.asarray(y)), color=col, ls=ls, lw=0.8, label=name)
        line(ax['site'], 1000 * r[first.z], 'k', f'{first.name} ({label})')
        for j, s in enumerate(layout.sites):
            line(ax['acc'], r[s.acc], CORNER_COLORS[j % len(CORNER_COLORS)],
                 f'{s.name} ({label})')
        for a in layout.angles:
            line(ax[a], 1000 * r[a], 'k', label)
        for j, c in enumerate(layout.corners):
            col = CORNER_COLORS[j % len(CORNER_COLORS)]
            line(ax['stroke'], 1000 * r[c.column('damper_stroke_m')], col, f'{c.name} ({label})')
            line(ax['tire'], r[c.column('tire_force_N')] / 1000, col, f'{c.name} ({label})')
    if orifice is not None:
        z1, z2, c0 = (1000 * orifice.soft_half_length_m, 1000 * orifice.taper_length_m,
                      1000 * orifice.center_m)
        ax['stroke'].axhspan(c0 - z1, c0 + z1, color=ZONE_COLORS[0], zorder=0)
        for sgn in (-1, 1):
            ax['stroke'].axhspan(c0 + sgn * z1, c0 + sgn * (z1 + z2), color=ZONE_COLORS[1],
                                 zorder=0)
    for key, label in panels:
        ax[key].set_ylabel(label)
        ax[key].legend(loc='upper right', ncol=4, fontsize='small')
    ax[panels[-1][0]].set_xlabel('time (s)')
    fig.suptitle(title + '   (runs: ' + ', '.join(
        f'{label} {RUN_STYLES[i % len(RUN_STYLES)]}' for i, label in enumerate(runs)) + ')')
    return save_figure(fig, path)


def psds(runs: dict, layout, path: Path, title: str) -> Path:
    """PSDs of every comfort site's acceleration (the first one with its
    Wk-weighted PSD) and of the body angles."""
    keys = [(s.acc, f'{s.name} acceleration ((m/s²)²/Hz)') for s in layout.sites]
    keys += [(a, f'{a.replace("_rad", "").replace("_", " ")} (rad²/Hz)') for a in layout.angles]
    return plot_psds(runs, path, title, keys=keys, weighted=layout.sites[0].acc)
