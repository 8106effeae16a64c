"""The comparison report's own plots: the seed's Fig. 10(b), the comfort /
road-holding trade-off and the damper's displacement sensitivity on the road.

Drawing only; the numbers come from ``claims`` and ``tradeoff``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import ZONE_COLORS, pyplot, save_figure, color
from .tradeoff import blend_label


def deflection_psds(f: np.ndarray, psd: dict, bands: dict, path: Path, title: str,
                    setting=None) -> Path:
    """Suspension-deflection PSD of every mode on log axes (the seed's
    Fig. 10(b)), the claims' bands shaded; below, each mode over passive."""
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout='constrained',
                           gridspec_kw={'height_ratios': [3, 1.3]})
    shown = (f >= 0.3) & (f <= 40)
    base = 'passive' if 'passive' in psd else next(iter(psd))
    for i, (mode, p) in enumerate(psd.items()):
        same = mode != base and np.array_equal(p, psd[base])
        kw = dict(color=color(mode, i), lw=1.3 if mode in ('dssa', 'passive') else 1.0,
                  ls='--' if same else '-',
                  label=f'{mode} (identical to {base})' if same else mode)
        ax[0].loglog(f[shown], p[shown], **kw)
        if mode != base:
            ax[1].semilogx(f[shown], p[shown] / psd[base][shown], **kw)
    names = {'sprung': 'sprung-mass resonance', 'unsprung': 'unsprung-mass resonance'}
    for k, (name, band) in enumerate((n, bands[n]) for n in names if n in bands):
        for a in ax:
            a.axvspan(*band, color=('#e8eef8', '#fbeccb')[k], zorder=0)
        ax[0].text(np.sqrt(band[0] * band[1]), 0.02,
                   f'{names[name]}\n{band[0]:.2f}-{band[1]:.2f} Hz',
                   transform=ax[0].get_xaxis_transform(), ha='center', va='bottom', fontsize=8)
    ax[1].axhline(1.0, color='0.5', lw=0.7)
    ax[0].set_ylabel('suspension deflection PSD (m²/Hz)')
    ax[1].set_ylabel(f'over {base}')
    ax[1].set_xlabel('frequency (Hz)')
    ax[1].set_xlim(0.3, 40)
    top = max(np.max(p[shown]) for p in psd.values()) * 3
    ax[0].set_ylim(top * 1e-6, top)
    ax[0].legend(loc='upper right')
    if setting is not None:
        title += (f'\n(Welch, {setting.window}, {setting.resolution_hz:.3g} Hz resolution, '
                  f'{setting.segments} segments)')
    fig.suptitle(title)
    return save_figure(fig, path)


