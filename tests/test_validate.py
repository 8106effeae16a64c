"""`dssa validate`: passes healthy cars, fails broken ones on the right check."""

import copy
import json

import numpy as np
import pytest

from dssa_mujoco.analysis import checks as K, linear, spectra, validate as V
from dssa_mujoco.apps.cli import main
from dssa_mujoco.vehicles import kinds as simulation, quarter_car
from dssa_mujoco.scenario import bundled, load_scenario

SCENARIOS = sorted(bundled())

# Front corners of realistic cars (typical published values: sprung mass per
# corner, wheel and hub, coil spring rate at the wheel, tire rate).
CARS = {
    '500 kg body, 30 kN/m, 45 kg wheel': {'body_mass_kg': 500, 'spring_k_N_per_m': 30e3,
                                          'wheel_mass_kg': 45},
    'small car': {'body_mass_kg': 280, 'wheel_mass_kg': 30, 'spring_k_N_per_m': 20e3,
                  'tire_k_N_per_m': 190e3},
    'SUV': {'body_mass_kg': 600, 'wheel_mass_kg': 60, 'spring_k_N_per_m': 50e3,
            'tire_k_N_per_m': 300e3},
    'sports car': {'body_mass_kg': 320, 'wheel_mass_kg': 35, 'spring_k_N_per_m': 60e3,
                   'tire_k_N_per_m': 260e3},
}


def car(name, scenario='iso8608_C_60kmh', duration_s=4.0, **extra):
    sets = [f'vehicle.{k}={v}' for k, v in CARS[name].items()]
    sets += [f'scenario.duration_s={duration_s}'] + [f'{k}={v}' for k, v in extra.items()]
    return load_scenario(scenario, overrides=sets)[0]


def by_name(checks):
    return {c.name: c for c in checks}


@pytest.mark.slow
@pytest.mark.parametrize('name', SCENARIOS)
def test_bundled_scenarios_pass_validation(name, tmp_path, capsys):
    short = [] if name.startswith('dyno') else ['--set', 'scenario.duration_s=4.0']
    out = tmp_path / 'v'
    code = main(['validate', name, '--out', str(out), '--quiet'] + short)
    report = json.loads((out / 'validation.json').read_text())
    failed = [c for c in report['checks'] if not c['passed']]
    assert code == 0, failed
    status = {c['name']: c['status'] for c in report['checks']}
    assert status['bench steady state'] == 'pass'
    assert status['ISO 2631 Wk weighting'] == 'pass'
    assert status['damper dissipation'] == 'pass'
    vehicle = ('timestep convergence', 'fluid conservation', 'energy balance', 'linear limit')
    if name.startswith('dyno'):
        assert {status[n] for n in vehicle} == {'skipped'}
    else:
        assert {status[n] for n in vehicle} == {'pass'}
    assert status['road PSD'] == ('pass' if 'iso8608' in name else 'skipped')
    assert 'pass' in (out / 'validation.html').read_text()


@pytest.mark.slow
@pytest.mark.parametrize('name', sorted(CARS))
def test_realistic_cars_pass_validation(name):
    checks = V.validate(car(name))
    assert all(c.passed for c in checks), K.summary(checks)
    assert by_name(checks)['linear limit'].value < 2e-4


@pytest.mark.slow
def test_linear_limit_explains_the_old_stepped_sine_error():
    """The old check set |simulated| against the steady-state theory; the free
    transient the fade-in starts had not died out in its window, which at 3 Hz,
    above the body mode, is > 1 % of the small forced response.  The same fit
    applied to the exact linear solution of the same road sees the same
    transient: the model itself is within 2e-4."""
    scn = car('500 kg body, 30 kN/m, 45 kg wheel')
    c = V.check_linear_limit(scn)
    assert c.passed and c.value < 2e-4
    f = np.array(c.details['f_hz'])
    c_lin = float(np.mean(K.equivalent_linear(scn)))
    mats, body = V.linear_matrices(scn, c_lin)
    steady = np.abs(spectra.linear_response(*mats, f)[:, body])
    old_error = np.abs(np.array(c.details['simulated']) / steady - 1)
    assert old_error[f == 3.0][0] > 0.01
    np.testing.assert_allclose(c.details['simulated'], c.details['reference'], rtol=2e-4)


