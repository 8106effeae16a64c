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


def pyplot():
    """matplotlib.pyplot on the Agg backend, with this package's style."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    plt.rcParams.update({'figure.dpi': 110, 'axes.grid': True, 'grid.alpha': 0.3,
                         'axes.spines.top': False, 'axes.spines.right': False,
                         'font.size': 9, 'legend.fontsize': 8, 'legend.frameon': False})
    return plt


def envelope(t: np.ndarray, y: np.ndarray, points: int = 4000):
    """Min-max decimation for drawing: at most ``2 points`` samples that keep
    every peak of ``y`` (a long run drawn sample by sample looks the same)."""
    n = len(t)
    if n <= 2 * points:
        return t, y
    k = n // points
    m = (n // k) * k
    tb, yb = t[:m].reshape(-1, k), y[:m].reshape(-1, k)
    i_lo, i_hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    rows = np.arange(len(tb))
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    yy = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return tt, yy


def color(label: str, i: int = 0) -> str:
    return COLORS.get(label, f'C{i}')


def save_figure(fig, path: Path) -> Path:
    """Save ``fig`` as ``path`` (its folder made if missing), close it, and
    return ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path




def time_histories(runs: dict, path: Path, title: str, orifice=None, window_s=None) -> Path:
    """Road and body motion, body acceleration, suspension deflection and
    stroke (orifice zones shaded), damper force and chamber pressures.

    ``runs``: ``{label: {column: array}}`` (a run table as read back, or
    ``PlotSamples.envelope()``); ``window_s = (t0, t1)`` shows only that
    stretch of the run.
    """
    plt = pyplot()
    if window_s is not None:
        runs = {k: {c: np.asarray(v)[(r['t_s'] >= window_s[0]) & (r['t_s'] <= window_s[1])]
                    for c, v in r.items()} for k, r in runs.items()}
        title += f'  ({window_s[0]:g}-{window_s[1]:g} s)'

    hydraulic = any(np.isfinite(r['p_comp_Pa']).any() for r in runs.values())
    n = 5 if hydraulic else 4
    fig, ax = plt.subplots(n, 1, figsize=(9, 2.0 * n + 0.6), sharex=True,
                           layout='constrained')
    for i, (label, r) in enumerate(runs.items()):
        t, col = r['t_s'], color(label, i)

        def line(a, y, **kw):
            a.plot(*envelope(t, np.asarray(y)), **kw)
        if i == 0:
            line(ax[0], 1000 * r['road_m'], color='0.55', lw=0.8, label='road')
        line(ax[0], 1000 * r['body_z_m'], color=col, lw=0.9, label=f'body ({label})')
        line(ax[1], r['body_acc_mps2'], color=col, lw=0.7, label=label)
        line(ax[2], 1000 * r['damper_stroke_m'], color=col, lw=0.8, label=label)
        line(ax[3], r['damper_force_N'], color=col, lw=0.7, label=label)
        if hydraulic and np.isfinite(r['p_comp_Pa']).any():
            line(ax[4], r['p_reb_Pa'] / 1e5, color=col, lw=0.8, label=f'rebound ({label})')
            line(ax[4], r['p_comp_Pa'] / 1e5, color=col, lw=0.8, ls='--',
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
    return save_figure(fig, path)


QUARTER_CAR_PSDS = (('body_acc_mps2', 'body acceleration ((m/s²)²/Hz)'),
                    ('susp_defl_m', 'suspension deflection (m²/Hz)'),
                    ('tire_force_N', 'dynamic tire load (N²/Hz)'))


def psds(runs: dict, path: Path, title: str, keys=QUARTER_CAR_PSDS,
         weighted: str = 'body_acc_mps2') -> Path:
    """PSDs of each run's ``keys`` ((column, panel title) pairs; by default
    body acceleration, suspension deflection and dynamic tire load), one
    panel each, and the Wk-weighted PSD of column ``weighted`` in its panel."""
    plt = pyplot()
    keys = [k for k in keys if all(np.isfinite(r[k[0]]).all() for r in runs.values())]
    fig, ax = plt.subplots(1, len(keys), figsize=(4.0 * len(keys), 3.6), layout='constrained')
    ax = np.atleast_1d(ax)
    setting = None
    for i, (label, r) in enumerate(runs.items()):
        fs = 1.0 / (r['t_s'][1] - r['t_s'][0])
        for a, (key, name) in zip(ax, keys):
            f, p, setting = spectra.psd(r[key], fs)
            shown = (f > 0) & (f <= 60)
            a.loglog(f[shown], p[shown], color=color(label, i), lw=1.0, label=label)
            a.set_title(name)
        for a, (key, _) in zip(ax, keys):
            if key == weighted:
                f, p, _ = spectra.psd(iso2631.weight(r[key], fs), fs)
                shown = (f > 0) & (f <= 60)
                a.loglog(f[shown], p[shown], color=color(label, i), lw=0.8, ls=':',
                         label=f'{label}, Wk weighted')
    for a in ax:
        a.set_xlim(0.3, 50)
        top = max(line.get_ydata().max() for line in a.get_lines()) * 3
        a.set_ylim(top * 1e-6, top)        # six decades: a readable, quick axis
        a.set_xlabel('frequency (Hz)')
        a.legend()
    if setting is not None:
        title += (f'   (Welch, {setting.window}, {setting.resolution_hz:.3g} Hz resolution, '
                  f'{setting.segments} segments)')
    fig.suptitle(title)
    return save_figure(fig, path)


def _force_axes(ax) -> None:
    """Labels and zero lines of a (force-velocity, force-stroke) pair of axes."""
    ax[0].set_xlabel('stroke velocity (m/s), + extension')
    ax[1].set_xlabel('stroke (mm), + extension')
    for a in ax:
        a.set_ylabel('damper force (N), + tension')
        a.axhline(0, color='0.6', lw=0.6)
        a.axvline(0, color='0.6', lw=0.6)


def force_velocity(runs: dict, path: Path, title: str) -> Path:
    """Damper force against stroke velocity during the run, and against stroke."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), layout='constrained')
    for i, (label, r) in enumerate(runs.items()):
        kw = dict(s=1.5, alpha=0.35, color=color(label, i), label=label, rasterized=True)
        step = max(1, len(r['t_s']) // 20000)
        ax[0].scatter(r['damper_vel_mps'][::step], r['damper_force_N'][::step], **kw)
        ax[1].scatter(1000 * r['damper_stroke_m'][::step], r['damper_force_N'][::step], **kw)
    _force_axes(ax)
    for a in ax:
        leg = a.legend(markerscale=6)
        for h in leg.legend_handles:
            h.set_alpha(1)
    fig.suptitle(title)
    return save_figure(fig, path)


def transmissibility(curves: dict, path: Path, title: str) -> Path:
    """|T| of body displacement and of force, with the coherence below.

    ``curves`` maps a label to a ``transmissibility.Transmissibility``.
    """
    plt = pyplot()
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
    ax[0, 0].set_title('vibration transmissibility\n|body z / road z|')
    ax[0, 1].set_title('force transmissibility\n|m_body a_body / dynamic tire force (rig: bush)|')
    single = all(tr.coherence is not None and np.allclose(tr.coherence[np.isfinite(
        tr.coherence)], 1.0) for tr in curves.values())
    for a in ax[1]:
        a.set_ylim(0, 1.05)
        a.set_ylabel('coherence')
        a.set_xlabel('frequency (Hz)')
        if single:      # one Welch segment: coherence is 1 by construction
            a.text(0.5, 0.4, 'one Welch segment: coherence is 1 by construction and says '
                   'nothing (a longer run)', transform=a.transAxes, ha='center', fontsize=7)
    for a in ax[0]:
        a.legend()
    fig.suptitle(title)
    return save_figure(fig, path)


def zone_occupancy(fractions: dict, path: Path, title: str) -> Path:
    """Share of the run in the soft, transient and hard zones, per damper."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 1.2 + 0.45 * len(fractions)), layout='constrained')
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
    # below the axis label, in the figure: constrained layout makes room for it
    fig.legend(*ax.get_legend_handles_labels(), loc='outside lower center', ncol=3)
    ax.grid(False)
    fig.suptitle(title)
    return save_figure(fig, path)


def _amplitude_colors(amplitudes):
    plt = pyplot()
    cmap = plt.get_cmap('viridis')
    amps = sorted(set(amplitudes))
    return {a: cmap(0.1 + 0.8 * i / max(len(amps) - 1, 1)) for i, a in enumerate(amps)}


def dyno_loops(tests, path: Path, title: str) -> Path:
    """Force-velocity loops (hysteresis) and force-displacement work diagrams,
    one colour per stroke amplitude."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.4), layout='constrained')
    colors = _amplitude_colors([t.amplitude_m for t in tests])
    seen = set()
    for t in tests:
        label = None if t.amplitude_m in seen else f'±{1000 * t.amplitude_m:g} mm'
        seen.add(t.amplitude_m)
        c = colors[t.amplitude_m]
        ax[0].plot(t.vel_mps, t.force_N, color=c, lw=0.8, label=label)
        ax[1].plot(1000 * t.stroke_m, t.force_N, color=c, lw=0.8, label=label)
    _force_axes(ax)
    ax[0].set_title('force-velocity loops')
    ax[1].set_title('work diagrams (force-displacement)')
    for a in ax:
        a.legend()
    fig.suptitle(title)
    return save_figure(fig, path)


def dyno_characteristic(by_mode: dict, path: Path, title: str) -> Path:
    """Peak force against peak velocity (rebound up, compression down), and the
    energy per cycle against stroke amplitude; several modes overlay."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.4), layout='constrained')
    # one style per curve of an axes (line style and marker change together:
    # 42 distinct pairs), the colour per mode
    dashes = ['-', '--', ':', '-.', (0, (6, 2)), (0, (4, 1, 1, 1, 1, 1))]
    markers = ['o', 's', '^', 'D', 'v', 'P', 'X']
    counts = [0, 0]

    def style(a: int) -> dict:
        k = counts[a]
        counts[a] += 1
        return dict(ls=dashes[k % len(dashes)], marker=markers[k % len(markers)])
    for i, (mode, tests) in enumerate(by_mode.items()):
        amps = sorted({t.amplitude_m for t in tests})
        for a in amps:
            sel = sorted((t for t in tests if t.amplitude_m == a), key=lambda t: t.peak_vel_mps)
            v = [t.peak_vel_mps for t in sel]
            kw = dict(color=color(mode, i), ms=3, lw=1, **style(0))
            ax[0].plot(v, [t.force_N.max() for t in sel], label=f'{mode} ±{1000 * a:g} mm', **kw)
            ax[0].plot(v, [t.force_N.min() for t in sel], **kw)
        vels = sorted({round(t.peak_vel_mps, 6) for t in tests})
        for v in vels:
            sel = sorted((t for t in tests if round(t.peak_vel_mps, 6) == v),
                         key=lambda t: t.amplitude_m)
            if len(sel) > 1:
                ax[1].plot([1000 * t.amplitude_m for t in sel],
                           [t.energy_per_cycle_J for t in sel], color=color(mode, i),
                           ms=3, lw=1, **style(1),
                           label=f'{mode} {v:g} m/s' if len(vels) <= 6 else None)
    ax[0].axhline(0, color='0.6', lw=0.6)
    ax[0].set_xlabel('peak velocity (m/s)')
    ax[0].set_ylabel('peak force (N): rebound > 0, compression < 0')
    ax[0].set_title('characteristic')
    ax[1].set_xlabel('stroke amplitude (mm)')
    ax[1].set_ylabel('energy per cycle (J)')
    ax[1].set_title('energy per cycle against stroke')
    for a in ax:
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, ncol=2)
    fig.suptitle(title)
    return save_figure(fig, path)


