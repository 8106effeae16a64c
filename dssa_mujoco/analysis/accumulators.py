"""Statistics of a run fed chunk by chunk, in memory that does not grow with it.

Each accumulator takes consecutive chunks of one or more signals (``add``)
and gives its result at any time; the same result as the whole-array
computation, whatever the chunking (tested):

- ``Moments``: count, sum, sum of squares (about a shift), extremes;
- ``WkFilter``: the ISO 2631-1 Wk weighting as a causal IIR filter whose
  state carries across chunks (rms within 0.03 % of ``iso2631.weight``'s
  exact analog weighting on a road run at 1 kHz);
- ``WelchSpectra``: auto and cross spectral densities by Welch averaging
  (Hann, 50 % overlap, segment means removed), the estimate of
  ``spectra.cross_spectrum``;
- ``PlotSamples``: a bounded, decimated copy of the run for its plots.
"""

from __future__ import annotations

import math

import numpy as np

from .._native import sosfilt
from . import iso2631, spectra


class Moments:
    """Running count, sum and sum of squares of ``x - shift`` (the first
    sample, so that the rms about a nearby constant loses no digits), and
    the extremes of ``x``."""

    def __init__(self):
        self.n = 0
        self.shift = 0.0
        self.s1 = 0.0
        self.s2 = 0.0
        self.lo = math.inf
        self.hi = -math.inf

    def add(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return
        if self.n == 0:
            self.shift = float(x[0])
        d = x - self.shift
        self.n += x.size
        self.s1 += float(np.sum(d))
        self.s2 += float(np.einsum('i,i', d, d))    # not BLAS, whose threads would spin
        self.lo = min(self.lo, float(np.min(x)))
        self.hi = max(self.hi, float(np.max(x)))

    def rms(self, about: float = 0.0) -> float:
        """sqrt(mean((x - about)^2)); NaN without samples."""
        if self.n == 0:
            return math.nan
        c = about - self.shift
        return math.sqrt(max(self.s2 - 2.0 * c * self.s1 + self.n * c * c, 0.0) / self.n)

    @property
    def mean(self) -> float:
        return self.shift + self.s1 / self.n if self.n else math.nan

    @property
    def abs_max(self) -> float:
        return max(abs(self.lo), abs(self.hi)) if self.n else math.nan


def bilinear_biquad(b, a, fs: float) -> np.ndarray:
    """The digital biquad of the analog (b2 s^2 + b1 s + b0) / (a2 s^2 + a1 s
    + a0) by the bilinear transform s = 2 fs (1 - 1/z) / (1 + 1/z): the row
    (b0', b1', b2', 1, a1', a2') of a second-order section, normalised."""
    k = 2.0 * fs

    def poly(c):
        c2, c1, c0 = c
        return np.array([c2 * k * k + c1 * k + c0, 2.0 * (c0 - c2 * k * k),
                         c2 * k * k - c1 * k + c0])
    num, den = poly(b), poly(a)
    return np.concatenate([num, den]) / den[0]


def wk_sos(fs: float) -> np.ndarray:
    """The Wk weighting (``iso2631.wk_response``) as four second-order
    sections at the sampling rate ``fs``: each analog factor mapped by the
    bilinear transform, so the digital response at f is the analog one at
    (fs / pi) tan(pi f / fs): within 0.1 % of the analog weighting up to
    fs / 60, 0.2 % at fs / 40 (16 and 25 Hz at 1 kHz)."""
    w = {k: 2 * np.pi * v for k, v in iso2631.WK.items() if k.startswith('f')}
    q = iso2631.WK
    sections = (
        ((1.0, 0.0, 0.0), (1.0, w['f1'] / q['q1'], w['f1'] ** 2)),          # H_h
        ((0.0, 0.0, w['f2'] ** 2), (1.0, w['f2'] / q['q2'], w['f2'] ** 2)),  # H_l
        ((0.0, 1.0 / w['f3'], 1.0), (w['f4'] ** -2, 1.0 / (q['q4'] * w['f4']), 1.0)),  # H_t
        ((1.0, w['f5'] / q['q5'], w['f5'] ** 2), (1.0, w['f6'] / q['q6'], w['f6'] ** 2)),  # H_s
    )
    return np.array([bilinear_biquad(b, a, fs) for b, a in sections])


class WkFilter:
    """Wk-weighted acceleration a_w(t), chunk by chunk (zero initial state)."""

    def __init__(self, fs: float):
        self.sos = wk_sos(fs)
        self.zi = np.zeros((self.sos.shape[0], 2))

    def __call__(self, a: np.ndarray) -> np.ndarray:
        return sosfilt(self.sos, a, self.zi)      # the state carries over


class WelchSpectra:
    """Auto and cross spectral densities of named signals, by Welch averaging.

    ``pairs`` are (x, y) names; the estimate of S_xy is that of
    ``spectra.cross_spectrum(x, y, fs, nperseg, nperseg // 2)``.  Segments
    are transformed as soon as they are complete; only the unfinished
    segment is held.  ``nperseg`` is ``spectra.welch_settings``'s for a long
    run; a run shorter than one segment gets one segment of its own length
    (as ``welch_settings`` gives it).
    """

    def __init__(self, pairs, fs: float, resolution_hz: float = spectra.DEFAULT_RESOLUTION_HZ):
        self.pairs = tuple(pairs)
        self.names = tuple(dict.fromkeys(n for p in self.pairs for n in p))
        self.fs = fs
        self.nperseg = spectra.welch_settings(1 << 62, fs, resolution_hz).nperseg
        self.step = self.nperseg - self.nperseg // 2
        self.buf = {n: np.empty(0) for n in self.names}
        self.sums = {p: np.zeros(self.nperseg // 2 + 1, dtype=complex) for p in self.pairs}
        self.segments = 0
        self.n = 0

    def add(self, columns: dict) -> None:
        for n in self.names:
            self.buf[n] = np.concatenate([self.buf[n], np.asarray(columns[n], dtype=float)])
        self.n += len(columns[self.names[0]])
        length = len(self.buf[self.names[0]])
        if length < self.nperseg:
            return
        starts = np.arange(0, length - self.nperseg + 1, self.step)
        spec = {n: self._transform(self.buf[n], starts, self.nperseg) for n in self.names}
        for x, y in self.pairs:
            self.sums[x, y] += np.sum(np.conj(spec[x]) * spec[y], axis=0)
        self.segments += len(starts)
        keep = len(starts) * self.step
        for n in self.names:
            self.buf[n] = self.buf[n][keep:]

    @staticmethod
    def _transform(x, starts, nperseg):
        win = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)
        seg = x[starts[:, None] + np.arange(nperseg)]
        return np.fft.rfft((seg - seg.mean(axis=1, keepdims=True)) * win, axis=1)

    def result(self):
        """(f in Hz, {pair: one-sided density}, segments); None before 8 samples."""
        if self.segments:
            nperseg, sums, segments = self.nperseg, self.sums, self.segments
        else:       # shorter than one segment: one segment of the whole run
            nperseg = len(self.buf[self.names[0]])
            if nperseg < 8:
                return None
            starts = np.zeros(1, dtype=np.int64)
            spec = {n: self._transform(self.buf[n], starts, nperseg) for n in self.names}
            sums = {(x, y): (np.conj(spec[x]) * spec[y])[0] for x, y in self.pairs}
            segments = 1
        win = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)
        scale = 1.0 / (self.fs * np.sum(win ** 2) * segments)
        out = {}
        for p, s in sums.items():
            d = s * scale
            d[1:-1 if nperseg % 2 == 0 else None] *= 2
            out[p] = d
        return np.fft.rfftfreq(nperseg, 1.0 / self.fs), out, segments


class PlotSamples:
    """A copy of the run for its plots, at most about ``4 points`` rows.

    ``envelope()``: for each block of rows, the block's minimum and maximum of
    every column (the min-max decimation ``plots.envelope`` draws, so a long
    run's time histories keep every peak); ``rows()``: every k-th row as it
    was (for scatter plots of one column against another).  A run of at most
    ``2 points`` expected rows is kept whole.
    """

    def __init__(self, expected_rows: int, points: int = 4000):
        self.block = 1 if expected_rows <= 2 * points else math.ceil(expected_rows / points)
        self.stride = max(1, expected_rows // (4 * points))
        self.rows_kept: list[dict] = []
        self.env: list[dict] = []
        self.pending: dict | None = None
        self.seen = 0

    def add(self, columns: dict) -> None:
        n = len(next(iter(columns.values())))
        if n == 0:
            return
        first = (-self.seen) % self.stride
        self.rows_kept.append({k: np.array(v[first::self.stride]) for k, v in columns.items()})
        self.seen += n
        if self.block == 1:
            return
        cols = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
        if self.pending is not None:
            cols = {k: np.concatenate([self.pending[k], v]) for k, v in cols.items()}
        m = len(cols['t_s']) // self.block * self.block
        if m:
            self.env.append(self._blocks({k: v[:m] for k, v in cols.items()}, self.block))
        self.pending = {k: v[m:] for k, v in cols.items()}

    @staticmethod
    def _blocks(cols: dict, block: int) -> dict:
        """Two rows per block of ``block`` rows: (first time, minima), (last
        time, maxima)."""
        out = {}
        for k, v in cols.items():
            b = v.reshape(-1, block)
            pair = (b[:, 0], b[:, -1]) if k == 't_s' else (b.min(axis=1), b.max(axis=1))
            out[k] = np.column_stack(pair).ravel()
        return out

    @staticmethod
    def _join(parts: list[dict]) -> dict:
        if not parts:
            return {}
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def rows(self) -> dict:
        return self._join(self.rows_kept)

    def envelope(self) -> dict:
        if self.block == 1:
            return self.rows()
        parts = list(self.env)
        if self.pending is not None and len(self.pending['t_s']):     # the last, short block
            parts.append(self._blocks(self.pending, len(self.pending['t_s'])))
        return self._join(parts)
