"""A full-car run's folder, metrics, plots and comparison report.

The metrics reuse the quarter car's accumulators (``metrics.RunMetrics``)
on views of each chunk of rows: the body's centre of mass for the comfort
metrics, the driver's seat point for the seat's, and each corner's columns
(prefix stripped) for its tire, travel and damper metrics, which appear
once per corner with its prefix (``fl_tire_force_dyn_rms_N``, ...).  The
quarter car's keys at the top level hold the worst corner (largest rms and
maxima, smallest minimum, total dissipated energy), so that tables
comparing runs read the same for both kinds.  A run streams as the quarter
car's (``runner``): memory does not grow with its length.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from ..analysis import metrics as M
from ..damper.damper_params import HYDRAULIC_MODES
from .. import files
from . import outputs
from .runner import sample_dt_s
from ..vehicles.full_car import (COLUMNS, HYDRAULIC_COLUMNS, corner_columns, corner_scenario,
                                 corner_view, road_description, simulate)
from ..vehicles.full_car_params import AXLE_OF, CORNERS

CORNER_KEYS = ('tire_force_static_N', 'tire_force_dyn_rms_N', 'tire_force_dyn_ratio',
               'tire_force_min_N', 'tire_liftoff_s', 'susp_defl_rms_m', 'susp_defl_max_m',
               'damper_stroke_max_m', 'damper_stroke_min_m', 'damper_stroke_rms_m',
               'damper_vel_rms_mps', 'orifice_zone_crossed', 'time_soft_s', 'time_transient_s',
               'time_hard_s', 'damper_force_max_N', 'damper_force_rms_N', 'damper_energy_J',
               'damper_static_force_N', 'p_comp_max_Pa', 'p_comp_min_Pa', 'p_reb_max_Pa',
               'p_reb_min_Pa', 'cavitation_s', 'sprung_resonance_hz', 'unsprung_resonance_hz')
# The worst corner at the top level: how to combine the four.
WORST = {'tire_force_dyn_rms_N': max, 'tire_force_min_N': min, 'tire_liftoff_s': max,
         'susp_defl_rms_m': max, 'susp_defl_max_m': max, 'damper_stroke_max_m': max,
         'damper_stroke_min_m': min, 'damper_stroke_rms_m': max, 'damper_vel_rms_mps': max,
         'damper_force_max_N': max, 'damper_force_rms_N': max, 'damper_energy_J': sum,
         'orifice_zone_crossed': any, 'p_comp_max_Pa': max, 'p_comp_min_Pa': min,
         'p_reb_max_Pa': max, 'p_reb_min_Pa': min, 'cavitation_s': max}
ZONE_KEYS = ('time_soft_s', 'time_transient_s', 'time_hard_s')   # mean of the four


def body_columns(columns: dict, acc_column: str) -> dict:
    """The body (or the seat, ``acc_column``) as a quarter car's body, of a
    record or chunk: its comfort metrics are read from these columns."""
    cols = corner_columns(columns, 'fl')
    cols['body_acc_mps2'] = columns[acc_column]
    cols['body_z_m'] = columns['body_z_m']
    return cols


def body_view(rec, scn, acc_column: str):
    """(record, scenario) of the body (or the seat) as a quarter car's body."""
    fl = corner_view(rec, scn, 'fl')
    return dataclasses.replace(fl[0], columns=body_columns(rec.columns, acc_column)), fl[1]


