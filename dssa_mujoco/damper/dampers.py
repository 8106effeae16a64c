"""Damper models behind one interface.

The mechanical simulation and the dyno drive every damper the same way, one
step at a time, with the damper's state passed explicitly (``None`` for the
algebraic models, a small float workspace for the hydraulic one):

``state = damper.new_state()``
    at rest at the static ride position.
``force, f_next, df_dv = damper.step(state, x0, x1, v, dt)``
    the stroke went ``x0 -> x1`` over the last step and its velocity is now
    ``v``.  Commits that step (updating ``state`` in place), returns the rod
    force now, and the predicted force at the end of the coming step if the
    stroke velocity over it is ``v``, with its derivative with respect to
    ``v``: the simulation applies ``(force + f_next) / 2 + df_dv (v_new - v) / 2``
    (the trapezoidal rule), so that the damper is integrated implicitly
    together with the mechanics.

Forces are tension positive (``F v >= 0`` for a dissipative damper), strokes
and velocities positive in extension: see the interface document.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .._jit import jit
from ..errors import InputError
from . import hydraulics as hy
from .damper_params import HYDRAULIC_MODES, DamperParams

NAN = float('nan')


# Damper kinds of the compiled step.
HYDRAULIC, LINEAR, PIECEWISE, TABLE = range(4)


@jit
def linear_force(a, v):
    """a = (c_rebound, c_compression, F0): F = F0 + c v, and dF/dv."""
    c = a[0] if v > 0.0 else a[1]
    return a[2] + c * v, c


@jit
def piecewise_force(a, v):
    """a = (F0, knee1_r, knee2_r, s1_r, s2_r, s3_r, knee1_c, knee2_c, s1_c, s2_c, s3_c).

    Continuous, three slopes per direction through (0, F0) (seed Fig. 9A).
    """
    o, sign = (1, 1.0) if v > 0.0 else (6, -1.0)
    s = abs(v)
    k1, k2, s1, s2, s3 = a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4]
    if s < k1:
        return a[0] + sign * s1 * s, s1
    if s < k2:
        return a[0] + sign * (s1 * k1 + s2 * (s - k1)), s2
    return a[0] + sign * (s1 * k1 + s2 * (k2 - k1) + s3 * (s - k2)), s3


@jit
def table_force(tv, tf, v):
    """Linear interpolation of (tv, tf), end slopes carried on outside."""
    n = len(tv)
    i = np.searchsorted(tv, v, side='right') - 1
    i = min(max(i, 0), n - 2)
    slope = (tf[i + 1] - tf[i]) / (tv[i + 1] - tv[i])
    return tf[i] + slope * (v - tv[i]), slope


@jit
def rest_state(kind, carr, w, x):
    """Fill the workspace ``w`` for a damper at rest at stroke ``x``: for the
    hydraulic model every pressure at the gas pressure, the gas having taken
    up the rod volume, ``p = p_g0 (V_g0 / (V_g0 + A_rod x))^n``, no
    prediction yet (``hydraulics.new_workspace``); zeros otherwise."""
    w[:] = 0.0
    if kind == HYDRAULIC:
        c = carr[0]
        p0 = c.p_g0 * (c.v_g0 / (c.v_g0 + c.a_rod * x)) ** c.n_gas
        w[hy.W_PC] = w[hy.W_PR] = w[hy.W_PA] = p0
        w[hy.W_PRED] = w[hy.W_PRED + 1] = w[hy.W_PRED + 2] = p0
        w[hy.W_X_PRED] = np.nan


@jit
def damper_step(kind, carr, w, a, tv, tf, x0, x1, v, dt):
    """One step of any damper: (force now, predicted force, dF/dv, ok).

    For the hydraulic damper this commits the step x0 -> x1 in the workspace
    ``w`` and predicts the next (``hydraulics.coupled_step``); the algebraic
    dampers have no state.
    """
    if kind == HYDRAULIC:
        hy.coupled_step(carr, w, x0, x1, v, dt)
        return w[hy.W_FORCE], w[hy.W_F_PRED], w[hy.W_TANGENT], w[hy.W_STATUS] == 0.0
    if kind == LINEAR:
        f, df = linear_force(a, v)
    elif kind == PIECEWISE:
        f, df = piecewise_force(a, v)
    else:
        f, df = table_force(tv, tf, v)
    return f, f, df, True


class Damper:
    """Any damper mode; ``kernel`` holds what the compiled step needs."""

    def __init__(self, mode: str, kind: int, *, carr=None, a=(), table=((0.0, 1.0), (0.0, 0.0)),
                 params=None, travel=(-np.inf, np.inf)):
        self.mode = mode
        self.kind = kind
        self.hydraulic = kind == HYDRAULIC
        self.params = params
        self.constants = carr if carr is not None else hy.zero_constants()
        self.a = np.asarray(a, dtype=float) if len(a) else np.zeros(1)
        self.tv, self.tf = (np.asarray(t, dtype=float) for t in table)
        self.travel = travel

    def new_state(self, x: float = 0.0) -> np.ndarray:
        """At rest at stroke x (for the hydraulic model: the gas has taken up
        the rod volume).  The algebraic dampers get an unused workspace."""
        w = np.empty(hy.WORKSPACE)
        rest_state(self.kind, self.constants, w, x)
        return w

    @property
    def kernel(self):
        return self.kind, self.constants, self.a, self.tv, self.tf

    def step(self, w, x0, x1, v, dt):
        f, f_pred, df, ok = damper_step(self.kind, self.constants, w, self.a, self.tv, self.tf,
                                        x0, x1, v, dt)
        if not ok:
            raise FloatingPointError(
                f'hydraulic pressure solve did not converge (stroke {x1:.4g} m, '
                f'velocity {v:.4g} m/s)')
        return f, f_pred, df

    def curve(self, v):
        """(F, dF/dv) of an algebraic damper at stroke velocity v."""
        return self.step(self.new_state(), 0.0, 0.0, v, 1.0)[1:]

    def steady_force(self, v: float, x: float = 0.0) -> float:
        """Quasi-static force at constant stroke velocity v (m/s) and stroke x (m),
        tension positive, N, for every mode (``hydraulics.steady_force`` for the
        hydraulic modes, the force law for the algebraic ones)."""
        if self.hydraulic:
            return hy.steady_force(self.constants, v, x)
        return float(self.curve(v)[0])

    def static_force(self) -> float:
        if self.hydraulic:
            return hy.force(self.constants, hy.static_state(self.constants))
        return self.curve(0.0)[0]

    def pressures(self, w):
        """Chamber and reservoir pressures, Pa (a cavity is at vapour pressure)."""
        if not self.hydraulic:
            return NAN, NAN, NAN
        p_vap = self.params.vapour_pressure_Pa
        return max(w[hy.W_PC], p_vap), max(w[hy.W_PR], p_vap), w[hy.W_PA]

    def cavitating(self, w) -> bool:
        return self.hydraulic and bool(w[hy.W_CAV])


def read_table(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``vel_mps, force_N`` CSV; sorted by velocity, checked."""
    try:
        with open(path, newline='') as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f'{path}: cannot read damper table: {e.strerror}') from None
    if not rows or not {'vel_mps', 'force_N'} <= set(rows[0]):
        raise InputError(f'{path}: damper table needs columns vel_mps, force_N')
    try:
        v = np.array([float(r['vel_mps']) for r in rows])
        f = np.array([float(r['force_N']) for r in rows])
    except (TypeError, ValueError):
        raise InputError(f'{path}: damper table has a value that is not a number') from None
    if len(v) < 2 or not (np.isfinite(v).all() and np.isfinite(f).all()):
        raise InputError(f'{path}: damper table needs at least two finite rows')
    order = np.argsort(v)
    v, f = v[order], f[order]
    if np.any(np.diff(v) <= 0):
        raise InputError(f'{path}: damper table has repeated velocities')
    return v, f


