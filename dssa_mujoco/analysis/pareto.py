"""Pareto fronts: which designs no other design beats, and the knee of a front.

Objectives are given as an ``(n, k)`` array to be *minimised* (negate a
metric to be maximised).  Design ``a`` dominates ``b`` when it is no worse
on every objective and better on one.
"""

from __future__ import annotations

import numpy as np


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Boolean mask of the rows of ``points`` that no other row dominates.

    Rows with a non-finite objective are never on the front.  Equal rows are
    all kept (none dominates the other).
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f'points must be an (n, k) array, got shape {p.shape}')
    finite = np.isfinite(p).all(axis=1)
    keep = finite.copy()
    for i in np.flatnonzero(finite):
        others = p[finite]
        dominated = np.any(np.all(others <= p[i], axis=1) & np.any(others < p[i], axis=1))
        keep[i] = not dominated
    return keep


def knee(points: np.ndarray) -> int:
    """Index (into ``points``, a front) of the knee: the point nearest the
    utopia point (every objective at its best on the front) with each
    objective scaled to the front's range, ``argmin |(p - best) / (worst - best)|``.
    A single objective's knee is its best point."""
    p = np.asarray(points, dtype=float)
    if len(p) == 0:
        raise ValueError('an empty front has no knee')
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return int(np.argmin(np.linalg.norm((p - lo) / span, axis=1)))


KNEE_RULE = ('the front point nearest the utopia point (each objective at its best on the '
             'front), each objective scaled to its range over the front')
