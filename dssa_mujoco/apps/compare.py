"""``dssa compare``: one scenario, several dampers, a comparison and a report."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from ..analysis import claims as C, plots as P, plots_compare as PC, spectra, tradeoff as T
from ..analysis.tradeoff import BLEND_FRACTIONS
from ..analysis.transmissibility import from_record
from .. import files
from ..vehicles.kinds import kind_of
from . import outputs

# The four damping modes of the seed's Fig. 10(b); passive and dssa lead.
DEFAULT_MODES = ('passive', 'soft', 'hard', 'dssa')
# Longest scenario (s) whose fixed-damper blends are run for the trade-off.
MAX_BLEND_S = 120.0

# Metrics of the comparison table: (key, label, unit, scale, better when lower)
TABLE = (
    ('body_acc_wk_rms_mps2', 'weighted body acceleration (ISO 2631 Wk), rms', 'm/s²', 1, True),
    ('body_acc_rms_mps2', 'body acceleration, rms', 'm/s²', 1, True),
    ('body_acc_vdv_mps1_75', 'vibration dose value', 'm/s^1.75', 1, True),
    ('tire_force_dyn_rms_N', 'dynamic tire load, rms', 'N', 1, True),
    ('tire_force_min_N', 'minimum tire force', 'N', 1, False),
    ('tire_liftoff_s', 'time with the wheel off the road', 's', 1, True),
    ('susp_defl_rms_m', 'suspension deflection, rms', 'mm', 1000, True),
    ('susp_defl_max_m', 'suspension deflection, largest |value|', 'mm', 1000, True),
    ('damper_stroke_max_m', 'damper stroke, largest extension', 'mm', 1000, True),
    ('damper_stroke_min_m', 'damper stroke, deepest compression', 'mm', 1000, False),
    ('damper_force_max_N', 'damper force, largest |value|', 'N', 1, None),
    ('damper_energy_J', 'energy dissipated by the damper', 'J', 1, None),
    ('time_soft_s', 'time in the soft zone', 's', 1, None),
    ('time_hard_s', 'time in the hard zone', 's', 1, None),
    ('sprung_resonance_hz', 'sprung-mass resonance', 'Hz', 1, None),
    ('unsprung_resonance_hz', 'unsprung-mass resonance', 'Hz', 1, None),
)
PLOT_COLUMNS = ('t_s', 'road_m', 'body_z_m', 'body_acc_mps2', 'wheel_z_m', 'susp_defl_m',
                'damper_stroke_m', 'damper_vel_mps', 'damper_force_N', 'tire_force_N',
                'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa')


def vehicle_table(layout) -> tuple:
    """The comparison table of a vehicle of several corners: the comfort
    sites, the body angles and each corner's tire load and stroke."""
    rows = [(f'{s.name}_acc_wk_rms_mps2', f'weighted acceleration at {s.where} (Wk), rms',
             'm/s²', 1, True) for s in layout.sites]
    rows += [(f'{s.name}_acc_vdv_mps1_75', f'vibration dose value at {s.where}', 'm/s^1.75', 1,
              True) for s in layout.sites[1:] or layout.sites]
    rows += [(f'{a[:-len("_rad")]}_rms_rad', f'{a[:-len("_rad")].replace("_", " ")}, rms',
              'mrad', 1000, True) for a in layout.angles]
    for key, what, unit, scale, lower in (
            ('tire_force_dyn_rms_N', 'dynamic tire load, rms', 'N', 1, True),
            ('tire_force_min_N', 'minimum tire force', 'N', 1, False),
            ('damper_stroke_max_m', 'damper stroke, max', 'mm', 1000, True),
            ('damper_stroke_min_m', 'damper stroke, min (deepest compression)', 'mm', 1000,
             False),
            ('time_soft_s', 'time in the soft zone', 's', 1, None)):
        rows += [(f'{c.name}_{key}', f'{c.name} {what}', unit, scale, lower)
                 for c in layout.corners]
    rows.append(('damper_energy_J', 'energy dissipated by the dampers', 'J', 1, None))
    return tuple(rows)


def _run_one(scn, mode: str, out: Path, columns):
    from .runner import write_run
    rec, m = write_run(scn.with_damper_mode(mode), out, progress=False)
    cols = files.read_run_table(out, columns)     # the run streamed to its folder
    return m, cols, rec.static


