"""The verification checks shared by every vehicle (``dssa validate``).

Each check returns a ``Check``: its value against its tolerance in one unit
(``relative`` values are fractions, printed as percentages), whether it
passed, what it means and what to do if it fails; a check that does not
apply to the scenario is skipped with the reason (``skipped``) and counts as
passed.  ``validate`` runs them per vehicle kind; the full car's own checks
are in ``full_car_validate``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..damper import hydraulics as hy
from ..damper.damper_params import HYDRAULIC_MODES
from ..damper.dampers import make_damper, run_stroke
from ..vehicles import roads
from ..vehicles.kinds import kind_of, simulate
from . import iso2631, spectra
from .metrics import rms

# ISO 2631-1:1997 Table 3 (Wk x 1000) at nominal band frequencies.
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 6.3: 1054, 8.0: 1036, 10.0: 988,
            16.0: 768, 25.0: 513, 40.0: 314, 63.0: 186}


@dataclass
class Check:
    """One check: ``value`` against ``tolerance``, both in ``unit``.

    ``unit`` is ``relative`` for a fraction (printed as a percentage) or a
    physical unit (``N``, ``J``).  ``skipped`` is the reason a check does not
    apply to the scenario; a skipped check has no value (NaN; null in
    ``validation.json``) and counts as passed.
    """

    name: str
    value: float
    tolerance: float
    passed: bool
    unit: str = 'relative'
    meaning: str = ''
    if_failed: str = ''
    details: dict = field(default_factory=dict)
    skipped: str = ''

    @property
    def status(self) -> str:
        return 'skipped' if self.skipped else 'pass' if self.passed else 'FAIL'

    def quantity(self, x: float) -> str:
        """``x`` with its unit, as a person reads it: ``0.21 %``, ``12 N``."""
        if not np.isfinite(x):
            return 'none' if np.isnan(x) else f'{x}'
        if self.unit == 'relative':
            return f'{100 * x:.3g} %'
        return f'{x:.3g} {self.unit}'.rstrip()

    def result(self) -> str:
        """The value against the tolerance, or why the check was skipped."""
        if self.skipped:
            return f'skipped: {self.skipped}'
        return f'{self.quantity(self.value)} (tolerance {self.quantity(self.tolerance)})'

    def line(self) -> str:
        """One line for the terminal: ``pass    linear limit    0.0031 % (tolerance 0.1 %)``
        or ``skipped road PSD        a sine road has no ISO 8608 class ...``."""
        return f'{self.status:7s} {self.name:24s} {self.skipped or self.result()}'


def skipped(name: str, reason: str, meaning: str = '') -> Check:
    return Check(name, float('nan'), float('nan'), True, meaning=meaning, skipped=reason)


def summary(checks: list[Check]) -> str:
    """One line naming the failed checks with value and tolerance (empty when none)."""
    failed = [c for c in checks if not c.passed]
    if not failed:
        return ''
    return (f'{len(failed)} of {len(checks)} checks failed: '
            + '; '.join(f'{c.name} {c.result()}' for c in failed))


def with_scenario(scn, **info):
    """``scn`` with these fields of its ``[scenario]`` table replaced."""
    return dataclasses.replace(scn, scenario=dataclasses.replace(scn.scenario, **info))


# Tolerance of the convergence check: relative change of each rms value.
CONVERGENCE_TOL = 0.01
# Below these rms values a signal is rounding error (a flat road), not a response:
# m/s², N, N.
CONVERGENCE_FLOOR = {'body acceleration': 1e-6, 'damper force': 1e-3, 'dynamic tire load': 1e-3}


QUARTER_CAR_SIGNALS = (('body acceleration', 'body_acc_mps2', 'body acceleration'),
                       ('dynamic tire load', 'tire_force_N', 'dynamic tire load'),
                       ('damper force', 'damper_force_N', 'damper force'))


def check_convergence(scn, tol=CONVERGENCE_TOL, signals=QUARTER_CAR_SIGNALS):
    """The rms of each of ``signals`` ((label, column, ``CONVERGENCE_FLOOR``
    key)) at the scenario's step against a 10x finer one."""
    dt = scn.scenario.timestep_s
    coarse = simulate(scn)
    name = 'timestep convergence'
    advice = ('use a smaller scenario.timestep_s (stiffer mounts, lighter parts or '
              'harsher roads need one)')
    if not coarse.complete:
        return coarse, Check(name, float('inf'), tol, False, 'relative',
                             f'the run at the scenario\'s step did not complete: {coarse.error}',
                             advice, {'error': coarse.error})
    fine = simulate(dataclasses.replace(
        with_scenario(scn, timestep_s=dt / 10),
        output=dataclasses.replace(scn.output, sample_hz=1.0 / dt)))
    out = {}
    for label, col, floor in signals:
        a, b = coarse[col], fine[col]
        if not np.isfinite(a).all():
            continue
        a, b = a - a.mean(), b - b.mean()
        out[label] = abs(rms(a) - rms(b)) / max(rms(b), CONVERGENCE_FLOOR[floor])
    worst = max(out, key=out.get)
    return coarse, Check(
        name, out[worst], tol, bool(out[worst] <= tol), 'relative',
        f'largest relative change of an rms value (here the {worst}) between a '
        f'{1000 * dt:g} ms step and {100 * dt:g} ms', advice,
        {k: round(v, 6) for k, v in out.items()})


