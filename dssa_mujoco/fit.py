"""Fitting damper models to measured dyno data (``dssa fit``).

Input: a time series (``t_s, stroke_m, force_N``, optionally
``amplitude_m, frequency_hz`` to separate tests, as in ``loops.csv``) or a
characteristic table (``vel_mps, force_N``, rebound positive).  Velocities of
a time series are differentiated from the stroke with a Savitzky-Golay filter
(the seed's procedure: displacement measured, velocity derived).

Models, fitted by bounded nonlinear least squares (``scipy.optimize``):
  ``linear``     F = F0 + c v, one c per direction;
  ``piecewise``  F0 + three slopes per direction with two knees (seed Fig. 9A);
  ``hydraulic``  the twin-tube model's main parameters (bleed areas, cracking
                 pressures, blow-off slopes; with several stroke amplitudes
                 also the orifice width and soft-zone length), on its
                 quasi-static characteristic F(v, x).
The result is a ``[damper]`` TOML fragment usable with ``--params``.
"""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import optimize, signal

from .damper_params import DamperParams, HydraulicParams, LinearParams, PiecewiseParams
from .dampers import linear_force, piecewise_force
from .errors import InputError

MODELS = ('linear', 'piecewise', 'hydraulic')
MIN_POINTS = 8
MAX_POINTS = 1500     # points used by a fit (a random, seeded subset of more data)


@dataclass
class Data:
    vel_mps: np.ndarray
    force_N: np.ndarray
    stroke_m: np.ndarray | None     # None for a characteristic table
    amplitudes: int
    kind: str                        # 'timeseries' or 'characteristic'
    path: str