def make_damper(p: DamperParams, mode: str | None = None, base_dir: Path | None = None):
    """The damper model for ``p.mode`` (or ``mode``)."""
    mode = mode or p.mode
    if mode in HYDRAULIC_MODES:
        h = p.passive_hydraulic() if mode == 'passive' else p.hydraulic
        # 2 % of each chamber is left when the damper is taken to bottom out.
        travel = (-0.98 * h.compression_chamber_length_m, 0.98 * h.rebound_chamber_length_m)
        return Damper(mode, HYDRAULIC, carr=h.constants(mode), params=h, travel=travel)
    if mode == 'linear':
        q = p.linear
        return Damper(mode, LINEAR, a=(q.c_rebound_Ns_per_m, q.c_compression_Ns_per_m,
                                       q.static_force_N), params=q)
    if mode == 'piecewise':
        q = p.piecewise
        return Damper(mode, PIECEWISE, a=(q.static_force_N, *q.rebound_knees_mps,
                                          *q.rebound_slopes_Ns_per_m, *q.compression_knees_mps,
                                          *q.compression_slopes_Ns_per_m), params=q)
    if mode == 'table':
        if not p.table.path:
            raise InputError('damper.table.path: is required for the table damper (a CSV '
                             'with columns vel_mps, force_N)')
        path = Path(p.table.path)
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        return Damper(mode, TABLE, table=read_table(path), params=p.table)
    raise ValueError(f'unknown damper mode {mode!r}')


def run_stroke(damper, x: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """Drive a damper through a prescribed stroke history (an ideal dyno).

    Args:
      damper: any damper of this module.
      x: stroke at times ``k dt``, m; the damper starts at rest at ``x[0]``.
      dt: step, s.

    Returns:
      arrays, one value per sample: ``force_N``, ``vel_mps`` (of the step
      ending at the sample), ``p_comp_Pa``, ``p_reb_Pa``, ``p_res_Pa``,
      ``cavitating``.
    """
    n = len(x)
    out = {k: np.empty(n) for k in ('force_N', 'vel_mps', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa')}
    cav = np.zeros(n, dtype=bool)
    x = np.asarray(x, dtype=float)
    state = damper.new_state(x[0])
    v = np.diff(x, prepend=x[0]) / dt
    for k in range(n):
        x0 = x[k - 1] if k else x[0]
        out['force_N'][k] = damper.step(state, x0, x[k], v[k], dt)[0]
        out['p_comp_Pa'][k], out['p_reb_Pa'][k], out['p_res_Pa'][k] = damper.pressures(state)
        cav[k] = damper.cavitating(state)
    out['vel_mps'] = v
    out['cavitating'] = cav
    return out