def test_time_response_matches_the_frequency_response():
    scn = car('SUV')
    mats, body = V.linear_matrices(scn, 1500.0)
    f = 2.0
    t = np.arange(0, 20, 1e-3)
    z = 0.01 * np.sin(2 * np.pi * f * t)
    v = 0.01 * 2 * np.pi * f * np.cos(2 * np.pi * f * t)
    x = linear.time_response(*mats, t, z, v)[:, body]
    m = t > 15
    got = spectra.sine_amplitude(t[m], x[m], f) / spectra.sine_amplitude(t[m], z[m], f)
    want = spectra.linear_response(*mats, np.array([f]))[0, body]
    # inputs linear between samples: (2 pi f h)^2 / 12 = 1.3e-5 at 2 Hz, 1 ms
    assert abs(got - want) / abs(want) < 3e-5


@pytest.mark.slow
def test_a_coarse_step_fails_with_a_one_line_summary(tmp_path, capsys):
    code = main(['validate', 'bump_30kmh', '--out', str(tmp_path / 'v'), '--quiet',
                 '--set', 'scenario.timestep_s=0.005', '--set', 'scenario.duration_s=3.0'])
    assert code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error: ') and 'timestep convergence' in err[0]


@pytest.mark.parametrize('name', sorted(CARS))
def test_a_coarse_step_fails_convergence_on_every_car(name):
    scn = car(name, scenario='pothole_40kmh', duration_s=3.0, **{'scenario.timestep_s': 0.005})
    _, c = K.check_convergence(scn)
    assert not c.passed and c.value > 2 * K.CONVERGENCE_TOL


def test_a_sign_flipped_damper_fails_the_dissipation_check(tmp_path):
    table = tmp_path / 'flipped.csv'
    table.write_text('vel_mps,force_N\n-1.0,800.0\n0.0,0.0\n1.0,-1700.0\n')
    scn = car('small car', **{'damper.table.path': f'"{table}"', 'damper.mode': '"table"'})
    c = K.check_dissipation(scn)
    assert not c.passed and c.value == pytest.approx(1.0)
    table.write_text('vel_mps,force_N\n-1.0,-800.0\n0.0,0.0\n1.0,1700.0\n')
    assert K.check_dissipation(scn).passed


def _patched_model(monkeypatch, edit):
    """Make the compiled model differ from the parameters as ``edit`` says."""
    original = quarter_car.trapezoidal_model

    def broken(m):
        m = copy.copy(m)
        edit(m)
        return original(m)
    monkeypatch.setattr(quarter_car, 'trapezoidal_model', broken)


def test_a_non_dissipative_element_fails_the_energy_balance(monkeypatch):
    scn = car('500 kg body, 30 kN/m, 45 kg wheel', duration_s=6.0)
    ok = K.check_energy(scn, simulation.simulate(scn))
    assert ok.passed

    def negative_spring_damping(m):   # the coil spring feeds energy in
        m.tendon_damping[1] = -300.0
    _patched_model(monkeypatch, negative_spring_damping)
    c = K.check_energy(scn, simulation.simulate(scn))
    assert not c.passed and c.value > 10 * c.tolerance


@pytest.mark.slow
def test_a_wrong_element_in_the_model_fails_the_linear_limit(monkeypatch):
    scn = car('SUV')

    def stiffer_spring(m):   # 2 % stiffer than the parameters say
        m.tendon_stiffness[1] *= 1.02
    _patched_model(monkeypatch, stiffer_spring)
    c = V.check_linear_limit(scn)
    assert not c.passed and c.value > 3 * c.tolerance


@pytest.mark.slow
def test_output_states_values_against_tolerances_and_skips_what_does_not_apply(tmp_path):
    scn = load_scenario('rig_sine', overrides=['scenario.duration_s=3.0'])[0]
    checks = V.validate(scn)
    road = by_name(checks)['road PSD']
    assert road.status == 'skipped' and 'ISO 8608' in road.skipped
    assert road.line().startswith('skipped') and 'tolerance' not in road.line()
    conv = by_name(checks)['timestep convergence']
    assert conv.tolerance == K.CONVERGENCE_TOL     # the value itself, not a fraction of it
    assert conv.result().endswith('(tolerance 1 %)') and ' % ' in conv.result()
    V.write(checks, scn, tmp_path)
    data = json.loads((tmp_path / 'validation.json').read_text())
    rows = {c['name']: c for c in data['checks']}
    assert rows['road PSD']['value'] is None and rows['road PSD']['status'] == 'skipped'
    assert rows['energy balance']['unit'] == 'relative'
    assert rows['energy balance']['result'].endswith('(tolerance 0.5 %)')
    page = (tmp_path / 'validation.html').read_text()
    assert 'skipped: a sine road has no ISO 8608 class' in page
    assert '>1 %<' in page      # the tolerance with its unit


