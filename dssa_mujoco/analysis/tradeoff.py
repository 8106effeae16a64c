"""Comfort against road holding: is the DSSA better than a fixed damper?

A fixed damper between ``soft`` and ``hard`` is the twin-tube damper with its
bypass orifice held open at a fraction ``s`` of its full area
(``s = 0`` is ``hard``, ``s = 1`` is ``soft``).  Run over the same road, the
fixed dampers trace a line in the plane of road holding (dynamic tire load
rms, N) and comfort (Wk-weighted body acceleration rms, m/s^2); both are
better when lower.  The DSSA point lies on the better side of that line
(towards lower load and lower acceleration) when its displacement
sensitivity buys something a fixed damper cannot, on the worse side when not.

Distances are measured with each axis in % of the passive damper's value (of
the first point's when there is no passive), so that 1 % of tire load and 1 %
of acceleration weigh the same.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

# Orifice area fractions of the fixed dampers run between hard and soft.
BLEND_FRACTIONS = (0.2, 0.4, 0.6, 0.8)
X_KEY, Y_KEY = 'tire_force_dyn_rms_N', 'body_acc_wk_rms_mps2'
# A point closer than this to the line (% of the metric) is on it.
ON_LINE_PCT = 0.1


def blend(scn, fraction: float):
    """``scn`` with a fixed damper: the orifice open at ``fraction`` of its area."""
    if not 0.0 < fraction < 1.0:
        raise ValueError(f'fraction must lie strictly between 0 and 1, got {fraction!r}')
    h = scn.damper.hydraulic
    orifice = dataclasses.replace(h.orifice, width_m=h.orifice.width_m * fraction)
    damper = dataclasses.replace(scn.damper, mode='soft',
                                 hydraulic=dataclasses.replace(h, orifice=orifice))
    return dataclasses.replace(scn, damper=damper)


def blend_label(fraction: float) -> str:
    return f'fixed {100 * fraction:.0f}%'


def run_blends(scn, fractions=BLEND_FRACTIONS, *, threads: int = 0) -> dict:
    """``{fraction: metrics}`` of the fixed dampers over ``scn``'s road (in
    memory, nothing written).  Runs that stopped early are left out."""
    from ..vehicles.quarter_car import simulate_many
    from .metrics import road_metrics
    scenarios = [blend(scn, s) for s in fractions]
    records = simulate_many(scenarios, threads=threads)
    return {s: road_metrics(r, b) for s, r, b in zip(fractions, records, scenarios)
            if r.complete}


@dataclass(frozen=True)
class Tradeoff:
    """The points, the line of fixed dampers and where the DSSA lies.

    ``line`` holds (fraction, tire N, Wk m/s^2) from hard (0) to soft (1).
    ``distance_pct`` is the signed distance of the DSSA from the line, in %
    of the metrics, positive on the better side; ``wk_line_mps2`` the line's
    Wk at the DSSA's tire load and ``tire_line_N`` its tire load at the
    DSSA's Wk (None where the DSSA is beyond the line's ends).
    """

    points: dict
    line: tuple
    reference: str
    distance_pct: float
    wk_line_mps2: float | None
    tire_line_N: float | None
    blends_run: bool

    @property
    def side(self) -> str:
        if abs(self.distance_pct) < ON_LINE_PCT:
            return 'on'
        return 'better' if self.distance_pct > 0 else 'worse'

    @property
    def wk_change_pct(self) -> float | None:
        """DSSA's Wk against the fixed damper of equal road holding, %."""
        if self.wk_line_mps2 is None:
            return None
        return 100.0 * (self.points['dssa'][1] / self.wk_line_mps2 - 1.0)

    @property
    def tire_change_pct(self) -> float | None:
        """DSSA's tire load against the fixed damper of equal comfort, %."""
        if self.tire_line_N is None:
            return None
        return 100.0 * (self.points['dssa'][0] / self.tire_line_N - 1.0)

    def sentence(self) -> str:
        x, y = self.points['dssa']
        what = 'the line of fixed dampers between soft and hard' + (
            '' if self.blends_run else ' (the straight soft-hard segment: no blends were run)')
        if self.side == 'on':
            head = (f'The DSSA lies on {what}: {abs(self.distance_pct):.2f} % from it, '
                    'so its displacement sensitivity buys no better trade-off than a '
                    'fixed damper.')
        else:
            where = ('better side (below it)' if self.side == 'better'
                     else 'worse side (above it)')
            head = (f'The DSSA lies on the {where} of {what}, {abs(self.distance_pct):.2f} % '
                    '(of the metrics) from it.')
        parts = []
        if self.wk_change_pct is not None:
            parts.append(f'at its road holding ({x:.0f} N dynamic tire load rms) a fixed '
                         f'damper gives Wk rms {self.wk_line_mps2:.4f} m/s², the DSSA '
                         f'{y:.4f} m/s² ({self.wk_change_pct:+.2f} %)')
        if self.tire_change_pct is not None:
            parts.append(f'at its comfort a fixed damper has {self.tire_line_N:.0f} N of '
                         f'dynamic tire load, the DSSA {x:.0f} N ({self.tire_change_pct:+.2f} %)')
        if not parts:
            return head
        tail = '; '.join(parts)
        return f'{head} {tail[0].upper()}{tail[1:]}.'


