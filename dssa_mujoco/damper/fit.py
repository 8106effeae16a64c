"""Fitting damper models to measured dyno data (``dssa fit``).

Input (CSV, ``#`` lines are comments), one of:

* a time series ``t_s, stroke_m, force_N``, optionally ``amplitude_m,
  frequency_hz`` to separate tests (as in the dyno's ``loops.csv``);
  velocities are differentiated from the stroke with a Savitzky-Golay filter
  (the seed's procedure: displacement measured, velocity derived);
* a characteristic table ``vel_mps, force_N`` (rebound positive), one row per
  point: a data sheet needs at least two points per direction;
* the dyno's ``characteristic.csv`` (``peak_vel_mps, force_rebound_N,
  force_compression_N``): each row gives a rebound and a compression point.

An optional ``weight`` column scales each point's weight (default 1).

Residuals are relative, so that every point counts, the low-speed points
where ride comfort lives as much as the large forces: point i enters the
least squares as ``w_i (F_model - F_i) / s_i`` with ``s_i = max(|F_i|,
FLOOR * max |F|)``.

Static force ``F0`` (N, the force at rest; ``static_force``): a value the
user gives (``dssa fit --static-force N``) is kept; else a characteristic's
point at zero velocity fixes it; a characteristic without one cannot tell
it (every point has the damping in it), so it is kept at 0; a time series,
which passes through zero velocity, fits it.  ``fit.json``'s notes say
which.

Signs (``docs/interface.md``): tension positive, velocity positive in
extension, so compression points have negative velocity and negative force.
A characteristic whose compression forces are all positive (magnitudes, as
some data sheets print them) or whose rebound forces are all negative is
refused (``check_signs``): fitted as written it would be a damper that does
not damp in that direction.

Models:
  ``linear``     F = F0 + c v, one c per direction (weighted linear least squares);
  ``piecewise``  F0 + three slopes per direction with two knees (seed Fig. 9A).
                 A direction with two or three points is interpolated exactly,
                 its knees at the data points; with more, knees and slopes are
                 fitted (non-negative slopes, knees started from data points);
  ``hydraulic``  the twin-tube model's valves: per assembly the bleed area,
                 the blow-off's cracking pressure and its opening slope
                 ``(p_m - p_cr) / q_m``.  A characteristic is fitted with the
                 quasi-static force ``hydraulics.steady_force``; a time series
                 by running the time-domain model through the measured stroke,
                 so that the compressibility's hysteresis is part of the model.
                 With several stroke amplitudes the displacement-sensitive
                 orifice (width, soft-zone length) is fitted too, and kept only
                 if it explains the data markedly better than the damper
                 without it (``ORIFICE_GAIN``); ``fit.json`` says why.
The result is a ``[damper]`` TOML fragment usable with ``--params``.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
from scipy import optimize, signal

from ..errors import InputError
from ..params import plain
from .damper_params import DamperParams, HydraulicParams, LinearParams, PiecewiseParams
from .dampers import linear_force, piecewise_force

MODELS = ('linear', 'piecewise', 'hydraulic')
MIN_PER_DIRECTION = 2   # characteristic points per direction
MAX_POINTS = 1500       # points used by a velocity-only fit (a seeded subset of more)
FLOOR = 0.05            # relative residuals: forces below FLOOR * max|F| count as that
ORIFICE_GAIN = 0.5      # the orifice is kept if it removes half the weighted cost
ZERO_VELOCITY_MPS = 1e-9


@dataclass
class Data:
    vel_mps: np.ndarray
    force_N: np.ndarray
    stroke_m: np.ndarray | None     # None for a characteristic table
    amplitudes: int
    kind: str                        # 'timeseries' or 'characteristic'
    path: str
    weight: np.ndarray | None = None     # per-point weights (the `weight` column)
    # time series: one (dt, stroke, sample indices, frequency or 0) per test
    tests: list = field(default_factory=list)
    rows: np.ndarray | None = None   # the CSV line number of each point

    def __post_init__(self):
        if self.weight is None:
            self.weight = np.ones_like(self.force_N)
        if self.rows is None:
            self.rows = np.arange(len(self.force_N)) + 2

    @property
    def static_points(self) -> np.ndarray:
        """Indices of a characteristic's points at zero velocity."""
        if self.kind != 'characteristic':
            return np.array([], dtype=int)
        return np.flatnonzero(np.abs(self.vel_mps) <= ZERO_VELOCITY_MPS)


