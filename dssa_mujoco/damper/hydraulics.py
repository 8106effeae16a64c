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
The kernels are scalar functions compiled with numba (``_jit``).  Their
constants are one record of the structured dtype ``CONSTANTS`` (built by
``HydraulicParams.constants``), passed as a one-element array, because numba
unboxes arrays a hundred times faster than named tuples.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._jit import jit
from .valves import ds_orifice_area, orifice_flow, shared_port_flow, valve_flow

_VALVE = ('f8', 5)   # see valves.P_CR ... valves.R_FULL

CONSTANTS = np.dtype([
    ('a_p', 'f8'),               # piston area, m^2
    ('a_r', 'f8'),               # annular rebound-side area A_p - A_rod, m^2
    ('a_rod', 'f8'),             # rod area, m^2
    ('l_c', 'f8'),               # compression chamber length at x = 0, m
    ('l_r', 'f8'),               # rebound chamber length at x = 0, m
    ('bulk', 'f8'),              # effective bulk modulus K, Pa
    ('p_ref', 'f8'),             # reference pressure of the density law, Pa
    ('dp_t', 'f8'),              # laminar-turbulent transition pressure, Pa
    ('p_vap', 'f8'),             # vapour pressure (cavitation floor), Pa
    ('p_atm', 'f8'),             # atmospheric pressure, Pa
    ('p_g0', 'f8'),              # gas precharge at x = 0, Pa
    ('v_g0', 'f8'),              # gas volume at x = 0, m^3
    ('n_gas', 'f8'),             # polytropic index
    ('cd_k', 'f8'),              # Cd sqrt(2 / rho), m/s per sqrt(Pa)
    ('piston_bleed', 'f8'),      # Cd A_eff sqrt(2/rho) of the piston bleed path
    ('piston_bleed_orifice', 'f8'),  # Cd A_pb sqrt(2/rho) of the bleed orifice alone
    ('piston_port', 'f8'),       # rho/(2 Cd^2 A_d1^2) of the shared rebound port
    ('piston_open_dp', 'f8'),    # p_r - p_c at which the blow-off cracks, Pa
    ('piston_rebound', _VALVE),  # blow-off valve law (opens for p_r > p_c)
    ('piston_compression', _VALVE),  # intake valve law (opens for p_c > p_r)
    ('body_bleed', 'f8'),        # Cd A_eff sqrt(2/rho) of the body bleed path
    ('body_bleed_orifice', 'f8'),    # Cd A_bb sqrt(2/rho) of the bleed orifice alone
    ('body_port', 'f8'),         # rho/(2 Cd^2 A_d3^2) of the shared compression port
    ('body_open_dp', 'f8'),      # p_c - p_a at which the body blow-off cracks, Pa
    ('body_rebound', _VALVE),    # suction valve law (opens for p_a > p_c)
    ('body_compression', _VALVE),    # body blow-off law (opens for p_c > p_a)
    ('ds_mode', 'i8'),           # DS_CLOSED, DS_STROKE or DS_OPEN
    ('ds_wh', 'f8'),             # orifice full area w h, m^2
    ('ds_center', 'f8'),         # orifice zone centre, m of stroke
    ('ds_z1', 'f8'),             # soft half length z1, m
    ('ds_z2', 'f8'),             # taper length z2, m
    ('f_coulomb', 'f8'),         # Coulomb friction, N
    ('c_viscous', 'f8'),         # viscous friction, N s/m
    ('v_smooth', 'f8'),          # friction smoothing velocity, m/s
])

DS_CLOSED, DS_STROKE, DS_OPEN = 0, 1, 2


class State(NamedTuple):
    """Absolute pressures, Pa."""

    p_comp: float
    p_reb: float
    p_res: float


@jit
def ds_area(c, x):
    """Displacement-sensitive orifice area (m^2) and dA/dx at stroke x."""
    if c.ds_mode == DS_STROKE:
        return ds_orifice_area(x, c.ds_wh, c.ds_center, c.ds_z1, c.ds_z2)
    if c.ds_mode == DS_OPEN:
        return c.ds_wh, 0.0
    return 0.0, 0.0


