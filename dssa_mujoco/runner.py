"""One run of a scenario, from validated parameters to its folder of results.

The run streams: every chunk of samples the simulation hands over
(``simulation.simulate(..., on_chunk=...)``) goes to the time-series file,
to the metrics' accumulators (``metrics.RunMetrics``) and to a bounded,
decimated copy for the plots (``accumulators.PlotSamples``), and is then
dropped, so that memory does not grow with the length of the run.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import metrics as M
from . import outputs
from .accumulators import PlotSamples
from .simulation import COLUMNS, HYDRAULIC_COLUMNS, sample_every, simulate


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


def table_format(scn) -> str:
    return getattr(scn.output, 'format', 'csv')


def resolved_table(scn) -> dict:
    """The scenario table as run: relative file paths made absolute, and the
    sampling rate the one actually used (``sample_hz``)."""
    t = scn.to_table()
    if scn.base_dir is not None:
        for section, key in (('road', 'path'), ('damper', 'table')):
            node = t[section]
            if section == 'damper':
                node = node['table']
                key = 'path'
            if node.get(key) and not Path(node[key]).is_absolute():
                node[key] = str((scn.base_dir / node[key]).resolve())
    if scn.scenario.kind in ('road', 'rig'):
        t['output']['sample_hz'] = sample_hz(scn)
    return t


def write_run(scn, out: Path, *, progress: bool = False, plots: bool = True, fmt=None,
              should_stop=None):
    """Simulate ``scn`` and write its folder.  Returns (record, metrics); the
    record's columns are empty (the rows are in the folder:
    ``outputs.read_run_table``).

    The resolved scenario is written before the run starts and the rows as
    they are simulated; a run that stops early (diverged, or
    ``should_stop()`` true: ``errors.Interrupted``) still writes what it
    recorded, with ``complete = false``, and then raises its failure.
    """
    from .params import dumps_toml
    fmt = fmt or table_format(scn)
    outputs.check_format(fmt)
    outputs.write_text(out / 'scenario.resolved.toml', dumps_toml(
        resolved_table(scn), header='Resolved scenario: every key, defaults filled in.'))
    metrics = M.RunMetrics(scn, sample_dt_s(scn))
    samples = PlotSamples(expected_rows(scn)) if plots else None
    hydraulic = scn.damper.mode in M.HYDRAULIC_MODES

    with outputs.TableWriter(out, COLUMNS, fmt) as table:
        def on_chunk(columns):
            if not hydraulic:
                columns = dict(columns)
                for c in HYDRAULIC_COLUMNS:
                    columns[c] = np.full(len(columns[c]), np.nan)
            table.write(columns)
            metrics.add(columns)
            if samples is not None:
                samples.add(columns)
        rec = simulate(scn, progress=progress, on_chunk=on_chunk, should_stop=should_stop)
    m = metrics.finalize(rec)
    outputs.write_json(out / 'metrics.json', m)
    if samples is not None and metrics.n > 1:
        from . import plots as P
        label = scn.damper.mode
        title = f'{scn.scenario.name}: {label} damper'
        orifice = scn.damper.hydraulic.orifice if label == 'dssa' else None
        P.time_histories({label: samples.envelope()}, out / 'plots' / 'time_histories.png',
                         title, orifice)
        P.force_velocity({label: samples.rows()}, out / 'plots' / 'force_velocity.png', title)
    if rec.failure is not None:
        raise rec.failure
    return rec, m
