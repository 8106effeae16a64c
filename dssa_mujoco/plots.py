"""The standard plots of a run, with matplotlib (Agg, no display needed).

Each function takes recorded series, draws one figure and saves it as PNG;
several runs overlay in one figure when given as a ``{label: record}`` dict.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import iso2631, spectra

COLORS = {'passive': '#4c72b0', 'dssa': '#dd5f32', 'soft': '#55a868', 'hard': '#8172b2',
          'linear': '#937860', 'piecewise': '#da8bc3', 'table': '#8c8c8c'}
ZONE_COLORS = ('#d8f0d8', '#fbeccb', '#f6d5d5')


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    plt.rcParams.update({'figure.dpi': 110, 'axes.grid': True, 'grid.alpha': 0.3,
                         'axes.spines.top': False, 'axes.spines.right': False,
                         'font.size': 9, 'legend.fontsize': 8, 'legend.frameon': False})
    return plt


def _columns(r) -> dict:
    return r.columns if hasattr(r, 'columns') else r


def color(label: str, i: int = 0) -> str:
    return COLORS.get(label, f'C{i}')


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def time_histories(runs: dict, path: Path, title: str, orifice=None, window_s=None) -> Path:
    """Road and body motion, body acceleration, suspension deflection and
    stroke (orifice zones shaded), damper force and chamber pressures.

    ``window_s = (t0, t1)`` shows only that stretch of the run.
    """
    plt = _plt()
    if window_s is not None:
        runs = {k: {c: np.asarray(v)[(r['t_s'] >= window_s[0]) & (r['t_s'] <= window_s[1])]
                    for c, v in _columns(r).items()} for k, r in runs.items()}
        title += f'  ({window_s[0]:g}-{window_s[1]:g} s)'

    hydraulic = any(np.isfinite(r['p_comp_Pa']).any() for r in runs.values())
    n = 5 if hydraulic else 4
    fig, ax = plt.subplots(n, 1, figsize=(9, 2.0 * n + 0.6), sharex=True,
                           layout='constrained')
    for i, (label, r) in enumerate(runs.items()):
        t, col = r['t_s'], color(label, i)
        if i == 0:
            ax[0].plot(t, 1000 * r['road_m'], color='0.55', lw=0.8, label='road')
        ax[0].plot(t, 1000 * r['body_z_m'], color=col, lw=0.9, label=f'body ({label})')
        ax[1].plot(t, r['body_acc_mps2'], color=col, lw=0.7, label=label)
        ax[2].plot(t, 1000 * r['damper_stroke_m'], color=col, lw=0.8, label=label)
        ax[3].plot(t, r['damper_force_N'], color=col, lw=0.7, label=label)
        if hydraulic and np.isfinite(r['p_comp_Pa']).any():
            ax[4].plot(t, r['p_reb_Pa'] / 1e5, color=col, lw=0.8, label=f'rebound ({label})')
            ax[4].plot(t, r['p_comp_Pa'] / 1e5, color=col, lw=0.8, ls='--',
                       label=f'compression ({label})')
    if orifice is not None:
        z1, z2, c0 = (1000 * orifice.soft_half_length_m, 1000 * orifice.taper_length_m,
                      1000 * orifice.center_m)
        ax[2].axhspan(c0 - z1, c0 + z1, color=ZONE_COLORS[0], zorder=0, label='soft zone')
        for sgn in (-1, 1):
            ax[2].axhspan(c0 + sgn * z1, c0 + sgn * (z1 + z2), color=ZONE_COLORS[1], zorder=0,
                          label='transient zone' if sgn > 0 else None)
    ax[0].set_ylabel('height (mm)')
    ax[1].set_ylabel('body acc. (m/s²)')
    ax[2].set_ylabel('damper stroke (mm)\n+ extension')
    ax[3].set_ylabel('damper force (N)\n+ tension')
    if hydraulic:
        ax[4].set_ylabel('pressure (bar abs.)')
    ax[-1].set_xlabel('time (s)')
    for a in ax:
        a.legend(loc='upper right', ncol=3)
    fig.suptitle(title)
    return _save(fig, path)


def psds(runs: dict, path: Path, title: str) -> Path:
    """PSDs of body acceleration (and Wk-weighted), suspension deflection and
    dynamic tire load."""
    plt = _plt()
    keys = [('body_acc_mps2', 'body acceleration ((m/s²)²/Hz)'),
            ('susp_defl_m', 'suspension deflection (m²/Hz)'),
            ('tire_force_N', 'dynamic tire load (N²/Hz)')]
    keys = [k for k in keys if all(np.isfinite(r[k[0]]).all() for r in runs.values())]
    fig, ax = plt.subplots(1, len(keys), figsize=(4.0 * len(keys), 3.6), layout='constrained')
    ax = np.atleast_1d(ax)
    setting = None
    for i, (label, r) in enumerate(runs.items()):
        fs = 1.0 / (r['t_s'][1] - r['t_s'][0])
        for a, (key, name) in zip(ax, keys):
            f, p, setting = spectra.psd(r[key], fs)
            a.loglog(f[1:], p[1:], color=color(label, i), lw=1.0, label=label)
            a.set_title(name)
        if keys[0][0] == 'body_acc_mps2':
            f, p, _ = spectra.psd(iso2631.weight(r['body_acc_mps2'], fs), fs)
            ax[0].loglog(f[1:], p[1:], color=color(label, i), lw=0.8, ls=':',
                         label=f'{label}, Wk weighted')
    for a in ax:
        a.set_xlim(0.3, 50)
        a.set_xlabel('frequency (Hz)')
        a.legend()
    if setting is not None:
        title += (f'   (Welch, {setting.window}, {setting.resolution_hz:.3g} Hz resolution, '
                  f'{setting.segments} segments)')
    fig.suptitle(title)
    return _save(fig, path)


def force_velocity(runs: dict, path: Path, title: str) -> Path:
    """Damper force against stroke velocity during the run, and against stroke."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), layout='constrained')
    for i, (label, r) in enumerate(runs.items()):
        kw = dict(s=1.5, alpha=0.35, color=color(label, i), label=label, rasterized=True)
        step = max(1, len(r['t_s']) // 20000)
        ax[0].scatter(r['damper_vel_mps'][::step], r['damper_force_N'][::step], **kw)
        ax[1].scatter(1000 * r['damper_stroke_m'][::step], r['damper_force_N'][::step], **kw)
    ax[0].set_xlabel('stroke velocity (m/s), + extension')
    ax[1].set_xlabel('stroke (mm), + extension')
    for a in ax:
        a.set_ylabel('damper force (N), + tension')
        a.axhline(0, color='0.6', lw=0.6)
        a.axvline(0, color='0.6', lw=0.6)
        leg = a.legend(markerscale=6)
        for h in leg.legend_handles:
            h.set_alpha(1)
    fig.suptitle(title)
    return _save(fig, path)


def standard_plots(rec, scn, plots_dir: Path) -> list[Path]:
    """The plots of one road or rig run."""
    label = scn.damper.mode
    title = f'{scn.scenario.name}: {label} damper'
    runs = {label: rec}
    paths = [time_histories(runs, plots_dir / 'time_histories.png', title,
                            scn.damper.hydraulic.orifice if label == 'dssa' else None),
             force_velocity(runs, plots_dir / 'force_velocity.png', title)]
    if rec.steps * rec.timestep_s >= 4.0 and np.std(rec['body_acc_mps2']) > 0:
        paths.append(psds(runs, plots_dir / 'psd.png', title))
    return paths


def transmissibility(curves: dict, path: Path, title: str) -> Path:
    """|T| of body displacement and of force, with the coherence below.

    ``curves`` maps a label to a ``transmissibility.Transmissibility``.
    """
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(10, 5.6), sharex=True, layout='constrained',
                           gridspec_kw={'height_ratios': [3, 1]})
    for i, (label, tr) in enumerate(curves.items()):
        kw = dict(color=color(label, i), lw=1.1, label=label)
        ok = (tr.f_hz > 0.3) & (tr.f_hz < 30)
        ax[0, 0].loglog(tr.f_hz[ok], np.abs(tr.body[ok]), **kw)
        ax[0, 1].loglog(tr.f_hz[ok], np.abs(tr.force[ok]), **kw)
        if tr.coherence is not None:
            ax[1, 0].semilogx(tr.f_hz[ok], tr.coherence[ok], **kw)
            ax[1, 1].semilogx(tr.f_hz[ok], tr.coherence[ok], **kw)
    ax[0, 0].set_title('vibration transmissibility  |body z / road z|')
    ax[0, 1].set_title('force transmissibility  |m_body a_body / dynamic tire force|')
    for a in ax[1]:
        a.set_ylim(0, 1.05)
        a.set_ylabel('coherence')
        a.set_xlabel('frequency (Hz)')
    for a in ax[0]:
        a.legend()
    fig.suptitle(title)
    return _save(fig, path)


def zone_occupancy(fractions: dict, path: Path, title: str) -> Path:
    """Share of the run in the soft, transient and hard zones, per damper."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 0.5 + 0.45 * len(fractions)), layout='constrained')
    labels = list(fractions)
    left = np.zeros(len(labels))
    for k, (zone, col) in enumerate(zip(('soft', 'transient', 'hard'), ZONE_COLORS)):
        vals = np.array([100 * fractions[m][k] for m in labels])
        ax.barh(labels, vals, left=left, color=col, edgecolor='0.4', label=f'{zone} zone')
        for y, (x0, v) in enumerate(zip(left, vals)):
            if v > 6:
                ax.text(x0 + v / 2, y, f'{v:.0f}%', ha='center', va='center', fontsize=8)
        left += vals
    ax.set_xlim(0, 100)
    ax.set_xlabel('share of the run (%) by damper stroke position')
    ax.legend(loc='upper center', bbox_to_anchor=(0.5, -0.35), ncol=3)
    ax.grid(False)
    fig.suptitle(title)
    return _save(fig, path)
