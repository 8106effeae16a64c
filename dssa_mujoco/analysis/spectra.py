"""Frequency-domain analysis: PSDs, transmissibility, resonances.

All functions take arrays and an explicit sampling rate ``fs`` (Hz) and
return plain arrays, in the manner of ``scipy.signal``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Frequency resolution of the Welch estimates: 0.125 Hz resolves the
# sprung-mass resonance (~1.2 Hz) and the wheel hop (~11 Hz) with averaging
# over 60 s of road.
DEFAULT_RESOLUTION_HZ = 0.125


@dataclass(frozen=True)
class Welch:
    """How a Welch estimate was made, for the record."""

    window: str
    nperseg: int
    noverlap: int
    resolution_hz: float
    segments: int


def welch_settings(n: int, fs: float, resolution_hz: float = DEFAULT_RESOLUTION_HZ) -> Welch:
    """Welch settings for ``n`` samples at ``fs``: segments of the power of two
    nearest ``fs / resolution_hz`` samples (at most ``n``), as many as fit at
    half overlap, spread to overlap by up to half so that the last one ends at
    the record's end (a run's last seconds, where a chirp sweeps its top
    frequencies, are not dropped)."""
    nperseg = int(min(n, 2 ** round(np.log2(fs / resolution_hz))))
    nperseg = max(nperseg, 8)
    half = nperseg - nperseg // 2
    segments = 1 + max(n - nperseg, 0) // half
    step = half if segments == 1 else (n - nperseg) // (segments - 1)
    return Welch('hann', nperseg, nperseg - step, fs / nperseg, segments)


def cross_spectrum(x: np.ndarray, y: np.ndarray, fs: float, nperseg: int,
                   noverlap: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided cross spectral density S_xy by Welch's method, density scaling.

    Hann window (periodic), each segment's mean removed, segments averaged:
    the same estimate as ``scipy.signal.csd(x, y, fs, 'hann', nperseg,
    noverlap, detrend='constant')`` (tested), in NumPy alone.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    step = nperseg - noverlap
    starts = np.arange(0, len(x) - nperseg + 1, step)
    win = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)
    scale = 1.0 / (fs * np.sum(win ** 2))
    idx = starts[:, None] + np.arange(nperseg)
    xs, ys = x[idx], y[idx]
    xs = (xs - xs.mean(axis=1, keepdims=True)) * win
    ys = (ys - ys.mean(axis=1, keepdims=True)) * win
    sxy = np.mean(np.conj(np.fft.rfft(xs, axis=1)) * np.fft.rfft(ys, axis=1), axis=0) * scale
    sxy[1:-1 if nperseg % 2 == 0 else None] *= 2
    return np.fft.rfftfreq(nperseg, 1.0 / fs), sxy


def psd(x: np.ndarray, fs: float, resolution_hz: float = DEFAULT_RESOLUTION_HZ):
    """One-sided PSD by Welch's method (Hann, 50 % overlap, mean removed).

    Returns (f in Hz, PSD in unit^2/Hz, the ``Welch`` settings).
    """
    w = welch_settings(len(x), fs, resolution_hz)
    f, p = cross_spectrum(x, x, fs, w.nperseg, w.noverlap)
    return f, p.real, w


def h1(x: np.ndarray, y: np.ndarray, fs: float, resolution_hz: float = DEFAULT_RESOLUTION_HZ):
    """H1 estimate of the frequency response from input x to output y.

    H1 = S_xy / S_xx, coherence = |S_xy|^2 / (S_xx S_yy).

    Returns (f, complex H, coherence, ``Welch`` settings).
    """
    w = welch_settings(len(x), fs, resolution_hz)
    f, sxx = cross_spectrum(x, x, fs, w.nperseg, w.noverlap)
    _, syy = cross_spectrum(y, y, fs, w.nperseg, w.noverlap)
    _, sxy = cross_spectrum(x, y, fs, w.nperseg, w.noverlap)
    sxx, syy = sxx.real, syy.real
    with np.errstate(divide='ignore', invalid='ignore'):
        h = sxy / sxx
        coh = np.abs(sxy) ** 2 / (sxx * syy)
    return f, h, coh, w


def sine_amplitude(t: np.ndarray, x: np.ndarray, f_hz: float) -> complex:
    """Complex amplitude of the f_hz component by least squares (x ~ Re(A e^{iwt}))."""
    w = 2 * np.pi * f_hz
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return complex(a, -b)


def _refine_peak(f: np.ndarray, mag: np.ndarray, i: int) -> float:
    """Frequency of the peak at bin ``i``: the vertex of the parabola through
    the log magnitudes of the bin and its two neighbours (exact for a
    Gaussian peak; for a resonance within a small fraction of a bin, so the
    result does not move with the bin grid)."""
    if 0 < i < len(f) - 1 and np.all(mag[i - 1:i + 2] > 0):
        y0, y1, y2 = np.log(mag[i - 1:i + 2])
        denom = y0 - 2 * y1 + y2
        if denom < 0:
            return float(f[i] + 0.5 * (y0 - y2) / denom * (f[i + 1] - f[i]))
    return float(f[i])


def peak_frequency(f: np.ndarray, mag: np.ndarray, band: tuple[float, float]) -> float:
    """Frequency of the largest value of ``mag`` inside ``band`` (Hz),
    refined by a parabola through the peak and its neighbours.

    For a known curve (linear theory on a fine grid); a resonance read from
    measured spectra goes through ``resonance_peak``, which also says whether
    there is one."""
    idx = np.flatnonzero((f >= band[0]) & (f <= band[1]) & np.isfinite(mag))
    if idx.size == 0:
        return float('nan')
    return _refine_peak(f, mag, idx[np.argmax(mag[idx])])


# What ``resonance_peak`` asks of the data.
MIN_SEGMENTS = 6            # Welch segments averaged: with fewer, coherence is biased
                            # towards 1 (exactly 1 for one segment)
MIN_COHERENCE = 0.75        # mean over the peak bin and its two neighbours (a
                            # nonlinear damper on a road gives 0.8-0.9 at the body mode)
BROADBAND_RANGE = 1e-3      # input PSD within this of its band maximum: excited
MIN_BROADBAND_SHARE = 0.5   # the excited stretch of the band: at least this share of it
MIN_PROMINENCE = 1.05       # the peak over the lowest value on either side of it


def _longest_run(mask: np.ndarray) -> slice:
    """The longest stretch of consecutive True values of ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if starts.size == 0:
        return slice(0, 0)
    k = int(np.argmax(stops - starts))
    return slice(int(starts[k]), int(stops[k]))


