"""Road profiles: the ``[road]`` table and the height under the tire.

Each road type is a parameter dataclass; ``profile(road, ...)`` turns one into
a ``Profile`` whose ``evaluate(t)`` gives the road height (m) and its rate
(m/s) under the tire at times ``t``.  Spatial profiles are defined over
distance and played at ``speed_mps`` (or ``speed_kmh`` in the table);
``sine`` and ``chirp`` are defined in time (a shaker under the wheel).  For
the rig (``kind = "rig"``) the same profile is the base motion x0.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..params import bounds, load, non_negative, positive, report, source_for

# ISO 8608:2016 Table 1 (waviness w = 2): geometric mean of the class band of
# the displacement PSD Gd(n0) at n0 = 0.1 cycles/m, m^3.
ISO8608_GD_N0 = {c: 16e-6 * 4 ** i for i, c in enumerate('ABCDEFGH')}
ISO8608_N0 = 0.1

# Road speed: notes above 70 m/s (250 km/h; a value in km/h most likely).
SPEED = bounds(ge=0.0, le=1000.0, plausible=(0.0, 70.0))
# Heights of bumps, steps, potholes and shakers: notes beyond a wheel radius.
HEIGHT = bounds(ge=-10.0, le=10.0, plausible=(-0.35, 0.35))


@dataclass(frozen=True)
class FlatRoad:
    type: str = 'flat'
    speed_mps: float = field(default=16.667, metadata=SPEED)


@dataclass(frozen=True)
class Iso8608Road:
    """Random road of an ISO 8608 class: Gd(n) = Gd(n0) (n / n0)^-2.

    Generated over distance with random phases (seeded), geometric-mean class
    level, spatial frequencies from ``n_min_per_m`` to ``n_max_per_m``
    (cycles/m).  The first ``fade_in_m`` blend in from flat so the run starts
    in equilibrium.  ``length_m = 0`` covers the run.
    """

    type: str = 'iso8608'
    speed_mps: float = field(default=16.667, metadata=SPEED)
    road_class: str = field(default='C', metadata={'key': 'class', 'choices': tuple('ABCDEFGH')})
    length_m: float = field(default=0.0, metadata=bounds(ge=0.0, le=1e6))
    n_min_per_m: float = field(default=0.011, metadata=positive)
    n_max_per_m: float = field(default=2.83, metadata=bounds(gt=0.0, le=100.0))
    fade_in_m: float = field(default=5.0, metadata=non_negative)

    def problems(self):
        if self.speed_mps <= 0:
            yield 'speed_mps', f'{self.speed_mps!r} must be > 0 for an iso8608 road'
        if self.n_max_per_m <= self.n_min_per_m:
            yield 'n_max_per_m', f'{self.n_max_per_m!r} must exceed n_min_per_m'


@dataclass(frozen=True)
class BumpRoad:
    """Half-cosine bump of ``height_m`` and ``length_m`` starting at ``start_m``."""

    type: str = 'bump'
    speed_mps: float = field(default=8.333, metadata=SPEED)
    height_m: float = field(default=0.05, metadata=HEIGHT)
    length_m: float = field(default=0.5, metadata=positive)
    start_m: float = field(default=5.0, metadata=non_negative)


@dataclass(frozen=True)
class PotholeRoad:
    """Pothole of ``depth_m`` over ``length_m`` with cosine edges of ``edge_m``."""

    type: str = 'pothole'
    speed_mps: float = field(default=11.111, metadata=SPEED)
    depth_m: float = field(default=0.04, metadata=HEIGHT | positive)
    length_m: float = field(default=0.6, metadata=positive)
    edge_m: float = field(default=0.05, metadata=positive)
    start_m: float = field(default=5.0, metadata=non_negative)

    def problems(self):
        if self.length_m < 2 * self.edge_m:
            yield 'length_m', f'{self.length_m!r} must be at least twice edge_m = {self.edge_m!r}'


@dataclass(frozen=True)
class StepRoad:
    """Step of ``height_m`` (negative: down) smoothed over ``ramp_m``."""

    type: str = 'step'
    speed_mps: float = field(default=8.333, metadata=SPEED)
    height_m: float = field(default=0.03, metadata=HEIGHT)
    ramp_m: float = field(default=0.05, metadata=positive)
    start_m: float = field(default=5.0, metadata=non_negative)


@dataclass(frozen=True)
class SineRoad:
    """z = A sin(2 pi f t), faded in over ``fade_in_s``."""

    type: str = 'sine'
    speed_mps: float = field(default=0.0, metadata=SPEED)
    amplitude_m: float = field(default=0.01, metadata=HEIGHT | non_negative)
    frequency_hz: float = field(default=1.5, metadata=positive)
    fade_in_s: float = field(default=1.0, metadata=non_negative)


@dataclass(frozen=True)
class ChirpRoad:
    """Sweep from ``f0_hz`` to ``f1_hz`` over the run (``log`` or ``linear``)."""

    type: str = 'chirp'
    speed_mps: float = field(default=0.0, metadata=SPEED)
    amplitude_m: float = field(default=0.005, metadata=HEIGHT | non_negative)
    f0_hz: float = field(default=0.5, metadata=positive)
    f1_hz: float = field(default=25.0, metadata=positive)
    sweep: str = field(default='log', metadata={'choices': ('log', 'linear')})
    fade_in_s: float = field(default=0.5, metadata=non_negative)


def _given(column) -> bool:
    """Whether a ``*_column`` key names or numbers a column ('': not given)."""
    return column != ''


@dataclass(frozen=True)
class CsvRoad:
    """Measured profile: a distance (``x_column``) or time (``t_column``)
    column and a height column, units in the column names (``_m``, ``_mm``,
    ``_s``).  Columns not given are found in the file: ``x_m``, ``x_mm`` or
    ``t_s`` (in that order), and ``z_m`` or ``z_mm``.  A column may also be
    given by its index (0: the first); such a column is in m (or s for
    ``t_column``) unless its name in the header states ``_mm``.  A file
    without a header row needs ``header = false``: its columns are given by
    index, by default distance in column 0 and height in column 1, in m.  A
    relative path is taken from the folder of the file that gives it."""

    type: str = 'csv'
    speed_mps: float = field(default=16.667, metadata=SPEED)
    path: str = ''
    header: bool = True
    x_column: str | int = ''
    t_column: str | int = ''
    z_column: str | int = ''

    def problems(self):
        if not self.path:
            yield 'path', 'is required for a csv road'
        for f in fields(self):
            if not f.name.endswith('_column'):
                continue
            value = getattr(self, f.name)
            if isinstance(value, int) and value < 0:
                yield f.name, f'{value!r} must be >= 0 (0: the first column)'
            elif isinstance(value, str) and value and not self.header:
                yield f.name, (f'{value!r} names a column, but the file has no header '
                               '(header = false): give its index (0: the first column)')


ROAD_TYPES = {cls.type: cls for cls in (FlatRoad, Iso8608Road, BumpRoad, PotholeRoad,
                                          StepRoad, SineRoad, ChirpRoad, CsvRoad)}


# The road's speed may be given in km/h instead: ``speed_kmh``, converted to
# ``speed_mps`` when loaded (one of the two; a later layer's replaces an
# earlier layer's other one, ``replace_speed``).
SPEED_KEYS = ('speed_mps', 'speed_kmh')
SPEED_KMH_MAX = 3.6 * SPEED['le']


def replace_speed(road: dict, layer_road: dict) -> dict:
    """``road`` (a merged ``[road]`` table) without its speed key when the
    layer about to be merged over it gives the other one."""
    given = [k for k in SPEED_KEYS if k in layer_road]
    if len(given) != 1:
        return road
    other = SPEED_KEYS[1 - SPEED_KEYS.index(given[0])]
    return {k: v for k, v in road.items() if k != other}


def speed_in_mps(table: dict, source) -> dict:
    """The ``[road]`` table with ``speed_kmh`` converted to ``speed_mps``."""
    if 'speed_kmh' not in table:
        return table
    out = {k: v for k, v in table.items() if k != 'speed_kmh'}
    kmh = table['speed_kmh']
    where = source_for(source, 'road.speed_kmh')
    if 'speed_mps' in table:
        report(InputError(f'{where}: road.speed_kmh = {kmh!r} and road.speed_mps = '
                          f'{table["speed_mps"]!r}: give the speed once, in one of them'))
    elif isinstance(kmh, bool) or not isinstance(kmh, (int, float)) or not math.isfinite(kmh):
        report(InputError(f'{where}: road.speed_kmh = {kmh!r} must be a finite number'))
    elif not 0 <= kmh <= SPEED_KMH_MAX:
        report(InputError(f'{where}: road.speed_kmh = {kmh!r} must be >= 0 and '
                          f'<= {SPEED_KMH_MAX:g}'))
    else:
        out['speed_mps'] = kmh / 3.6
    return out


def load_road(table: dict, source: str, types: dict | None = None):
    """The road dataclass of ``table['type']`` (``types``: the one-track
    ``ROAD_TYPES`` unless given, e.g. ``TWO_TRACK_ROAD_TYPES``)."""
    types = ROAD_TYPES if types is None else types
    kind = table.get('type', 'flat')
    if kind not in types:
        raise InputError(f'{source_for(source, "road.type")}: road.type = {kind!r} must be '
                         f'one of {", ".join(map(repr, types))}')
    return load(types[kind], speed_in_mps(table, source), where='road', source=source)


class Profile:
    """Road height under the tire as a function of time."""

    def __init__(self, fun, description: str):
        self._fun = fun     # t -> (height, rate)
        self.description = description

    BLOCK = 1 << 16     # times evaluated at once: bounds the temporaries of a long run

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(height in m, rate in m/s) at times t (1-D), block by block."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or len(t) <= self.BLOCK:
            return self._fun(t)
        z, v = np.empty_like(t), np.empty_like(t)
        for i in range(0, len(t), self.BLOCK):
            z[i:i + self.BLOCK], v[i:i + self.BLOCK] = self._fun(t[i:i + self.BLOCK])
        return z, v


def _cosine_ramp(s: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """0 -> 1 over [0, length] as (1 - cos(pi s / L)) / 2, with d/ds."""
    u = np.clip(s / length, 0.0, 1.0)
    inside = (s > 0) & (s < length)
    return 0.5 * (1 - np.cos(np.pi * u)), np.where(inside, 0.5 * np.pi / length
                                                    * np.sin(np.pi * u), 0.0)


def _fade(s: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """The cosine ramp over ``length`` (none when it is 0), with its derivative."""
    return _cosine_ramp(s, length) if length > 0 else (np.ones_like(s), np.zeros_like(s))


def iso8608_spectrum(road_class: str, n: np.ndarray) -> np.ndarray:
    """Gd(n) = Gd(n0) (n / n0)^-2 in m^3 (n in cycles/m)."""
    return ISO8608_GD_N0[road_class] * (np.asarray(n) / ISO8608_N0) ** -2.0


def _iso8608_grid(road: Iso8608Road, length_m: float, dx_m: float | None):
    """(points, spacing, amplitudes) of the cosines at n_k = k / L: sqrt(2 Gd(n_k) dn)."""
    dx = dx_m or 1.0 / (10.0 * road.n_max_per_m)
    n_pts = int(2 ** math.ceil(math.log2(length_m / dx)))
    dx = length_m / n_pts
    n = np.arange(n_pts // 2 + 1) / length_m
    band = (n >= road.n_min_per_m) & (n <= road.n_max_per_m)
    amp = np.zeros_like(n)
    amp[band] = np.sqrt(2.0 * iso8608_spectrum(road.road_class, n[band]) / length_m)
    return n_pts, dx, n, amp


def iso8608_heights(road: Iso8608Road, length_m: float, seed: int,
                    dx_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A periodic ISO 8608 profile sampled on a grid: (x in m, z in m).

    Sum of cosines at n_k = k / L with amplitudes sqrt(2 Gd(n_k) dn) and
    uniform random phases, evaluated by an inverse FFT.
    """
    x, n, (spectrum,) = _iso8608_spectra(road, length_m, seed, dx_m, 1)
    return x, np.fft.irfft(spectrum, n=len(x))