def _read_rows(path: Path, table: dict | None = None) -> tuple[list[dict], np.ndarray]:
    """The data rows of a CSV (``#`` lines skipped) or of a table already read
    (``{column: values}``, e.g. a Parquet file's), and their line (row) numbers."""
    if table is not None:
        n = len(next(iter(table.values()), ()))
        if not n:
            raise InputError(f'{path}: no data rows')
        return [dict(zip(table, r)) for r in zip(*table.values())], np.arange(1, n + 1)
    if path.suffix == '.parquet':
        raise InputError(f'{path}: not a CSV file: read_data needs its columns (table=)')
    try:
        with open(path, newline='') as f:
            kept = [(i + 1, ln) for i, ln in enumerate(f)
                    if ln.strip() and not ln.lstrip().startswith('#')]
    except OSError as e:
        raise InputError(f'{path}: {e.strerror}') from None
    rows = list(csv.DictReader([ln for _, ln in kept]))
    if not rows:
        raise InputError(f'{path}: no data rows')
    return rows, np.array([i for i, _ in kept[1:len(rows) + 1]])


def _column(path, rows, lines, c) -> np.ndarray:
    try:
        return np.array([float(r[c]) if r[c] not in ('', None) else np.nan for r in rows])
    except (TypeError, ValueError):
        bad = next(i for i, r in enumerate(rows) if not _is_number(r[c]))
        raise InputError(f'{path}: line {lines[bad]}, column {c}: {rows[bad][c]!r} is not a '
                         'number') from None


