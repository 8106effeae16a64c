"""The seed's claims about the DSSA, judged on one comparison run.

Lee & Moon's Fig. 10(b) shows the suspension-deflection PSD of four damping
modes (passive, soft, hard, DSSA) and claims three things, each judged here
from band sums of the suspension-deflection PSD or from the Wk-weighted body
acceleration of the run:

``sprung_similar_to_passive``
    around the sprung-mass resonance the DSSA is closer to passive than to
    soft: ``|ln(S_dssa / S_passive)| < |ln(S_dssa / S_soft)|``;
``unsprung_soft``
    around the unsprung-mass resonance the DSSA is closer to soft than to
    hard: ``|ln(S_dssa / S_soft)| < |ln(S_dssa / S_hard)|``;
``comfort_improves``
    the Wk-weighted body acceleration rms of the DSSA is below passive's.

``S_mode`` is the sum of the PSD over the band.  Each band spans one octave
centred on the resonance, ``f0 / sqrt(2)`` to ``f0 sqrt(2)``, where ``f0`` is
the resonance measured on the passive run (peak of the road-to-body and
road-to-wheel H1 estimates) or, when the run cannot show it, the undamped
modal frequency of the linear quarter car.  The bands follow the response;
nothing here is adjusted toward the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

MODES = ('passive', 'soft', 'hard', 'dssa')
CLAIMS = ('sprung_similar_to_passive', 'unsprung_soft', 'comfort_improves')
COLUMNS = ('claim', 'band_hz', 'value', 'verdict')


@dataclass(frozen=True)
class Claim:
    """One claim judged: the band (Hz, or None), the numbers, the verdict."""

    claim: str
    band_hz: tuple[float, float] | None
    numbers: dict
    reproduced: bool

    @property
    def verdict(self) -> str:
        return 'reproduced' if self.reproduced else 'not reproduced'

    @property
    def band_text(self) -> str:
        return '' if self.band_hz is None else f'{self.band_hz[0]:.2f}-{self.band_hz[1]:.2f}'

    @property
    def value_text(self) -> str:
        return '; '.join(f'{k}={v:.4g}' for k, v in self.numbers.items())


def octave_band(f0_hz: float) -> tuple[float, float]:
    """One octave centred (geometrically) on ``f0_hz``."""
    return f0_hz / math.sqrt(2.0), f0_hz * math.sqrt(2.0)


def modal_frequencies_hz(vehicle) -> tuple[float, float]:
    """Sprung- and unsprung-mass natural frequencies (Hz) of the linear
    quarter car without damper: the two lowest roots of ``det(K - w^2 M) = 0``
    (the others are the stiff mounts of tube and piston)."""
    from .linear import quarter_car_matrices
    M, _, K, _, _ = quarter_car_matrices(vehicle, 0.0)
    w2 = np.sort(scipy.linalg.eigvalsh(K, M))
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    return float(f[0]), float(f[1])


def resonance_bands(passive_metrics: dict, vehicle) -> dict:
    """``{'sprung': (lo, hi), 'unsprung': (lo, hi)}`` in Hz, and where each
    centre came from (``'sprung_source'``: ``'measured'`` or ``'linear model'``)."""
    modal = modal_frequencies_hz(vehicle)
    out = {}
    for name, fallback in zip(('sprung', 'unsprung'), modal):
        f0 = passive_metrics.get(f'{name}_resonance_hz')
        out[f'{name}_source'] = 'measured' if f0 else 'linear model'
        out[name] = octave_band(f0 or fallback)
    return out


def band_sum(f: np.ndarray, p: np.ndarray, band) -> float:
    """Sum of the PSD ``p`` over ``band[0] <= f <= band[1]``."""
    b = (f >= band[0]) & (f <= band[1])
    return float(np.sum(p[b]))


def judge(f: np.ndarray, deflection_psd: dict, wk_rms: dict, bands: dict) -> list[Claim]:
    """The three claims from the suspension-deflection PSDs (``{mode: psd}``
    on the frequencies ``f``), the Wk rms (``{mode: m/s^2}``) and the bands.

    The numbers of the PSD claims are each mode's band sum over passive's.
    """
    missing = [m for m in MODES if m not in deflection_psd or m not in wk_rms]
    if missing:
        raise ValueError(f'the claims need the modes {MODES}; missing {missing}')
    claims = []
    for name, band, near, far in (
            ('sprung_similar_to_passive', bands['sprung'], 'passive', 'soft'),
            ('unsprung_soft', bands['unsprung'], 'soft', 'hard')):
        s = {m: band_sum(f, deflection_psd[m], band) for m in MODES}
        rel = {f'{m}/passive': s[m] / s['passive'] for m in ('soft', 'hard', 'dssa')}
        d_near = abs(math.log(s['dssa'] / s[near]))
        d_far = abs(math.log(s['dssa'] / s[far]))
        claims.append(Claim(name, band, rel, d_near < d_far))
    ratio = wk_rms['dssa'] / wk_rms['passive']
    claims.append(Claim('comfort_improves', None,
                        {'dssa_wk_rms_mps2': wk_rms['dssa'],
                         'passive_wk_rms_mps2': wk_rms['passive'], 'dssa/passive': ratio},
                        ratio < 1.0))
    return claims


def log_distances(claim: Claim) -> tuple[float, float] | None:
    """(|ln| to the mode it should be near, |ln| to the other) of a PSD claim."""
    near, far = {'sprung_similar_to_passive': ('passive', 'soft'),
                 'unsprung_soft': ('soft', 'hard')}.get(claim.claim, (None, None))
    if near is None:
        return None
    rel = {'passive': 1.0, **{k.split('/')[0]: v for k, v in claim.numbers.items()}}
    d = rel['dssa']
    return abs(math.log(d / rel[near])), abs(math.log(d / rel[far]))


def csv_text(claims: list[Claim]) -> str:
    """``claims.csv``: one row per claim, columns ``claim, band_hz, value, verdict``."""
    lines = [','.join(COLUMNS)]
    lines += [f'{c.claim},{c.band_text},{c.value_text},{c.verdict}' for c in claims]
    return '\n'.join(lines) + '\n'
