"""``dssa fit``: read the data, fit, and write ``fitted.toml``, ``fit.json``
and ``fit.png``.

The fitting is ``damper.fit``'s; this module reads the input (CSV, or
Parquet through ``files.read_table``) and writes the folder.
"""

from __future__ import annotations

from pathlib import Path

from ..analysis.plots_fit import fit_plot
from ..damper import fit as F
from ..params import dumps_toml, plain
from .. import files


def read_data(path: str | Path) -> F.Data:
    """``damper.fit.read_data`` of a CSV or a ``.parquet`` file (by its suffix)."""
    path = Path(path)
    table = files.read_table(path) if path.suffix == '.parquet' else None
    return F.read_data(path, table)


def fit_json(result: F.Fit, data: F.Data, used: F.Data) -> dict:
    """The contents of fit.json."""
    v_min, v_max = F.velocity_range(data)
    return plain({
        'model': result.model, 'damper_mode': result.damper.mode,
        'parameters': result.table,
        'rms_residual_N': result.rms_residual_N, 'rel_rms_residual': result.rel_rms_residual,
        'worst_rel_error': result.worst['rel_error'], 'worst_point': result.worst,
        'weighting': f'relative: each point by max(|F|, {F.FLOOR:g} max|F|), times its weight',
        'notes': {**result.notes,
                  'velocity_range': (f'the data span {v_min:g} to {v_max:g} m/s; beyond, the '
                                     'fitted damper is extrapolated')},
        'data': {'path': str(data.path), 'kind': data.kind, 'points': int(len(data.force_N)),
                 'points_fitted': int(len(used.force_N)),
                 'stroke_amplitudes': data.amplitudes,
                 'velocity_range_mps': [v_min, v_max]}})


def write(result: F.Fit, data: F.Data, out: Path) -> None:
    """fitted.toml, fit.json and a plot of the data against the model."""
    mode = result.damper.mode
    v_min, v_max = F.velocity_range(data)
    files.write_text(out / 'fitted.toml', dumps_toml(
        {'damper': {'mode': mode, **result.table,
                    'data_velocity_range_mps': [min(v_min, 0.0), max(v_max, 0.0)]}},
        header=f'Fitted {result.model} damper from {Path(data.path).name}.\n'
               f'The data span {v_min:g} to {v_max:g} m/s; beyond, the force is '
               'extrapolated.\n'
               'Use with: dssa run SCENARIO --params fitted.toml'))
    used = data if len(result.predicted_N) == len(data.force_N) else F.subsample(data)
    files.write_json(out / 'fit.json', fit_json(result, data, used))
    idx = F.subset(len(used.force_N), F.MAX_POINTS, 0)
    fit_plot(used.vel_mps[idx], used.force_N[idx], result.predicted_N[idx], mode=mode,
             label=f'{result.model} fit (rms residual {result.rms_residual_N:.1f} N, '
                   f'{100 * result.rel_rms_residual:.1f} %; worst point '
                   f'{100 * result.worst["rel_error"]:.1f} %)',
             curve_markers=data.stroke_m is None, path=out / 'fit.png',
             title=f'{Path(data.path).name}: {result.model} fit')
