"""Scalar results of a road or rig run (the ``metrics.json`` of a run)."""

from __future__ import annotations

import math
import platform

import numpy as np

from . import iso2631, spectra

SPRUNG_BAND_HZ = (0.5, 3.0)
UNSPRUNG_BAND_HZ = (5.0, 25.0)


def rms(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float('nan')


def versions() -> dict:
    import mujoco
    import scipy

    from . import __version__
    return {'package': __version__, 'mujoco': mujoco.__version__, 'numpy': np.__version__,
            'scipy': scipy.__version__, 'python': platform.python_version()}


def orifice_zones(stroke: np.ndarray, orifice) -> np.ndarray:
    """0 soft, 1 transient, 2 hard for each stroke sample (orifice geometry)."""
    d = np.abs(np.asarray(stroke) - orifice.center_m)
    return np.where(d <= orifice.soft_half_length_m, 0,
                    np.where(d < orifice.soft_half_length_m + orifice.taper_length_m, 1, 2))


def _finite_or_none(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def road_metrics(rec, scn) -> dict:
    """Every scalar of the interface for a finished (or stopped) run."""
    c = rec.columns
    fs = 1.0 / rec.sample_dt_s
    dt = rec.sample_dt_s
    acc = c['body_acc_mps2']
    a_w = iso2631.weight(acc, fs)
    wk_rms = rms(a_w)
    hydraulic = scn.damper.mode in ('dssa', 'passive', 'soft', 'hard')
    orifice = scn.damper.hydraulic.orifice
    zones = orifice_zones(c['damper_stroke_m'], orifice)
    n = max(len(acc), 1)
    m = {
        'scenario': scn.scenario.name,
        'kind': scn.scenario.kind,
        'damper_mode': scn.damper.mode,
        'road': scn.road.type,
        'speed_mps': scn.road.speed_mps,
        'body_acc_rms_mps2': rms(acc),
        'body_acc_wk_rms_mps2': wk_rms,
        'body_acc_vdv_mps1_75': iso2631.vdv(a_w, fs),
        'body_acc_crest_factor': float(np.max(np.abs(a_w)) / wk_rms) if wk_rms > 0 else None,
        'body_acc_max_mps2': float(np.max(np.abs(acc))) if acc.size else None,
        'comfort_iso2631': iso2631.comfort(wk_rms),
        'susp_defl_rms_m': rms(c['susp_defl_m']),
        'susp_defl_max_m': float(np.max(np.abs(c['susp_defl_m']))) if n else None,
        'damper_stroke_max_m': float(np.max(np.abs(c['damper_stroke_m']))),
        'damper_stroke_min_m': float(np.min(c['damper_stroke_m'])),
        'damper_stroke_rms_m': rms(c['damper_stroke_m']),
        'damper_vel_rms_mps': rms(c['damper_vel_mps']),
        'orifice_zone_crossed': bool(np.any(zones == 2)),
        'time_soft_s': float(np.sum(zones == 0) * dt),
        'time_transient_s': float(np.sum(zones == 1) * dt),
        'time_hard_s': float(np.sum(zones == 2) * dt),
        'damper_force_max_N': float(np.max(np.abs(c['damper_force_N']))),
        'damper_force_rms_N': rms(c['damper_force_N'] - rec.static['damper_N']),
        'damper_energy_J': rec.damper_energy_J,
        'damper_static_force_N': rec.static['damper_N'],
    }
    if scn.scenario.kind == 'road':
        tire = c['tire_force_N']
        static = rec.static['tire_N']
        dyn = rms(tire - static)
        m.update({
            'tire_force_static_N': static,
            'tire_force_dyn_rms_N': dyn,
            'tire_force_dyn_ratio': dyn / static,
            'tire_force_min_N': float(np.min(tire)),
            'tire_liftoff_s': float(np.sum(tire <= 0.0) * dt),
        })
    else:
        for key in ('tire_force_static_N', 'tire_force_dyn_rms_N', 'tire_force_dyn_ratio',
                    'tire_force_min_N', 'tire_liftoff_s'):
            m[key] = None
    if hydraulic:
        m.update({
            'p_comp_max_Pa': float(np.max(c['p_comp_Pa'])),
            'p_comp_min_Pa': float(np.min(c['p_comp_Pa'])),
            'p_reb_max_Pa': float(np.max(c['p_reb_Pa'])),
            'p_reb_min_Pa': float(np.min(c['p_reb_Pa'])),
            'cavitation_s': float(np.sum(c['cavitating']) * dt),
        })
    else:
        for key in ('p_comp_max_Pa', 'p_comp_min_Pa', 'p_reb_max_Pa', 'p_reb_min_Pa',
                    'cavitation_s'):
            m[key] = None
    m.update(resonances(rec))
    m.update({
        'complete': rec.complete,
        'error': rec.error,
        'sim_duration_s': rec.steps * rec.timestep_s,
        'timestep_s': rec.timestep_s,
        'sample_hz': fs,
        'steps': rec.steps,
        'wall_s': rec.wall_s,
        'realtime_factor': rec.steps * rec.timestep_s / rec.wall_s if rec.wall_s > 0 else None,
        'seed': scn.scenario.seed,
        'versions': versions(),
    })
    return {k: _finite_or_none(v) for k, v in m.items()}


def resonances(rec) -> dict:
    """The vehicle's resonances from its response, where the run can show them.

    Each is the interior peak of |H1| from the road (rig: the base) to a
    part's displacement (``spectra.resonance_peak``), with a one-line note:
    what was measured, or why there is no value (null).  Road runs: the
    sprung-mass mode (body) in ``SPRUNG_BAND_HZ``, the wheel hop (wheel) in
    ``UNSPRUNG_BAND_HZ``, and the tube on its bush (tube) from 30 Hz to 0.4 x
    the sampling rate.  Rig runs have no wheel: the body on the spring, the
    tube on the bush, and no unsprung mode.
    """
    c = rec.columns
    fs = 1.0 / rec.sample_dt_s
    road = np.asarray(c['road_m'], dtype=float)
    rig = not np.isfinite(c['wheel_z_m']).all()
    targets = {'sprung': ('body_z_m', SPRUNG_BAND_HZ, 'body'),
               'unsprung': (None, UNSPRUNG_BAND_HZ, 'wheel') if rig else
               ('wheel_z_m', UNSPRUNG_BAND_HZ, 'wheel'),
               'tube': ('tube_z_m', (30.0, 0.4 * fs), 'tube')}
    source = 'base' if rig else 'road'
    out = {}
    w = spectra.welch_settings(len(road), fs)
    have = len(road) >= w.nperseg and np.std(road) > 0
    if have:
        f, p_in = spectra.cross_spectrum(road, road, fs, w.nperseg, w.noverlap)
    for name, (col, band, part) in targets.items():
        value, note = None, ''
        if col is None:
            note = 'a rig has no wheel: no unsprung-mass mode (see tube_resonance_hz)'
        elif not have:
            note = f'the {source} does not move' if len(road) else 'no samples'
        else:
            y = np.asarray(c[col], dtype=float)
            _, p_out = spectra.cross_spectrum(y, y, fs, w.nperseg, w.noverlap)
            _, p_cross = spectra.cross_spectrum(road, y, fs, w.nperseg, w.noverlap)
            value, why = spectra.resonance_peak(f, p_in.real, p_out.real, p_cross,
                                                w.segments, band)
            note = why or (f'peak of |H1| {source} -> {part} displacement in '
                           f'{band[0]:g}-{band[1]:.3g} Hz ({w.segments} Welch segments of '
                           f'{w.nperseg / fs:.3g} s, resolution {w.resolution_hz:.3g} Hz)')
        out[f'{name}_resonance_hz'] = value
        out[f'{name}_resonance_note'] = note
    return out