def tradeoff(tr, path: Path, title: str) -> Path:
    """Comfort (Wk rms) against road holding (dynamic tire load rms): every
    mode, and the line of fixed dampers from hard to soft."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5), layout='constrained')
    line = np.array([r[1:] for r in tr.line])
    ax.plot(line[:, 0], line[:, 1], '-', color='0.45', lw=1.2, zorder=1,
            label='fixed dampers, soft to hard' if tr.blends_run else 'soft-hard segment')
    for s, x, y in tr.line[1:-1]:
        ax.plot(x, y, 'o', ms=4, color='0.45', zorder=2)
        ax.annotate(blend_label(s), (x, y), textcoords='offset points', xytext=(6, 4),
                    fontsize=7, color='0.35')
    offsets = {'hard': (8, 6), 'passive': (8, -12), 'soft': (8, 4), 'dssa': (-14, -14)}
    for i, (mode, (x, y)) in enumerate(tr.points.items()):
        marker = '*' if mode == 'dssa' else 'o'
        ax.plot(x, y, marker, ms=13 if mode == 'dssa' else 8, color=color(mode, i),
                mec='k', mew=0.5, zorder=3, ls='none', label=mode)
    # Modes at the same point (hard is the passive damper by default) share
    # one label, "hard = passive", instead of two drawn over each other.
    groups: dict[tuple, list[str]] = {}
    for mode, (x, y) in tr.points.items():
        key = next((k for k in groups if np.isclose(k[0], x, rtol=1e-9, atol=0.0)
                    and np.isclose(k[1], y, rtol=1e-9, atol=0.0)), (x, y))
        groups.setdefault(key, []).append(mode)
    for (x, y), modes in groups.items():
        ax.annotate(' = '.join(modes), (x, y), textcoords='offset points',
                    xytext=offsets.get(modes[0], (8, 4)), fontsize=8,
                    fontweight='bold' if 'dssa' in modes else None)
    if tr.wk_line_mps2 is not None:
        x, y = tr.points['dssa']
        ax.annotate('', (x, y), (x, tr.wk_line_mps2),
                    arrowprops=dict(arrowstyle='->', color=color('dssa'), lw=1.0))
    ax.set_xlabel('dynamic tire load, rms (N)   ← better road holding')
    ax.set_ylabel('Wk-weighted body acceleration, rms (m/s²)   ← better comfort')
    ax.legend(loc='upper right')
    fig.suptitle(f'{title}\nDSSA {abs(tr.distance_pct):.2f} % of the metrics '
                 f'{"from" if tr.side == "on" else "on the " + tr.side + " side of"} '
                 'the fixed-damper line')
    return save_figure(fig, path)


def force_stroke_at_velocity(runs: dict, orifice, path: Path, title: str,
                             vel_mps: float = 0.1, half_width_mps: float = 0.02) -> Path:
    """Damper force against stroke for the samples whose stroke velocity lies
    within ``vel_mps +- half_width_mps``, in rebound (+) and compression (-),
    the orifice's soft, transient and hard zones shaded.  At a fixed velocity
    a passive damper's force does not depend on the stroke; a DSSA's drops in
    the soft zone.  Points are the samples, lines the medians over 2 mm bins."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), layout='constrained')
    c0, z1, z2 = (1000 * orifice.center_m, 1000 * orifice.soft_half_length_m,
                  1000 * orifice.taper_length_m)
    reach = max(np.max(np.abs(1000 * r['damper_stroke_m'] - c0)) for r in runs.values())
    reach = max(reach, z1 + z2) * 1.05
    for a, sign, name in ((ax[0], 1, 'rebound'), (ax[1], -1, 'compression')):
        lo, hi = sign * vel_mps - half_width_mps, sign * vel_mps + half_width_mps
        a.axvspan(c0 - z1, c0 + z1, color=ZONE_COLORS[0], zorder=0, label='soft zone')
        for k, s in enumerate((-1, 1)):
            a.axvspan(c0 + s * z1, c0 + s * (z1 + z2), color=ZONE_COLORS[1], zorder=0,
                      label='transient zone' if k else None)
            a.axvspan(c0 + s * (z1 + z2), c0 + s * reach, color=ZONE_COLORS[2], zorder=0,
                      label='hard zone' if k else None)
        edges = np.arange(c0 - reach, c0 + reach + 2.0, 2.0)
        for i, (mode, r) in enumerate(runs.items()):
            v, x, F = r['damper_vel_mps'], 1000 * r['damper_stroke_m'], r['damper_force_N']
            sel = (v >= lo) & (v <= hi)
            col = color(mode, i)
            a.scatter(x[sel], F[sel], s=2, alpha=0.25, color=col, rasterized=True)
            idx = np.digitize(x[sel], edges)
            mids, med = [], []
            for j in np.unique(idx):
                in_bin = idx == j
                if in_bin.sum() >= 5:
                    mids.append(0.5 * (edges[j - 1] + edges[j]) if 0 < j < len(edges) else np.nan)
                    med.append(np.median(F[sel][in_bin]))
            a.plot(mids, med, '-', color=col, lw=1.6,
                   label=f'{mode} (samples, and their median over 2 mm bins)')
        a.set_xlim(c0 - reach, c0 + reach)
        a.set_title(f'{name}: stroke velocity {lo:+.2f} to {hi:+.2f} m/s')
        a.set_xlabel('stroke (mm), + extension')
        a.set_ylabel('damper force (N), + tension')
    handles, labels = ax[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='outside lower center', ncol=5)
    fig.suptitle(title)
    return save_figure(fig, path)
