"""One run of a scenario, from validated parameters to its folder of results."""

from __future__ import annotations

from pathlib import Path

from . import metrics as M
from . import outputs
from .simulation import COLUMNS, HYDRAULIC_COLUMNS, simulate


def resolved_table(scn) -> dict:
    """The scenario table with relative file paths made absolute."""
    t = scn.to_table()
    if scn.base_dir is not None:
        for section, key in (('road', 'path'), ('damper', 'table')):
            node = t[section]
            if section == 'damper':
                node = node['table']
                key = 'path'
            if node.get(key) and not Path(node[key]).is_absolute():
                node[key] = str((scn.base_dir / node[key]).resolve())
    return t


def write_run(scn, out: Path, *, progress: bool = False, plots: bool = True):
    """Simulate ``scn`` and write its folder.  Returns (record, metrics).

    The resolved scenario is written before the run starts; a run that stops
    early still writes what it recorded, with ``complete = false``.
    """
    if scn.scenario.kind == 'full_car':
        from .full_car_run import write_run as write_full_car
        return write_full_car(scn, out, progress=progress, plots=plots)
    from .params import dumps_toml
    outputs.write_text(out / 'scenario.resolved.toml', dumps_toml(
        resolved_table(scn), header='Resolved scenario: every key, defaults filled in.'))
    rec = simulate(scn, progress=progress)
    cols = dict(rec.columns)
    if scn.damper.mode not in ('dssa', 'passive', 'soft', 'hard'):
        for c in HYDRAULIC_COLUMNS:
            cols[c] = cols[c] * float('nan')
    cols['cavitating'] = cols['cavitating'].astype(float)
    outputs.write_csv(out / 'timeseries.csv', cols, COLUMNS)
    m = M.road_metrics(rec, scn) if len(rec['t_s']) > 1 else {'complete': False,
                                                               'error': rec.error}
    outputs.write_json(out / 'metrics.json', m)
    if plots and len(rec['t_s']) > 1:
        from . import plots as P
        P.standard_plots(rec, scn, out / 'plots')
    if rec.failure is not None:
        raise rec.failure
    return rec, m