class FullCarMetrics:
    """The metrics of a full-car run, accumulated chunk by chunk.

    The quarter car's accumulators (``metrics.RunMetrics``) on views of each
    chunk: the body's centre of mass, the driver's seat and each corner
    (``body_columns``, ``full_car.corner_columns``); pitch and roll by
    ``accumulators.Moments``.  ``add(columns)`` takes consecutive chunks of
    ``full_car.COLUMNS`` (or a whole record at once); ``finalize(rec)``
    gives ``metrics.json``.  Memory does not grow with the run.
    """

    def __init__(self, scn, sample_dt_s: float):
        from ..analysis.accumulators import Moments
        self.scn = scn
        body_scn = corner_scenario(scn, 'fl')
        self.body = M.RunMetrics(body_scn, sample_dt_s)
        self.driver = M.RunMetrics(body_scn, sample_dt_s)
        self.corners = {c: M.RunMetrics(corner_scenario(scn, c), sample_dt_s) for c in CORNERS}
        self.pitch, self.roll = Moments(), Moments()

    @property
    def n(self) -> int:
        return self.body.n

    def add(self, columns: dict) -> None:
        self.body.add(body_columns(columns, 'body_acc_mps2'))
        self.driver.add(body_columns(columns, 'driver_acc_mps2'))
        for c, acc in self.corners.items():
            acc.add(corner_columns(columns, c))
        self.pitch.add(columns['body_pitch_rad'])
        self.roll.add(columns['body_roll_rad'])

    def finalize(self, rec) -> dict:
        """Every scalar of a full-car run; null where the run has no samples."""
        scn = self.scn
        body = self.body.finalize(body_view(rec, scn, 'body_acc_mps2')[0])
        driver = self.driver.finalize(body_view(rec, scn, 'driver_acc_mps2')[0])
        corners = {c: acc.finalize(corner_view(rec, scn, c)[0])
                   for c, acc in self.corners.items()}
        out = {k: v for k, v in body.items() if k not in CORNER_KEYS}
        out['kind'] = scn.scenario.kind
        out['damper_mode'] = scn.damper.mode
        out['damper_modes'] = {a: d.mode for a, d in scn.axle_dampers.items()}
        out['vehicle_mass_kg'] = scn.vehicle.total_mass_kg
        out['body_pitch_rms_rad'] = self.pitch.rms()
        out['body_roll_rms_rad'] = self.roll.rms()
        out['body_pitch_max_rad'] = self.pitch.abs_max
        out['body_roll_max_rad'] = self.roll.abs_max
        out['driver_acc_rms_mps2'] = driver['body_acc_rms_mps2']
        out['driver_acc_wk_rms_mps2'] = driver['body_acc_wk_rms_mps2']
        out['driver_acc_vdv_mps1_75'] = driver['body_acc_vdv_mps1_75']
        out['driver_comfort_iso2631'] = driver['comfort_iso2631']
        for key in CORNER_KEYS:
            values = [corners[c][key] for c in CORNERS]
            if key in WORST:
                out[key] = (None if any(v is None for v in values) else WORST[key](values))
            elif key in ZONE_KEYS:
                out[key] = (None if any(v is None for v in values)
                            else float(np.mean(values)))
            else:
                out[key] = None
            for c in CORNERS:
                out[f'{c}_{key}'] = corners[c][key]
        return {k: M.finite_or_none(v) if not isinstance(v, dict) else v
                for k, v in out.items()}


def metrics(rec, scn) -> dict:
    """Every scalar of a full-car run held in memory (``metrics.json``):
    ``FullCarMetrics`` fed the whole record at once."""
    acc = FullCarMetrics(scn, rec.sample_dt_s)
    acc.add(rec.columns)
    return acc.finalize(rec)


def run_metrics(scn) -> dict:
    """Simulate and return the metrics (a sweep's variant); a failed run raises.
    The run streams: nothing but the accumulators is held."""
    acc = FullCarMetrics(scn, sample_dt_s(scn))
    rec = simulate(scn, on_chunk=acc.add)
    if not rec.complete:
        raise RuntimeError(rec.error)
    return acc.finalize(rec)


def output_columns(columns: dict, scn) -> dict:
    """The columns as written: hydraulic columns empty for corners without hydraulics."""
    cols = dict(columns)
    for c in CORNERS:
        if scn.axle_dampers[AXLE_OF[c]].mode not in HYDRAULIC_MODES:
            for k in HYDRAULIC_COLUMNS:
                cols[f'{c}_{k}'] = cols[f'{c}_{k}'] * np.nan
        cols[f'{c}_cavitating'] = cols[f'{c}_cavitating'].astype(float)
    return cols


def write_run(scn, out: Path, *, progress: bool = False, plots: bool = True, fmt=None,
              should_stop=None):
    """Simulate a full car and write its folder (as ``runner.write_run``).

    The run streams, as the quarter car's: each chunk of rows goes to
    ``timeseries.csv`` (or ``.parquet``, ``output.format``), to the metrics'
    accumulators (``FullCarMetrics``) and to a bounded, decimated copy for
    the plots (``accumulators.PlotSamples``), and is then dropped; the
    returned record's columns are empty (``files.read_run_table``).
    ``should_stop`` as in ``full_car.simulate``: a stopped run still writes
    what it recorded, with ``complete = false``.
    """
    from ..analysis.accumulators import PlotSamples
    from ..params import dumps_toml
    from .runner import check_fits, expected_rows, resolved_table
    fmt = fmt or scn.output.format
    files.check_format(fmt)
    # The road's height and rate under each of the four wheels, float64 each.
    check_fits(scn, out, fmt, columns=COLUMNS, bytes_per_step=64.0)
    files.write_text(out / 'scenario.resolved.toml', dumps_toml(
        resolved_table(scn), header='Resolved scenario: every key, defaults filled in.'))
    acc = FullCarMetrics(scn, sample_dt_s(scn))
    samples = PlotSamples(expected_rows(scn)) if plots else None
    with files.TableWriter(out, COLUMNS, fmt) as table:
        def on_chunk(columns):
            columns = output_columns(columns, scn)
            table.write(columns)
            acc.add(columns)
            if samples is not None:
                samples.add({k: columns[k] for k in PLOT_COLUMNS})
        # ``rec.wall_s`` is the compiled loop's alone: it leaves out on_chunk
        rec = simulate(scn, progress=progress, on_chunk=on_chunk, should_stop=should_stop)
    m = acc.finalize(rec) if acc.n > 1 else {'complete': False, 'error': rec.error}
    files.write_json(out / 'metrics.json', m)
    if samples is not None and acc.n > 1:
        time_histories({scn.damper.mode: samples.envelope()}, out / 'plots' / 'full_car.png',
                       scn.scenario.name, scn.damper.hydraulic.orifice)
    if rec.failure is not None:
        raise rec.failure
    return rec, m