def read_data(path: str | Path) -> Data:
    """Read and check a measured time series or characteristic table."""
    path = Path(path)
    try:
        with open(path, newline='') as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f'{path}: {e.strerror}') from None
    if not rows:
        raise InputError(f'{path}: no data rows')
    cols = set(rows[0])
    if {'t_s', 'stroke_m', 'force_N'} <= cols:
        kind, need = 'timeseries', ['t_s', 'stroke_m', 'force_N']
    elif {'vel_mps', 'force_N'} <= cols:
        kind, need = 'characteristic', ['vel_mps', 'force_N']
    else:
        raise InputError(f'{path}: needs columns t_s, stroke_m, force_N (a time series) or '
                         f'vel_mps, force_N (a characteristic); found {", ".join(sorted(cols))}')
    extra = [c for c in ('amplitude_m', 'frequency_hz') if c in cols]
    data = {}
    for c in need + extra:
        try:
            data[c] = np.array([float(r[c]) if r[c] != '' else np.nan for r in rows])
        except (TypeError, ValueError):
            bad = next(i for i, r in enumerate(rows) if not _is_number(r[c]))
            raise InputError(f'{path}: row {bad + 2}, column {c}: {rows[bad][c]!r} is not a '
                             'number') from None
    for c in need:
        bad = np.flatnonzero(~np.isfinite(data[c]))
        if bad.size:
            raise InputError(f'{path}: row {bad[0] + 2}, column {c} is not finite')
    n = len(rows)
    if n < MIN_POINTS:
        raise InputError(f'{path}: {n} rows is too little data (at least {MIN_POINTS})')
    if kind == 'characteristic':
        return Data(data['vel_mps'], data['force_N'], None, 1, kind, str(path))
    groups = _groups(data, extra)
    v, x, f = [], [], []
    for idx in groups:
        t = data['t_s'][idx]
        if len(t) < 11 or np.any(np.diff(t) <= 0):
            raise InputError(f'{path}: t_s must increase within each test '
                             '(at least 11 samples per test)')
        dt = float(np.median(np.diff(t)))
        window = min(len(t) // 2 * 2 - 1, 11)
        v.append(signal.savgol_filter(data['stroke_m'][idx], window, 3, deriv=1, delta=dt))
        x.append(data['stroke_m'][idx])
        f.append(data['force_N'][idx])
    amps = len({round(float(np.ptp(xx)), 4) for xx in x})
    return Data(np.concatenate(v), np.concatenate(f), np.concatenate(x), amps, kind, str(path))


def _is_number(s) -> bool:
    try:
        float(s)
        return True
    except (TypeError, ValueError):
        return False


def _groups(data, extra):
    if not extra:
        return [np.arange(len(data['t_s']))]
    keys = np.column_stack([data[c] for c in extra])
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    return [np.flatnonzero(inverse == g) for g in range(inverse.max() + 1)]


@dataclass
class Fit:
    model: str
    damper: DamperParams
    table: dict            # the fitted parameters, TOML-ready
    predicted_N: np.ndarray
    rms_residual_N: float
    rel_rms_residual: float


def _result(model, damper, table, data, pred) -> Fit:
    res = pred - data.force_N
    rms = float(np.sqrt(np.mean(res ** 2)))
    return Fit(model, damper, table, pred, rms, rms / float(np.sqrt(np.mean(data.force_N ** 2))))


def fit_linear(data: Data) -> Fit:
    v, f = data.vel_mps, data.force_N
    A = np.column_stack([np.ones_like(v), np.where(v > 0, v, 0), np.where(v <= 0, v, 0)])
    (f0, cr, cc), *_ = np.linalg.lstsq(A, f, rcond=None)
    p = LinearParams(max(cr, 0.0), max(cc, 0.0), float(f0))
    a = np.array([p.c_rebound_Ns_per_m, p.c_compression_Ns_per_m, p.static_force_N])
    pred = np.array([linear_force(a, x)[0] for x in v])
    return _result('linear', DamperParams(mode='linear', linear=p),
                   {'linear': dataclasses.asdict(p)}, data, pred)


def fit_piecewise(data: Data) -> Fit:
    v, f = data.vel_mps, data.force_N
    vmax = float(np.abs(v).max())

    def unpack(q):
        f0, kr1, kr2, kc1, kc2, *s = q
        return f0, (kr1, kr1 + kr2), tuple(s[:3]), (kc1, kc1 + kc2), tuple(s[3:])

    def model(q):
        f0, kr, sr, kc, sc = unpack(q)
        a = np.array([f0, *kr, *sr, *kc, *sc])
        return np.array([piecewise_force(a, x)[0] for x in v])

    lin = fit_linear(data).damper.linear
    q0 = [lin.static_force_N, 0.1 * vmax, 0.3 * vmax, 0.1 * vmax, 0.3 * vmax,
          2 * lin.c_rebound_Ns_per_m, lin.c_rebound_Ns_per_m, 0.6 * lin.c_rebound_Ns_per_m,
          2 * lin.c_compression_Ns_per_m, lin.c_compression_Ns_per_m,
          0.6 * lin.c_compression_Ns_per_m]
    lo = [-np.inf, 1e-3 * vmax, 1e-3 * vmax, 1e-3 * vmax, 1e-3 * vmax] + [0.0] * 6
    hi = [np.inf, vmax, vmax, vmax, vmax] + [np.inf] * 6
    q0 = np.clip(q0, np.array(lo) + 1e-12, np.array(hi) - 1e-12)
    sol = optimize.least_squares(lambda q: model(q) - f, q0, bounds=(lo, hi), x_scale='jac')
    f0, kr, sr, kc, sc = unpack(sol.x)
    p = PiecewiseParams(tuple(map(float, kr)), tuple(map(float, sr)), tuple(map(float, kc)),
                        tuple(map(float, sc)), float(f0))
    table = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(p).items()}
    return _result('piecewise', DamperParams(mode='piecewise', piecewise=p),
                   {'piecewise': table}, data, model(sol.x))


# Hydraulic parameters fitted, as (dotted path in HydraulicParams, log-scaled).
HYDRAULIC_FIT = ('piston_valve.bleed_area_m2', 'piston_valve.rebound.crack_Pa',
                 'piston_valve.rebound.full_open_Pa', 'piston_valve.rebound.max_flow_m3ps',
                 'body_valve.bleed_area_m2', 'body_valve.compression.crack_Pa',
                 'body_valve.compression.full_open_Pa', 'body_valve.compression.max_flow_m3ps')
ORIFICE_FIT = ('orifice.width_m', 'orifice.soft_half_length_m')


def _get(obj, path):
    for part in path.split('.'):
        obj = getattr(obj, part)
    return obj


def _replace(obj, path, value):
    head, _, rest = path.partition('.')
    if not rest:
        return dataclasses.replace(obj, **{head: value})
    return dataclasses.replace(obj, **{head: _replace(getattr(obj, head), rest, value)})


