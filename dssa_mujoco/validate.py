"""``dssa validate``: the verification checks, run on the user's own parameters.

Each check returns a ``Check`` (name, value, tolerance, pass, what it means)
and, where it helps, data for a plot:

convergence   the road run at the scenario's step against a 10x finer step:
              body acceleration, dynamic tire load and damper force rms;
conservation  the hydraulic damper driven through the run's stroke history:
              oil content drift relative to the rod volume of the largest
              stroke, and the time at the cavitation floor;
energy        the vehicle's energy balance: work in through the tire (or the
              rig's bush) = change of kinetic, elastic and gravitational
              energy + dissipation in mounts + work taken by the damper;
linear limit  the damper replaced by a linear one of the same mean
              coefficient: stepped-sine transmissibility against the exact
              linear theory of the same M, C, K (at a quarter of the step, so
              that the check tests the model, not the step; the convergence
              check covers the step);
bench         steady force-velocity of the hydraulic model at constant
              velocity against the closed-form valve equations;
weighting     the ISO 2631 Wk filter against the standard's table;
road          the generated road's PSD against its ISO 8608 class.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import hydraulics as hy, iso2631, linear, roads, spectra
from .dampers import make_damper, run_stroke
from .scenario import load_scenario
from .simulation import simulate

# ISO 2631-1:1997 Table 3 (Wk x 1000) at nominal band frequencies.
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 6.3: 1054, 8.0: 1036, 10.0: 988,
            16.0: 768, 25.0: 513, 40.0: 314, 63.0: 186}


@dataclass
class Check:
    name: str
    value: float
    tolerance: float
    passed: bool
    unit: str = ''
    meaning: str = ''
    if_failed: str = ''
    details: dict = field(default_factory=dict)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def _rel(a, b):
    return abs(a - b) / max(abs(b), 1e-12)


def _with(scn, **info):
    return dataclasses.replace(scn, scenario=dataclasses.replace(scn.scenario, **info))


# Tolerance of the convergence check, for each rms value.
CONVERGENCE_TOL = {'body acceleration': 0.01, 'damper force': 0.01, 'dynamic tire load': 0.01}
# Below these rms values a signal is rounding error (a flat road), not a response:
# m/s², N, N.
CONVERGENCE_FLOOR = {'body acceleration': 1e-6, 'damper force': 1e-3, 'dynamic tire load': 1e-3}


def check_convergence(scn, tol=None):
    dt = scn.scenario.timestep_s
    coarse = simulate(scn)
    if not coarse.complete:
        return coarse, Check('timestep convergence', float('inf'), 1.0, False, '',
                             'the run at the scenario\'s step did not complete',
                             'use a smaller scenario.timestep_s', {'error': coarse.error})
    fine = simulate(dataclasses.replace(
        _with(scn, timestep_s=dt / 10),
        output=dataclasses.replace(scn.output, sample_hz=1.0 / dt)))
    out = {}
    for name, col in (('body acceleration', 'body_acc_mps2'), ('dynamic tire load',
                                                               'tire_force_N'),
                      ('damper force', 'damper_force_N')):
        a, b = coarse[col], fine[col]
        if not np.isfinite(a).all():
            continue
        a, b = a - a.mean(), b - b.mean()
        out[name] = abs(_rms(a) - _rms(b)) / max(_rms(b), CONVERGENCE_FLOOR[name])
    tol = tol or CONVERGENCE_TOL
    # the value is the worst change as a fraction of its own tolerance
    worst = max(out[k] / tol[k] for k in out)
    return coarse, Check(
        'timestep convergence', worst, 1.0, bool(coarse.complete and worst <= 1.0), '',
        f'largest relative change of an rms value between a {1000 * dt:g} ms step and '
        f'{100 * dt:g} ms, as a fraction of its 1 % tolerance', 'use a smaller scenario.timestep_s '
        '(stiffer mounts or lighter parts need one)', {k: round(v, 6) for k, v in out.items()})


def check_conservation(scn, rec, tol=1e-6):
    if scn.damper.mode not in ('dssa', 'passive', 'soft', 'hard'):
        return Check('fluid conservation', 0.0, tol, True, '', 'no hydraulics in this mode')
    damper = make_damper(scn.damper)
    carr = damper.constants
    x = np.asarray(rec['damper_stroke_m'])
    dt = rec.sample_dt_s
    s = hy.static_state(carr)
    c0 = hy.fluid_content(carr, s, x[0])
    drift = 0.0
    cav = 0
    for k in range(1, len(x)):
        s = hy.step(carr, s, x[k - 1], x[k], dt)
        drift = max(drift, abs(hy.fluid_content(carr, s, x[k]) - c0))
        cav += min(s.p_comp, s.p_reb) < carr[0]['p_vap']
    ref = carr[0]['a_rod'] * max(np.ptp(x), 1e-3)
    value = drift / ref
    return Check('fluid conservation', value, tol, bool(value <= tol), '',
                 'largest drift of the oil content over the run, relative to the rod volume '
                 'of the stroke range', 'report it: the hydraulic solver lost oil',
                 {'cavitation_fraction': cav / max(len(x) - 1, 1)})


def check_energy(scn, rec, tol=0.005):
    v = scn.vehicle
    c = rec.columns
    dt = rec.sample_dt_s
    g = 9.81
    damper = make_damper(scn.damper)
    from .vehicle import static_loads
    loads = static_loads(v, damper.static_force(), g)
    road = scn.scenario.kind == 'road'
    kw = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cw = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m
    zb, zt, zp = c['body_z_m'], c['tube_z_m'], c['piston_z_m']
    vb, vt, vp = c['body_vel_mps'], c['tube_vel_mps'], c['piston_vel_mps']
    # Work as the integrator does it: a force evaluated at t_n (the tire, the
    # bush's spring) acts on the centred displacement (q_n+1 - q_n-1)/2, a
    # force applied across a step (damping, the damper) on q_n+1 - q_n.
    def work(force, disp):
        return float(np.sum(force[1:-1] * (disp[2:] - disp[:-2]) / 2))

    def damping(c_, rel):
        return float(c_ * np.sum(np.diff(rel) ** 2) / dt)
    ke = 0.5 * (v.body_mass_kg * vb ** 2 + v.tube_mass_kg * vt ** 2 + v.piston_mass_kg * vp ** 2)
    pe = (0.5 * v.spring_k_N_per_m * (zb - zt - loads.spring_N / v.spring_k_N_per_m) ** 2
          + 0.5 * kw * (zp - zb - loads.washers_N / kw) ** 2
          + g * (v.body_mass_kg * zb + v.tube_mass_kg * zt + v.piston_mass_kg * zp))
    d = damping(cw, zp - zb)
    if road:
        zw, vw = c['wheel_z_m'], c['wheel_vel_mps']
        ke = ke + 0.5 * v.wheel_mass_kg * vw ** 2
        pe = pe + (0.5 * v.bush_k_N_per_m * (zt - zw - loads.bush_N / v.bush_k_N_per_m) ** 2
                   + g * v.wheel_mass_kg * zw)
        d += damping(v.bush_c_Ns_per_m, zt - zw)
        w_in = work(c['tire_force_N'], zw)
    else:
        f_bush = (loads.bush_N + v.bush_k_N_per_m * (c['road_m'] - zt)
                  + v.bush_c_Ns_per_m * c['road_vel_mps'])
        w_in = work(f_bush, zt) - damping(v.bush_c_Ns_per_m, zt)
    f = c['damper_force_N']
    w_damper = float(np.sum(0.5 * (f[:-1] + f[1:]) * np.diff(c['damper_stroke_m'])))
    stored = float((ke[-1] + pe[-1]) - (ke[0] + pe[0]))
    residual = w_in - (stored + d + w_damper)
    scale = max(abs(w_in), d + abs(w_damper), 1e-9)
    value = abs(residual) / scale
    return Check('energy balance', value, tol, bool(value <= tol), '',
                 'work in through the tire (rig: bush) minus stored change, mount '
                 'dissipation and damper work, relative to the work in',
                 'use a smaller timestep; at an output rate below the step rate the '
                 'integrals lose accuracy (set output.sample_hz to 1/timestep)',
                 {'work_in_J': w_in, 'stored_change_J': stored, 'mount_dissipation_J': d,
                  'damper_work_J': w_damper})


def equivalent_linear(scn) -> tuple[float, float]:
    """Mean slopes of the damper's steady characteristic over 0-0.5 m/s."""
    damper = make_damper(scn.damper)
    v = np.linspace(0.02, 0.5, 25)
    if damper.hydraulic:
        f = lambda x: hy.steady_force(damper.constants, x)  # noqa: E731
    else:
        f = lambda x: damper.curve(x)[0]  # noqa: E731
    f0 = damper.static_force()
    reb = np.array([f(x) - f0 for x in v])
    comp = np.array([f0 - f(-x) for x in v])
    return float(reb @ v / (v @ v)), float(comp @ v / (v @ v))