def _iso8608_spectra(road, length_m, seed, dx_m, count):
    """The grid x, the frequencies n and ``count`` independent random-phase
    spectra of the class (the first as ``iso8608_heights`` draws it)."""
    n_pts, dx, n, amp = _iso8608_grid(road, length_m, dx_m)
    rng = np.random.default_rng(seed)
    spectra = [0.5 * n_pts * amp * np.exp(1j * rng.uniform(0.0, 2 * np.pi, size=n.shape))
               for _ in range(count)]
    return np.arange(n_pts) * dx, n, spectra


def isotropic_coherency(n: np.ndarray, track_m: float) -> np.ndarray:
    """Coherency of two parallel tracks ``track_m`` apart on an isotropic road
    whose profile spectrum is Gd(n) ~ n^-2 (ISO 8608 waviness 2)::

        gamma(n) = G_lr(n) / Gd(n) = 2 pi n B K1(2 pi n B)

    (real: the cross spectrum of an isotropic surface has no phase).  Kamash
    & Robson, "The application of isotropy in road surface modelling", J.
    Sound Vib. 57(1), 1978, 89-100: the 2-D spectrum of an isotropic surface
    with a 1-D spectrum C n^-2 is C/2 |kappa|^-3, and its line integral with
    cos(2 pi m B) is C (2 pi B / n) K1(2 pi n B).  gamma -> 1 for long waves.
    """
    from scipy.special import k1
    u = 2 * np.pi * np.asarray(n, dtype=float) * track_m
    with np.errstate(invalid='ignore', over='ignore'):
        g = np.where(u > 0, u * k1(np.where(u > 0, u, 1.0)), 1.0)
    return np.where(u > 700, 0.0, g)