@jit
def piston_flow(c, dp, x, s_guess=-1.0):
    """Piston valve plus orifice flow from the rebound to the compression chamber.

    ``dp = p_r - p_c``; ``s_guess``: a guess of the pressure drop across the
    blow-off in rebound (``valves.shared_port_flow``).  Returns
    (Q, dQ/d(dp), dQ/dx, that drop or -1).
    """
    if dp > 0.0:   # rebound: port, then bleed and blow-off (seed eqs. 13-15)
        q, g, s = shared_port_flow(dp, c.piston_port, c.piston_bleed_orifice,
                                   c.piston_rebound, c.dp_t, c.piston_open_dp, c.piston_bleed,
                                   s_guess)
    else:          # compression: bleed + port (eq. 6) and intake + its port (eq. 7)
        q, g = orifice_flow(dp, c.piston_bleed, c.dp_t)
        qv, gv = valve_flow(-dp, c.piston_compression)
        q, g, s = q - qv, g + gv, -1.0
    area, darea = ds_area(c, x)
    if area > 0.0 or darea != 0.0:
        f, df = orifice_flow(dp, c.cd_k, c.dp_t)
        return q + area * f, g + area * df, darea * f, s
    return q, g, 0.0, s


@jit
def body_flow(c, dp, s_guess=-1.0):
    """Body valve flow from the reservoir to the compression chamber.

    ``dp = p_a - p_c``.  Returns (Q, dQ/d(dp), the blow-off's drop or -1).
    """
    if dp < 0.0:   # compression: port, then bleed and blow-off (seed eqs. 10-12)
        q, g, s = shared_port_flow(-dp, c.body_port, c.body_bleed_orifice, c.body_compression,
                                   c.dp_t, c.body_open_dp, c.body_bleed, s_guess)
        return -q, g, s
    q, g = orifice_flow(dp, c.body_bleed, c.dp_t)   # rebound: eqs. 18 and 19
    qv, gv = valve_flow(dp, c.body_rebound)
    return q + qv, g + gv, -1.0


# Below the vapour pressure a chamber holds vapour as well as oil: its
# content per chamber volume falls by this much per Pa, so a cavity of 10 %
# of the chamber sits only 1 kPa below the vapour pressure, whatever K.
CAVITY_COMPLIANCE_PER_PA = 1e-4


@jit
def density_ratio(c, p):
    """Oil content per chamber volume, e(p) = rho(p) / rho0, and de/dp.

    ``exp((p - p_ref) / K)`` above the vapour pressure; below it, a steep
    linear continuation that stands for the vapour cavity (cavitation).
    """
    if p >= c.p_vap:
        e = math.exp((p - c.p_ref) / c.bulk)
        return e, e / c.bulk
    e_v = math.exp((c.p_vap - c.p_ref) / c.bulk)
    slope = e_v * CAVITY_COMPLIANCE_PER_PA
    return e_v + (p - c.p_vap) * slope, slope


@jit
def gas_volume(c, p_a):
    """Gas volume at reservoir pressure p_a, m^3 (polytropic law)."""
    return c.v_g0 * (c.p_g0 / p_a) ** (1.0 / c.n_gas)


@jit
def chamber_volumes(c, x):
    """(V_c, V_r) at stroke x, m^3."""
    return c.a_p * (c.l_c + x), c.a_r * (c.l_r - x)


@jit
def friction(c, v):
    """Seal friction, tension positive: F_c tanh(v / v_s) + c_v v, and dF/dv."""
    if c.f_coulomb == 0.0:
        return c.c_viscous * v, c.c_viscous
    t = math.tanh(v / c.v_smooth)
    return (c.f_coulomb * t + c.c_viscous * v,
            c.f_coulomb * (1.0 - t * t) / c.v_smooth + c.c_viscous)


@jit
def rod_force(c, p_c, p_r, v):
    """Rod force, tension positive, N (eq. 24 with gauge pressures + friction).

    A cavitating chamber (p below the vapour pressure) pushes with p_vap.
    """
    p_c = max(p_c, c.p_vap)
    p_r = max(p_r, c.p_vap)
    return (p_r - c.p_atm) * c.a_r - (p_c - c.p_atm) * c.a_p + friction(c, v)[0]


@jit
def oil_density_ratio(c, p):
    """e(p) of the liquid oil that leaves a chamber at pressure p, and de/dp.

    The oil in a cavitating chamber is liquid at the vapour pressure.
    """
    if p >= c.p_vap:
        e = math.exp((p - c.p_ref) / c.bulk)
        return e, e / c.bulk
    return math.exp((c.p_vap - c.p_ref) / c.bulk), 0.0


@jit
def content_flow(q, g, e_from, de_from, e_to, de_to):
    """Oil-content flow ``e_up Q`` of a volume flow Q from one chamber to another.

    ``q, g``: the volume flow (positive from ``from`` to ``to``) and its
    derivative with respect to ``p_from - p_to``; ``e, de``: each chamber's
    ``oil_density_ratio``.  The flow carries the density of the chamber it
    leaves.  Returns ``(F, dF/dp_from, dF/dp_to)``.
    """
    if q >= 0.0:
        return e_from * q, de_from * q + e_from * g, -e_from * g
    return e_to * q, e_to * g, de_to * q - e_to * g