def read_data(path: str | Path, table: dict | None = None) -> Data:
    """Read and check a measured time series or characteristic table.

    ``table``: the file's columns already read (``{column: values}``, as
    ``files.read_table`` gives a Parquet file's); without it ``path``
    is read as CSV.
    """
    path = Path(path)
    rows, lines = _read_rows(path, table)
    cols = set(rows[0])
    if {'t_s', 'stroke_m', 'force_N'} <= cols:
        kind, need = 'timeseries', ['t_s', 'stroke_m', 'force_N']
    elif {'vel_mps', 'force_N'} <= cols:
        kind, need = 'characteristic', ['vel_mps', 'force_N']
    elif {'peak_vel_mps', 'force_rebound_N', 'force_compression_N'} <= cols:
        kind, need = 'dyno characteristic', ['peak_vel_mps', 'force_rebound_N',
                                             'force_compression_N']
    else:
        raise InputError(f'{path}: needs columns t_s, stroke_m, force_N (a time series), '
                         'vel_mps, force_N (a characteristic) or peak_vel_mps, '
                         'force_rebound_N, force_compression_N (the dyno\'s '
                         f'characteristic.csv); found {", ".join(sorted(cols))}')
    extra = [c for c in ('amplitude_m', 'frequency_hz') if c in cols]
    optional = extra + (['weight'] if 'weight' in cols else [])
    data = {c: _column(path, rows, lines, c) for c in need + optional}
    for c in need + (['weight'] if 'weight' in cols else []):
        bad = np.flatnonzero(~np.isfinite(data[c]))
        if bad.size:
            raise InputError(f'{path}: line {lines[bad[0]]}, column {c} is not finite')
    weight = data.get('weight')
    if weight is not None and (weight < 0).any():
        bad = int(np.flatnonzero(weight < 0)[0])
        raise InputError(f'{path}: line {lines[bad]}, column weight = {weight[bad]!r} must be '
                         '>= 0')
    if kind == 'dyno characteristic':
        v = np.abs(data['peak_vel_mps'])
        rows_idx = lines
        w = np.ones_like(v) if weight is None else weight
        data = {'vel_mps': np.concatenate([v, -v]),
                'force_N': np.concatenate([data['force_rebound_N'],
                                           data['force_compression_N']])}
        weight, rows_idx = np.concatenate([w, w]), np.concatenate([rows_idx, rows_idx])
        kind = 'characteristic'
    else:
        rows_idx = lines
    if kind == 'characteristic':
        v = data['vel_mps']
        for side, n in (('rebound (vel_mps > 0)', int((v > ZERO_VELOCITY_MPS).sum())),
                        ('compression (vel_mps < 0)', int((v < -ZERO_VELOCITY_MPS).sum()))):
            if n < MIN_PER_DIRECTION:
                raise InputError(f'{path}: {n} {side} points is too little data (at least '
                                 f'{MIN_PER_DIRECTION} per direction)')
        check_signs(path, v, data['force_N'], rows_idx)
        return Data(v, data['force_N'], None, 1, kind, str(path), weight=weight, rows=rows_idx)
    groups = _groups(data, extra)
    v = np.empty(len(rows))
    tests = []
    for idx in groups:
        t = data['t_s'][idx]
        if len(t) < 11 or np.any(np.diff(t) <= 0):
            raise InputError(f'{path}: t_s must increase within each test '
                             '(at least 11 samples per test)')
        dt = float(np.median(np.diff(t)))
        window = min(len(t) // 2 * 2 - 1, 11)
        v[idx] = signal.savgol_filter(data['stroke_m'][idx], window, 3, deriv=1, delta=dt)
        freq = float(data['frequency_hz'][idx][0]) if 'frequency_hz' in data else math.nan
        tests.append((dt, data['stroke_m'][idx], idx, freq if math.isfinite(freq) else 0.0))
    amps = len({round(float(np.ptp(data['stroke_m'][idx])), 4) for idx in groups})
    return Data(v, data['force_N'], data['stroke_m'], amps, kind, str(path), weight=weight,
                tests=tests, rows=lines)


def check_signs(path, vel_mps: np.ndarray, force_N: np.ndarray, lines: np.ndarray) -> None:
    """Refuse a characteristic written in another sign convention.

    Tension positive, velocity positive in extension: a damper's rebound
    points (v > 0) pull (F > 0) and its compression points (v < 0) push
    (F < 0), apart from a static force smaller than the damping.  All
    compression forces positive (or all rebound forces negative) is a sheet
    of magnitudes, which fitted as written has no damping in that
    direction.

    Raises:
      InputError: naming the file, a line and the convention.
    """
    for side, sel, wrong in (('compression', vel_mps < -ZERO_VELOCITY_MPS, force_N > 0),
                             ('rebound', vel_mps > ZERO_VELOCITY_MPS, force_N < 0)):
        if sel.any() and wrong[sel].all():
            i = int(np.flatnonzero(sel)[np.argmax(np.abs(vel_mps[sel]))])
            sign = 'positive' if side == 'compression' else 'negative'
            raise InputError(
                f'{path}: every {side} force is {sign} (line {int(lines[i])}: vel_mps = '
                f'{vel_mps[i]:g}, force_N = {force_N[i]:g}): the sign convention is rebound: '
                'positive velocity, positive force (tension); compression: negative velocity, '
                'negative force; write compression forces as negative values')


def _is_number(s) -> bool:
    try:
        float(s)
        return True
    except (TypeError, ValueError):
        return False


def _groups(data, extra):
    if not extra:
        return [np.arange(len(data['t_s']))]
    keys = np.column_stack([np.nan_to_num(data[c], nan=-1.0) for c in extra])
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    return [np.flatnonzero(inverse == g) for g in range(inverse.max() + 1)]


def force_scale(force_N: np.ndarray) -> np.ndarray:
    """The denominators of the relative residuals, N (see the module docstring)."""
    f = np.abs(np.asarray(force_N, dtype=float))
    return np.maximum(f, FLOOR * max(float(f.max()), 1e-9))


def point_weights(data: Data) -> np.ndarray:
    """Least-squares weights of the points, 1/N: the `weight` column over the scale."""
    return data.weight / force_scale(data.force_N)


@dataclass
class Fit:
    model: str
    damper: DamperParams
    table: dict            # the fitted parameters, TOML-ready (plain floats)
    predicted_N: np.ndarray
    rms_residual_N: float
    rel_rms_residual: float
    worst: dict = field(default_factory=dict)     # the worst point
    notes: dict = field(default_factory=dict)     # model-specific facts for fit.json


def _result(model, damper, table, data, pred, notes=None) -> Fit:
    res = pred - data.force_N
    rms = float(np.sqrt(np.mean(res ** 2)))
    rel = np.abs(res) / force_scale(data.force_N)
    rel = np.where(data.weight > 0, rel, 0.0)
    i = int(np.argmax(rel))
    worst = {'rel_error': float(rel[i]), 'line': int(data.rows[i]),
             'vel_mps': float(data.vel_mps[i]), 'force_N': float(data.force_N[i]),
             'predicted_N': float(pred[i])}
    if data.stroke_m is not None:
        worst['stroke_m'] = float(data.stroke_m[i])
    return Fit(model, damper, plain(table), np.asarray(pred, dtype=float), rms,
               rms / float(np.sqrt(np.mean(data.force_N ** 2))), worst, notes or {})


@dataclass(frozen=True)
class StaticForce:
    """The static force a fit keeps: ``value_N`` (None: fitted) and why.

    ``source``: ``'given'`` (``--static-force``), ``'data'`` (the mean of
    the zero-velocity points), ``'unknown'`` (a characteristic without one:
    kept at 0 N) or ``'fitted'`` (a time series).
    """

    value_N: float | None
    source: str

    @property
    def note(self) -> str:
        if self.source == 'given':
            return f'fixed at {self.value_N:g} N as given (--static-force)'
        if self.source == 'data':
            return f'fixed by the zero-velocity point ({self.value_N:g} N)'
        if self.source == 'unknown':
            return ('fixed at 0 N: the data have no zero-velocity point and cannot tell the '
                    'static force (give it with --static-force N)')
        return 'fitted'


def static_force(data: Data, given_N: float | None = None) -> StaticForce:
    """The static force ``F0`` (N) of a fit: ``given_N`` if given; else the mean
    force of a characteristic's points at zero velocity; else 0 for a
    characteristic (it cannot tell ``F0``: ``F(v) = F0 + F_d(v)`` at v != 0 only
    ever shows the sum); a time series' is fitted (None)."""
    if given_N is not None:
        if not math.isfinite(given_N):
            raise InputError(f'--static-force {given_N}: must be a finite force in N')
        return StaticForce(float(given_N), 'given')
    idx = data.static_points
    if idx.size:
        return StaticForce(float(np.mean(data.force_N[idx])), 'data')
    if data.kind == 'characteristic':
        return StaticForce(0.0, 'unknown')
    return StaticForce(None, 'fitted')


def fit_linear(data: Data, static_force_N: float | None = None) -> Fit:
    """F = F0 + c_r v (v > 0), F0 + c_c v (v <= 0), N; c >= 0 (N s/m) by weighted
    linear least squares, F0 by ``static_force`` (fitted with them if None)."""
    v, f = data.vel_mps, data.force_N
    w = point_weights(data)
    static = static_force(data, static_force_N)
    f0 = static.value_N
    basis = np.column_stack([np.where(v > 0, v, 0.0), np.where(v <= 0, v, 0.0)])
    if f0 is None:   # F0, c_rebound, c_compression; dissipative slopes
        sol = optimize.lsq_linear(np.column_stack([np.ones_like(v), basis]) * w[:, None],
                                  f * w, bounds=([-np.inf, 0.0, 0.0], [np.inf] * 3))
        f0, cr, cc = (float(x) for x in sol.x)
    else:
        cr, cc = (float(x) for x in optimize.nnls(basis * w[:, None], (f - f0) * w)[0])
    p = LinearParams(cr, cc, float(f0))
    a = np.array([p.c_rebound_Ns_per_m, p.c_compression_Ns_per_m, p.static_force_N])
    pred = np.array([linear_force(a, x)[0] for x in v])
    return _result('linear', DamperParams(mode='linear', linear=p),
                   {'linear': dataclasses.asdict(p)}, data, pred,
                   {'static_force': static.note})


def _side_basis(s, k1, k2):
    """Columns of the piecewise force of one direction in its slopes (s >= 0)."""
    return np.column_stack([np.minimum(s, k1), np.clip(s - k1, 0, k2 - k1),
                            np.maximum(s - k2, 0)])


def _fit_side(s, df, w):
    """Knees and slopes of one direction: s = |v| > 0, df = |F - F0|-ish, weights w.

    Two or three points: exact interpolation with the knees at the points.
    More: every pair of candidate knees (data velocities) with non-negative
    slopes by NNLS, the best refined by bounded least squares.
    """
    order = np.argsort(s)
    s, df, w = s[order], df[order], w[order]
    if len(s) <= 3:
        k1, k2 = s[0], s[1]
        pts = np.concatenate([[0.0], s])
        vals = np.concatenate([[0.0], df])
        slopes = np.diff(vals) / np.diff(pts)
        slopes = np.maximum(slopes, 0.0)
        if len(s) == 2:
            slopes = np.append(slopes, slopes[-1])
        return (float(k1), float(k2)), tuple(float(x) for x in slopes)
    cand = np.unique(np.quantile(s, np.linspace(0.0, 0.9, 10)))
    best = None
    for k1, k2 in combinations(cand, 2):
        if k2 <= k1:
            continue
        q, rn = optimize.nnls(_side_basis(s, k1, k2) * w[:, None], df * w)
        if best is None or rn < best[0]:
            best = (rn, k1, k2, q)
    _, k1, k2, q = best
    smax = float(s.max())

    def resid(p):
        a1, d, *sl = p
        return (_side_basis(s, a1, a1 + d) @ np.array(sl) - df) * w

    lo = [1e-4 * smax, 1e-4 * smax, 0.0, 0.0, 0.0]
    hi = [smax, smax, np.inf, np.inf, np.inf]
    p0 = np.clip([k1, k2 - k1, *q], np.array(lo) + 1e-12, np.array(hi) - 1e-12)
    sol = optimize.least_squares(resid, p0, bounds=(lo, hi), x_scale='jac')
    a1, d, *sl = sol.x
    return (float(a1), float(a1 + d)), tuple(float(x) for x in sl)


def fit_piecewise(data: Data, static_force_N: float | None = None) -> Fit:
    """Three slopes per direction through (0, F0) (``dampers.piecewise_force``);
    F0 by ``static_force`` (searched with the slopes if None)."""
    v, f = data.vel_mps, data.force_N
    w = point_weights(data)
    reb, com = v > ZERO_VELOCITY_MPS, v < -ZERO_VELOCITY_MPS
    static = static_force(data, static_force_N)
    fixed = static.value_N

    def sides(f0):
        kr, sr = _fit_side(v[reb], f[reb] - f0, w[reb])
        kc, sc = _fit_side(-v[com], f0 - f[com], w[com])
        return PiecewiseParams(kr, sr, kc, sc, float(f0))

    def predict(p):
        a = np.array([p.static_force_N, *p.rebound_knees_mps, *p.rebound_slopes_Ns_per_m,
                      *p.compression_knees_mps, *p.compression_slopes_Ns_per_m])
        return np.array([piecewise_force(a, x)[0] for x in v])

    if fixed is not None:
        p = sides(fixed)
    else:
        f0 = fit_linear(data, static_force_N).damper.linear.static_force_N
        if min(reb.sum(), com.sum()) > 3:
            # The static force with the knees and slopes: a one-dimensional
            # search around the linear fit's, each direction refitted.
            span = FLOOR * float(np.abs(f).max()) * 4
            cost = lambda g: float(np.sum(((predict(sides(g)) - f) * w) ** 2))  # noqa: E731
            f0 = optimize.minimize_scalar(cost, bounds=(f0 - span, f0 + span),
                                          method='bounded', options={'xatol': 1e-3}).x
        p = sides(f0)
    table = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(p).items()}
    return _result('piecewise', DamperParams(mode='piecewise', piecewise=p),
                   {'piecewise': table}, data, predict(p),
                   {'static_force': static.note,
                    'knees': 'at the data points (exact interpolation)'
                    if min(reb.sum(), com.sum()) <= 3 else 'fitted'})