def _interp_on(line_a: np.ndarray, line_b: np.ndarray, a: float) -> float | None:
    """``b`` on the polyline at coordinate ``a``; None when ``a`` is outside
    the polyline's range or the polyline is not monotone in ``a``."""
    d = np.diff(line_a)
    if not (np.all(d > 0) or np.all(d < 0)):
        return None
    if not min(line_a) <= a <= max(line_a):
        return None
    order = np.argsort(line_a)
    return float(np.interp(a, line_a[order], line_b[order]))


def signed_distance(p: np.ndarray, polyline: np.ndarray) -> float:
    """Distance of point ``p`` from a polyline (rows of points), positive when
    ``p`` lies on the side towards lower values of both coordinates."""
    best = None
    for a, b in zip(polyline[:-1], polyline[1:]):
        d = b - a
        t = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
        q = a + t * d
        n = np.array([d[1], -d[0]])
        if n.sum() > 0:                      # the normal towards lower-left
            n = -n
        dist = float(np.hypot(*(p - q)))
        sign = 1.0 if np.dot(p - q, n) > 0 else -1.0
        if best is None or dist < abs(best):
            best = sign * dist
    return best


def analyse(metrics: dict, blends: dict | None = None) -> Tradeoff | None:
    """The trade-off of a comparison (``{mode: metrics}``) with the fixed
    dampers' metrics (``{fraction: metrics}``, may be empty).  None when the
    comparison lacks soft, hard or dssa, or a road-holding metric."""
    if not all(m in metrics for m in ('soft', 'hard', 'dssa')):
        return None
    pts = {}
    for mode, m in metrics.items():
        if m.get(X_KEY) is None or m.get(Y_KEY) is None:
            return None
        pts[mode] = (float(m[X_KEY]), float(m[Y_KEY]))
    blends = {s: m for s, m in sorted((blends or {}).items())
              if m.get(X_KEY) is not None and m.get(Y_KEY) is not None}
    line = [(0.0, *pts['hard'])]
    line += [(s, float(m[X_KEY]), float(m[Y_KEY])) for s, m in blends.items()]
    line += [(1.0, *pts['soft'])]
    reference = 'passive' if 'passive' in pts else next(iter(pts))
    ref = np.array(pts[reference])
    poly = 100.0 * np.array([r[1:] for r in line]) / ref
    dssa = 100.0 * np.array(pts['dssa']) / ref
    xs, ys = np.array([r[1] for r in line]), np.array([r[2] for r in line])
    return Tradeoff(points=pts, line=tuple(line), reference=reference,
                    distance_pct=signed_distance(dssa, poly),
                    wk_line_mps2=_interp_on(xs, ys, pts['dssa'][0]),
                    tire_line_N=_interp_on(ys, xs, pts['dssa'][1]),
                    blends_run=bool(blends))


def csv_text(tr: Tradeoff) -> str:
    """``tradeoff.csv``: every point of the plot, modes then fixed dampers."""
    lines = ['label,orifice_fraction,tire_force_dyn_rms_N,body_acc_wk_rms_mps2']
    fractions = {'hard': 0.0, 'soft': 1.0}
    for mode, (x, y) in tr.points.items():
        s = fractions.get(mode)
        lines.append(f'{mode},{"" if s is None else f"{s:g}"},{x:.10g},{y:.10g}')
    for s, x, y in tr.line[1:-1]:
        lines.append(f'{blend_label(s)},{s:g},{x:.10g},{y:.10g}')
    return '\n'.join(lines) + '\n'
