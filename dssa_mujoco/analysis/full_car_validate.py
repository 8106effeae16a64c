"""``dssa validate`` of a full car: the checks of ``validate`` on the whole car.

convergence   the run at the scenario's step against a 10x finer step: rms of
              the heave and seat accelerations, pitch and roll, each corner's
              dynamic tire load and damper force;
conservation  each corner's hydraulic damper through its stroke history
              (``validate.check_conservation``), the worst corner;
dissipation   each corner's damper opposes the motion and took energy out
              (``validate.check_dissipation``), the worst corner;
energy        work in through the four tires = change of kinetic, elastic
              (springs, mounts, bushes, anti-roll bars) and gravitational
              energy + dissipation in the mounts and bushes + work taken by
              the four dampers;
linear limit  the dampers replaced by linear ones of the same mean
              coefficient (per axle): stepped-sine heave and pitch responses
              against the exact linear theory of the same M, C, K
              (``full_car_linear``), at a quarter of the step;
bench, weighting, road   as for the quarter car.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import linear
from .metrics import rms
from .checks import (CONVERGENCE_FLOOR, Check, check_bench, check_conservation,
                     check_dissipation, check_road, check_weighting, equivalent_linear,
                     skipped, with_scenario)
from ..vehicles import full_car
from ..vehicles.full_car_linear import (HEAVE_INPUT, PITCH_INPUT, Q, ROLL_INPUT, matrices,
                                        response, stepped_sine)
from ..vehicles.full_car_model import build
from ..vehicles.full_car_params import AXLE_OF, CORNERS

G = 9.81
SIGNALS = (('heave acceleration', 'body_acc_mps2', 'body acceleration'),
           ('seat acceleration', 'driver_acc_mps2', 'body acceleration'),
           ) + tuple((f'{c} dynamic tire load', f'{c}_tire_force_N', 'dynamic tire load')
                     for c in CORNERS) + tuple(
    (f'{c} damper force', f'{c}_damper_force_N', 'damper force') for c in CORNERS)


def check_convergence(scn, tol=0.01):
    dt = scn.scenario.timestep_s
    coarse = full_car.simulate(scn)
    if not coarse.complete:
        return coarse, Check('timestep convergence', float('inf'), tol, False, 'relative',
                             "the run at the scenario's step did not complete",
                             'use a smaller scenario.timestep_s', {'error': coarse.error})
    fine = full_car.simulate(dataclasses.replace(
        with_scenario(scn, timestep_s=dt / 10),
        output=dataclasses.replace(scn.output, sample_hz=1.0 / dt)))
    out = {}
    for name, col, floor in SIGNALS:
        a, b = coarse[col], fine[col]
        a, b = a - a.mean(), b - b.mean()
        out[name] = abs(rms(a) - rms(b)) / max(rms(b), CONVERGENCE_FLOOR[floor])
    for name, col in (('pitch', 'body_pitch_rad'), ('roll', 'body_roll_rad')):
        out[name] = abs(rms(coarse[col]) - rms(fine[col])) / max(rms(fine[col]), 1e-9)
    worst = max(out, key=out.get)
    return coarse, Check(
        'timestep convergence', out[worst], tol, bool(out[worst] <= tol), 'relative',
        f'largest relative change of an rms value (here the {worst}) between a '
        f'{1000 * dt:g} ms step and {100 * dt:g} ms',
        'use a smaller scenario.timestep_s', {k: round(v, 6) for k, v in out.items()})


def energy_terms(scn, rec) -> dict:
    """The full car's energy balance from a record sampled at every step, J.

    Work as the integrator does it (``validate.check_energy``): a force at
    t_n on the centred displacement, a force across a step on q_n+1 - q_n.
    """
    v = scn.vehicle
    c = rec.columns
    dt = rec.sample_dt_s

    def work(force, disp):
        return float(np.sum(force[1:-1] * (disp[2:] - disp[:-2]) / 2))

    def damping(c_, rel):
        return float(c_ * np.sum(np.diff(rel) ** 2) / dt)
    ke = 0.5 * (v.body_mass_kg * c['body_vel_mps'] ** 2
                + v.body_pitch_inertia_kg_m2 * c['body_pitch_rate_radps'] ** 2
                + v.body_roll_inertia_kg_m2 * c['body_roll_rate_radps'] ** 2)
    pe = G * v.body_mass_kg * c['body_z_m']
    diss = w_in = w_damper = w_stops = 0.0
    defl = {}
    for corner in CORNERS:
        p, ld = v.corner(corner), rec.static
        col = {k: c[f'{corner}_{k}'] for k in ('wheel_z_m', 'tube_z_m', 'piston_z_m',
                                               'body_z_m', 'wheel_vel_mps', 'tube_vel_mps',
                                               'piston_vel_mps', 'damper_force_N',
                                               'damper_stroke_m', 'tire_force_N',
                                               'end_stop_force_N')}
        zw, zt, zp, zb = (col[k] for k in ('wheel_z_m', 'tube_z_m', 'piston_z_m', 'body_z_m'))
        kw = p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m
        cw = p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m
        bush_N = ld['bush_N'][corner]
        ke = ke + 0.5 * (p.wheel_mass_kg * col['wheel_vel_mps'] ** 2
                         + p.tube_mass_kg * col['tube_vel_mps'] ** 2
                         + p.piston_mass_kg * col['piston_vel_mps'] ** 2)
        pe = pe + (0.5 * p.spring_k_N_per_m
                   * (zb - zt - ld['spring_N'][corner] / p.spring_k_N_per_m) ** 2
                   + 0.5 * kw * (zp - zb - ld['washers_N'][corner] / kw) ** 2
                   + 0.5 * p.bush_k_N_per_m * (zt - zw - bush_N / p.bush_k_N_per_m) ** 2
                   + G * (p.wheel_mass_kg * zw + p.tube_mass_kg * zt + p.piston_mass_kg * zp))
        diss += damping(cw, zp - zb) + damping(p.bush_c_Ns_per_m, zt - zw)
        w_in += work(col['tire_force_N'], zw)
        f, dx = col['damper_force_N'], np.diff(col['damper_stroke_m'])
        w_damper += float(np.sum(0.5 * (f[:-1] + f[1:]) * dx))
        f = col['end_stop_force_N']            # pushing the ends apart
        w_stops -= float(np.sum(0.5 * (f[:-1] + f[1:]) * dx))
        defl[corner] = zb - zw
    for axle, (left, right) in (('front', ('fl', 'fr')), ('rear', ('rl', 'rr'))):
        pe = pe + 0.5 * v.anti_roll_k_N_per_m(axle) * (defl[left] - defl[right]) ** 2
    stored = float((ke[-1] + pe[-1]) - (ke[0] + pe[0]))
    return {'work_in_J': w_in, 'stored_change_J': stored, 'mount_dissipation_J': diss,
            'damper_work_J': w_damper, 'end_stop_work_J': w_stops}


def check_energy(scn, rec, tol=0.005):
    e = energy_terms(scn, rec)
    residual = e['work_in_J'] - (e['stored_change_J'] + e['mount_dissipation_J']
                                 + e['damper_work_J'] + e['end_stop_work_J'])
    scale = max(abs(e['work_in_J']), e['mount_dissipation_J'] + abs(e['damper_work_J'])
                + abs(e['end_stop_work_J']), 1e-9)
    value = abs(residual) / scale
    return Check('energy balance', value, tol, bool(value <= tol), 'relative',
                 'work in through the four tires minus stored change, mount and bush '
                 'dissipation and the dampers\' and end stops\' work, relative to the work in',
                 'use a smaller timestep', e)


LINEAR_LIMIT_TOL = 1e-3
LINEAR_LIMIT_HZ = (0.8, 1.2, 2.0, 5.0, 11.0)
MODES = (('heave', HEAVE_INPUT, 0), ('pitch', PITCH_INPUT, 1), ('roll', ROLL_INPUT, 2))


def check_linear_limit(scn, tol=LINEAR_LIMIT_TOL):
    """Stepped sines in heave, pitch and roll against the exact solution of
    the linear equations of the same 15-DOF car, read by the same fit."""
    c = {}
    for axle, d in scn.axle_dampers.items():
        c_r, c_c = equivalent_linear(dataclasses.replace(scn, damper=d))
        c[axle] = 0.5 * (c_r + c_c)
    c_corner = {k: c[AXLE_OF[k]] for k in CORNERS}
    from ..damper.damper_params import DamperParams, LinearParams
    from ..damper.dampers import make_damper
    dampers = {k: make_damper(DamperParams(mode='linear', linear=LinearParams(
        c_corner[k], c_corner[k], 0.0))) for k in CORNERS}
    dt = min(scn.scenario.timestep_s / 4, 1e-4)
    car = build(scn.vehicle, dict.fromkeys(CORNERS, 0.0), dt)
    f = np.array(LINEAR_LIMIT_HZ)
    M, C, K, B_k, B_c = matrices(scn.vehicle, c_corner)
    errors, details = [], {}
    for name, inputs, col in MODES:
        u = np.asarray(inputs, dtype=float)

        def exact(t, z, zd):
            x = linear.time_response(M, C, K, B_k @ u, B_c @ u, t, z, zd)
            return x[:, [Q['heave'], Q['pitch'], Q['roll']]]
        sim, ref = stepped_sine(car, dampers, f, inputs, 0.002, dt, min_settle_s=3.0,
                                reference=exact)
        errors.append(np.abs(sim[:, col] - ref[:, col]) / np.abs(ref[:, col]))
        details[f'{name}_simulated'] = np.abs(sim[:, col]).tolist()
        details[f'{name}_reference'] = np.abs(ref[:, col]).tolist()
        details[f'{name}_relative_difference'] = errors[-1].tolist()
    worst = float(np.max(errors))
    dense = np.geomspace(0.5, 15.0, 200)
    details.update({'f_hz': f.tolist(), 'simulated': details['heave_simulated'],
                    'reference': details['heave_reference'], 'dense_f_hz': dense.tolist(),
                    'theory': np.abs(response(scn.vehicle, c_corner, dense, HEAVE_INPUT)[
                        :, Q['heave']]).tolist(), 'c_Ns_per_m': c})
    return Check('linear limit', worst, tol, bool(worst <= tol), 'relative',
                 'largest relative difference of the complex heave, pitch and roll responses '
                 'to road sines (all wheels together; front against rear; left against right) '
                 'from the exact solution of the linear equations of the same 15-DOF M, C, K '
                 '(dampers linear) driven by the same road and read by the same fit, '
                 f'{f[0]:g}-{f[-1]:g} Hz',
                 'report it: the model and its linear theory disagree', details)


def _worst_corner(per: dict) -> Check:
    """One check from the four corners' checks of the same name: the worst."""
    ran = {c: k for c, k in per.items() if not k.skipped}
    if not ran:
        return next(iter(per.values()))
    worst = max(ran.values(), key=lambda k: k.value / k.tolerance)
    return dataclasses.replace(
        worst, passed=all(k.passed for k in per.values()),
        meaning=worst.meaning + ' (the worst of the four corners)',
        details={c: {'value': k.value, **k.details} for c, k in per.items()})


def validate(scn) -> list[Check]:
    """Every check, in order (``validate.validate`` for a full car)."""
    scn = dataclasses.replace(scn, output=dataclasses.replace(
        scn.output, sample_hz=1.0 / scn.scenario.timestep_s))
    rec, conv = check_convergence(scn)
    checks = [conv]
    views = {c: full_car.corner_view(rec, scn, c) for c in CORNERS}
    if rec.complete:
        checks.append(_worst_corner({c: check_conservation(s, r) for c, (r, s) in
                                     views.items()}))
        checks.append(check_energy(scn, rec))
    else:
        checks += [skipped(n, "the run at the scenario's step did not complete")
                   for n in ('fluid conservation', 'energy balance')]
    checks.append(_worst_corner({c: check_dissipation(s, r) for c, (r, s) in views.items()}))
    checks.append(check_linear_limit(scn))
    checks += [check_bench(scn), check_weighting(), check_road(scn)]
    return checks
