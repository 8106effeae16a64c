"""An independent reference: the quarter car with the hydraulic damper as one
ODE system, integrated by ``scipy.integrate.solve_ivp``.

What an engineer would write instead of the MuJoCo coupling: the same
equations (linear springs and dampers about the static equilibrium, the
unilateral tire, the damper's continuity equations in pressure form and its
valve laws) with an off-the-shelf stiff integrator.  It shares only the
valve flow laws with the package; the mechanics, the coupling and the time
integration are its own.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from dssa_mujoco.damper import hydraulics as hy
from dssa_mujoco.damper.dampers import make_damper
from dssa_mujoco.vehicles.vehicle import GRAVITY_MPS2, static_loads


def quarter_car_ode(scn):
    """(rhs, y0, output) for a road scenario with a hydraulic damper."""
    v = scn.vehicle
    damper = make_damper(scn.damper)
    carr = damper.constants
    c = carr[0]
    f0 = damper.static_force()
    loads = static_loads(v, f0, GRAVITY_MPS2)
    road = scn.road_profile()
    m = np.array([v.wheel_mass_kg, v.tube_mass_kg, v.piston_mass_kg, v.body_mass_kg])
    kw = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cw = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m
    a_p, a_r, p_atm = c['a_p'], c['a_r'], c['p_atm']

    def rod_force(pc, pr):
        return (pr - p_atm) * a_r - (pc - p_atm) * a_p

    def rhs(t, y):
        qw, qt, qp, qb, vw, vt, vp, vb, pc, pr, pa = y
        (zr,), (vr,) = road.evaluate(np.array([t]))
        x, xd = qp - qt, vp - vt
        f_d = rod_force(pc, pr) - f0
        f_tire = max(0.0, loads.tire_N + v.tire_k_N_per_m * (zr - qw)
                     + v.tire_c_Ns_per_m * (vr - vw)) - loads.tire_N
        f_bush = v.bush_k_N_per_m * (qt - qw) + v.bush_c_Ns_per_m * (vt - vw)
        f_spring = v.spring_k_N_per_m * (qb - qt)
        f_wash = kw * (qp - qb) + cw * (vp - vb)
        acc = np.array([f_tire + f_bush, -f_bush + f_spring + f_d, -f_wash - f_d,
                        f_wash - f_spring]) / m
        qp_flow = hy.piston_flow(c, pr - pc, x)[0]
        qb_flow = hy.body_flow(c, pa - pc)[0]
        v_c, v_r = hy.chamber_volumes(c, x)
        ec, dec = hy.density_ratio(c, pc)
        er, der = hy.density_ratio(c, pr)
        dpc = (qp_flow + qb_flow - ec * a_p * xd) / (v_c * dec)
        dpr = (-qp_flow + er * a_r * xd) / (v_r * der)
        dpa = -qb_flow * c['n_gas'] * pa / hy.gas_volume(c, pa)
        return np.concatenate([[vw, vt, vp, vb], acc, [dpc, dpr, dpa]])

    p0 = c['p_g0']
    y0 = np.array([0.0] * 8 + [p0, p0, p0])

    def output(sol_t, y):
        qw, qt, qp, qb, vw, vt, vp, vb, pc, pr, pa = y
        acc = np.array([rhs(t, yi)[7] for t, yi in zip(sol_t, y.T)])
        return {'t_s': sol_t, 'body_z_m': qb, 'body_acc_mps2': acc,
                'damper_force_N': rod_force(pc, pr), 'p_comp_Pa': pc, 'p_reb_Pa': pr}
    return rhs, y0, output


def solve(scn, *, method='Radau', rtol=1e-6, t_eval=None):
    """Integrate the scenario; returns the output columns at ``t_eval``."""
    rhs, y0, output = quarter_car_ode(scn)
    T = scn.scenario.duration_s
    if t_eval is None:
        t_eval = np.arange(0.0, T, scn.scenario.timestep_s)
    atol = np.array([1e-9] * 4 + [1e-7] * 4 + [1.0, 1.0, 1e-2])
    sol = solve_ivp(rhs, (0.0, T), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval,
                    max_step=0.01)
    if not sol.success:
        raise RuntimeError(sol.message)
    return output(sol.t, sol.y), sol.nfev