def check_linear_limit(scn, tol=0.02):
    from .transmissibility import stepped_sine
    c_r, c_c = equivalent_linear(scn)
    c = 0.5 * (c_r + c_c)
    lin = dataclasses.replace(scn, damper=dataclasses.replace(
        scn.damper, mode='linear', linear=dataclasses.replace(
            scn.damper.linear, c_rebound_Ns_per_m=c, c_compression_Ns_per_m=c,
            static_force_N=0.0)))
    lin = _with(lin, timestep_s=min(scn.scenario.timestep_s / 4, 1e-4))
    freqs = np.array([0.7, 1.2, 3.0, 8.0, 11.0, 15.0, 18.0])
    tr = stepped_sine(lin, freqs, settle_cycles=4, cycles=4, min_settle_s=1.5)
    if scn.scenario.kind == 'road':
        M, C, K, bk, bc = linear.quarter_car_matrices(scn.vehicle, c)
        body = 3
    else:
        M, C, K, bk, bc = linear.rig_matrices(scn.vehicle, c)
        body = 0
    X = spectra.linear_response(M, C, K, bk, bc, freqs)[:, body]
    err = np.abs(np.abs(tr.body) / np.abs(X) - 1)
    return Check('linear limit', float(err.max()), tol, bool(err.max() <= tol), '',
                 f'transmissibility with a linear damper of {c:.0f} N s/m (the damper\'s mean '
                 'slope) against exact linear theory, largest relative error 0.7-18 Hz',
                 'the MuJoCo model and the linear matrices disagree: report it',
                 {'f_hz': freqs.tolist(), 'simulated': np.abs(tr.body).tolist(),
                  'theory': np.abs(X).tolist()})