TRACK_COHERENCE = ('isotropic', 'identical', 'independent')


def iso8608_track_heights(road: Iso8608Road, length_m: float, seed: int, track_m: float,
                          coherence: str = 'isotropic', dx_m: float | None = None):
    """Left and right tracks of an ISO 8608 road: (x, z_left, z_right), m.

    The left track is the one-track profile of ``iso8608_heights`` (same
    seed).  ``isotropic``: the right track is two lines ``track_m`` apart of
    one isotropic surface, ``Z_r = gamma Z_l + sqrt(1 - gamma^2) Z_i`` per
    frequency with ``Z_i`` an independent track of the same spectrum and
    gamma the coherency of ``isotropic_coherency``: both tracks have the
    class's spectrum and their cross spectrum is gamma Gd.  ``identical``:
    Z_r = Z_l; ``independent``: Z_r = Z_i.
    """
    if coherence not in TRACK_COHERENCE:
        raise ValueError(f'unknown track coherence {coherence!r}')
    x, n, (left, other) = _iso8608_spectra(road, length_m, seed, dx_m, 2)
    if coherence == 'identical':
        right = left
    elif coherence == 'independent':
        right = other
    else:
        g = isotropic_coherency(n, track_m)
        right = g * left + np.sqrt(1.0 - g * g) * other
    left, right = (np.fft.irfft(z, n=len(x)) for z in (left, right))
    return x, left, right


