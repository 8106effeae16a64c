"""End stops: the bump stop and the rebound stop between the damper's ends.

A suspension meets its bump stop (a progressive microcellular-polyurethane
or rubber jounce bumper on the damper rod) after ``bump_stop_travel_m`` of
compression from the ride pose, and its rebound stop (an elastomer or
hydraulic stop inside the damper) after ``rebound_stop_travel_m`` of
extension.  Each stop's force, for a deflection ``d`` beyond its free
travel, is progressive with a little damping::

    F = k d + k3 d^3 + c d'      (F >= 0: a stop only pushes)

The bump stop pushes the damper's ends apart, the rebound stop pulls them
together; the sign convention of ``end_stop_force_N`` is positive pushing
apart.  The engine plugin ``dssa.damper`` applies them with the damper
(``bump_stop.*``, ``rebound_stop.*`` config keys), stepped by the
trapezoidal rule implicitly in the stroke rate, as the model's linear
elements are, so that a stiff stop stays stable at the model's step.

Defaults: a mid-size passenger car's front corner (``models/README.md``):
70 mm of free jounce travel to the bumper and 90 mm of rebound travel; the
bumper about 1 kN at 10 mm, 5 kN at 20 mm and 15 kN at 30 mm of
deflection, the rebound stop four times as stiff.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..params import bounds

_travel = bounds(ge=0.0, le=10.0, plausible=(0.01, 0.5))
_k = bounds(ge=0.0, le=1e9, plausible=(1e3, 1e7))
_k3 = bounds(ge=0.0, le=1e14, plausible=(0.0, 1e11))
_c = bounds(ge=0.0, le=1e6, plausible=(0.0, 2e4))


@dataclass(frozen=True)
class EndStopParams:
    """A corner's bump and rebound stops (keys of its ``[vehicle]`` table)."""

    # Free compression travel from the ride pose to the bump stop's contact.
    bump_stop_travel_m: float = field(default=0.07, metadata=_travel)
    bump_stop_k_N_per_m: float = field(default=5.0e4, metadata=_k)
    bump_stop_k3_N_per_m3: float = field(default=5.0e8, metadata=_k3)
    bump_stop_c_Ns_per_m: float = field(default=1000.0, metadata=_c)
    # Free extension travel from the ride pose to the rebound stop.
    rebound_stop_travel_m: float = field(default=0.09, metadata=_travel)
    rebound_stop_k_N_per_m: float = field(default=2.0e5, metadata=_k)
    rebound_stop_k3_N_per_m3: float = field(default=2.0e9, metadata=_k3)
    rebound_stop_c_Ns_per_m: float = field(default=1000.0, metadata=_c)


FIELDS = tuple(f.name for f in dataclasses.fields(EndStopParams))


def of(params) -> EndStopParams:
    """The end stops of a parameter object that carries their keys."""
    return EndStopParams(**{k: getattr(params, k) for k in FIELDS})


def plugin_config(stops: EndStopParams) -> dict[str, str]:
    """The ``dssa.damper`` config keys of the stops."""
    out = {}
    for side in ('bump', 'rebound'):
        for key, unit in (('travel', 'm'), ('k', 'N_per_m'), ('k3', 'N_per_m3'),
                          ('c', 'Ns_per_m')):
            out[f'{side}_stop.{key}_{unit}'] = repr(float(getattr(stops,
                                                                  f'{side}_stop_{key}_{unit}')))
    return out


def force(stops: EndStopParams, x, v) -> np.ndarray:
    """The stops' force (N, pushing the damper's ends apart) at stroke ``x``
    (m, extension positive, from the ride pose) and rate ``v`` (m/s)."""
    x, v = np.asarray(x, dtype=float), np.asarray(v, dtype=float)
    d_b = -x - stops.bump_stop_travel_m
    d_r = x - stops.rebound_stop_travel_m
    bump = np.where(d_b > 0, stops.bump_stop_k_N_per_m * d_b
                    + stops.bump_stop_k3_N_per_m3 * d_b ** 3 - stops.bump_stop_c_Ns_per_m * v, 0.0)
    rebound = np.where(d_r > 0, stops.rebound_stop_k_N_per_m * d_r
                       + stops.rebound_stop_k3_N_per_m3 * d_r ** 3
                       + stops.rebound_stop_c_Ns_per_m * v, 0.0)
    return np.maximum(bump, 0.0) - np.maximum(rebound, 0.0)