# Hydraulic parameters fitted (log-scaled): per assembly the bleed area, the
# blow-off's cracking pressure and its opening slope (p_m - p_cr) / q_m (with
# q_m held, so p_m follows); the orifice's width and soft-zone half length.
VALVE_FIT = ('piston_valve.bleed_area_m2', 'piston_valve.rebound.crack_Pa',
             'piston_valve.rebound.slope', 'body_valve.bleed_area_m2',
             'body_valve.compression.crack_Pa', 'body_valve.compression.slope')
ORIFICE_FIT = ('orifice.width_m', 'orifice.soft_half_length_m')
# at most this many samples per test are simulated while fitting (decimated)
FIT_SAMPLES_PER_TEST = 1200


def _get(obj, path):
    if path.endswith('.slope'):
        valve = _get(obj, path[:-len('.slope')])
        return (valve.full_open_Pa - valve.crack_Pa) / valve.max_flow_m3ps
    for part in path.split('.'):
        obj = getattr(obj, part)
    return obj


def _replace(obj, path, value):
    if path.endswith('.slope'):
        valve_path = path[:-len('.slope')]
        valve = _get(obj, valve_path)
        return _replace(obj, valve_path + '.full_open_Pa',
                        valve.crack_Pa + value * valve.max_flow_m3ps)
    head, _, rest = path.partition('.')
    if not rest:
        return dataclasses.replace(obj, **{head: value})
    return dataclasses.replace(obj, **{head: _replace(getattr(obj, head), rest, value)})