def check_conservation(scn, rec, tol=1e-6):
    if scn.damper.mode not in HYDRAULIC_MODES:
        return skipped('fluid conservation', f'the {scn.damper.mode} damper has no oil')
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
    return Check('fluid conservation', value, tol, bool(value <= tol), 'relative',
                 'largest drift of the oil content over the run, relative to the rod volume '
                 'of the stroke range', 'report it: the hydraulic solver lost oil',
                 {'cavitation_fraction': cav / max(len(x) - 1, 1)})


def check_energy(scn, rec, tol=0.005):
    v = scn.vehicle
    c = rec.columns
    dt = rec.sample_dt_s
    g = 9.81
    damper = make_damper(scn.damper)
    from ..vehicles.vehicle import static_loads
    loads = static_loads(v, damper.static_force(), g)
    road = kind_of(scn).layout(scn).corners[0].tire     # the quarter car; the rig has none
    kw = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cw = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m
    zb, zt, zp = c['body_z_m'], c['tube_z_m'], c['piston_z_m']
    vb, vt, vp = c['body_vel_mps'], c['tube_vel_mps'], c['piston_vel_mps']
    # Work as the integrator does it: a force evaluated at t_n (the tire, the
    # bush's spring) acts on the centred displacement (q_n+1 - q_n-1)/2, a
    # force applied across a step (damping, the damper) on q_n+1 - q_n.
    # The centred sum covers [t_0, t_n-1] but for half of the first and last
    # steps; those halves are added with the end forces (otherwise the
    # static load's work over them, some 0.3 J on the rig, shows as an
    # imbalance that does not shrink with the run's length).
    def work(force, disp):
        return float(np.sum(force[1:-1] * (disp[2:] - disp[:-2]) / 2)
                     + force[0] * (disp[1] - disp[0]) / 2 + force[-1] * (disp[-1] - disp[-2]) / 2)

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
    f, dx = c['damper_force_N'], np.diff(c['damper_stroke_m'])
    w_damper = float(np.sum(0.5 * (f[:-1] + f[1:]) * dx))
    # The end stops push the ends apart: the work they take is -F dx (their
    # damping, and their elastic energy where a run ends on a stop).
    f = c['end_stop_force_N']
    w_stops = -float(np.sum(0.5 * (f[:-1] + f[1:]) * dx))
    stored = float((ke[-1] + pe[-1]) - (ke[0] + pe[0]))
    residual = w_in - (stored + d + w_damper + w_stops)
    scale = max(abs(w_in), d + abs(w_damper) + abs(w_stops), 1e-9)
    value = abs(residual) / scale
    return Check('energy balance', value, tol, bool(value <= tol), 'relative',
                 'work in through the tire (rig: bush) minus stored change, mount '
                 'dissipation, damper and end-stop work, relative to the work in',
                 'use a smaller timestep; at an output rate below the step rate the '
                 'integrals lose accuracy (set output.sample_hz to 1/timestep)',
                 {'work_in_J': w_in, 'stored_change_J': stored, 'mount_dissipation_J': d,
                  'damper_work_J': w_damper, 'end_stop_work_J': w_stops})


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


# Tolerance of the linear-limit check.  At its step (a quarter of the
# scenario's, at most 0.1 ms) the trapezoidal rule's second-order step error,
# a relative frequency shift (omega h)^2 / 12, is 1e-5 at 18 Hz, and the
# measured difference on the bundled cars is below 5e-5; a stiffness or mass
# 1 % off moves the response near its mode by more than 1e-3.
SIDE_DAMPING_MIN = 0.01    # each direction's largest damping force / the largest