def check_bench(scn, tol=0.01):
    if scn.damper.mode not in ('dssa', 'passive', 'soft', 'hard'):
        return Check('bench steady state', 0.0, tol, True, '', 'no hydraulics in this mode')
    damper = make_damper(scn.damper)
    dt = 2e-4
    worst = 0.0
    pts = []
    for v in (-1.0, -0.3, -0.05, 0.05, 0.3, 1.0):
        x = v * dt * np.arange(int(0.05 / dt))
        f = run_stroke(damper, x, dt)['force_N'][-1]
        ref = hy.steady_force(damper.constants, v, x[-1])
        worst = max(worst, abs(f - ref) / max(abs(ref), 50.0))
        pts.append((v, f, ref))
    return Check('bench steady state', worst, tol, bool(worst <= tol), '',
                 'force at constant stroke velocity after 50 ms against the closed-form valve '
                 'equations, largest relative error', 'check the valve parameters: a '
                 'regime the solver does not reach steady state in (very soft gas, '
                 'cavitation)', {'points': pts})


def check_weighting(tol=0.006):
    err = max(abs(1000 * abs(iso2631.wk_response(f)) / w - 1) for f, w in WK_TABLE.items())
    return Check('ISO 2631 Wk weighting', float(err), tol, bool(err <= tol), '',
                 'largest relative deviation from ISO 2631-1 Table 3 at nominal frequencies',
                 'report it')