def hydraulic_parameters(p: HydraulicParams, names=VALVE_FIT + ORIFICE_FIT) -> dict:
    """The fitted quantities of a hydraulic damper, by name."""
    return {n: float(_get(p, n)) for n in names}


def _with(base, names, values):
    p = base
    for n, val in zip(names, values):
        p = _replace(p, n, float(val))
    return p


def _top_frequency(x: np.ndarray, dt: float, share: float = 0.99) -> float:
    """The frequency below which ``share`` of the stroke velocity's power lies, Hz."""
    v = np.diff(x) / dt
    spec = np.abs(np.fft.rfft((v - v.mean()) * np.hanning(len(v)))) ** 2
    f = np.fft.rfftfreq(len(v), dt)
    power = np.cumsum(spec)
    if power[-1] <= 0:
        return 1.0 / (dt * len(x))
    return float(f[min(np.searchsorted(power, share * power[-1]), len(f) - 1)])


def _stroke_forces(carr, tests, n, fit_step: bool):
    """Time-domain force of the hydraulic damper at every sample of every test.

    Each test starts at rest; a periodic test (``frequency_hz`` given and at
    least one period long) is first driven through one period of its own
    periodic continuation, so that it is recorded in its periodic state, as
    a dyno records it.
    With ``fit_step`` long tests are decimated towards ``FIT_SAMPLES_PER_TEST``
    samples, never below the bench's steps per cycle of the test's frequency
    (without one, of its stroke's top frequency, ``_top_frequency``); the
    forces are returned on the kept samples, NaN elsewhere.
    """
    from . import hydraulics as hy
    from .dyno import bench_step
    out = np.full(n, np.nan)
    for dt, x, idx, freq in tests:
        k = 1
        if fit_step:   # decimate, but keep the bench's steps per cycle (dyno.bench_step)
            k = math.ceil(len(x) / FIT_SAMPLES_PER_TEST)
            f_top = freq if freq > 0 else _top_frequency(x, dt)
            k = max(1, min(k, math.floor(bench_step(f_top, math.inf) / dt * (1 + 1e-9))))
        xs, ids = x[::k], idx[::k]
        period = 1.0 / freq if freq > 0 else math.inf
        if period <= dt * (len(x) - 1):
            # one period of the test's own periodic continuation before it
            t_pre = period + dt * k * np.arange(-math.ceil(period / (dt * k)), 0)
            drive = np.concatenate([np.interp(t_pre, dt * np.arange(len(x)), x), xs])
        else:
            drive = xs
        w = hy.new_workspace(carr, float(drive[0]))
        forces = np.empty(len(drive))
        if not hy.drive_stroke(carr, w, drive, dt * k, forces):
            forces[:] = np.nan
        out[ids] = forces[-len(xs):]
    return out