def resonance_peak(f, p_in, p_out, p_cross, n_segments: int,
                   band_hz: tuple[float, float]) -> tuple[float | None, str]:
    """A resonance of the transfer input -> output in ``band_hz``, if the data show one.

    Args:
      f: frequencies, Hz.
      p_in, p_out: one-sided auto-spectra of the input and the output.
      p_cross: one-sided cross-spectrum input -> output (``cross_spectrum(x, y)``).
      n_segments: how many Welch segments were averaged.
      band_hz: (lo, hi), Hz.

    Returns:
      (frequency, '') of the peak of ``|H1| = |p_cross| / p_in``, refined by a
      parabola through the log magnitudes (``_refine_peak``), or (None,
      reason) where the data cannot show a resonance: fewer than
      ``MIN_SEGMENTS`` segments (coherence = |p_cross|^2 / (p_in p_out) is
      meaningless: identically 1 for one segment); an input that does not
      excite the band: the longest stretch where its PSD stays within
      ``BROADBAND_RANGE`` of its band maximum covers less than
      ``MIN_BROADBAND_SHARE`` of the band (a sine, a narrow chirp); the peak
      is then sought in that stretch alone, where |H1| means something; the
      largest ``|H1|`` at an edge of that stretch, or less than
      ``MIN_PROMINENCE`` above the lowest value on either side (no interior
      peak); coherence below ``MIN_COHERENCE`` at the peak (the output there
      is not the input's response).  The random error of ``|H1|`` at
      coherence g^2 over n segments is about sqrt(1 - g^2) / (g sqrt(2 n)).
    """
    f = np.asarray(f, dtype=float)
    p_in = np.real(np.asarray(p_in))
    p_out = np.real(np.asarray(p_out))
    p_cross = np.asarray(p_cross)
    lo, hi = band_hz
    if n_segments < MIN_SEGMENTS:
        return None, (f'only {n_segments} Welch segment{"s" if n_segments != 1 else ""}: '
                      f'coherence is meaningless (needs {MIN_SEGMENTS}; a longer run)')
    idx = np.flatnonzero((f >= lo) & (f <= hi))
    if idx.size < 5:
        return None, (f'{idx.size} frequency bins in {lo:g}-{hi:g} Hz: the band is narrower '
                      'than the resolution allows')
    pin = p_in[idx]
    excited = np.isfinite(pin) & (pin > 0) & (pin >= BROADBAND_RANGE * np.nanmax(pin, initial=0))
    run = _longest_run(excited)
    if run.stop - run.start < MIN_BROADBAND_SHARE * idx.size:
        return None, f'input not broadband in {lo:g}-{hi:g} Hz'
    where = f'in {lo:g}-{hi:g} Hz'
    if run.stop - run.start < idx.size:
        where += f' (the input excites {f[idx[run.start]]:.3g}-{f[idx[run.stop - 1]]:.3g} Hz)'
    idx, pin = idx[run], pin[run]
    mag = np.abs(p_cross[idx]) / pin
    k = int(np.argmax(mag))
    if k == 0 or k == idx.size - 1:
        return None, f'no interior peak {where}: maximum at the band edge'
    if mag[k] < MIN_PROMINENCE * max(mag[:k].min(), mag[k + 1:].min()):
        return None, (f'no interior peak {where}: |H1| rises less than '
                      f'{100 * (MIN_PROMINENCE - 1):.0f} % above its lowest value on one side')
    i = idx[k]
    with np.errstate(divide='ignore', invalid='ignore'):
        coh = np.abs(p_cross[i - 1:i + 2]) ** 2 / (p_in[i - 1:i + 2] * p_out[i - 1:i + 2])
    if not np.mean(coh) >= MIN_COHERENCE:
        return None, (f'coherence {np.mean(coh):.2f} at the peak near {f[i]:.3g} Hz is below '
                      f'{MIN_COHERENCE}: the output there is not the input\'s response')
    mag_all = np.abs(p_cross) / np.where(p_in > 0, p_in, np.inf)
    return _refine_peak(f, mag_all, i), ''


def linear_response(M: np.ndarray, C: np.ndarray, K: np.ndarray, b_k: np.ndarray,
                    b_c: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Exact frequency response X(f) / x0(f) of M x'' + C x' + K x = b_k x0 + b_c x0'.

    Returns an array (len(f), ndof) of complex responses.
    """
    out = np.empty((len(f), M.shape[0]), dtype=complex)
    for i, fi in enumerate(f):
        s = 2j * np.pi * fi
        out[i] = np.linalg.solve(M * s * s + C * s + K, b_k + b_c * s)
    return out