def check_road(scn, tol=0.2):
    if not isinstance(scn.road, roads.Iso8608Road):
        return Check('road PSD', 0.0, tol, True, '', 'not an ISO 8608 road')
    length = max(scn.road.speed_mps * scn.scenario.duration_s, 200.0)
    x, z = roads.iso8608_heights(scn.road, 2 ** np.ceil(np.log2(length)), scn.scenario.seed)
    nper = min(len(z), 4096)
    n, p = spectra.cross_spectrum(z, z, 1 / (x[1] - x[0]), nper, nper // 2)
    p = p.real
    band = (n >= max(scn.road.n_min_per_m, 2 / x[-1])) & (n <= scn.road.n_max_per_m)
    ratio = float(np.exp(np.mean(np.log(p[band] / roads.iso8608_spectrum(
        scn.road.road_class, n[band])))))
    return Check('road PSD', abs(ratio - 1), tol, bool(abs(ratio - 1) <= tol), '',
                 f'generated profile PSD over the class {scn.road.road_class} level '
                 '(geometric mean over the band), minus one', 'use a longer road')


def validate(scn) -> list[Check]:
    if scn.scenario.kind == 'full_car':
        from .full_car_validate import validate as validate_full_car
        return validate_full_car(scn)
    checks = []
    if scn.scenario.kind in ('road', 'rig'):
        scn = dataclasses.replace(scn, output=dataclasses.replace(
            scn.output, sample_hz=1.0 / scn.scenario.timestep_s))
        rec, conv = check_convergence(scn)
        checks.append(conv)
        if rec.complete:
            checks += [check_conservation(scn, rec), check_energy(scn, rec)]
        checks.append(check_linear_limit(scn))
    checks += [check_bench(scn), check_weighting()]
    if scn.scenario.kind == 'road':
        checks.append(check_road(scn))
    return checks


def write(checks: list[Check], scn, out: Path) -> None:
    from . import outputs, plots as P
    data = {'scenario': scn.scenario.name, 'passed': all(c.passed for c in checks),
            'checks': [dataclasses.asdict(c) for c in checks]}
    def finite(x):
        if isinstance(x, dict):
            return {k: finite(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [finite(v) for v in x]
        if isinstance(x, (float, np.floating)):
            return float(x) if np.isfinite(x) else None
        if isinstance(x, np.integer):
            return int(x)
        return x
    outputs.write_json(out / 'validation.json', finite(data))
    imgs = []
    lin = next((c for c in checks if c.name == 'linear limit'), None)
    if lin is not None:
        plt = P._plt()
        fig, ax = plt.subplots(figsize=(6.5, 3.8), layout='constrained')
        ax.loglog(lin.details['f_hz'], lin.details['theory'], 'k-', label='exact linear theory')
        ax.loglog(lin.details['f_hz'], lin.details['simulated'], 'o', color='#dd5f32',
                  label='MuJoCo, stepped sines')
        ax.set_xlabel('frequency (Hz)')
        ax.set_ylabel('|body z / road z|')
        ax.legend()
        ax.set_title('linear limit')
        imgs.append(P._save(fig, out / 'plots' / 'linear_limit.png'))
    bench = next((c for c in checks if c.name == 'bench steady state' and c.details), None)
    if bench is not None:
        plt = P._plt()
        fig, ax = plt.subplots(figsize=(6.5, 3.8), layout='constrained')
        v, f, ref = np.array(bench.details['points']).T
        ax.plot(v, ref, 'k-', label='closed-form valve equations')
        ax.plot(v, f, 'o', color='#4c72b0', label='hydraulic model at constant velocity')
        ax.set_xlabel('stroke velocity (m/s)')
        ax.set_ylabel('force (N)')
        ax.legend()
        ax.set_title('bench steady state')
        imgs.append(P._save(fig, out / 'plots' / 'bench.png'))
    import html
    from .report import CSS, _img
    rows = ''.join(
        f'<tr><td>{html.escape(c.name)}</td><td>{c.value:.3g}</td><td>{c.tolerance:.3g}</td>'
        f'<td class="{"better" if c.passed else "worse"}">{"pass" if c.passed else "FAIL"}</td>'
        f'<td style="text-align:left">{html.escape(c.meaning)}'
        + ('' if c.passed else f'<br><b>If it fails:</b> {html.escape(c.if_failed)}')
        + '</td></tr>' for c in checks)
    page = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>validation: '
            f'{html.escape(scn.scenario.name)}</title><style>{CSS}</style></head><body>'
            f'<h1>Validation of {html.escape(scn.scenario.name)}</h1>'
            f'<p class="summary">{sum(c.passed for c in checks)} of {len(checks)} checks pass.'
            f'</p><table><tr><th>check</th><th>value</th><th>tolerance</th><th>result</th>'
            f'<th style="text-align:left">what it means</th></tr>{rows}</table>'
            + ''.join(_img(p) for p in imgs) + '</body></html>')
    outputs.write_text(out / 'validation.html', page)


def run(ref: str, *, params_files=(), overrides=()) -> tuple[list[Check], object]:
    scn, _ = load_scenario(ref, params_files=params_files, overrides=overrides)
    return validate(scn), scn