def fit_hydraulic(data: Data, base: HydraulicParams | None = None,
                  static_force_N: float | None = None) -> Fit:
    """Fit the valves (and, where the data can show it, the orifice).

    The static force is the gas force ``-(p_g0 - p_atm) A_rod``: one the data
    or the user give fixes the precharge ``p_g0``; otherwise the precharge
    of ``base`` is kept (a twin tube's gas force, which the data cannot
    tell), and the notes say so.
    """
    from . import hydraulics as hy
    base = base or HydraulicParams()
    series = data.stroke_m is not None
    if not series and len(data.force_N) < len(VALVE_FIT):
        raise InputError(f'{data.path}: {len(data.force_N)} points is too little data for the '
                         f'hydraulic model (at least {len(VALVE_FIT)}, one per fitted '
                         'parameter); fit linear or piecewise instead')
    weight = point_weights(data)
    known = static_force(data, static_force_N)
    static = known.value_N if known.source in ('given', 'data') else None
    gas_note = None
    if known.source == 'unknown':
        a_rod = math.pi / 4 * base.rod_diameter_m ** 2
        gas = -(base.gas_precharge_Pa - base.atmospheric_pressure_Pa) * a_rod
        gas_note = ('the data have no zero-velocity point and cannot tell the static force: '
                    f'the gas precharge is kept at {base.gas_precharge_Pa:.6g} Pa, a static gas '
                    f'force of {gas:.4g} N (give the static force with --static-force N)')
    if static is not None:
        # The static force is the gas force -(p_g0 - p_atm) A_rod: it fixes the precharge.
        a_rod = math.pi / 4 * base.rod_diameter_m ** 2
        p_g0 = base.atmospheric_pressure_Pa - static / a_rod
        if p_g0 > 1.2 * base.atmospheric_pressure_Pa:
            base = dataclasses.replace(base, gas_precharge_Pa=p_g0)
            gas_note = (f'gas precharge {p_g0:.6g} Pa fixed by the static force '
                        f'{static:.4g} N ({known.note})')
        else:
            gas_note = (f'the static force {static:.4g} N ({known.note}) is below the gas '
                        'force of a pressurised twin tube (the data may have the gas force '
                        'subtracted); the precharge is kept at '
                        f'{base.gas_precharge_Pa:.6g} Pa')

    if series:
        def model(p, mode, fit_step=True):
            return _stroke_forces(p.constants(mode), data.tests, len(data.force_N), fit_step)
    else:
        def model(p, mode, fit_step=True):
            carr = p.constants(mode)
            return np.array([hy.steady_force(carr, v) for v in data.vel_mps])

    def solve(names, start, mode):
        q0 = np.log([_get(start, n) for n in names])

        def resid(q):
            pred = model(_with(start, names, np.exp(q)), mode)
            r = (pred - data.force_N) * weight
            r = r[np.isfinite(pred)] if series else r
            return r if np.isfinite(r).all() else np.full_like(r, 1e3)

        sol = optimize.least_squares(resid, q0, bounds=(q0 - np.log(20), q0 + np.log(20)),
                                     x_scale=1.0, diff_step=1e-4, max_nfev=40 * len(q0))
        return _with(start, names, np.exp(sol.x)), float(np.sum(sol.fun ** 2))

    passive, cost_passive = solve(VALVE_FIT, base, 'passive')
    notes = {'fitted': list(VALVE_FIT), 'weighted_cost_passive': cost_passive}
    if gas_note:
        notes['static_force'] = gas_note
    p, mode = passive, 'passive'
    if not series:
        notes['orifice'] = ('not identifiable: a characteristic has no stroke, and the '
                            'orifice acts by stroke; the damper is fitted without it')
    elif data.amplitudes < 2:
        notes['orifice'] = ('not identifiable: one stroke amplitude cannot separate a '
                            'stroke-dependent orifice from the valves')
    else:
        dssa, cost_dssa = solve(VALVE_FIT + ORIFICE_FIT, passive, 'dssa')
        notes['weighted_cost_dssa'] = cost_dssa
        if cost_dssa < (1.0 - ORIFICE_GAIN) * cost_passive:
            p, mode = dssa, 'dssa'
            notes['fitted'] = list(VALVE_FIT + ORIFICE_FIT)
            notes['orifice'] = (f'identified: it lowers the weighted cost from '
                                f'{cost_passive:.4g} to {cost_dssa:.4g}')
        else:
            notes['orifice'] = (f'not identified: with an orifice the weighted cost is '
                                f'{cost_dssa:.4g} against {cost_passive:.4g} without '
                                f'(needs a {100 * ORIFICE_GAIN:.0f} % reduction); the data '
                                'look like a damper without one, so the mode stays passive')
    pred = model(p, mode, fit_step=False)
    from ..params import to_table
    return _result('hydraulic', DamperParams(mode=mode, hydraulic=p),
                   {'hydraulic': to_table(p)}, data, pred,
                   {**notes, 'values': hydraulic_parameters(p, notes['fitted'])})