def test_summary_names_failed_checks_with_units():
    c = K.Check('energy balance', 0.0123, 0.005, False)
    assert K.summary([c]) == '1 of 1 checks failed: energy balance 1.23 % (tolerance 0.5 %)'
    assert K.summary([K.skipped('road PSD', 'no class')]) == ''


def test_energy_balance_closes_to_second_order_on_a_short_run():
    """A 3 s rig run: the work sums cover the whole run (first and last half
    steps included), so nothing but the step's own error is left over."""
    values = []
    for dt in (1e-3, 5e-4):
        scn = load_scenario('rig_sine', overrides=['scenario.duration_s=3.0',
                                                   f'scenario.timestep_s={dt}',
                                                   f'output.sample_hz={1 / dt}'])[0]
        c = K.check_energy(scn, simulation.simulate(scn))
        values.append(c.value)
    assert values[0] < 1e-4
    assert values[1] < values[0] / 3       # second order: a quarter per halving


def test_validate_fails_a_sign_flipped_damper_table_end_to_end(tmp_path, capsys):
    table = tmp_path / 'flipped.csv'
    table.write_text('vel_mps,force_N\n-1.0,800.0\n0.0,0.0\n1.0,-1700.0\n')
    out = tmp_path / 'v'
    code = main(['validate', 'bump_30kmh', '--out', str(out), '--quiet',
                 '--set', 'scenario.duration_s=2.0', '--set', f'damper.table.path="{table}"',
                 '--set', 'damper.mode="table"'])
    assert code == 1
    assert 'damper dissipation' in capsys.readouterr().err
    report = json.loads((out / 'validation.json').read_text())
    status = {c['name']: c['status'] for c in report['checks']}
    assert status['damper dissipation'] == 'FAIL'
    assert status['fluid conservation'] == 'skipped' and status['road PSD'] == 'skipped'
    assert status['linear limit'] == 'skipped'     # no stable linear limit to compare with


@pytest.mark.parametrize('side', ['compression', 'rebound'])
def test_a_damper_without_damping_on_one_side_fails_the_dissipation_check(tmp_path, side):
    """A sheet of magnitudes fitted as written: no compression damping (a
    constant 144 N at every compression speed) passed as "0 %"."""
    slopes = '[1e-10, 1e-10, 1e-10]'
    damped = '[3000.0, 1500.0, 800.0]'
    over = {'damper.mode': '"piecewise"', 'damper.piecewise.static_force_N': '144.0',
            'damper.piecewise.compression_slopes_Ns_per_m':
                slopes if side == 'compression' else damped,
            'damper.piecewise.rebound_slopes_Ns_per_m':
                slopes if side == 'rebound' else damped}
    c = K.check_dissipation(car('small car', **over))
    assert not c.passed and c.value == pytest.approx(1.0, abs=1e-6)
    assert f'no {side} damping' in c.meaning
    assert c.details['damping_share'][side] < 1e-9
    over[f'damper.piecewise.{side}_slopes_Ns_per_m'] = '[1000.0, 500.0, 200.0]'
    assert K.check_dissipation(car('small car', **over)).passed


HEAVY_CAR = {'vehicle.body_mass_kg': 2500.0,          # inertias scaled with the mass
             'vehicle.body_pitch_inertia_kg_m2': 2200.0 * 2500 / 1400,
             'vehicle.body_roll_inertia_kg_m2': 500.0 * 2500 / 1400,
             'vehicle.front.spring_k_N_per_m': 50000.0, 'vehicle.rear.spring_k_N_per_m': 45000.0}


@pytest.mark.slow
def test_a_heavy_full_car_passes_and_fails_at_a_coarse_step():
    """A healthy 2500 kg car: its linear limit is the model against the exact
    solution of the same input (no settling transient in it), so it passes;
    at a 5 ms step the convergence check still fails it."""
    sets = [f'{k}={v}' for k, v in HEAVY_CAR.items()] + ['scenario.duration_s=2.0']
    scn, _ = load_scenario('full_car_left_bump_40kmh', overrides=sets)
    checks = by_name(V.validate(scn))
    assert all(c.passed for c in checks.values()), K.summary(list(checks.values()))
    assert checks['linear limit'].value < 2e-4
    assert {'heave_relative_difference', 'pitch_relative_difference',
            'roll_relative_difference'} <= set(checks['linear limit'].details)
    coarse, _ = load_scenario('full_car_left_bump_40kmh',
                              overrides=sets + ['scenario.timestep_s=0.005'])
    from dssa_mujoco.analysis.full_car_validate import check_convergence
    _, conv = check_convergence(coarse)
    assert not conv.passed and conv.value > 0.1