def run_modes(scn, modes, out: Path, *, workers: int, done=lambda mode, metrics: None,
              columns=PLOT_COLUMNS):
    """Run every mode into ``out/<mode>``, in parallel processes when asked,
    and read back ``columns`` of each.

    ``done(mode, metrics)`` is called as each run finishes.
    """
    for mode in modes:
        (out / mode).mkdir(parents=True, exist_ok=True)
    results = {}
    if workers <= 1 or len(modes) == 1:
        for m in modes:
            results[m] = _run_one(scn, m, out / m, columns)
            done(m, results[m][0])
        return results
    with ProcessPoolExecutor(max_workers=min(workers, len(modes))) as pool:
        futures = {pool.submit(_run_one, scn, m, out / m, columns): m for m in modes}
        for f in as_completed(futures):
            results[futures[f]] = f.result()
            done(futures[f], results[futures[f]][0])
    return {m: results[m] for m in modes}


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


def compare(scn, modes=DEFAULT_MODES, *, out=None, force=False, quiet=False, workers=0,
            blends=BLEND_FRACTIONS) -> Path:
    """Run, tabulate, plot and report; returns the comparison folder.

    With passive, soft, hard and dssa among ``modes`` it also judges the
    seed's claims (``claims.csv``); with soft, hard and dssa it places the DSSA
    against the line of fixed dampers between soft and hard, running the
    ``blends`` (orifice area fractions, ``tradeoff.blend``) when the scenario
    is at most ``MAX_BLEND_S`` long (``blends=()`` draws the straight segment).
    """
    from ..analysis import report
    kind = kind_of(scn)
    layout = kind.layout(scn)
    if not layout.single:
        return _compare_vehicle(scn, list(modes), layout, out=out, force=force, quiet=quiet,
                                workers=workers)
    modes = list(modes)
    out, metrics, cols, statics = _run_and_tabulate(scn, modes, out, force=force, quiet=quiet,
                                                    workers=workers, columns=PLOT_COLUMNS)

    plots_dir = out / 'plots'
    title = scn.scenario.name
    t = cols[modes[0]]['t_s']
    fs = 1.0 / (t[1] - t[0])
    duration = len(t) / fs
    moving = bool(np.std(cols[modes[0]]['road_m']) > 0)
    complete = all(metrics[m].get('complete', True) for m in modes)

    judged = bands = f = psd = setting = None
    # The claims are about a vehicle's sprung and unsprung masses: road runs only.
    if (layout.seed_claims and layout.corners[0].tire and moving and complete
            and all(m in modes for m in C.MODES)):
        bands = C.resonance_bands(metrics['passive'], scn.vehicle)
        f, psd, setting = _deflection_psds(cols, modes, fs)
        judged = C.judge(f, psd, {m: metrics[m]['body_acc_wk_rms_mps2'] for m in modes}, bands)
        files.write_text(out / 'claims.csv', C.csv_text(judged))

    trade = None
    if complete and T.analyse(metrics) is not None:
        run = blends and scn.scenario.duration_s <= MAX_BLEND_S
        if run and not quiet:
            print(f'  fixed dampers between soft and hard: orifice at '
                  f'{", ".join(f"{100 * s:.0f}" for s in blends)} % of its area', flush=True)
        trade = T.analyse(metrics, T.run_blends(scn, blends, threads=workers) if run else {})
        files.write_text(out / 'tradeoff.csv', T.csv_text(trade))

    orifice = scn.damper.hydraulic.orifice
    images = {'time histories': P.time_histories(
        cols, plots_dir / 'time_histories.png', title,
        orifice if 'dssa' in modes else None, window_s=_window(duration))}
    if judged is not None:
        images[report.CLAIMS_FIGURE] = PC.deflection_psds(
            f, psd, bands, plots_dir / 'deflection_psd.png',
            f'{title}: suspension deflection (cf. the seed\'s Fig. 10(b))', setting)
    if trade is not None:
        images[report.TRADEOFF_FIGURE] = PC.tradeoff(
            trade, plots_dir / 'tradeoff.png', f'{title}: comfort against road holding')
    if 'dssa' in modes and 'passive' in modes:
        images[report.SENSITIVITY_FIGURE] = PC.force_stroke_at_velocity(
            {m: cols[m] for m in ('passive', 'dssa')}, orifice,
            plots_dir / 'force_stroke_at_velocity.png',
            f'{title}: damper force against stroke at a fixed stroke velocity')
    broadband = scn.road.type in ('iso8608', 'chirp', 'csv')
    if duration >= 4.0 and moving:
        images['power spectral densities'] = P.psds(cols, plots_dir / 'psd.png', title)
    if duration >= 8.0 and broadband:
        curves = {m: from_record(cols[m], fs, scn.vehicle.body_mass_kg,
                                 statics[m].get('tire_N', 0.0), vehicle=scn.vehicle)
                  for m in modes}
        images['transmissibility'] = P.transmissibility(
            curves, plots_dir / 'transmissibility.png', f'{title} (H1 estimates)')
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
                 images=images, table=TABLE, claims=judged, bands=bands, tradeoff=trade,
                 random_road=scn.road.type in ('iso8608', 'csv'))
    if not quiet:
        print(text, flush=True)
        if judged is not None:
            for c in judged:
                print(f'  {c.claim}: {c.verdict} ({c.value_text})', flush=True)
        if trade is not None:
            print(f'  {trade.sentence()}', flush=True)
    return out


