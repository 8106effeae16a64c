"""Damper models behind one interface.

The mechanical simulation and the dyno drive every damper the same way, one
step at a time, with the damper's state passed explicitly (``None`` for the
algebraic models, a small float workspace for the hydraulic one):

``state = damper.new_state()``
    at rest at the static ride position.
``force, f_next, df_dv = damper.step(state, x0, x1, v, dt)``
    the stroke went ``x0 -> x1`` over the last step and its velocity is now
    ``v``.  Commits that step (updating ``state`` in place), returns the rod
    force now, and the predicted force over the coming step if the stroke
    velocity over it is ``v``, with its derivative with respect to ``v``: the
    simulation applies ``f_next + df_dv (v_new - v)`` so that the damper is
    integrated implicitly together with the mechanics.

Forces are tension positive (``F v >= 0`` for a dissipative damper), strokes
and velocities positive in extension: see the interface document.
"""

from __future__ import annotations

import bisect
import csv
import math
from pathlib import Path

import numpy as np

from . import hydraulics as hy
from .damper_params import HYDRAULIC_MODES, DamperParams
from .errors import InputError

NAN = float('nan')


class HydraulicDamper:
    """The twin-tube hydraulic model in one of the modes dssa/passive/soft/hard."""

    hydraulic = True

    def __init__(self, params, mode: str = 'dssa'):
        self.mode = mode
        self.params = params
        self.constants = params.constants(mode)

    def new_state(self, x: float = 0.0) -> np.ndarray:
        """At rest at stroke x (the gas has taken up the rod volume)."""
        return hy.new_workspace(self.constants, x)

    def static_force(self) -> float:
        return hy.force(self.constants, hy.static_state(self.constants))

    def step(self, w, x0, x1, v, dt):
        hy.coupled_step(self.constants, w, x0, x1, v, dt)
        if w[hy.W_STATUS]:
            raise FloatingPointError(
                f'hydraulic pressure solve did not converge (stroke {x1:.4g} m, '
                f'velocity {v:.4g} m/s)')
        return w[hy.W_FORCE], w[hy.W_F_PRED], w[hy.W_TANGENT]

    def pressures(self, w):
        """Chamber and reservoir pressures, Pa (a cavity is at vapour pressure)."""
        p_vap = self.params.vapour_pressure_Pa
        return max(w[hy.W_PC], p_vap), max(w[hy.W_PR], p_vap), w[hy.W_PA]

    def cavitating(self, w) -> bool:
        return bool(w[hy.W_CAV])

    def orifice_area(self, x):
        return hy.orifice_area(self.constants, x)


class AlgebraicDamper:
    """A damper whose force is a function of stroke velocity alone."""

    hydraulic = False

    def __init__(self, mode: str, curve):
        self.mode = mode
        self.curve = curve

    def new_state(self, x: float = 0.0):
        return None

    def static_force(self) -> float:
        return self.curve(0.0)[0]

    def step(self, state, x0, x1, v, dt):
        f, df = self.curve(v)
        return f, f, df

    def pressures(self, state):
        return NAN, NAN, NAN

    def cavitating(self, state) -> bool:
        return False

    def orifice_area(self, x):
        return NAN


def linear_curve(c_rebound: float, c_compression: float, f0: float = 0.0):
    """F = F0 + c_r v for v > 0, F0 + c_c v otherwise; returns (F, dF/dv)."""
    def curve(v):
        c = c_rebound if v > 0.0 else c_compression
        return f0 + c * v, c
    return curve


def piecewise_curve(knees_r, slopes_r, knees_c, slopes_c, f0: float = 0.0):
    """Continuous three-slope curve per direction through (0, F0) (Fig. 9A)."""
    def table(knees, slopes):
        vs = [0.0, *knees]
        fs = [0.0]
        for i in range(1, len(vs)):
            fs.append(fs[-1] + slopes[i - 1] * (vs[i] - vs[i - 1]))
        return vs, fs

    vr, fr = table(knees_r, slopes_r)
    vc, fc = table(knees_c, slopes_c)

    def curve(v):
        vs, fs, slopes, sign = (vr, fr, slopes_r, 1.0) if v > 0.0 else (vc, fc, slopes_c, -1.0)
        s = abs(v)
        i = 2 if s >= vs[2] else (1 if s >= vs[1] else 0)
        return f0 + sign * (fs[i] + slopes[i] * (s - vs[i])), slopes[i]
    return curve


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


def table_curve(v_tab: np.ndarray, f_tab: np.ndarray):
    """Linear interpolation with the end slopes carried on outside the table."""
    v_tab = [float(x) for x in v_tab]
    f_tab = [float(x) for x in f_tab]

    def curve(v):
        i = min(max(bisect.bisect_right(v_tab, v) - 1, 0), len(v_tab) - 2)
        slope = (f_tab[i + 1] - f_tab[i]) / (v_tab[i + 1] - v_tab[i])
        return f_tab[i] + slope * (v - v_tab[i]), slope
    return curve


def make_damper(p: DamperParams, mode: str | None = None, base_dir: Path | None = None):
    """The damper model for ``p.mode`` (or ``mode``)."""
    mode = mode or p.mode
    if mode in HYDRAULIC_MODES:
        return HydraulicDamper(p.hydraulic, mode)
    if mode == 'linear':
        return AlgebraicDamper(mode, linear_curve(p.linear.c_rebound_Ns_per_m,
                                                  p.linear.c_compression_Ns_per_m,
                                                  p.linear.static_force_N))
    if mode == 'piecewise':
        q = p.piecewise
        return AlgebraicDamper(mode, piecewise_curve(
            q.rebound_knees_mps, q.rebound_slopes_Ns_per_m,
            q.compression_knees_mps, q.compression_slopes_Ns_per_m, q.static_force_N))
    if mode == 'table':
        path = Path(p.table.path)
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        return AlgebraicDamper(mode, table_curve(*read_table(path)))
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
