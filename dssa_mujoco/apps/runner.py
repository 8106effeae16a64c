"""One run of a scenario, from validated parameters to its folder of results.

The run streams: every chunk of samples the simulation hands over
(``kinds.simulate(..., on_chunk=...)``) goes to the time-series file,
to the metrics' accumulators (``metrics.RunMetrics``) and to a bounded,
decimated copy for the plots (``accumulators.PlotSamples``), and is then
dropped, so that memory does not grow with the length of the run.
"""

from __future__ import annotations

import math
import os
import shutil
import time
from pathlib import Path


from ..analysis import metrics as M
from ..analysis.accumulators import PlotSamples
from ..errors import InputError
from ..mj.record import sample_every
from ..vehicles.kinds import is_vehicle, kind_of
from ..vehicles.quarter_car import COLUMNS
from .. import files


def sample_dt_s(scn) -> float:
    """The output sampling interval: a whole number of physics steps."""
    dt = scn.scenario.timestep_s
    return dt * sample_every(dt, scn.output.sample_hz)


def sample_hz(scn) -> float:
    """The output sampling rate actually used: ``output.sample_hz`` rounded to
    a whole number of physics steps per sample (at most one sample a step)."""
    return 1.0 / sample_dt_s(scn)


def expected_rows(scn) -> int:
    """Rows of the time series of a complete run."""
    dt = scn.scenario.timestep_s
    n_steps = int(round(scn.scenario.duration_s / dt))
    return math.ceil(n_steps / sample_every(dt, scn.output.sample_hz))


# Bytes per value of the time series: %.10g text and a comma (measured: 299
# bytes a row of 23 columns on a road run); float64 in Parquet.
BYTES_PER_VALUE = {'csv': 13.0, 'parquet': 8.0}
# Bytes per physics step the simulation holds for the whole run (the road's
# height and rate under the tire, float64 each).
BYTES_PER_STEP = 16.0


def _size(n: float) -> str:
    for unit in ('bytes', 'kB', 'MB', 'GB', 'TB', 'PB'):
        if abs(n) < 1000 or unit == 'PB':
            return f'{n:.0f} {unit}' if unit == 'bytes' else f'{n:.3g} {unit}'
        n /= 1000.0


def _available_memory() -> float | None:
    try:
        with open('/proc/meminfo') as f:
            for line in f:
                if line.startswith('MemAvailable:'):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf('SC_AVPHYS_PAGES') * os.sysconf('SC_PAGE_SIZE'))
    except (ValueError, OSError, AttributeError):
        return None


def check_fits(scn, out: Path | None = None, fmt: str = 'csv', *, columns=COLUMNS,
               bytes_per_step: float = BYTES_PER_STEP) -> None:
    """Refuse, before anything runs, a run whose time series would not fit
    on the disk of ``out`` (None: nothing written) or whose steps would not
    fit in memory (``columns`` a row, ``bytes_per_step`` held per step).

    Raises:
      InputError: with the estimate, what it is made of and what is free.
    """
    where = f'scenario.duration_s = {scn.scenario.duration_s!r}'
    dt = scn.scenario.timestep_s
    steps = scn.scenario.duration_s / dt
    if not math.isfinite(steps):
        raise InputError(f'{where}: must be a finite number of seconds')
    if out is not None:
        rows = math.ceil(round(steps) / sample_every(dt, scn.output.sample_hz))
        size = rows * len(columns) * BYTES_PER_VALUE[fmt]
        probe = Path(out).resolve()
        while not probe.exists():
            probe = probe.parent
        free = shutil.disk_usage(probe).free
        if size > free:
            raise InputError(f'{where}: the time series would take about {_size(size)} '
                             f'({rows:.3g} rows at output.sample_hz = {sample_hz(scn):g} Hz, '
                             f'about {len(columns) * BYTES_PER_VALUE[fmt]:.0f} bytes a row in '
                             f'{fmt}) and {probe} has {_size(free)} free; shorten the run, lower '
                             'output.sample_hz or free some space')
    memory = steps * bytes_per_step
    free_memory = _available_memory()
    if free_memory is not None and memory > free_memory:
        raise InputError(f'{where}: the run would hold about {_size(memory)} in memory '
                         f'({steps:.3g} steps of {dt:g} s at {bytes_per_step:.0f} bytes each) '
                         f'and {_size(free_memory)} are available; shorten the run or '
                         'lengthen scenario.timestep_s')


