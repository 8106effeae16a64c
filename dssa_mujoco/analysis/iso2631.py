"""ISO 2631-1:1997 whole-body vibration: the Wk weighting, VDV, comfort bands.

The Wk (vertical, seated) weighting is the product of four analog filters
(ISO 2631-1 Annex A, Table A.2; identical to ISO 8041)::

    band limiting  H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)                  f1 = 0.4 Hz
                   H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)                 f2 = 100 Hz
                   Q1 = Q2 = 1/sqrt(2)
    a-v transition H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)   f3 = f4 = 12.5 Hz, Q4 = 0.63
    upward step    H_s = (s^2 + w5 s / Q5 + w5^2)
                         / (s^2 + w6 s / Q6 + w6^2)                      f5 = 2.37, f6 = 3.35 Hz, Q5 = Q6 = 0.91

The upward step has gain (f5/f6)^2 ~ 0.5 below f5 and 1 above f6, which is
what the standard's table shows (Wk = 0.482 at 1 Hz, 1.054 at 6.3 Hz).  The
standard tabulates the weights at the nominal band frequencies (0.125, 1.6,
16 Hz, ...), not at the exact ones (10^(n/10) Hz).

``weight`` applies the exact analog response in the frequency domain (FFT of
the zero-padded signal), so the result does not depend on a discretisation of
the filter.
"""

from __future__ import annotations

import numpy as np

WK = dict(f1=0.4, f2=100.0, q1=2 ** -0.5, q2=2 ** -0.5, f3=12.5, f4=12.5, q4=0.63,
          f5=2.37, q5=0.91, f6=3.35, q6=0.91)

# ISO 2631-1 Annex C: approximate reactions to vibration in public transport,
# by frequency-weighted r.m.s. acceleration (m/s^2).  The bands overlap.
COMFORT_BANDS = (
    (0.0, 0.315, 'not uncomfortable'),
    (0.315, 0.63, 'a little uncomfortable'),
    (0.5, 1.0, 'fairly uncomfortable'),
    (0.8, 1.6, 'uncomfortable'),
    (1.25, 2.5, 'very uncomfortable'),
    (2.0, float('inf'), 'extremely uncomfortable'),
)


def wk_response(f: np.ndarray) -> np.ndarray:
    """Complex Wk weighting at frequencies f (Hz)."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w = {k: 2 * np.pi * v for k, v in WK.items() if k.startswith('f')}
    p = WK
    hh = s ** 2 / (s ** 2 + w['f1'] * s / p['q1'] + w['f1'] ** 2)
    hl = w['f2'] ** 2 / (s ** 2 + w['f2'] * s / p['q2'] + w['f2'] ** 2)
    ht = (1 + s / w['f3']) / (1 + s / (p['q4'] * w['f4']) + (s / w['f4']) ** 2)
    hs = ((s ** 2 + w['f5'] * s / p['q5'] + w['f5'] ** 2)
          / (s ** 2 + w['f6'] * s / p['q6'] + w['f6'] ** 2))
    return hh * hl * ht * hs


def weight(a: np.ndarray, fs: float) -> np.ndarray:
    """Wk-weighted acceleration a_w(t) of a signal a sampled at fs (Hz)."""
    a = np.asarray(a, dtype=float)
    n = len(a)
    if n == 0:
        return a.copy()
    n_fft = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.rfft(a, n_fft)
    f = np.fft.rfftfreq(n_fft, 1.0 / fs)
    return np.fft.irfft(spectrum * wk_response(f), n_fft)[:n]


def vdv(a_w: np.ndarray, fs: float) -> float:
    """Vibration dose value (int a_w^4 dt)^(1/4), m/s^1.75 (not time-averaged)."""
    return float(np.sum(np.asarray(a_w) ** 4) / fs) ** 0.25


def comfort(a_w_rms: float) -> str:
    """The ISO 2631-1 Annex C reaction(s) for a weighted r.m.s. value."""
    labels = [name for lo, hi, name in COMFORT_BANDS if lo <= a_w_rms < hi]
    return ' / '.join(labels)