def _spatial(z_of_x, speed: float, description: str, contact_length_m: float = 0.0) -> Profile:
    if contact_length_m > 0:
        z_of_x = enveloped(z_of_x, contact_length_m)
        description += f', enveloped over {contact_length_m * 1000:.0f} mm'

    def fun(t):
        z, dz_dx = z_of_x(speed * t)
        return z, speed * dz_dx
    return Profile(fun, description)


def enveloped(z_of_x, length_m: float, grid_m: float = 0.002):
    """The road as a tire with a flat contact patch of ``length_m`` feels it.

    The mean height over the patch and its slope::

        z_e(x) = (Z(x + L/2) - Z(x - L/2)) / L,   Z(x) = integral_0^x z(s) ds
        z_e'(x) = (z(x + L/2) - z(x - L/2)) / L

    ``Z`` is the exact integral of the cubic Hermite interpolant of z (values
    and slopes) on a ``grid_m`` grid, itself interpolated as a cubic Hermite
    with ``Z' = z``; the slope is exact.  Short bumps and potholes are filled
    in and rounded off; wavelengths much longer than L pass unchanged.
    """
    half = 0.5 * length_m

    def z_e(s):
        s = np.asarray(s, dtype=float)
        if s.size == 0:
            return s.copy(), s.copy()
        lo = float(s.min()) - half
        n = int(math.ceil((float(s.max()) + half - lo) / grid_m)) + 1
        x = lo + grid_m * np.arange(n + 1)
        z, dz = z_of_x(x)
        h = grid_m
        big_z = np.concatenate([[0.0], np.cumsum(0.5 * h * (z[:-1] + z[1:])
                                                 + h * h / 12.0 * (dz[:-1] - dz[1:]))])

        def antiderivative(q):
            i = np.clip(((q - lo) / h).astype(np.int64), 0, n - 1)
            u = (q - x[i]) / h
            u2, u3 = u * u, u * u * u
            return ((2 * u3 - 3 * u2 + 1) * big_z[i] + (u3 - 2 * u2 + u) * h * z[i]
                    + (3 * u2 - 2 * u3) * big_z[i + 1] + (u3 - u2) * h * z[i + 1])
        mean = (antiderivative(s + half) - antiderivative(s - half)) / length_m
        return mean, (z_of_x(s + half)[0] - z_of_x(s - half)[0]) / length_m
    return z_e