def restoring_force_surface(tests, path: Path, title: str) -> Path:
    """F(x, v) as a filled contour over every measured point (seed section G)."""
    plt = pyplot()
    import matplotlib.tri as mtri
    x = np.concatenate([t.stroke_m for t in tests])
    v = np.concatenate([t.vel_mps for t in tests])
    f = np.concatenate([t.force_N for t in tests])
    step = max(1, len(x) // 20000)
    x, v, f = x[::step], v[::step], f[::step]
    # Triangulate in scaled coordinates so that the mesh follows the data.
    sx, sv = np.ptp(x) or 1.0, np.ptp(v) or 1.0
    tri = mtri.Triangulation(x / sx, v / sv)
    tri.x, tri.y = 1000 * x, v
    edges = np.hypot(np.diff(tri.x[tri.triangles], axis=1, append=tri.x[tri.triangles][:, :1])
                     / (1000 * sx), np.diff(tri.y[tri.triangles], axis=1,
                                            append=tri.y[tri.triangles][:, :1]) / sv)
    tri.set_mask(edges.max(axis=1) > 0.3)
    fig, ax = plt.subplots(figsize=(7.5, 5.5), layout='constrained')
    lim = np.abs(f).max()
    cs = ax.tricontourf(tri, f, levels=np.linspace(-lim, lim, 25), cmap='RdBu_r')
    ax.plot(1000 * x, v, ',', color='k', alpha=0.15)
    fig.colorbar(cs, ax=ax, label='damper force (N), + tension')
    ax.set_xlabel('stroke (mm), + extension')
    ax.set_ylabel('stroke velocity (m/s)')
    ax.set_title(title)
    ax.grid(False)
    return save_figure(fig, path)


def dyno_pressures(test, path: Path, title: str) -> Path:
    """Chamber and reservoir pressures over one cycle of a test."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.8), layout='constrained')
    n = len(test.t_s) // max(test.cycles, 1)
    t = test.t_s[-n:] - test.t_s[-n]
    for k, (name, ls) in enumerate((('compression chamber', '-'), ('rebound chamber', '-'),
                                    ('reservoir', '--'))):
        ax.plot(t, test.pressures[-n:, k] / 1e5, ls=ls, label=name)
    ax2 = ax.twinx()
    ax2.plot(t, 1000 * test.stroke_m[-n:], color='0.5', lw=0.8, label='stroke')
    ax2.set_ylabel('stroke (mm)')
    ax2.grid(False)
    ax.set_xlabel('time in the cycle (s)')
    ax.set_ylabel('pressure (bar abs.)')
    ax.legend(loc='upper left')
    fig.suptitle(title)
    return save_figure(fig, path)


def pareto_front(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Indices of the points not dominated in (x, y), both to be minimised, by x."""
    order = np.argsort(x, kind='stable')
    front, best = [], np.inf
    for i in order:
        if y[i] < best:
            front.append(i)
            best = y[i]
    return np.array(front, dtype=int)


def sweep_plots(table: dict, swept: list, out: Path, title: str, travel_limit_m=None) -> list:
    """Metrics against the swept parameters (line or heat map) and the Pareto
    front of comfort against road holding, suspension travel as constraint."""
    plt = pyplot()
    paths = []
    wk = np.asarray(table['body_acc_wk_rms_mps2'], dtype=float)
    tire = np.asarray(table['tire_force_dyn_rms_N'], dtype=float)
    travel = np.asarray(table['susp_defl_max_m'], dtype=float)
    numeric = [k for k in swept if np.isfinite(np.asarray(table[k], dtype=float)).all()]
    if len(numeric) == 1:
        k = numeric[0]
        x = np.asarray(table[k], dtype=float)
        o = np.argsort(x)
        fig, ax = plt.subplots(1, 3, figsize=(12, 3.6), layout='constrained')
        for a, (y, name) in zip(ax, ((wk, 'weighted body acc. (m/s²)'),
                                     (tire, 'dynamic tire load rms (N)'),
                                     (1000 * travel, 'suspension travel max (mm)'))):
            a.plot(x[o], y[o], 'o-', ms=3)
            a.set_xlabel(k)
            a.set_ylabel(name)
        fig.suptitle(title)
        paths.append(save_figure(fig, out / 'metrics_vs_parameter.png'))
    elif len(numeric) >= 2:
        kx, ky = numeric[:2]
        x, y = np.asarray(table[kx], dtype=float), np.asarray(table[ky], dtype=float)
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), layout='constrained')
        for a, (z, name) in zip(ax, ((wk, 'weighted body acc. (m/s²)'),
                                     (tire, 'dynamic tire load rms (N)'))):
            if len(np.unique(x)) * len(np.unique(y)) == len(x):
                xs, ys = np.unique(x), np.unique(y)
                grid = np.full((len(ys), len(xs)), np.nan)
                for xi, yi, zi in zip(x, y, z):
                    grid[np.searchsorted(ys, yi), np.searchsorted(xs, xi)] = zi
                im = a.pcolormesh(xs, ys, grid, shading='nearest', cmap='viridis')
            else:
                im = a.tricontourf(x, y, z, levels=15, cmap='viridis')
                a.plot(x, y, 'k.', ms=2)
            fig.colorbar(im, ax=a, label=name)
            a.set_xlabel(kx)
            a.set_ylabel(ky)
            a.grid(False)
        fig.suptitle(title)
        paths.append(save_figure(fig, out / 'metrics_heatmap.png'))
    ok = np.isfinite(wk) & np.isfinite(tire)
    feasible = ok & (travel <= travel_limit_m if travel_limit_m else ok)
    fig, ax = plt.subplots(figsize=(7, 5), layout='constrained')
    ax.scatter(tire[ok & ~feasible], wk[ok & ~feasible], color='0.75', s=14,
               label=f'suspension travel > {1000 * travel_limit_m:.0f} mm' if travel_limit_m
               else None)
    sc = ax.scatter(tire[feasible], wk[feasible], c=1000 * travel[feasible], s=16,
                    cmap='viridis', label='variants')
    fig.colorbar(sc, ax=ax, label='suspension travel max (mm)')
    idx = np.flatnonzero(feasible)
    if idx.size:
        front = idx[pareto_front(tire[idx], wk[idx])]
        ax.plot(tire[front], wk[front], 'r-o', ms=4, lw=1.2, label='Pareto front')
    ax.set_xlabel('dynamic tire load rms (N)  (road holding: lower is better)')
    ax.set_ylabel('weighted body acceleration (m/s²)  (comfort: lower is better)')
    ax.legend()
    ax.set_title(title)
    paths.append(save_figure(fig, out / 'pareto.png'))
    return paths
