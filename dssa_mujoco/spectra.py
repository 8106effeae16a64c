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
    nperseg = int(min(n, 2 ** round(np.log2(fs / resolution_hz))))
    nperseg = max(nperseg, 8)
    noverlap = nperseg // 2
    segments = max(1, (n - noverlap) // (nperseg - noverlap))
    return Welch('hann', nperseg, noverlap, fs / nperseg, segments)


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


def peak_frequency(f: np.ndarray, mag: np.ndarray, band: tuple[float, float]) -> float:
    """Frequency of the largest value of ``mag`` inside ``band`` (Hz),
    refined by a parabola through the peak and its neighbours."""
    idx = np.flatnonzero((f >= band[0]) & (f <= band[1]) & np.isfinite(mag))
    if idx.size == 0:
        return float('nan')
    i = idx[np.argmax(mag[idx])]
    if 0 < i < len(f) - 1 and mag[i - 1] > 0 and mag[i + 1] > 0:
        y0, y1, y2 = np.log(mag[i - 1:i + 2])
        denom = y0 - 2 * y1 + y2
        if denom < 0:
            return float(f[i] + 0.5 * (y0 - y2) / denom * (f[i + 1] - f[i]))
    return float(f[i])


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