def fit_hydraulic(data: Data, base: HydraulicParams | None = None) -> Fit:
    """Fit the valve parameters on the quasi-static characteristic F(v, x)."""
    from . import hydraulics as hy
    base = base or HydraulicParams()
    names = HYDRAULIC_FIT + (ORIFICE_FIT if data.stroke_m is not None and data.amplitudes > 1
                             else ())
    mode = 'dssa' if len(names) > len(HYDRAULIC_FIT) else 'passive'
    small = subsample(data, 300, seed=1)
    v = small.vel_mps
    x = small.stroke_m if small.stroke_m is not None else np.zeros_like(v)
    f = small.force_N
    q0 = np.log([_get(base, n) for n in names])

    def params(q):
        p = base
        for n, val in zip(names, np.exp(q)):
            p = _replace(p, n, float(val))
        return p

    def model(q, v=v, x=x):
        p = params(q)
        try:
            carr = p.constants(mode)
        except ValueError:
            return np.full_like(v, 1e6)
        return np.array([hy.steady_force(carr, vi, xi) for vi, xi in zip(v, x)])

    def resid(q):
        p = params(q)
        penalty = []
        for side in ('piston_valve.rebound', 'body_valve.compression'):
            valve = _get(p, side)
            penalty.append(max(0.0, valve.crack_Pa * 1.05 - valve.full_open_Pa) * 1e-3)
        return np.concatenate([model(q) - f, penalty])

    sol = optimize.least_squares(resid, q0, bounds=(q0 - np.log(20), q0 + np.log(20)),
                                 x_scale=1.0, diff_step=1e-3, max_nfev=60 * len(q0))
    p = params(sol.x)
    carr = p.constants(mode)
    pred = np.array([hy.steady_force(carr, vi, xi) for vi, xi in
                     zip(data.vel_mps, data.stroke_m if data.stroke_m is not None
                         else np.zeros_like(data.vel_mps))])
    from .params import to_table
    return _result('hydraulic', DamperParams(mode=mode, hydraulic=p),
                   {'hydraulic': to_table(p)}, data, pred)


def subsample(data: Data, n: int = MAX_POINTS, seed: int = 0) -> Data:
    """At most n points of the data, chosen at random (seeded)."""
    if len(data.force_N) <= n:
        return data
    idx = np.sort(np.random.default_rng(seed).choice(len(data.force_N), n, replace=False))
    return dataclasses.replace(data, vel_mps=data.vel_mps[idx], force_N=data.force_N[idx],
                               stroke_m=None if data.stroke_m is None else data.stroke_m[idx])


def fit(data: Data, model: str) -> Fit:
    """Fit ``model`` on (at most ``MAX_POINTS`` of) the data."""
    fun = {'linear': fit_linear, 'piecewise': fit_piecewise, 'hydraulic': fit_hydraulic}[model]
    return fun(subsample(data))


def write(result: Fit, data: Data, out: Path) -> None:
    """fitted.toml, fit.json and a plot of the data against the model."""
    from . import outputs
    from .params import dumps_toml
    mode = result.damper.mode
    outputs.write_text(out / 'fitted.toml', dumps_toml(
        {'damper': {'mode': mode, **result.table}},
        header=f'Fitted {result.model} damper from {Path(data.path).name}.\n'
               'Use with: dssa run SCENARIO --params fitted.toml'))
    outputs.write_json(out / 'fit.json', {
        'model': result.model, 'damper_mode': mode, 'parameters': result.table,
        'rms_residual_N': result.rms_residual_N, 'rel_rms_residual': result.rel_rms_residual,
        'data': {'path': str(data.path), 'kind': data.kind, 'points': int(len(data.force_N)),
                 'points_fitted': int(len(result.predicted_N)),
                 'stroke_amplitudes': data.amplitudes}})
    from . import plots as P
    plt = P._plt()
    fig, ax = plt.subplots(figsize=(7.5, 4.8), layout='constrained')
    used = subsample(data)
    ax.scatter(used.vel_mps, used.force_N, s=4, color='0.4', alpha=0.5, label='data')
    order = np.argsort(used.vel_mps)
    ax.plot(used.vel_mps[order], result.predicted_N[order], color=P.color(mode), lw=1.2,
            label=f'{result.model} fit (rms residual {result.rms_residual_N:.1f} N, '
                  f'{100 * result.rel_rms_residual:.1f} %)')
    ax.set_xlabel('stroke velocity (m/s), + extension')
    ax.set_ylabel('damper force (N), + tension')
    ax.legend()
    ax.set_title(f'{Path(data.path).name}: {result.model} fit')
    P._save(fig, out / 'fit.png')