class LoopTime:
    """Wraps a chunk callback and keeps its wall time, so that a run's
    ``wall_s`` can be the loop's alone (``loop_wall_s``): what the callback
    spends writing and accumulating is not simulation."""

    def __init__(self, callback):
        self.callback = callback
        self.spent_s = 0.0

    def __call__(self, columns) -> None:
        t0 = time.perf_counter()
        self.callback(columns)
        self.spent_s += time.perf_counter() - t0

    def loop_wall_s(self, rec) -> float:
        return max(rec.wall_s - self.spent_s, 0.0)


def table_format(scn) -> str:
    return scn.output.format


def resolved_table(scn) -> dict:
    """The scenario table as run: relative file paths made absolute, and the
    sampling rate the one actually used (``sample_hz``)."""
    t = scn.to_table()
    if scn.base_dir is not None:
        for section, key in (('road', 'path'), ('damper', 'table')):
            node = t.get(section) or {}
            if section == 'damper':
                node = node['table']
                key = 'path'
            if node.get(key) and not Path(node[key]).is_absolute():
                node[key] = str((scn.base_dir / node[key]).resolve())
        model = (t.get('vehicle') or {}).get('model')
        if isinstance(model, str) and not Path(model).is_absolute():
            t['vehicle']['model'] = str((scn.base_dir / model).resolve())
    if is_vehicle(scn):
        t['output']['sample_hz'] = sample_hz(scn)
    return t


def plot_runs(scn, runs: dict, plots_dir: Path, title: str, *, every_row: dict | None = None,
              window_s=None) -> dict[str, Path]:
    """The time histories of runs (``{label: columns}``) of one vehicle; for a
    vehicle of one corner also its force-velocity loops (``every_row``: the
    runs' undecimated rows).  Returns {caption: image}."""
    from ..analysis import plots as P, plots_vehicle as PV
    layout = kind_of(scn).layout(scn)
    orifice = scn.damper.hydraulic.orifice if 'dssa' in runs else None
    if not layout.single:
        return {'the vehicle: comfort sites, strokes and tire loads': PV.time_histories(
            runs, layout, plots_dir / 'time_histories.png', title, orifice, window_s=window_s)}
    images = {'time histories': P.time_histories(runs, plots_dir / 'time_histories.png', title,
                                                 orifice, window_s=window_s)}
    if every_row is not None:
        images['damper force during the run'] = P.force_velocity(
            every_row, plots_dir / 'force_velocity.png', title)
    return images


def write_run(scn, out: Path, *, progress: bool = False, plots: bool = True, fmt=None,
              should_stop=None):
    """Simulate ``scn`` and write its folder.  Returns (record, metrics); the
    record's columns are empty (the rows are in the folder:
    ``files.read_run_table``).

    The run streams: each chunk of rows goes to the time series
    (``output.format``), to the metrics' accumulators
    (``metrics.accumulator``) and to a bounded, decimated copy for the plots
    (``accumulators.PlotSamples``), and is then dropped.  The resolved
    scenario is written before the run starts and the rows as they are
    simulated; a run that stops early (diverged, or ``should_stop()`` true:
    ``errors.Interrupted``) still writes what it recorded, with ``complete =
    false``, and then raises its failure.
    """
    from ..params import dumps_toml
    kind = kind_of(scn)
    fmt = fmt or table_format(scn)
    files.check_format(fmt)
    columns = kind.columns(scn)
    check_fits(scn, out, fmt, columns=columns, bytes_per_step=kind.bytes_per_step(scn))
    files.write_text(out / 'scenario.resolved.toml', dumps_toml(
        resolved_table(scn), header='Resolved scenario: every key, defaults filled in.'))
    metrics = M.accumulator(scn, sample_dt_s(scn))
    samples = PlotSamples(expected_rows(scn)) if plots else None

    with files.TableWriter(out, columns, fmt) as table:
        def on_chunk(chunk):
            chunk = kind.output_columns(scn, chunk)
            table.write(chunk)
            metrics.add(chunk)
            if samples is not None:
                samples.add(chunk)
        timed = LoopTime(on_chunk)
        rec = kind.simulate(scn, progress=progress, on_chunk=timed, should_stop=should_stop)
    rec.wall_s = timed.loop_wall_s(rec)
    if isinstance(metrics, M.RunMetrics) or metrics.n > 1:
        m = metrics.finalize(rec)
        note = M.extrapolation_notes(scn, m)
        if note:
            m['extrapolation_note'] = note
    else:
        m = {'complete': False, 'error': rec.error}
    files.write_json(out / 'metrics.json', m)
    if samples is not None and metrics.n > 1:
        label = kind.mode_label(scn)
        plot_runs(scn, {label: samples.envelope()}, out / 'plots',
                  f'{scn.scenario.name}: {label} damper', every_row={label: samples.rows()})
    if rec.failure is not None:
        raise rec.failure
    return rec, m