def subset(n: int, m: int, seed: int) -> np.ndarray:
    """Sorted indices of at most m of n items, chosen at random (seeded)."""
    if n <= m:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, m, replace=False))


def subsample(data: Data, n: int = MAX_POINTS, seed: int = 0) -> Data:
    """At most n points of the data, chosen at random (seeded)."""
    if len(data.force_N) <= n:
        return data
    idx = subset(len(data.force_N), n, seed)
    return dataclasses.replace(data, vel_mps=data.vel_mps[idx], force_N=data.force_N[idx],
                               stroke_m=None if data.stroke_m is None else data.stroke_m[idx],
                               weight=data.weight[idx], rows=data.rows[idx], tests=[])


def fit(data: Data, model: str, static_force_N: float | None = None) -> Fit:
    """Fit ``model``: the velocity-only models on at most ``MAX_POINTS`` of the data,
    the hydraulic model on all of it; ``static_force_N`` as in ``static_force``."""
    if model == 'hydraulic':
        return fit_hydraulic(data, static_force_N=static_force_N)
    fun = {'linear': fit_linear, 'piecewise': fit_piecewise}[model]
    return fun(subsample(data), static_force_N)


def velocity_range(data: Data) -> tuple[float, float]:
    """The data's stroke velocities, (most negative, most positive), m/s: beyond
    them a fitted damper is extrapolated (``dampers.extrapolation_note``)."""
    return float(np.min(data.vel_mps)), float(np.max(data.vel_mps))