@jit
def _residual(c, pc, pr, pa, x1, dt, v_c1, v_r1, m_c0, m_r0, vg_0, sp, sb):
    qp, gp, dqx, sp = piston_flow(c, pr - pc, x1, sp)
    qb, gb, sb = body_flow(c, pa - pc, sb)
    ec, dec = density_ratio(c, pc)
    er, der = density_ratio(c, pr)
    # The oil leaving a chamber: its density, or at the vapour pressure in a cavity.
    oc, doc = (ec, dec) if pc >= c.p_vap else oil_density_ratio(c, pc)
    orr, dor = (er, der) if pr >= c.p_vap else oil_density_ratio(c, pr)
    oa, doa = oil_density_ratio(c, pa) if qb > 0.0 else (1.0, 0.0)   # only if upstream
    fp, fp_r, fp_c = content_flow(qp, gp, orr, dor, oc, doc)
    fb, fb_a, fb_c = content_flow(qb, gb, oa, doa, oc, doc)
    vg = gas_volume(c, pa)
    r_c = v_c1 * ec - m_c0 - dt * (fp + fb)
    r_r = v_r1 * er - m_r0 + dt * fp
    r_a = vg_0 - vg + dt * fb
    # The Jacobian is an arrow: rows/columns (c, r, a), no r-a coupling.
    j11 = v_c1 * dec - dt * (fp_c + fb_c)
    j12 = -dt * fp_r
    j13 = -dt * fb_a
    j21 = dt * fp_c
    j22 = v_r1 * der + dt * fp_r
    j31 = dt * fb_c
    j33 = vg / (c.n_gas * pa) + dt * fb_a
    # d(fp)/dx at fixed pressures: the upstream density times dQ/dx.
    e_up = fp / qp if qp != 0.0 else ec
    return (r_c, r_r, r_a, j11, j12, j13, j21, j22, j31, j33, e_up * dqx, ec, er, sp, sb)


@jit
def _solve(j11, j12, j13, j21, j22, j31, j33, b1, b2, b3):
    """Solve [[j11, j12, j13], [j21, j22, 0], [j31, 0, j33]] y = b in closed form."""
    y1 = (b1 - j12 * b2 / j22 - j13 * b3 / j33) / (j11 - j12 * j21 / j22 - j13 * j31 / j33)
    return y1, (b2 - j21 * y1) / j22, (b3 - j31 * y1) / j33


MAX_ITER = 60
TOL_PA = 1e-3
_P_MIN = -1e6   # pressure floor of a Newton iterate (a deep cavity), Pa


@jit
def implicit_step(c, pc0, pr0, pa0, x0, x1, dt, gc, gr, ga, sp=-1.0, sb=-1.0):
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
    v_c0, v_r0 = chamber_volumes(c, x0)
    v_c1, v_r1 = chamber_volumes(c, x1)
    m_c0 = v_c0 * density_ratio(c, pc0)[0]
    m_r0 = v_r0 * density_ratio(c, pr0)[0]
    vg_0 = gas_volume(c, pa0)
    pc, pr, pa = gc, gr, ga
    # The valves' node pressures of the last residual start the next one's.
    r_c, r_r, r_a, j11, j12, j13, j21, j22, j31, j33, dfx, ec, er, sp, sb = _residual(
        c, pc, pr, pa, x1, dt, v_c1, v_r1, m_c0, m_r0, vg_0, sp, sb)
    norm = abs(r_c) + abs(r_r) + abs(r_a)
    converged = False
    it = 0
    while it < MAX_ITER:
        it += 1
        dpc, dpr, dpa = _solve(j11, j12, j13, j21, j22, j31, j33, -r_c, -r_r, -r_a)
        full = max(abs(dpc), abs(dpr), abs(dpa))
        if full < TOL_PA:
            # Converged: take the last (tiny) Newton step without another
            # residual; the Jacobian here serves the sensitivity below.
            pc, pr, pa = max(pc + dpc, _P_MIN), max(pr + dpr, _P_MIN), max(pa + dpa, 1.0)
            converged = math.isfinite(pc) and math.isfinite(pr) and math.isfinite(pa)
            break
        # Backtrack while the residual grows (valve kinks), but always move.
        step = 1.0
        for _ in range(12):
            npc = max(pc + step * dpc, _P_MIN)
            npr = max(pr + step * dpr, _P_MIN)
            npa = max(pa + step * dpa, 1.0)
            r_c, r_r, r_a, j11, j12, j13, j21, j22, j31, j33, dfx, ec, er, sp, sb = _residual(
                c, npc, npr, npa, x1, dt, v_c1, v_r1, m_c0, m_r0, vg_0, sp, sb)
            new_norm = abs(r_c) + abs(r_r) + abs(r_a)
            if new_norm <= norm:
                break
            step *= 0.5
        pc, pr, pa, norm = npc, npr, npa, new_norm
    # Sensitivity d(p)/d(x1) = -J^-1 dR/dx1 at the solution.
    s_c, s_r, s_a = _solve(j11, j12, j13, j21, j22, j31, j33,
                           -(c.a_p * ec - dt * dfx), -(-c.a_r * er + dt * dfx), 0.0)
    return pc, pr, pa, s_c, s_r, s_a, it, converged, sp, sb