def _read_csv_profile(road: CsvRoad, base_dir: Path | None, source: str):
    path = Path(road.path)
    if base_dir is not None and not path.is_absolute():
        path = base_dir / path
    try:
        with open(path, newline='') as f:
            rows = [(line, [c.strip() for c in cells])
                    for line, cells in enumerate(csv.reader(f), 1) if any(c.strip() for c in cells)]
    except OSError as e:
        raise InputError(f'{source}: road.path = {road.path!r}: {e.strerror}') from None
    header = None
    if road.header:
        header = rows[0][1] if rows else []
        rows = rows[1:]
    width = len(header) if header is not None else (len(rows[0][1]) if rows else 0)
    have = (', '.join(header) if header else 'no rows') if header is not None else (
        f'{width} columns, no header row' if rows else 'no rows')

    def numeric_header() -> bool:
        try:
            return bool(header) and all(math.isfinite(float(c)) for c in header)
        except ValueError:
            return False

    def column(given, key: str, found: tuple[str, ...], default: int) -> tuple[int, str | None]:
        """(index, name in the header or None) of a column."""
        if isinstance(given, int):
            if given >= width:
                raise InputError(f'{path}: {key} = {given} is beyond the last column '
                                 f'({have}; 0 is the first)')
            return given, header[given] if header is not None else None
        if header is None:
            if default >= width:
                raise InputError(f'{path}: no column {default} ({have}); give the columns '
                                 f'by index with {key}')
            return default, None
        if given:
            if given not in header:
                raise InputError(f'{path}: {key} = {given!r} is not a column ({have})')
            return header.index(given), given
        col = next((c for c in found if c in header), None)
        if col is None:
            hint = (f'; the first row is numbers: for a file without a header row set '
                    f'road.header = false and give the columns by index (0: the first)'
                    if numeric_header() else
                    f'; name the column with {key}, or give its index (0: the first)')
            raise InputError(f'{path}: no {" or ".join(found)} column ({have}){hint}')
        return header.index(col), col
    if _given(road.t_column):
        axis, axis_name = column(road.t_column, 'road.t_column', (), 0)
    else:
        axis, axis_name = column(road.x_column, 'road.x_column', ('x_m', 'x_mm', 't_s'), 0)
    timed = _given(road.t_column) or (not _given(road.x_column) and axis_name == 't_s')
    key = 'road.t_column' if timed else 'road.x_column'
    z_col, z_name = column(road.z_column, 'road.z_column', ('z_m', 'z_mm'), 1 if axis != 1 else 0)
    if header is not None and not _given(road.z_column) and {'z_m', 'z_mm'} <= set(header):
        raise InputError(f'{path}: both z_m and z_mm are columns; choose one with '
                         'road.z_column')
    scales = {'_m': 1.0, '_mm': 1e-3, '_s': 1.0}
    units = []
    for col, name, k, given in ((axis, axis_name, key, road.t_column if timed else road.x_column),
                                (z_col, z_name, 'road.z_column', road.z_column)):
        by_index = header is None or isinstance(given, int)
        suffix = next((s for s in ('_mm', '_m', '_s') if name and name.endswith(s)), None)
        is_axis = col == axis and k == key
        if by_index and suffix is None:       # a column by index: SI unless named in mm
            units.append(1.0)
            continue
        if suffix is None or (is_axis and (suffix == '_s') != timed) or (
                not is_axis and suffix == '_s'):
            raise InputError(f'{path}: {k} = {name!r} must state its unit '
                             f'({"_s" if is_axis and timed else "_m or _mm"})')
        units.append(scales[suffix])
    try:
        a = np.array([float(cells[axis]) for _, cells in rows]) * units[0]
        z = np.array([float(cells[z_col]) for _, cells in rows]) * units[1]
    except (TypeError, ValueError, IndexError):
        bad = next(line for line, cells in rows if not _numbers(cells, (axis, z_col)))
        raise InputError(f'{path}: line {bad}: a value of column {axis_name or axis!r} or '
                         f'{z_name or z_col!r} is missing or not a number') from None
    bad = np.flatnonzero(~(np.isfinite(a) & np.isfinite(z)))
    if bad.size:
        raise InputError(f'{path}: line {rows[bad[0]][0]} is not finite')
    if len(a) < 4:
        raise InputError(f'{path}: a measured profile needs at least 4 rows')
    dec = np.flatnonzero(np.diff(a) <= 0)
    if dec.size:
        raise InputError(f'{path}: column {axis_name or axis!r} must increase strictly '
                         f'(line {rows[dec[0] + 1][0]} does not)')
    return path, a, z, timed


def _numbers(cells: list[str], columns) -> bool:
    try:
        for c in columns:
            float(cells[c])
    except (ValueError, IndexError):
        return False
    return True