def _run_and_tabulate(scn, modes, out, *, force, quiet, workers, columns):
    """Run every mode into its folder of ``out`` and write ``comparison.csv``:
    (the folder, {mode: metrics}, {mode: ``columns`` read back}, {mode: the
    record's static values})."""
    out = outputs.prepare_dir(out, force=force, default_name=f'{scn.scenario.name}_compare')
    for stale in ('claims.csv', 'tradeoff.csv'):   # written later only when they apply
        (out / stale).unlink(missing_ok=True)
    workers = workers or os.cpu_count() or 1
    if not quiet:
        print(f'running {", ".join(modes)} on {scn.scenario.name} '
              f'({min(workers, len(modes))} in parallel)', flush=True)

    def done(mode, m):
        if not quiet:
            print(f'  {mode:10s} done: {m["sim_duration_s"]:.0f} s simulated in '
                  f'{m["wall_s"]:.1f} s', flush=True)
    results = run_modes(scn, modes, out, workers=workers, done=done, columns=columns)
    metrics = {m: r[0] for m, r in results.items()}
    keys = [k for k, v in metrics[modes[0]].items() if not isinstance(v, (dict, str))
            or k in ('comfort_iso2631', 'error')]
    rows = {'damper_mode': list(modes)} | {k: [metrics[m].get(k) for m in modes] for k in keys}
    files.write_text(out / 'comparison.csv', csv_rows(rows))
    return (out, metrics, {m: r[1] for m, r in results.items()},
            {m: r[2] for m, r in results.items()})


def _compare_vehicle(scn, modes, layout, *, out, force, quiet, workers) -> Path:
    """``compare`` of a vehicle of several corners: each mode on every corner,
    the table, the time histories, the PSDs and the report."""
    from ..analysis import plots_vehicle as PV, report
    out, metrics, cols, _ = _run_and_tabulate(scn, modes, out, force=force, quiet=quiet,
                                              workers=workers, columns=PV.plot_columns(layout))
    t = cols[modes[0]]['t_s']
    duration = len(t) * (t[1] - t[0])
    title = scn.scenario.name
    images = {'the vehicle: comfort sites, strokes and tire loads': PV.time_histories(
        cols, layout, out / 'plots' / 'time_histories.png', title,
        scn.damper.hydraulic.orifice if 'dssa' in modes else None, window_s=_window(duration))}
    if duration >= 4.0 and scn.road.type != 'flat':
        images['power spectral densities'] = PV.psds(cols, layout, out / 'plots' / 'psd.png',
                                                      title)
    text = summary(metrics, modes, kind_of(scn).road_description(scn)).replace(
        'weighted body acceleration', f'weighted acceleration at {layout.sites[0].where}')
    seat = layout.sites[layout.comfort_site]
    report.write(out / 'report.html', scn=scn, modes=modes, metrics=metrics, summary=text,
                 images=images, table=vehicle_table(layout),
                 comfort=(f'{seat.name}_comfort_iso2631' if seat.name != 'body'
                          else 'comfort_iso2631', seat.where))
    if not quiet:
        print(text, flush=True)
    return out


def _window(duration: float):
    """The 5 s shown in the time histories of a long run (None: all of it)."""
    return (duration / 2 - 2.5, duration / 2 + 2.5) if duration > 12 else None


def _deflection_psds(cols, modes, fs):
    """(f, {mode: suspension-deflection PSD}, Welch settings)."""
    psd = {}
    for m in modes:
        f, psd[m], setting = spectra.psd(cols[m]['susp_defl_m'], fs)
    return f, psd, setting


def _road_words(scn) -> str:
    try:
        return kind_of(scn).road_description(scn)
    except Exception:  # noqa: BLE001 - a description only
        return scn.road.type


def csv_rows(rows: dict) -> str:
    """``{column: values}`` as CSV text: a header row, then one row per
    index; floats with 10 significant digits (``files.csv_cell``)."""
    def fmt(v):
        return files.csv_cell(v, '{:.10g}'.format)
    keys = list(rows)
    n = len(rows[keys[0]])
    lines = [','.join(keys)] + [','.join(fmt(rows[k][i]) for k in keys) for i in range(n)]
    return '\n'.join(lines) + '\n'