# Layout of the workspace of ``coupled_step``.
W_PC, W_PR, W_PA, W_FORCE, W_F_PRED, W_TANGENT, W_CAV = range(7)
W_PRED, W_SENS, W_X_PRED, W_STATUS, W_NODE = 7, 10, 13, 14, 15
WORKSPACE = 17


@jit
def coupled_step(carr, w, x0, x1, v, dt):
    """Commit the step x0 -> x1 and predict the next one, in place on ``w``.

    The workspace ``w`` (``WORKSPACE`` floats, layout ``W_*``) holds the
    committed pressures, the last prediction and the blow-off valves' last
    pressure drops (the start of their next solve).  This call

    1. integrates the pressures over the step just taken, x0 -> x1 (Newton
       starting from the last prediction moved along its sensitivity);
    2. records the rod force at the new state at stroke velocity v;
    3. predicts the next step, x1 -> x1 + v dt: its rod force and the
       derivative of that force with respect to v.

    ``w[W_STATUS]`` is 0 on success, 1 if a Newton solve failed.
    """
    c = carr[0]
    gc, gr, ga = w[W_PC], w[W_PR], w[W_PA]
    if w[W_X_PRED] == w[W_X_PRED]:  # not NaN: a prediction exists
        dx = x1 - w[W_X_PRED]
        gc = max(w[W_PRED] + w[W_SENS] * dx, _P_MIN)
        gr = max(w[W_PRED + 1] + w[W_SENS + 1] * dx, _P_MIN)
        ga = max(w[W_PRED + 2] + w[W_SENS + 2] * dx, 1.0)
    pc, pr, pa, _, _, _, _, ok1, sp, sb = implicit_step(
        c, w[W_PC], w[W_PR], w[W_PA], x0, x1, dt, gc, gr, ga, w[W_NODE], w[W_NODE + 1])
    w[W_NODE], w[W_NODE + 1] = sp, sb
    x2 = x1 + v * dt
    qc, qr, qa, s_c, s_r, s_a, _, ok2, _, _ = implicit_step(c, pc, pr, pa, x1, x2, dt,
                                                           pc, pr, pa, sp, sb)
    w[W_PC], w[W_PR], w[W_PA] = pc, pr, pa
    w[W_FORCE] = rod_force(c, pc, pr, v)
    w[W_F_PRED] = rod_force(c, qc, qr, v)
    # A cavitating chamber's pressure no longer follows the stroke.
    w[W_TANGENT] = (dt * ((c.a_r * s_r if qr > c.p_vap else 0.0)
                          - (c.a_p * s_c if qc > c.p_vap else 0.0)) + friction(c, v)[1])
    w[W_CAV] = 1.0 if min(pc, pr) < c.p_vap else 0.0
    w[W_PRED], w[W_PRED + 1], w[W_PRED + 2] = qc, qr, qa
    w[W_SENS], w[W_SENS + 1], w[W_SENS + 2] = s_c, s_r, s_a
    w[W_X_PRED] = x2
    w[W_STATUS] = 0.0 if (ok1 and ok2) else 1.0


@jit
def drive_stroke(carr, w, x, dt, force):
    """Drive the damper through the stroke samples x (step dt), in place.

    ``w``: a workspace at rest at ``x[0]`` (``new_workspace``); ``force``
    receives the rod force at each sample, the velocity of each step being
    its backward difference.  Returns False if a pressure solve failed.
    """
    ok = True
    for k in range(len(x)):
        x0 = x[k - 1] if k > 0 else x[0]
        coupled_step(carr, w, x0, x[k], (x[k] - x0) / dt, dt)
        force[k] = w[W_FORCE]
        ok = ok and w[W_STATUS] == 0.0
    return ok


def static_pressure(carr, x: float = 0.0) -> float:
    """Pressure at rest at stroke x: the gas has followed the rod volume."""
    c = carr[0]
    return float(c['p_g0'] * (c['v_g0'] / (c['v_g0'] + c['a_rod'] * x)) ** c['n_gas'])


