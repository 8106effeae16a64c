"""``dssa compare``: one scenario, several dampers, a comparison and a report."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from . import outputs, plots as P
from .transmissibility import from_record

# Metrics of the comparison table: (key, label, unit, scale, better when lower)
TABLE = (
    ('body_acc_wk_rms_mps2', 'weighted body acceleration (ISO 2631 Wk), rms', 'm/s²', 1, True),
    ('body_acc_rms_mps2', 'body acceleration, rms', 'm/s²', 1, True),
    ('body_acc_vdv_mps1_75', 'vibration dose value', 'm/s^1.75', 1, True),
    ('tire_force_dyn_rms_N', 'dynamic tire load, rms', 'N', 1, True),
    ('tire_force_min_N', 'minimum tire force', 'N', 1, False),
    ('tire_liftoff_s', 'time with the wheel off the road', 's', 1, True),
    ('susp_defl_rms_m', 'suspension deflection, rms', 'mm', 1000, True),
    ('susp_defl_max_m', 'suspension deflection, max', 'mm', 1000, True),
    ('damper_stroke_max_m', 'damper stroke, max', 'mm', 1000, True),
    ('damper_force_max_N', 'damper force, max', 'N', 1, None),
    ('damper_energy_J', 'energy dissipated by the damper', 'J', 1, None),
    ('time_soft_s', 'time in the soft zone', 's', 1, None),
    ('time_hard_s', 'time in the hard zone', 's', 1, None),
    ('sprung_resonance_hz', 'sprung-mass resonance', 'Hz', 1, None),
    ('unsprung_resonance_hz', 'unsprung-mass resonance', 'Hz', 1, None),
)
SPRUNG_BAND_HZ = (0.8, 1.8)
UNSPRUNG_BAND_HZ = (8.0, 15.0)
PLOT_COLUMNS = ('t_s', 'road_m', 'body_z_m', 'body_acc_mps2', 'wheel_z_m', 'susp_defl_m',
                'damper_stroke_m', 'damper_vel_mps', 'damper_force_N', 'tire_force_N',
                'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa')


def _run_one(scn, mode: str, out: Path):
    from .runner import write_run
    rec, m = write_run(scn.with_damper_mode(mode), out, progress=False)
    cols = outputs.read_run_table(out, PLOT_COLUMNS)     # the run streamed to its folder
    return m, cols, rec.static


def run_modes(scn, modes, out: Path, *, workers: int, done=lambda mode, metrics: None):
    """Run every mode into ``out/<mode>``, in parallel processes when asked.

    ``done(mode, metrics)`` is called as each run finishes.
    """
    for mode in modes:
        (out / mode).mkdir(parents=True, exist_ok=True)
    results = {}
    if workers <= 1 or len(modes) == 1:
        for m in modes:
            results[m] = _run_one(scn, m, out / m)
            done(m, results[m][0])
        return results
    with ProcessPoolExecutor(max_workers=min(workers, len(modes))) as pool:
        futures = {pool.submit(_run_one, scn, m, out / m): m for m in modes}
        for f in as_completed(futures):
            results[futures[f]] = f.result()
            done(futures[f], results[futures[f]][0])
    return {m: results[m] for m in modes}


def band_ratio(f, p_mode, p_base, band) -> float:
    b = (f >= band[0]) & (f <= band[1])
    return float(np.sum(p_mode[b]) / np.sum(p_base[b]))


def change(new, base) -> float | None:
    if new is None or base is None or base == 0:
        return None
    return 100.0 * (new - base) / abs(base)


def summary(metrics: dict, modes, road: str) -> str:
    """One sentence: what the candidate does against the baseline."""
    base = 'passive' if 'passive' in modes else modes[0]
    cand = 'dssa' if 'dssa' in modes and base != 'dssa' else next(
        (m for m in modes if m != base), None)
    if cand is None:
        return f'{base} damper on {road}.'
    b, c = metrics[base], metrics[cand]

    def verb(key, what):
        d = change(c.get(key), b.get(key))
        if d is None:
            return None
        if abs(d) < 0.5:
            return f'leaves {what} unchanged'
        return f'{"lowers" if d < 0 else "raises"} {what} by {abs(d):.1f}%'

    parts = [p for p in (verb('body_acc_wk_rms_mps2', 'weighted body acceleration'),
                         verb('tire_force_dyn_rms_N', 'dynamic tire load')) if p]
    travel = change(c.get('susp_defl_rms_m'), b.get('susp_defl_rms_m'))
    tail = ''
    if travel is not None:
        tail = (f', at {abs(travel):.1f}% {"more" if travel > 0 else "less"} suspension travel '
                '(rms)')
    name = {'dssa': 'DSSA'}.get(cand, cand)
    return f'On {road}, {name} {" and ".join(parts)}{tail} than the {base} damper.'


def compare(scn, modes, *, out=None, force=False, quiet=False, workers=0, video=False) -> Path:
    """Run, tabulate, plot and report; returns the comparison folder."""
    from . import report
    out = outputs.prepare_dir(out, force=force, default_name=f'{scn.scenario.name}_compare')
    workers = workers or os.cpu_count() or 1
    if not quiet:
        print(f'running {", ".join(modes)} on {scn.scenario.name} '
              f'({min(workers, len(modes))} in parallel)', flush=True)

    def done(mode, m):
        if not quiet:
            print(f'  {mode:10s} done: {m["sim_duration_s"]:.0f} s simulated in '
                  f'{m["wall_s"]:.1f} s', flush=True)
    results = run_modes(scn, modes, out, workers=workers, done=done)
    metrics = {m: r[0] for m, r in results.items()}
    cols = {m: r[1] for m, r in results.items()}
    statics = {m: r[2] for m, r in results.items()}
    keys = [k for k, v in metrics[modes[0]].items() if not isinstance(v, (dict, str))
            or k in ('comfort_iso2631', 'error')]
    rows = {'damper_mode': list(modes)}
    for k in keys:
        rows[k] = [metrics[m].get(k) for m in modes]
    outputs.write_text(out / 'comparison.csv', _csv_rows(rows))

    plots_dir = out / 'plots'
    title = scn.scenario.name
    t = cols[modes[0]]['t_s']
    duration = len(t) * (t[1] - t[0])
    window = (duration / 2 - 2.5, duration / 2 + 2.5) if duration > 12 else None
    images = {'time histories': P.time_histories(
        cols, plots_dir / 'time_histories.png', title,
        scn.damper.hydraulic.orifice if 'dssa' in modes else None, window_s=window)}
    psd_ratios = {}
    broadband = scn.road.type in ('iso8608', 'chirp', 'csv')
    if duration >= 4.0 and np.std(cols[modes[0]]['road_m']) > 0:
        images['power spectral densities'] = P.psds(cols, plots_dir / 'psd.png', title)
    if duration >= 8.0 and broadband:
        fs = 1.0 / (t[1] - t[0])
        curves = {m: from_record(cols[m], fs, scn.vehicle.body_mass_kg,
                                 statics[m].get('tire_N', 0.0)) for m in modes}
        images['transmissibility'] = P.transmissibility(
            curves, plots_dir / 'transmissibility.png', f'{title} (H1 estimates)')
        psd_ratios = _psd_ratios(cols, modes, fs)
    images['damper force during the run'] = P.force_velocity(
        cols, plots_dir / 'force_velocity.png', title)
    fractions = {}
    for m in modes:
        total = sum(metrics[m][k] for k in ('time_soft_s', 'time_transient_s', 'time_hard_s'))
        fractions[m] = [metrics[m][k] / total for k in
                        ('time_soft_s', 'time_transient_s', 'time_hard_s')]
    images['orifice zone occupancy'] = P.zone_occupancy(
        fractions, plots_dir / 'zones.png', f'{title}: where the piston was')
    text = summary(metrics, modes, _road_words(scn))
    report.write(out / 'report.html', scn=scn, modes=modes, metrics=metrics, summary=text,
                 images=images, table=TABLE, psd_ratios=psd_ratios)
    if not quiet:
        print(text, flush=True)
    return out


def _psd_ratios(cols, modes, fs) -> dict:
    """Suspension-deflection PSD of each mode over the first, in two bands."""
    from . import spectra
    base = 'passive' if 'passive' in modes else modes[0]
    f, pb, _ = spectra.psd(cols[base]['susp_defl_m'], fs)
    out = {}
    for m in modes:
        if m == base:
            continue
        _, pm, _ = spectra.psd(cols[m]['susp_defl_m'], fs)
        out[m] = {'base': base, 'sprung': band_ratio(f, pm, pb, SPRUNG_BAND_HZ),
                  'unsprung': band_ratio(f, pm, pb, UNSPRUNG_BAND_HZ)}
    return out


def _road_words(scn) -> str:
    try:
        return scn.road_profile(1.0).description
    except Exception:  # noqa: BLE001 - a description only
        return scn.road.type


def _csv_rows(rows: dict) -> str:
    def fmt(v):
        if v is None:
            return ''
        if isinstance(v, bool):
            return 'true' if v else 'false'
        if isinstance(v, float):
            return f'{v:.10g}'
        s = str(v)
        return f'"{s}"' if ',' in s else s
    keys = list(rows)
    n = len(rows[keys[0]])
    lines = [','.join(keys)] + [','.join(fmt(rows[k][i]) for k in keys) for i in range(n)]
    return '\n'.join(lines) + '\n'