def _iso8608_length(road: Iso8608Road, duration_s: float, source: str) -> float:
    """The road's length: ``length_m``, or a power of two covering the run."""
    v = road.speed_mps
    if v <= 0:
        raise InputError(f'{source}: road.speed_mps must be > 0 for an iso8608 road')
    travel = v * duration_s
    length = road.length_m or max(2.0 ** math.ceil(math.log2(travel + 1.0)), 64.0)
    if length < travel:
        raise InputError(f'{source}: road.length_m = {road.length_m!r} is shorter than '
                         f'the run ({travel:.1f} m at {v} m/s for {duration_s} s)')
    return length


def periodic_hermite(z: np.ndarray, length_m: float):
    """``s -> (z(s), z'(s))`` of a periodic band-limited profile sampled at
    ``len(z)`` equal steps over ``length_m``.

    The slopes at the samples are exact (spectral: ``z' = irfft(2 pi i n Z)``),
    and between samples a cubic Hermite joins values and slopes, a local
    interpolation: two arrays the size of the grid, no global solve, so a long
    road costs no more memory than its samples.
    """
    n_pts = len(z)
    dx = length_m / n_pts
    spectrum = np.fft.rfft(z) * (2j * np.pi * np.fft.rfftfreq(n_pts, d=dx))
    if n_pts % 2 == 0:
        spectrum[-1] = 0.0          # the Nyquist term has no defined slope
    dz = np.fft.irfft(spectrum, n=n_pts)
    del spectrum

    def z_of_x(s):
        u = np.mod(np.asarray(s, dtype=float), length_m) / dx
        i = np.minimum(u.astype(np.int64), n_pts - 1)
        t = u - i
        j = (i + 1) % n_pts
        t2 = t * t
        z0, z1, d0, d1 = z[i], z[j], dx * dz[i], dx * dz[j]
        height = ((2 * t - 3) * t2 + 1) * z0 + ((t - 2) * t + 1) * t * d0 \
            + (3 - 2 * t) * t2 * z1 + (t - 1) * t2 * d1
        slope = (6 * t * (t - 1) * (z0 - z1) + (3 * t - 4) * t * d0 + d0
                 + (3 * t - 2) * t * d1) / dx
        return height, slope
    return z_of_x


def _iso8608_track(road: Iso8608Road, x: np.ndarray, z: np.ndarray, length: float):
    """z(s), z'(s) of a periodic grid profile, faded in over ``road.fade_in_m``."""
    track = periodic_hermite(z, length)

    def z_of_x(s):
        w, dw = _fade(s, road.fade_in_m)
        zz, dzz = track(s)
        return w * zz, w * dzz + dw * zz
    return z_of_x