def new_workspace(carr, x: float = 0.0) -> np.ndarray:
    """Workspace at rest at stroke x, every pressure at the gas pressure."""
    w = np.zeros(WORKSPACE)
    p0 = static_pressure(carr, x)
    w[W_PC] = w[W_PR] = w[W_PA] = p0
    w[W_PRED:W_PRED + 3] = p0
    w[W_X_PRED] = np.nan
    w[W_NODE:W_NODE + 2] = -1.0
    return w


def static_state(carr) -> State:
    """Pressures at rest at x = 0: all equal to the gas precharge."""
    p0 = float(carr[0]['p_g0'])
    return State(p0, p0, p0)


def force(carr, s: State, v: float = 0.0) -> float:
    """Rod force at state s and stroke velocity v, tension positive, N."""
    return float(rod_force(carr[0], s[0], s[1], v))


def step(carr, s: State, x0: float, x1: float, dt: float) -> State:
    """One backward-Euler step from state s, stroke x0 -> x1 (Python API).

    Raises:
      FloatingPointError: if Newton's method does not converge.
    """
    pc, pr, pa, _, _, _, it, ok, _, _ = implicit_step(carr[0], s[0], s[1], s[2], x0, x1, dt,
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
    c = carr[0]
    v_c, v_r = chamber_volumes(c, x)
    return (v_c * density_ratio(c, s[0])[0] + v_r * density_ratio(c, s[1])[0]
            - gas_volume(c, s[2]))


def _invert(fun, q: float) -> float:
    """dp with fun(dp) == q for a monotonically increasing flow law."""
    from scipy.optimize import brentq
    return brentq(lambda dp: fun(dp) - q, -1e9, 1e9, xtol=1e-9, rtol=1e-14, maxiter=500)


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
    reference by ``dp / K``).
    """
    c = carr[0]
    p_vap = float(c['p_vap'])
    p_a = static_pressure(carr, x)
    a_p, a_r = float(c['a_p']), float(c['a_r'])
    v_c, v_r = chamber_volumes(c, x)
    p0 = float(c['p_g0'])
    content0 = fluid_content(carr, State(p0, p0, p0), 0.0)
    e = lambda p: float(oil_density_ratio(c, p)[0])  # noqa: E731
    piston = lambda dp: piston_flow(c, dp, x)[0]  # noqa: E731
    body = lambda dp: body_flow(c, dp)[0]  # noqa: E731
    p_c = p_r = p_a
    for _ in range(50):
        e_c, e_r, e_a = e(p_c), e(p_r), e(p_a)
        # Rebound chamber: content flow A_r v e_r through the piston.
        q_p = a_r * v * e_r / (e_r if v > 0 else e_c)
        f_b = v * (a_p * e_c - a_r * e_r)
        q_b = f_b / (e_a if f_b > 0 else e_c)
        new_c = p_a - _invert(body, q_b)
        if new_c < p_vap:                 # the compression chamber cavitates
            new_c = p_vap
        new_r = new_c + _invert(piston, q_p)
        if new_r < p_vap:                 # the rebound chamber cavitates
            new_r = p_vap

            def balance(pc):
                qp, qb = piston(p_vap - pc), body(p_a - pc)
                fp = qp * (e(p_vap) if qp > 0 else e(pc))
                fb = qb * (e(p_a) if qb > 0 else e(pc))
                return fp + fb - a_p * v * e(pc)
            from scipy.optimize import brentq
            new_c = brentq(balance, p_vap, 1e9, xtol=1e-9, rtol=1e-14, maxiter=500)
        v_g = (v_c * density_ratio(c, max(new_c, p_vap))[0]
               + v_r * density_ratio(c, max(new_r, p_vap))[0] - content0)
        new_a = float(c['p_g0'] * (c['v_g0'] / v_g) ** c['n_gas'])
        done = abs(new_c - p_c) + abs(new_r - p_r) + abs(new_a - p_a) < 1e-6
        p_c, p_r, p_a = new_c, new_r, new_a
        if done:
            break
    return State(p_c, p_r, p_a)


def steady_force(carr, v: float, x: float = 0.0) -> float:
    """Quasi-static rod force at stroke velocity v and stroke x, N."""
    return force(carr, steady_state(carr, v, x), v)


def zero_constants() -> np.ndarray:
    """A placeholder constants record for dampers without hydraulics."""
    from .._jit import ENABLED
    carr = np.zeros(1, dtype=CONSTANTS)
    return carr if ENABLED else carr.view(np.recarray)