def check_dissipation(scn, rec=None, tol=1e-6):
    """The damper opposes the motion: ``(F(v) - F(0)) v >= 0`` on its steady
    characteristic over +-2 m/s, it damps in both directions (on each side
    the largest ``(F(v) - F(0)) sign(v)`` is at least ``SIDE_DAMPING_MIN`` of
    the largest force: a side without it does no work over a cycle), and it
    took energy out over the run."""
    damper = make_damper(scn.damper, base_dir=scn.base_dir)
    f0 = damper.static_force()
    v = np.concatenate([-np.geomspace(2.0, 1e-3, 30), np.geomspace(1e-3, 2.0, 30)])
    if damper.hydraulic:
        f = np.array([hy.steady_force(damper.constants, x) for x in v])
    else:
        f = np.array([damper.curve(x)[0] for x in v])
    scale = max(np.max(np.abs(f - f0)), 1.0)
    against = np.maximum(-(f - f0) * np.sign(v), 0.0) / scale
    worst = int(np.argmax(against))
    value = float(against[worst])
    details = {'vel_mps': v.tolist(), 'force_N': f.tolist()}
    meaning = ('largest force of the steady characteristic that pushes along the motion '
               '(F(v) - F(0) with the sign of -v), relative to the largest damper force')
    if value > tol:
        meaning += f'; at {v[worst]:+.3g} m/s: {f[worst] - f0:+.4g} N'
    share = {side: float(np.max(np.maximum((f - f0) * np.sign(v), 0.0)[sel])) / scale
             for side, sel in (('compression', v < 0), ('rebound', v > 0))}
    details['damping_share'] = share
    weak = min(share, key=share.get)
    if share[weak] < SIDE_DAMPING_MIN:     # the value: 1 for a side without damping
        value = max(value, 1.0 - share[weak] / SIDE_DAMPING_MIN)
        meaning += (f'; no {weak} damping: its largest force against the motion is '
                    f'{100 * share[weak]:.3g} % of the largest (at least '
                    f'{100 * SIDE_DAMPING_MIN:g} %)')
    passed = value <= tol
    if rec is not None and rec.complete:
        x, force = rec['damper_stroke_m'], rec['damper_force_N']
        work = float(np.sum(0.5 * (force[:-1] + force[1:]) * np.diff(x)))
        details['damper_work_J'] = work
        meaning += f'; damper work over the run {work:.4g} J (must be > 0)'
        passed = passed and work > -tol
    return Check('damper dissipation', value, tol, bool(passed), 'relative', meaning,
                 "the damper's force has the wrong sign somewhere (a table or curve with "
                 'compression positive?): forces are positive in rebound (extension)', details)


def check_bench(scn, tol=0.01):
    if scn.damper.mode not in HYDRAULIC_MODES:
        return skipped('bench steady state', f'the {scn.damper.mode} damper has no valves '
                       'to compare with the closed-form valve equations')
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
    return Check('bench steady state', worst, tol, bool(worst <= tol), 'relative',
                 'force at constant stroke velocity after 50 ms against the closed-form valve '
                 'equations, largest relative error', 'check the valve parameters: a '
                 'regime the solver does not reach steady state in (very soft gas, '
                 'cavitation)', {'points': pts})


def check_weighting(tol=0.006):
    err = max(abs(1000 * abs(iso2631.wk_response(f)) / w - 1) for f, w in WK_TABLE.items())
    return Check('ISO 2631 Wk weighting', float(err), tol, bool(err <= tol), 'relative',
                 'largest relative deviation from ISO 2631-1 Table 3 at nominal frequencies',
                 'report it')


def check_road(scn, tol=0.2):
    if not isinstance(scn.road, roads.Iso8608Road):
        return skipped('road PSD', f'a {scn.road.type} road has no ISO 8608 class to compare '
                       'with')
    length = max(scn.road.speed_mps * scn.scenario.duration_s, 200.0)
    x, z = roads.iso8608_heights(scn.road, 2 ** np.ceil(np.log2(length)), scn.scenario.seed)
    nper = min(len(z), 4096)
    n, p = spectra.cross_spectrum(z, z, 1 / (x[1] - x[0]), nper, nper // 2)
    p = p.real
    band = (n >= max(scn.road.n_min_per_m, 2 / x[-1])) & (n <= scn.road.n_max_per_m)
    ratio = float(np.exp(np.mean(np.log(p[band] / roads.iso8608_spectrum(
        scn.road.road_class, n[band])))))
    return Check('road PSD', abs(ratio - 1), tol, bool(abs(ratio - 1) <= tol), 'relative',
                 f'relative deviation of the generated profile\'s PSD from the class '
                 f'{scn.road.road_class} level (geometric mean over the band)',
                 'use a longer road')