def _road_function(road, *, duration_s: float, seed: int, base_dir: Path | None, source: str):
    """A road given along the distance: (z_of_x, description), ``z_of_x(s)``
    being (height, slope) at distances s (m) from the start; a road given in
    time (sine, chirp, a timed CSV): its ``Profile``."""
    v = road.speed_mps
    if isinstance(road, Iso8608Road):
        length = _iso8608_length(road, duration_s, source)
        x, z = iso8608_heights(road, length, seed)
        return _iso8608_track(road, x, z, length), (f'ISO 8608 class {road.road_class} road '
                                                    f'at {v * 3.6:.0f} km/h')
    if isinstance(road, BumpRoad):
        def z_of_x(s):
            u = s - road.start_m
            inside = (u > 0) & (u < road.length_m)
            k = 2 * np.pi / road.length_m
            return (np.where(inside, 0.5 * road.height_m * (1 - np.cos(k * u)), 0.0),
                    np.where(inside, 0.5 * road.height_m * k * np.sin(k * u), 0.0))
        return z_of_x, f'{road.height_m * 1000:.0f} mm bump at {v * 3.6:.0f} km/h'
    if isinstance(road, PotholeRoad):
        def z_of_x(s):
            u = s - road.start_m
            down, ddown = _cosine_ramp(u, road.edge_m)
            up, dup = _cosine_ramp(u - (road.length_m - road.edge_m), road.edge_m)
            return -road.depth_m * (down - up), -road.depth_m * (ddown - dup)
        return z_of_x, f'{road.depth_m * 1000:.0f} mm pothole at {v * 3.6:.0f} km/h'
    if isinstance(road, StepRoad):
        def z_of_x(s):
            w, dw = _cosine_ramp(s - road.start_m, road.ramp_m)
            return road.height_m * w, road.height_m * dw
        return z_of_x, f'{road.height_m * 1000:.0f} mm step at {v * 3.6:.0f} km/h'
    if isinstance(road, SineRoad):
        w = 2 * np.pi * road.frequency_hz

        def sine(t):
            (f, df), a = _fade(t, road.fade_in_s), road.amplitude_m
            return a * f * np.sin(w * t), a * (f * w * np.cos(w * t) + df * np.sin(w * t))
        return Profile(sine, f'{road.amplitude_m * 1000:.1f} mm sine at {road.frequency_hz:g} Hz')
    if isinstance(road, ChirpRoad):
        f0, f1, T = road.f0_hz, road.f1_hz, duration_s

        def phase(t):
            if road.sweep == 'linear':
                return 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / T), \
                    2 * np.pi * (f0 + (f1 - f0) * t / T)
            k = f1 / f0
            if abs(k - 1) < 1e-12:
                return 2 * np.pi * f0 * t, 2 * np.pi * f0 * np.ones_like(t)
            return (2 * np.pi * f0 * T / np.log(k) * (k ** (t / T) - 1),
                    2 * np.pi * f0 * k ** (t / T))

        def chirp(t):
            (f, df), (p, dp), a = _fade(t, road.fade_in_s), phase(t), road.amplitude_m
            return a * f * np.sin(p), a * (f * dp * np.cos(p) + df * np.sin(p))
        return Profile(chirp, f'{road.amplitude_m * 1000:.1f} mm {road.sweep} chirp '
                              f'{f0:g}-{f1:g} Hz')
    if isinstance(road, CsvRoad):
        from scipy.interpolate import PchipInterpolator
        path, a, zz, timed = _read_csv_profile(road, base_dir, source)
        span = a[-1] - a[0]
        needed = duration_s if timed else v * duration_s
        if needed > span + 1e-9:
            unit = 's' if timed else 'm'
            raise InputError(f'{path}: the profile covers {span:g} {unit}, the run needs '
                             f'{needed:g} {unit}')
        p = PchipInterpolator(a - a[0], zz - zz[0])
        if timed:
            return Profile(lambda t: (p(t), p(t, 1)), f'measured profile {path.name}')

        def z_of_x(s):
            inside = (s >= 0) & (s <= span)       # level beyond the ends
            c = np.clip(s, 0.0, span)
            return p(c), np.where(inside, p(c, 1), 0.0)
        return z_of_x, f'measured profile {path.name} at {v * 3.6:.0f} km/h'
    raise TypeError(f'unknown road {road!r}')


FLAT = Profile(lambda t: (np.zeros_like(t), np.zeros_like(t)), 'flat road')


def profile(road, *, duration_s: float, seed: int, base_dir: Path | None = None,
            source: str = 'scenario', contact_length_m: float = 0.0) -> Profile:
    """The height under the tire over a run of ``duration_s``.

    ``contact_length_m`` > 0: the profile a tire with that contact patch
    feels (``enveloped``), for roads given along the distance.
    """
    if isinstance(road, FlatRoad):
        return FLAT
    road_fn = _road_function(road, duration_s=duration_s, seed=seed, base_dir=base_dir,
                             source=source)
    if isinstance(road_fn, Profile):
        return road_fn
    z_of_x, words = road_fn
    return _spatial(z_of_x, road.speed_mps, words, contact_length_m)


# -- Two tracks: the full car -------------------------------------------------

SIDES = ('both', 'left', 'right')


@dataclass(frozen=True)
class TwoTrackIso8608Road(Iso8608Road):
    """An ISO 8608 road under both tracks.  ``track_coherence``: ``isotropic``
    (two lines of one isotropic surface, ``iso8608_track_heights``),
    ``identical`` or ``independent`` tracks."""

    track_coherence: str = field(default='isotropic', metadata={'choices': TRACK_COHERENCE})


@dataclass(frozen=True)
class TwoTrackBumpRoad(BumpRoad):
    """The bump under the left, right or both tracks (the other one flat)."""

    side: str = field(default='both', metadata={'choices': SIDES})


@dataclass(frozen=True)
class TwoTrackPotholeRoad(PotholeRoad):
    """The pothole under the left, right or both tracks."""

    side: str = field(default='both', metadata={'choices': SIDES})


@dataclass(frozen=True)
class TwoTrackStepRoad(StepRoad):
    """The step under the left, right or both tracks."""

    side: str = field(default='both', metadata={'choices': SIDES})


@dataclass(frozen=True)
class TwoTrackCsvRoad(CsvRoad):
    """A measured profile per track: ``z_left_column`` and ``z_right_column``
    (empty: ``z_column`` for that track)."""

    z_left_column: str | int = ''
    z_right_column: str | int = ''


TWO_TRACK_ROAD_TYPES = {**ROAD_TYPES, 'iso8608': TwoTrackIso8608Road, 'bump': TwoTrackBumpRoad,
                        'pothole': TwoTrackPotholeRoad, 'step': TwoTrackStepRoad,
                        'csv': TwoTrackCsvRoad}