# -- Plots and the comparison ---------------------------------------------------

def time_histories(runs: dict, path: Path, title: str, orifice=None, window_s=None) -> Path:
    """Heave, pitch and roll, the driver's seat acceleration, the four tire
    loads and the four damper strokes (orifice zones shaded), per run."""
    from ..analysis.plots import ZONE_COLORS, pyplot, save_figure, color, envelope
    plt = pyplot()
    if window_s is not None:
        runs = {k: {c: np.asarray(v)[(r['t_s'] >= window_s[0]) & (r['t_s'] <= window_s[1])]
                    for c, v in r.items()} for k, r in runs.items()}
        title += f'  ({window_s[0]:g}-{window_s[1]:g} s)'
    fig, ax = plt.subplots(4, 2, figsize=(11, 9), sharex=True, layout='constrained')
    ax = ax.ravel()
    for i, (label, r) in enumerate(runs.items()):
        t, col = r['t_s'], color(label, i)

        def line(a, y, **kw):
            a.plot(*envelope(t, np.asarray(y)), color=col, lw=0.8, **kw)
        line(ax[0], 1000 * r['body_z_m'], label=label)
        line(ax[1], r['driver_acc_mps2'], label=label)
        line(ax[2], 1000 * r['body_pitch_rad'], label=label)
        line(ax[3], 1000 * r['body_roll_rad'], label=label)
        for j, c in enumerate(('fl', 'fr')):
            line(ax[4 + j], 1000 * r[f'{c}_damper_stroke_m'], label=f'{c} ({label})')
            line(ax[4 + j], 1000 * r[f'r{c[1]}_damper_stroke_m'], ls='--',
                 label=f'r{c[1]} ({label})')
            line(ax[6 + j], r[f'{c}_tire_force_N'] / 1000, label=f'{c} ({label})')
            line(ax[6 + j], r[f'r{c[1]}_tire_force_N'] / 1000, ls='--',
                 label=f'r{c[1]} ({label})')
    if orifice is not None:
        z1, z2, c0 = (1000 * orifice.soft_half_length_m, 1000 * orifice.taper_length_m,
                      1000 * orifice.center_m)
        for a in ax[4:6]:
            a.axhspan(c0 - z1, c0 + z1, color=ZONE_COLORS[0], zorder=0)
            for sgn in (-1, 1):
                a.axhspan(c0 + sgn * z1, c0 + sgn * (z1 + z2), color=ZONE_COLORS[1], zorder=0)
    labels = ('heave at the centre of mass (mm)', "driver's seat acc. (m/s²)",
              'pitch (mrad), + nose down', 'roll (mrad), + left side up',
              'left dampers: stroke (mm), + extension', 'right dampers: stroke (mm)',
              'left tires: load (kN)', 'right tires: load (kN)')
    for a, lab in zip(ax, labels):
        a.set_ylabel(lab)
        a.legend(loc='upper right', ncol=2)
    for a in ax[-2:]:
        a.set_xlabel('time (s)')
    fig.suptitle(title + ' (front solid, rear dashed)')
    return save_figure(fig, path)


def psds(runs: dict, path: Path, title: str) -> Path:
    """PSDs of the heave acceleration, the seat's (with its Wk-weighted one),
    pitch and roll."""
    from ..analysis.plots import psds as plot_psds
    keys = (('body_acc_mps2', 'heave acceleration ((m/s²)²/Hz)'),
            ('driver_acc_mps2', "driver's seat acceleration ((m/s²)²/Hz)"),
            ('body_pitch_rad', 'pitch (rad²/Hz)'), ('body_roll_rad', 'roll (rad²/Hz)'))
    return plot_psds(runs, path, title, keys=keys, weighted='driver_acc_mps2')


