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
import ctypes
from pathlib import Path

import numpy as np

from ..errors import InputError
from . import _core
from . import hydraulics as hy
from .damper_params import HYDRAULIC_MODES, MODES, DamperParams

NAN = float('nan')

HYDRAULIC, LINEAR, PIECEWISE, TABLE = _core.HYDRAULIC, _core.LINEAR, _core.PIECEWISE, _core.TABLE


def _law(kind: int, a, v: float) -> tuple[float, float]:
    """(F, dF/dv) of an algebraic force law of the C core."""
    record = np.zeros(1, dtype=_core.DAMPER)
    record[0]['kind'] = kind
    a = np.asarray(a, dtype=float)
    record[0]['a'][:len(a)] = a
    w, out = np.zeros(hy.WORKSPACE), _core.doubles(3)
    _core.lib.dssa_damper_step_out(record.ctypes.data, _core.ptr(w), 0.0, 0.0, v, 1.0, out)
    return out[0], out[2]


def linear_force(a, v):
    """a = (c_rebound, c_compression, F0): F = F0 + c v, and dF/dv."""
    return _law(LINEAR, a, v)


def piecewise_force(a, v):
    """a = (F0, knee1_r, knee2_r, s1_r, s2_r, s3_r, knee1_c, knee2_c, s1_c, s2_c, s3_c).

    Continuous, three slopes per direction through (0, F0) (seed Fig. 9A).
    """
    return _law(PIECEWISE, a, v)


class Damper:
    """Any damper mode: the C core's ``dssa_damper`` record and what it came from.

    ``record`` is a one-element array of dtype ``_core.DAMPER`` that the core
    steps (``dssa_damper_step``); a table damper's velocities and forces are
    kept alive beside it.
    """

    def __init__(self, mode: str, kind: int, *, carr=None, a=(), table=((0.0, 1.0), (0.0, 0.0)),
                 params=None, travel=(-np.inf, np.inf), source: DamperParams | None = None):
        self.mode = mode
        self.kind = kind
        self.hydraulic = kind == HYDRAULIC
        self.params = params
        self.source = source
        self.constants = carr if carr is not None else hy.zero_constants()
        self.a = np.asarray(a, dtype=float) if len(a) else np.zeros(1)
        self.tv, self.tf = (np.ascontiguousarray(t, dtype=float) for t in table)
        self.travel = travel
        self.record = np.zeros(1, dtype=_core.DAMPER)
        r = self.record[0]
        r['kind'] = kind
        r['h'] = self.constants[0]
        r['a'][:len(self.a)] = self.a
        r['ntable'] = len(self.tv)
        r['tv'], r['tf'] = self.tv.ctypes.data, self.tf.ctypes.data

    def new_state(self, x: float = 0.0) -> np.ndarray:
        """At rest at stroke x (for the hydraulic model: the gas has taken up
        the rod volume).  The algebraic dampers get an unused workspace."""
        w = np.empty(hy.WORKSPACE)
        _core.lib.dssa_rest_state(self.record.ctypes.data, _core.ptr(w), x)
        return w

    def step(self, w, x0, x1, v, dt):
        """Commit the step x0 -> x1 (workspace ``w`` in place) and predict the next:
        (force now, predicted force, its derivative in v)."""
        out = _core.doubles(3)
        if w.dtype != np.float64 or not w.flags.c_contiguous or w.size < hy.WORKSPACE:
            raise TypeError('the workspace must be new_state()\'s array')
        ok = _core.lib.dssa_damper_step_out(self.record.ctypes.data, _core.ptr(w), x0, x1, v,
                                            dt, out)
        if not ok:
            raise FloatingPointError(
                f'hydraulic pressure solve did not converge (stroke {x1:.4g} m, '
                f'velocity {v:.4g} m/s)')
        return out[0], out[1], out[2]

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
        return Damper(mode, HYDRAULIC, carr=h.constants(mode), params=h, travel=travel,
                      source=p)
    if mode == 'linear':
        q = p.linear
        return Damper(mode, LINEAR, a=(q.c_rebound_Ns_per_m, q.c_compression_Ns_per_m,
                                       q.static_force_N), params=q, source=p)
    if mode == 'piecewise':
        q = p.piecewise
        return Damper(mode, PIECEWISE, a=(q.static_force_N, *q.rebound_knees_mps,
                                          *q.rebound_slopes_Ns_per_m, *q.compression_knees_mps,
                                          *q.compression_slopes_Ns_per_m), params=q, source=p)
    if mode == 'table':
        if not p.table.path:
            raise InputError('damper.table.path: is required for the table damper (a CSV '
                             'with columns vel_mps, force_N)')
        path = Path(p.table.path)
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        return Damper(mode, TABLE, table=read_table(path), params=p.table, source=p)
    raise InputError(f'damper.mode = {mode!r} is not a damper mode ({", ".join(MODES)})')


def data_range(damper: Damper, velocity_range_mps: tuple[float, float] | None = None
               ) -> tuple[float, float] | None:
    """The stroke velocities (m/s, most negative, most positive) that a damper's
    force law was made from: a table damper's first and last row, else
    ``velocity_range_mps`` (a fit's data, ``fit.json``'s
    ``data.velocity_range_mps``); None where neither is known."""
    if damper.kind == TABLE:
        return float(damper.tv[0]), float(damper.tv[-1])
    if velocity_range_mps is None:
        return None
    lo, hi = (float(x) for x in velocity_range_mps)
    return lo, hi


def extrapolation_note(damper: Damper, speed_max_mps: float,
                       velocity_range_mps: tuple[float, float] | None = None) -> str | None:
    """A note when a run's largest stroke speed ``speed_max_mps`` = max |v| (m/s)
    went beyond the velocities the damper's force was made from
    (``data_range``): there its force is extrapolated (a table with its end
    slopes, a fitted law with its last slopes).  None when it stayed within
    ``min(-v_lo, v_hi)`` (both directions' data reach it) or the range is
    unknown."""
    rng = data_range(damper, velocity_range_mps)
    if rng is None or not np.isfinite(speed_max_mps):
        return None
    lo, hi = rng
    reach = min(-lo, hi)
    if abs(speed_max_mps) <= reach * (1 + 1e-9):
        return None
    what = f'the {damper.mode} damper' + ("'s table" if damper.kind == TABLE else "'s data")
    return (f'the stroke speed reached {abs(speed_max_mps):.3g} m/s, beyond {what} '
            f'({lo:.3g} to {hi:.3g} m/s): its force there is extrapolated')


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

    Raises:
      FloatingPointError: if a pressure solve did not converge.
    """
    x = np.ascontiguousarray(x, dtype=float)
    n = len(x)
    out = {k: np.empty(n) for k in ('force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa')}
    cav = np.zeros(n)
    done = ctypes.c_int64(0)
    ok = _core.lib.dssa_drive_stroke(damper.record.ctypes.data, _core.ptr(x), n, dt,
                                     *(_core.ptr(out[k]) for k in ('force_N', 'p_comp_Pa',
                                                                    'p_reb_Pa', 'p_res_Pa')),
                                     _core.ptr(cav), ctypes.byref(done))
    if not ok:
        k = done.value - 1
        raise FloatingPointError(f'hydraulic pressure solve did not converge (stroke '
                                 f'{x[k]:.4g} m, sample {k})')
    out['vel_mps'] = np.diff(x, prepend=x[0]) / dt if n else np.empty(0)
    out['cavitating'] = cav > 0.5
    return out