WHEELS = {'fl': ('front', 'left'), 'fr': ('front', 'right'), 'rl': ('rear', 'left'),
          'rr': ('rear', 'right')}


def _track_roads(road, side: str):
    """The one-track road under ``side`` ('left' or 'right')."""
    import dataclasses
    if getattr(road, 'side', side) not in ('both', side):
        return FlatRoad(speed_mps=road.speed_mps)
    if isinstance(road, TwoTrackCsvRoad):
        column = getattr(road, f'z_{side}_column')
        column = column if _given(column) else road.z_column
        return dataclasses.replace(road, z_column=column)
    return road


def _delayed(p: Profile, delay_s: float) -> Profile:
    """The profile ``delay_s`` later; level (its start) before."""
    if delay_s <= 0:
        return p

    def fun(t):
        late = t - delay_s
        z, dz = p.evaluate(np.maximum(late, 0.0))
        return z, np.where(late >= 0.0, dz, 0.0)
    return Profile(fun, p.description)


@dataclass(frozen=True)
class Post:
    """Where a post of a post rig meets the road: ``lag_m`` behind the
    front-most post along x, on the ``side`` track ('left' or 'right'), under
    a tire whose contact patch is ``contact_length_m`` long (0: a point)."""

    lag_m: float
    side: str
    contact_length_m: float = 0.0


def post_profiles(road, posts: dict[str, Post], *, track_m: float, duration_s: float,
                  seed: int, base_dir: Path | None = None,
                  source: str = 'scenario') -> dict[str, Profile]:
    """The height under each post of a post rig: {name: Profile}.

    Each post follows the road on its side's track, ``lag_m`` behind the
    front-most one: a road given along x is shifted by the lag, one given in
    time is delayed by lag / speed (at speed 0 all posts move together).
    ``track_m`` is the distance between the tracks (the isotropic coherence
    of a two-track ISO 8608 road depends on it).
    """
    if isinstance(road, FlatRoad):
        return {name: FLAT for name in posts}
    v = road.speed_mps
    if isinstance(road, TwoTrackIso8608Road):
        length = _iso8608_length(road, duration_s, source)
        x, zl, zr = iso8608_track_heights(road, length, seed, track_m, road.track_coherence)
        words = (f'ISO 8608 class {road.road_class} road at {v * 3.6:.0f} km/h, '
                 f'{road.track_coherence} tracks')
        tracks = {'left': (_iso8608_track(road, x, zl, length), words),
                  'right': (_iso8608_track(road, x, zr, length), words)}
    else:
        tracks = {}
        for side in sorted({p.side for p in posts.values()}):
            one = _track_roads(road, side)
            tracks[side] = FLAT if isinstance(one, FlatRoad) else _road_function(
                one, duration_s=duration_s, seed=seed, base_dir=base_dir, source=source)
    out = {}
    for name, post in posts.items():
        track = tracks[post.side]
        if isinstance(track, Profile):      # flat, or given in time
            out[name] = _delayed(track, post.lag_m / v if v > 0 else 0.0)
            continue
        z_of_x, words = track
        if post.lag_m:
            z_of_x = _shifted(z_of_x, post.lag_m)
        out[name] = _spatial(z_of_x, v, words, post.contact_length_m)
    return out


def track_profiles(road, *, wheelbase_m: float, track_m: float, duration_s: float, seed: int,
                   base_dir: Path | None = None, source: str = 'scenario',
                   contact_length_m: tuple[float, float] = (0.0, 0.0)) -> dict[str, Profile]:
    """The height under each wheel of a car: {'fl', 'fr', 'rl', 'rr': Profile}
    (``post_profiles`` with the four wheels as posts).

    The rear wheels follow the front ones on the same tracks, ``wheelbase_m``
    behind; ``track_m`` is the distance between the tracks;
    ``contact_length_m`` the (front, rear) tire contact patch lengths.
    """
    posts = {wheel: Post(0.0 if axle == 'front' else wheelbase_m, side,
                         contact_length_m[0 if axle == 'front' else 1])
             for wheel, (axle, side) in WHEELS.items()}
    return post_profiles(road, posts, track_m=track_m, duration_s=duration_s, seed=seed,
                         base_dir=base_dir, source=source)


def _shifted(z_of_x, lag_m: float):
    """The road ``lag_m`` behind: z(s - lag)."""
    return lambda s: z_of_x(np.asarray(s, dtype=float) - lag_m)