TABLE = (
    ('body_acc_wk_rms_mps2', 'weighted heave acceleration at the centre of mass (Wk), rms',
     'm/s²', 1, True),
    ('driver_acc_wk_rms_mps2', "weighted acceleration at the driver's seat (Wk), rms", 'm/s²', 1,
     True),
    ('driver_acc_vdv_mps1_75', "vibration dose value at the driver's seat", 'm/s^1.75', 1, True),
    ('body_pitch_rms_rad', 'pitch, rms', 'mrad', 1000, True),
    ('body_roll_rms_rad', 'roll, rms', 'mrad', 1000, True),
    ('body_pitch_max_rad', 'pitch, max', 'mrad', 1000, True),
    ('body_roll_max_rad', 'roll, max', 'mrad', 1000, True),
) + tuple((f'{c}_tire_force_dyn_rms_N', f'{c} dynamic tire load, rms', 'N', 1, True)
          for c in CORNERS) + tuple(
    (f'{c}_tire_force_min_N', f'{c} minimum tire force', 'N', 1, False) for c in CORNERS) + tuple(
    (f'{c}_damper_stroke_max_m', f'{c} damper stroke, max', 'mm', 1000, True)
    for c in CORNERS) + tuple(
    (f'{c}_time_soft_s', f'{c} time in the soft zone', 's', 1, None) for c in CORNERS) + (
    ('damper_energy_J', 'energy dissipated by the four dampers', 'J', 1, None),)
PLOT_COLUMNS = ('t_s', 'body_z_m', 'body_acc_mps2', 'driver_acc_mps2', 'body_pitch_rad', 'body_roll_rad') + tuple(
    f'{c}_{k}' for c in CORNERS for k in ('damper_stroke_m', 'tire_force_N'))


def _run_one(scn, mode: str, out: Path):
    _, m = write_run(scn.with_damper_mode(mode), out, progress=False)
    return m, files.read_run_table(out, PLOT_COLUMNS)     # 60 s runs: the rows read back


def compare(scn, modes, *, out=None, force=False, quiet=False, workers=0) -> Path:
    """``dssa compare`` of a full car: each mode on all four corners, a table,
    the plots and the report (``compare.compare``'s folder layout)."""
    from concurrent.futures import ProcessPoolExecutor

    from ..analysis import report
    from .compare import csv_rows, summary
    out = outputs.prepare_dir(out, force=force, default_name=f'{scn.scenario.name}_compare')
    workers = min(workers or os.cpu_count() or 1, len(modes))
    if not quiet:
        print(f'running {", ".join(modes)} on {scn.scenario.name} ({workers} in parallel)',
              flush=True)
    for mode in modes:
        (out / mode).mkdir(parents=True, exist_ok=True)
    if workers <= 1:
        results = {m: _run_one(scn, m, out / m) for m in modes}
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {m: pool.submit(_run_one, scn, m, out / m) for m in modes}
            results = {m: f.result() for m, f in futures.items()}
    metrics_ = {m: r[0] for m, r in results.items()}
    cols = {m: r[1] for m, r in results.items()}
    if not quiet:
        for m in modes:
            print(f'  {m:10s} done: {metrics_[m]["sim_duration_s"]:.0f} s simulated in '
                  f'{metrics_[m]["wall_s"]:.1f} s', flush=True)
    keys = [k for k, v in metrics_[modes[0]].items() if not isinstance(v, (dict, str))
            or k in ('comfort_iso2631', 'error')]
    rows = {'damper_mode': list(modes)} | {k: [metrics_[m].get(k) for m in modes] for k in keys}
    files.write_text(out / 'comparison.csv', csv_rows(rows))
    t = cols[modes[0]]['t_s']
    duration = len(t) * (t[1] - t[0])
    window = (duration / 2 - 2.5, duration / 2 + 2.5) if duration > 12 else None
    images = {'the car: heave, pitch, roll, seat, strokes and tire loads': time_histories(
        cols, out / 'plots' / 'full_car.png', scn.scenario.name,
        scn.damper.hydraulic.orifice if 'dssa' in modes else None, window_s=window)}
    if duration >= 4.0 and scn.road.type != 'flat':
        images['power spectral densities: heave, seat, pitch, roll'] = psds(
            cols, out / 'plots' / 'psd.png', scn.scenario.name)
    text = summary(metrics_, modes, road_description(scn)).replace(
        'weighted body acceleration', "weighted acceleration at the centre of mass")
    # The quarter car's claims (its deflection spectra) are not judged here.
    report.write(out / 'report.html', scn=scn, modes=modes, metrics=metrics_, summary=text,
                 images=images, table=TABLE)
    if not quiet:
        print(text, flush=True)
    return out
