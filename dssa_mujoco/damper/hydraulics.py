"""Hydraulic model of the displacement-sensitive twin-tube shock absorber.

Lee & Moon's fluid-flow model (seed sections II.A-E), in corrected form.

Geometry and signs
------------------
Stroke ``x`` (m) is positive in extension (rebound), measured from the static
ride position.  The rebound chamber lies above the piston, on the rod side;
the compression chamber below it; the reservoir surrounds the cylinder and
holds oil and a gas pocket::

    V_r(x) = A_r (L_r - x),   V_c(x) = A_p (L_c + x),   A_r = A_p - A_rod

State
-----
Absolute pressures ``(p_c, p_r, p_a)`` of the compression chamber, the rebound
chamber and the reservoir gas (Pa).  The gas volume follows from ``p_a``
through the polytropic law ``p_a V_g^n = p_a0 V_g0^n`` (n = 1: isothermal,
seed eq. 21).

Continuity
----------
Oil density follows ``rho(p) = rho0 exp((p - p_ref) / K)`` with an effective
bulk modulus K (oil, entrained air and tube compliance together).  The valve
laws give volume flows; the oil content they carry (mass over rho0) is the
volume flow times the density ratio ``e = rho / rho0`` of the oil that flows,
that of the chamber it leaves (``content_flow``)::

    F_p = e_up Q_p,   F_b = e_up Q_b

where ``Q_p`` is the piston-valve flow from the rebound to the compression
chamber and ``Q_b`` the body-valve flow from the reservoir to the
compression chamber (both signed).  The oil content ``V e(p)`` of each
chamber obeys::

    d/dt [V_c e(p_c)] = F_p + F_b          (seed eqs. 1-2)
    d/dt [V_r e(p_r)] = -F_p               (seed eqs. 3-4)
    d/dt  V_g         = F_b                (seed eq. 22)

For small ``p / K`` this is the seed's ``(V/K) dp/dt = Q_in - dV/dt``;
written on the content it conserves oil exactly in discrete time, and with
the upstream density the steady constant-velocity force does not depend on
K (in rebound the piston passes exactly ``A_r v`` of rebound-chamber oil).

Valves
------
Both valve assemblies have the seed's structure (``valves`` module).  In its
main direction (piston: rebound, eqs. 13-15; body: compression, eqs. 10-12)
the flow passes the assembly's port restriction to the node in front of the
valve disc, where it divides between the bleed orifice and the blow-off
valve (``shared_port_flow``).  In the other direction the bleed flows back
through the same port, in series, in parallel with the check valve
(piston: intake, eq. 7; body: suction, eq. 19) and its own port.  The
displacement-sensitive orifice (eqs. 8, 9, 16) bypasses the piston in both
directions.

Force
-----
The force of the damper on the body through its rod, positive in tension::

    F = (p_r - p_atm) A_r - (p_c - p_atm) A_p + F_fric(v)           (eq. 24)

which at rest is the gas force ``-(p_a - p_atm) A_rod`` pushing the rod out.

Integration
-----------
Backward Euler over the step, solved by Newton's method.  The Jacobian is a
positive diagonal (compliances) plus ``dt`` times the upwinded valve
conductances (a graph Laplacian up to the ``dp / K`` density factors), and
has arrow structure (no rebound-reservoir coupling): the 3x3 system is
solved in closed form.

Implementation
--------------
The kernels are those of the C core (``_native/dssa_core.c``), the one
implementation of the hydraulic step, which the engine plugin steps inside
MuJoCo; these are their Python entry points.  Their constants are one record
of the structured dtype ``CONSTANTS`` (the C struct ``dssa_hydraulic``, built
by ``HydraulicParams.constants``), passed as a one-element array.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _core
from ._core import CONSTANTS

DS_CLOSED, DS_STROKE, DS_OPEN = 0, 1, 2

_lib = _core.lib


class State(NamedTuple):
    """Absolute pressures, Pa."""

    p_comp: float
    p_reb: float
    p_res: float


def _c(carr):
    """A constants record (a one-element ``CONSTANTS`` array, or one record of
    it) as a C pointer argument that keeps it alive through the call."""
    if isinstance(carr, np.void) and carr.dtype == CONSTANTS:
        carr = np.array([carr], dtype=CONSTANTS)
    if not (isinstance(carr, np.ndarray) and carr.dtype == CONSTANTS and carr.flags.c_contiguous):
        raise TypeError('hydraulic constants must be a one-element array of dtype CONSTANTS '
                        '(HydraulicParams.constants)')
    return carr.ctypes


def _call(name: str, n: int, *args) -> tuple:
    out = _core.doubles(n)
    getattr(_lib, name)(*args, out)
    return tuple(out)


def ds_area(carr, x):
    """Displacement-sensitive orifice area (m^2) and dA/dx at stroke x."""
    return _call('dssa_ds_area', 2, _c(carr), x)


def ds_areas(carr, x: np.ndarray) -> np.ndarray:
    """The orifice area (m^2) at each stroke of the array x."""
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty(len(x))
    _lib.dssa_ds_area_many(_c(carr), _core.ptr(x), len(x), _core.ptr(out))
    return out


def piston_flow(carr, dp, x, s_guess=-1.0):
    """Piston valve plus orifice flow from the rebound to the compression chamber.

    ``dp = p_r - p_c``; ``s_guess``: a guess of the pressure drop across the
    blow-off in rebound (``valves.shared_port_flow``).  Returns
    (Q, dQ/d(dp), dQ/dx, that drop or -1).
    """
    return _call('dssa_piston_flow', 4, _c(carr), dp, x, s_guess)


def body_flow(carr, dp, s_guess=-1.0):
    """Body valve flow from the reservoir to the compression chamber.

    ``dp = p_a - p_c``.  Returns (Q, dQ/d(dp), the blow-off's drop or -1).
    """
    return _call('dssa_body_flow', 3, _c(carr), dp, s_guess)


def density_ratio(carr, p):
    """Oil content per chamber volume, e(p) = rho(p) / rho0, and de/dp.

    ``exp((p - p_ref) / K)`` above the vapour pressure; below it, a steep
    linear continuation that stands for the vapour cavity (cavitation): the
    content falls by 1e-4 of the chamber per Pa, so a cavity of 10 % of the
    chamber sits only 1 kPa below the vapour pressure, whatever K.
    """
    return _call('dssa_density_ratio', 2, _c(carr), p)


def oil_density_ratio(carr, p):
    """e(p) of the liquid oil that leaves a chamber at pressure p, and de/dp.

    The oil in a cavitating chamber is liquid at the vapour pressure.
    """
    return _call('dssa_oil_density_ratio', 2, _c(carr), p)


def gas_volume(carr, p_a):
    """Gas volume at reservoir pressure p_a, m^3 (polytropic law)."""
    return _lib.dssa_gas_volume(_c(carr), p_a)


def chamber_volumes(carr, x):
    """(V_c, V_r) at stroke x, m^3."""
    c = carr[0] if isinstance(carr, np.ndarray) else carr
    return float(c['a_p'] * (c['l_c'] + x)), float(c['a_r'] * (c['l_r'] - x))


def friction(carr, v):
    """Seal friction, tension positive: F_c tanh(v / v_s) + c_v v, and dF/dv."""
    return _call('dssa_friction', 2, _c(carr), v)


def rod_force(carr, p_c, p_r, v):
    """Rod force, tension positive, N (eq. 24 with gauge pressures + friction).

    A cavitating chamber (p below the vapour pressure) pushes with p_vap.
    """
    return _lib.dssa_rod_force(_c(carr), p_c, p_r, v)


def implicit_step(carr, pc0, pr0, pa0, x0, x1, dt, gc, gr, ga, sp=-1.0, sb=-1.0):
    """Advance the pressures over a step in which the stroke goes x0 -> x1.

    Backward Euler on the oil contents (module docstring), Newton's method
    from the guess ``(gc, gr, ga)`` with backtracking on the residual norm;
    ``sp, sb`` guess the blow-off valves' pressure drops (-1: none).

    Returns:
      ``(p_c, p_r, p_a, dpc_dx1, dpr_dx1, dpa_dx1, iterations, converged,
      sp, sb)``;
      the sensitivities of the new pressures to the end-of-step stroke couple
      the damper implicitly into the mechanical integrator.  A chamber
      pressure below the vapour pressure means a cavity (``density_ratio``);
      the state keeps it so that oil stays conserved, and everything
      reported (force, pressures) uses ``max(p, p_vap)``.
    """
    r = _call('dssa_implicit_step', 10, _c(carr), pc0, pr0, pa0, x0, x1, dt, gc, gr, ga, sp,
              sb)
    return (*r[:6], int(r[6]), bool(r[7]), r[8], r[9])


# Layout of the workspace of ``coupled_step`` (dssa_core.h, DSSA_W_*).
W_PC, W_PR, W_PA, W_FORCE, W_F_PRED, W_TANGENT, W_CAV = range(7)
W_PRED, W_SENS, W_X_PRED, W_STATUS, W_NODE = 7, 10, 13, 14, 15
W_M = 21    # the committed oil contents m_c, m_r (m^3 at reference density) and gas volume V_g
WORKSPACE = _core.WORKSPACE


def _workspace(w) -> np.ndarray:
    if not (isinstance(w, np.ndarray) and w.dtype == np.float64 and w.flags.c_contiguous
            and w.size >= WORKSPACE):
        raise TypeError(f'a workspace is a contiguous float64 array of {WORKSPACE} values '
                        '(new_workspace)')
    return w


def coupled_step(carr, w, x0, x1, v, dt):
    """Commit the step x0 -> x1 and predict the next one, in place on ``w``.

    The workspace ``w`` (``WORKSPACE`` floats, layout ``W_*``) holds the
    committed pressures and oil contents (``W_M``: m_c, m_r, V_g), the last
    prediction with its sensitivities to the stroke, and the blow-offs' last
    nodes (the start of their next solve).  This call

    1. integrates over the step just taken, to x1, from the committed
       contents (which stand for x0): Newton starting from the last
       prediction moved along its sensitivities; the contents follow the
       balances, so the oil is conserved exactly;
    2. records the rod force at the new state at stroke velocity v;
    3. predicts the next step, x1 -> x1 + v dt: its rod force and the
       derivative of that force with respect to v.

    ``w[W_STATUS]`` is 0 on success, 1 if a Newton solve failed.
    """
    _lib.dssa_coupled_step(_c(carr), _core.ptr(_workspace(w)), x0, x1, v, dt)


def drive_stroke(carr, w, x, dt, force):
    """Drive the damper through the stroke samples x (step dt), in place.

    ``w``: a workspace at rest at ``x[0]`` (``new_workspace``); ``force``
    receives the rod force at each sample, the velocity of each step being
    its backward difference.  Returns False if a pressure solve failed.
    """
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty(len(x))
    ok = _lib.dssa_drive_hydraulic(_c(carr), _core.ptr(_workspace(w)), _core.ptr(x), len(x),
                                   dt, _core.ptr(out))
    force[:] = out
    return bool(ok)


def static_pressure(carr, x: float = 0.0) -> float:
    """Pressure at rest at stroke x: the gas has followed the rod volume."""
    c = carr[0]
    return float(c['p_g0'] * (c['v_g0'] / (c['v_g0'] + c['a_rod'] * x)) ** c['n_gas'])


def new_workspace(carr, x: float = 0.0) -> np.ndarray:
    """Workspace at rest at stroke x, every pressure at the gas pressure
    (``static_pressure``), the contents theirs (the C core's rest state)."""
    _c(carr)                                     # a constants record, or TypeError
    record = np.zeros(1, dtype=_core.DAMPER)
    record[0]['kind'] = _core.HYDRAULIC
    record[0]['h'] = np.asarray(carr).reshape(-1)[0]
    w = np.zeros(WORKSPACE)
    _lib.dssa_rest_state(record.ctypes.data, _core.ptr(w), x)
    return w


def static_state(carr) -> State:
    """Pressures at rest at x = 0: all equal to the gas precharge."""
    p0 = float(carr[0]['p_g0'])
    return State(p0, p0, p0)


def force(carr, s: State, v: float = 0.0) -> float:
    """Rod force at state s and stroke velocity v, tension positive, N."""
    return float(rod_force(carr, s[0], s[1], v))


def step(carr, s: State, x0: float, x1: float, dt: float) -> State:
    """One backward-Euler step from state s, stroke x0 -> x1 (Python API).

    Raises:
      FloatingPointError: if Newton's method does not converge.
    """
    pc, pr, pa, _, _, _, it, ok, _, _ = implicit_step(carr, s[0], s[1], s[2], x0, x1, dt,
                                                s[0], s[1], s[2])
    if not ok:
        raise FloatingPointError(f'hydraulic Newton solve did not converge in {it} '
                                 f'iterations (x = {x1:.6g} m, dt = {dt:.3g} s)')
    return State(pc, pr, pa)


def fluid_content(carr, s: State, x: float) -> float:
    """Oil in the cylinder at reference density minus the gas volume, m^3.

    The reservoir's oil is its fixed total volume minus the gas volume, so
    this sum changes only if oil is created or lost: the model's conserved
    quantity (up to the constant reservoir volume).
    """
    v_c, v_r = chamber_volumes(carr, x)
    return (v_c * density_ratio(carr, s[0])[0] + v_r * density_ratio(carr, s[1])[0]
            - gas_volume(carr, s[2]))


def steady_state(carr, v: float, x: float = 0.0) -> State:
    """Quasi-static pressures at stroke velocity v and stroke x.

    The pressures the time-domain model settles at under a constant stroke
    velocity, with the chamber volumes taken as those at x.  The reservoir
    gas has taken up the oil the cylinder gained since rest at x = 0,
    ``V_g = V_g0 + [V_c e(p_c) + V_r e(p_r)](x) - [V_c e + V_r e](rest)``
    (``V_g0 + A_rod x`` for incompressible oil); with the
    content flows of the module docstring (each carrying the density of the
    chamber it leaves, ``e_up``) and constant pressures, the balances are::

        rebound chamber:      F_p = A_r v e(p_r)
        compression chamber:  F_p + F_b = A_p v e(p_c)

    with ``F_p = e_up Q_p(p_r - p_c, x)``, ``F_b = e_up Q_b(p_a - p_c)``.
    A chamber cannot sit below the vapour pressure: if the balances put it
    there, it cavitates, sits at ``p_vap``, and its own balance is dropped
    (the vapour cavity takes the volume the valves do not deliver); the other
    chamber's balance then fixes the remaining pressure.  (The reservoir
    pressure then depends on how long the cavity has grown; it is given as
    for full chambers, and the force does not depend on it.)  Each valve law is
    inverted for its pressure drop (a monotone one-dimensional root); the
    densities are found by fixed-point iteration (they differ from the
    reference by ``dp / K``).  The C core solves it (``dssa_steady_state``,
    Brent's method on each valve law as SciPy's ``brentq``).
    """
    return State(*_call('dssa_steady_state', 3, _c(carr), v, x))


def steady_force(carr, v: float, x: float = 0.0) -> float:
    """Quasi-static rod force at stroke velocity v and stroke x, N."""
    return force(carr, steady_state(carr, v, x), v)


def zero_constants() -> np.ndarray:
    """A placeholder constants record for dampers without hydraulics."""
    return np.zeros(1, dtype=CONSTANTS)
