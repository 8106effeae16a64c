"""Fitting damper models to measured data."""

import dataclasses
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from dssa_mujoco.apps.cli import main
from dssa_mujoco.errors import InputError
from dssa_mujoco.files import read_csv, write_csv
from dssa_mujoco.damper import fit, hydraulics as hy
from dssa_mujoco.damper.damper_params import HydraulicParams
from dssa_mujoco.damper.dampers import make_damper, piecewise_force
from dssa_mujoco.damper.dyno import loops_table
from dssa_mujoco.mj.dyno_bench import run_dyno
from dssa_mujoco.params import _toml_value, dumps_toml
from dssa_mujoco.scenario import load_scenario

DATA = Path(__file__).parent / 'data'
# A published 13-point characteristic (see the file's header for its source).
XC90 = DATA / 'xc90_rear_damper.csv'

RNG = np.random.default_rng(42)
PUBLISHED = """vel_mps,force_N
0.052,150
0.131,310
0.262,480
0.393,590
0.524,700
0.786,900
1.048,1100
-0.052,-95
-0.131,-170
-0.262,-250
-0.393,-305
-0.524,-360
-0.786,-460
-1.048,-560
"""


def _write_series(path, t, x, f):
    rows = ['t_s,stroke_m,force_N'] + [f'{a:.6f},{b:.9f},{c:.6f}' for a, b, c in zip(t, x, f)]
    path.write_text('\n'.join(rows) + '\n')


def test_linear_fit_recovers_coefficients(tmp_path):
    t = np.arange(0, 4, 1e-3)
    x = 0.03 * np.sin(2 * np.pi * 1.5 * t)
    v = 0.03 * 2 * np.pi * 1.5 * np.cos(2 * np.pi * 1.5 * t)
    f = -120 + np.where(v > 0, 2100 * v, 900 * v) + RNG.normal(0, 10, len(t))
    _write_series(tmp_path / 'lin.csv', t, x, f)
    r = fit.fit(fit.read_data(tmp_path / 'lin.csv'), 'linear')
    p = r.damper.linear
    assert p.c_rebound_Ns_per_m == pytest.approx(2100, rel=0.02)
    assert p.c_compression_Ns_per_m == pytest.approx(900, rel=0.02)
    assert p.static_force_N == pytest.approx(-120, abs=5)


def test_piecewise_fit_recovers_knees_and_slopes(tmp_path):
    truth = ((0.08, 0.4), (3500, 1200, 700), (0.06, 0.35), (1800, 600, 400))
    a = np.array([-100, *truth[0], *truth[1], *truth[2], *truth[3]], dtype=float)
    v = np.linspace(-1.2, 1.2, 1201)
    f = np.array([piecewise_force(a, x)[0] for x in v]) + RNG.normal(0, 5, len(v))
    (tmp_path / 'pw.csv').write_text('vel_mps,force_N\n' + '\n'.join(
        f'{a},{b}' for a, b in zip(v, f)) + '\n')
    r = fit.fit(fit.read_data(tmp_path / 'pw.csv'), 'piecewise')
    p = r.damper.piecewise
    np.testing.assert_allclose(p.rebound_slopes_Ns_per_m, truth[1], rtol=0.1)
    np.testing.assert_allclose(p.compression_slopes_Ns_per_m, truth[3], rtol=0.1)
    np.testing.assert_allclose(p.rebound_knees_mps, truth[0], rtol=0.15)
    assert r.rel_rms_residual < 0.02


def test_hydraulic_fit_recovers_a_perturbed_damper(tmp_path):
    truth = HydraulicParams()
    truth = dataclasses.replace(truth, piston_valve=dataclasses.replace(
        truth.piston_valve, bleed_area_m2=1.6e-6,
        rebound=dataclasses.replace(truth.piston_valve.rebound, crack_Pa=8e5)))
    carr = truth.constants('passive')
    v = np.concatenate([-np.geomspace(0.02, 1.2, 15), np.geomspace(0.02, 1.2, 15)])
    f = np.array([hy.steady_force(carr, x) for x in v]) * (1 + RNG.normal(0, 0.01, len(v)))
    (tmp_path / 'ch.csv').write_text('vel_mps,force_N\n' + '\n'.join(
        f'{a},{b}' for a, b in zip(v, f)) + '\n')
    r = fit.fit(fit.read_data(tmp_path / 'ch.csv'), 'hydraulic')
    assert r.rel_rms_residual < 0.02
    assert r.damper.hydraulic.piston_valve.bleed_area_m2 == pytest.approx(1.6e-6, rel=0.15)


@pytest.mark.parametrize('model, tol', [('piecewise', 0.05), ('hydraulic', 0.10)])
def test_published_style_table(tmp_path, model, tol):
    (tmp_path / 'pub.csv').write_text(PUBLISHED)
    r = fit.fit(fit.read_data(tmp_path / 'pub.csv'), model)
    assert r.rel_rms_residual < tol


def test_fit_command_and_use_in_a_road_run(tmp_path):
    (tmp_path / 'pub.csv').write_text(PUBLISHED)
    out = tmp_path / 'fit'
    assert main(['fit', str(tmp_path / 'pub.csv'), '--model', 'piecewise', '--out', str(out),
                 '--quiet']) == 0
    info = json.loads((out / 'fit.json').read_text())
    assert {'rms_residual_N', 'rel_rms_residual', 'parameters', 'data'} <= set(info)
    assert (out / 'fit.png').exists()
    run = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--params', str(out / 'fitted.toml'), '--out', str(run),
                 '--quiet', '--set', 'scenario.duration_s=1.0']) == 0
    assert 'mode = "piecewise"' in (run / 'scenario.resolved.toml').read_text()


@pytest.mark.parametrize('text, expect', [
    ('speed,force\n1,2\n', 'needs columns'),
    ('vel_mps,force_N\n' + '\n'.join(f'{i},{i}' for i in range(3)) + '\n', 'too little data'),
    ('vel_mps,force_N\n' + '\n'.join(f'{i},{i}' for i in range(9)) + '\n0.5,nan\n',
     'not finite'),
    ('vel_mps,force_N\n' + '\n'.join(f'{i},{i}' for i in range(9)) + '\nfast,3\n',
     'not a number'),
])
def test_bad_data_is_a_clear_error(tmp_path, capsys, text, expect):
    (tmp_path / 'bad.csv').write_text(text)
    assert main(['fit', str(tmp_path / 'bad.csv'), '--out', str(tmp_path / 'o'), '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0] and 'bad.csv' in err[0]


def _sheet(tmp_path, points, name='sheet.csv', weights=None):
    head = 'vel_mps,force_N' + (',weight' if weights is not None else '')
    rows = [f'{v},{f}' + (f',{w}' if weights is not None else '')
            for (v, f), w in zip(points, weights if weights is not None else [None] * len(points))]
    (tmp_path / name).write_text('\n'.join([head] + rows) + '\n')
    return tmp_path / name


# Six points of the published characteristic: three velocities per direction,
# the common industrial data-sheet format.
SIX = [(0.104, 658), (0.312, 1224), (0.832, 2652), (-0.104, -895), (-0.312, -1119),
       (-0.832, -1751)]


@pytest.mark.slow
@pytest.mark.parametrize('model', ['linear', 'piecewise'])
def test_six_point_data_sheet_is_fitted_and_reproduced_on_the_bench(tmp_path, model):
    data = _sheet(tmp_path, SIX)
    out = tmp_path / 'fit'
    assert main(['fit', str(data), '--model', model, '--out', str(out), '--quiet']) == 0
    info = json.loads((out / 'fit.json').read_text())
    worst = info['worst_rel_error']
    if model == 'piecewise':     # knees at the data points: exact
        assert worst < 1e-9
    bench = tmp_path / 'bench'
    speeds = sorted({abs(v) for v, _ in SIX})
    assert main(['dyno', 'dyno_sine_series', '--params', str(out / 'fitted.toml'), '--out',
                 str(bench), '--quiet', '--set', 'dyno.amplitudes_m=[0.05]', '--set',
                 f'dyno.peak_velocities_mps={speeds}']) == 0
    ch = read_csv(bench / 'characteristic.csv')
    for v, f in SIX:
        i = int(np.argmin(np.abs(ch['peak_vel_mps'] - abs(v))))
        got = ch['force_rebound_N'][i] if v > 0 else ch['force_compression_N'][i]
        err = abs(got - f) / abs(f)
        assert err <= worst + 2e-3          # the bench reproduces the fit's own error
        if model == 'piecewise':
            assert err < 0.05


@pytest.mark.parametrize('model', ['linear', 'piecewise'])
def test_a_zero_velocity_point_fixes_the_static_force(tmp_path, model):
    r = fit.fit(fit.read_data(_sheet(tmp_path, SIX + [(0.0, -120.0)])), model)
    params = getattr(r.damper, model)
    assert params.static_force_N == -120.0
    assert r.notes['static_force'].startswith('fixed')


def test_every_point_counts_on_the_published_characteristic():
    """Relative residuals: the low-speed points are fitted as well as the large
    forces, and the table's (0, 0) point is kept."""
    r = fit.fit(fit.read_data(XC90), 'piecewise')
    assert r.damper.piecewise.static_force_N == 0.0
    assert r.worst['rel_error'] < 0.05
    d = fit.read_data(XC90)
    low = np.abs(d.vel_mps) == 0.04
    rel = np.abs(r.predicted_N[low] - d.force_N[low]) / np.abs(d.force_N[low])
    assert rel.max() < 0.02


def test_a_weight_column_weights_the_points(tmp_path):
    pts = SIX + [(0.05, 500.0)]
    plain = fit.fit(fit.read_data(_sheet(tmp_path, pts, 'a.csv')), 'linear')
    heavy = fit.fit(fit.read_data(_sheet(tmp_path, pts, 'b.csv', [1] * 6 + [100])), 'linear')
    f_plain = plain.predicted_N[-1]
    f_heavy = heavy.predicted_N[-1]
    assert abs(f_heavy - 500.0) < 0.5 * abs(f_plain - 500.0)


def test_hydraulic_fit_of_a_characteristic_cannot_identify_an_orifice():
    r = fit.fit(fit.read_data(XC90), 'hydraulic')
    assert r.damper.mode == 'passive'
    assert 'not identifiable' in r.notes['orifice']
    assert r.rel_rms_residual < 0.05


@pytest.mark.slow
def test_the_dynos_characteristic_csv_is_fit_input(tmp_path):
    out = tmp_path / 'd'
    assert main(['dyno', 'dyno_sine_series', '--damper', 'hard', '--out', str(out), '--quiet',
                 '--set', 'dyno.amplitudes_m=[0.05]', '--set',
                 'dyno.peak_velocities_mps=[0.05, 0.26, 0.52]']) == 0
    d = fit.read_data(out / 'characteristic.csv')
    ch = read_csv(out / 'characteristic.csv')
    assert d.kind == 'characteristic' and len(d.force_N) == 2 * len(ch['peak_vel_mps'])
    np.testing.assert_array_equal(np.sort(d.force_N),
                                  np.sort(np.concatenate([ch['force_rebound_N'],
                                                          ch['force_compression_N']])))
    r = fit.fit(d, 'piecewise')
    assert r.worst['rel_error'] < 1e-9


def test_toml_values_are_plain_numbers():
    assert _toml_value(np.float64(1587.25)) == '1587.25'
    assert _toml_value(np.int64(3)) == '3'
    text = dumps_toml({'damper': {'linear': {'c_rebound_Ns_per_m': np.float64(2.5)}}})
    assert tomllib.loads(text)['damper']['linear']['c_rebound_Ns_per_m'] == 2.5


@pytest.mark.parametrize('model', fit.MODELS)
def test_fit_round_trip_through_params(tmp_path, model):
    """fit -> fitted.toml (plain TOML) -> dssa run --params: the run's damper
    is the fitted one and reproduces the fit."""
    out = tmp_path / 'fit'
    assert main(['fit', str(XC90), '--model', model, '--out', str(out), '--quiet']) == 0
    toml = tomllib.loads((out / 'fitted.toml').read_text())
    run = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--params', str(out / 'fitted.toml'), '--out', str(run),
                 '--quiet', '--set', 'scenario.duration_s=0.5']) == 0
    resolved = tomllib.loads((run / 'scenario.resolved.toml').read_text())
    assert resolved['damper']['mode'] == toml['damper']['mode']
    scn, _ = load_scenario('bump_30kmh', params_files=[out / 'fitted.toml'])
    damper = make_damper(scn.damper)
    d = fit.read_data(XC90)
    r = fit.fit(d, model)
    got = np.array([damper.steady_force(v) for v in d.vel_mps])
    np.testing.assert_allclose(got, r.predicted_N, rtol=1e-6, atol=1e-6)
    info = json.loads((out / 'fit.json').read_text())
    assert info['worst_rel_error'] == pytest.approx(r.worst['rel_error'])
    assert {'line', 'vel_mps', 'force_N', 'predicted_N'} <= set(info['worst_point'])


def _perturbed():
    h = HydraulicParams()
    pv, bv = h.piston_valve, h.body_valve
    return dataclasses.replace(
        h, piston_valve=dataclasses.replace(pv, bleed_area_m2=1.5e-6, rebound=dataclasses.replace(
            pv.rebound, crack_Pa=7.5e5)),
        body_valve=dataclasses.replace(bv, compression=dataclasses.replace(
            bv.compression, crack_Pa=3.4e5)),
        orifice=dataclasses.replace(h.orifice, width_m=1.8e-3))


@pytest.fixture(scope='module')
def bench_loops(tmp_path_factory):
    """Noise-free dyno loops of a perturbed damper, with and without its orifice."""
    scn, _ = load_scenario('dyno_sine_series', overrides=[
        'dyno.amplitudes_m=[0.005, 0.025]', 'dyno.peak_velocities_mps=[0.13, 0.52]'])
    scn = dataclasses.replace(scn, damper=dataclasses.replace(scn.damper,
                                                              hydraulic=_perturbed()))
    folder = tmp_path_factory.mktemp('loops')
    paths = {}
    for mode in ('dssa', 'passive'):
        paths[mode] = folder / f'{mode}.csv'
        write_csv(paths[mode], loops_table(run_dyno(scn, mode)))
    return paths


@pytest.mark.slow
def test_hydraulic_fit_recovers_a_dssa_from_its_loops(bench_loops):
    r = fit.fit(fit.read_data(bench_loops['dssa']), 'hydraulic')
    assert r.damper.mode == 'dssa' and r.notes['orifice'].startswith('identified')
    assert r.rel_rms_residual < 0.005
    got, want = (fit.hydraulic_parameters(p) for p in (r.damper.hydraulic, _perturbed()))
    for name in got:
        assert got[name] == pytest.approx(want[name], rel=0.015), name


@pytest.mark.slow
def test_hydraulic_fit_of_passive_loops_invents_no_orifice(bench_loops):
    r = fit.fit(fit.read_data(bench_loops['passive']), 'hydraulic')
    assert r.damper.mode == 'passive'
    assert r.notes['orifice'].startswith('not identified')
    assert r.rel_rms_residual < 0.005


@pytest.mark.slow
def test_hydraulic_fit_of_a_random_test(tmp_path):
    """A time series without a frequency (the seed's 2-30 Hz random stroke) is
    simulated at the steps its stroke's top frequency needs."""
    scn, _ = load_scenario('dyno_random', overrides=['dyno.random_duration_s=3.0'])
    path = tmp_path / 'random.csv'
    write_csv(path, loops_table(run_dyno(scn, 'passive')))
    d = fit.read_data(path)
    assert fit._top_frequency(d.tests[0][1], d.tests[0][0]) == pytest.approx(30.0, rel=0.05)
    r = fit.fit(d, 'hydraulic')
    assert r.damper.mode == 'passive' and r.rel_rms_residual < 0.02


def test_too_few_points_for_the_hydraulic_model_is_a_clear_error(tmp_path, capsys):
    data = _sheet(tmp_path, SIX[:2] + SIX[3:5])     # four points, six parameters
    assert main(['fit', str(data), '--model', 'hydraulic', '--out', str(tmp_path / 'o'),
                 '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'too little data for the hydraulic model' in err[0]


def test_the_damper_layer_imports_no_mujoco_and_no_layer_above():
    """damper/ (the physics, its bench programme and its fitting) imports
    neither MuJoCo nor mj/, vehicles/, analysis/ or apps/."""
    import ast

    import dssa_mujoco.damper as pkg
    above = ('mujoco', 'dssa_mujoco.mj', 'dssa_mujoco.vehicles', 'dssa_mujoco.analysis',
             'dssa_mujoco.apps')
    found = []
    for path in sorted(Path(pkg.__file__).parent.glob('*.py')):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ''
                if node.level:   # relative: from the damper package
                    up = 'dssa_mujoco.damper'.split('.')[:3 - node.level]
                    base = '.'.join(up + ([base] if base else []))
                names = [base] + [f'{base}.{a.name}' for a in node.names]
            else:
                continue
            found += [(path.name, n) for n in names
                      if any(n == a or n.startswith(a + '.') for a in above)]
    assert found == []


FOUR = SIX[:2] + SIX[3:5]
XC90_NO_ZERO = [(v, f) for v, f in zip(*np.loadtxt(XC90, delimiter=',', skiprows=9,
                                                    unpack=True)) if v != 0]


@pytest.mark.parametrize('points', [FOUR, SIX, XC90_NO_ZERO], ids=['four', 'six', 'xc90'])
def test_a_data_sheet_without_a_zero_velocity_point_keeps_no_static_force(tmp_path, points):
    """The sheet cannot tell the force at rest: it is kept at 0 (not fitted into
    a tension at rest that pulls at small compression speeds)."""
    r = fit.fit(fit.read_data(_sheet(tmp_path, points)), 'piecewise')
    damper = make_damper(r.damper)
    assert abs(damper.static_force()) <= 1.0
    assert damper.steady_force(-0.02) < 0 < damper.steady_force(0.02)
    assert r.worst['rel_error'] <= 0.10
    assert r.notes['static_force'].startswith('fixed at 0 N') and '--static-force' in \
        r.notes['static_force']
    lin = fit.fit(fit.read_data(_sheet(tmp_path, points, 'l.csv')), 'linear')
    assert lin.damper.linear.static_force_N == 0.0


def test_a_hydraulic_fit_of_a_sheet_says_the_gas_force_is_kept(tmp_path):
    """The hydraulic model's static force is its gas force: a sheet that cannot
    tell it keeps the precharge and says so; a given static force sets it."""
    data = fit.read_data(_sheet(tmp_path, XC90_NO_ZERO))
    r = fit.fit(data, 'hydraulic')
    assert r.damper.hydraulic.gas_precharge_Pa == HydraulicParams().gas_precharge_Pa
    assert 'cannot tell the static force' in r.notes['static_force']
    assert '--static-force' in r.notes['static_force']
    r = fit.fit(data, 'hydraulic', static_force_N=-300.0)
    a_rod = np.pi / 4 * r.damper.hydraulic.rod_diameter_m ** 2
    p = r.damper.hydraulic
    assert -(p.gas_precharge_Pa - p.atmospheric_pressure_Pa) * a_rod == pytest.approx(-300.0)
    assert 'as given' in r.notes['static_force']


@pytest.mark.parametrize('model', ['linear', 'piecewise'])
def test_static_force_option_fixes_the_force_at_rest(tmp_path, model):
    out = tmp_path / 'fit'
    assert main(['fit', str(_sheet(tmp_path, SIX)), '--model', model, '--out', str(out),
                 '--static-force', '-150', '--quiet']) == 0
    toml = tomllib.loads((out / 'fitted.toml').read_text())
    assert toml['damper'][model]['static_force_N'] == -150.0
    info = json.loads((out / 'fit.json').read_text())
    assert info['notes']['static_force'] == 'fixed at -150 N as given (--static-force)'


def test_a_time_series_still_fits_its_static_force(tmp_path):
    t = np.arange(0, 2, 1e-3)
    x = 0.03 * np.sin(2 * np.pi * 1.5 * t)
    v = np.gradient(x, t)
    _write_series(tmp_path / 's.csv', t, x, -80 + 1500 * v)
    r = fit.fit(fit.read_data(tmp_path / 's.csv'), 'linear')
    assert r.damper.linear.static_force_N == pytest.approx(-80, abs=3)
    assert r.notes['static_force'] == 'fitted'


@pytest.mark.parametrize('points, side', [
    ([(v, abs(f)) for v, f in SIX], 'every compression force is positive'),
    ([(v, -abs(f)) for v, f in SIX], 'every rebound force is negative'),
])
def test_a_sheet_in_another_sign_convention_is_refused(tmp_path, capsys, points, side):
    data = _sheet(tmp_path, points)
    assert main(['fit', str(data), '--out', str(tmp_path / 'o'), '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and side in err[0] and 'sheet.csv' in err[0]
    assert 'compression: negative velocity, negative force' in err[0]
    assert 'line 7' in err[0] if side.startswith('every compression') else 'line 4' in err[0]


def test_a_dyno_characteristic_with_compression_magnitudes_is_refused(tmp_path):
    path = tmp_path / 'characteristic.csv'
    path.write_text('peak_vel_mps,force_rebound_N,force_compression_N\n'
                    '0.1,300,144\n0.5,900,144\n1.0,1500,144\n')
    with pytest.raises(InputError, match='every compression force is positive'):
        fit.read_data(path)


def test_static_force_that_is_not_finite_is_an_input_error(tmp_path, capsys):
    assert main(['fit', str(_sheet(tmp_path, SIX)), '--out', str(tmp_path / 'o'),
                 '--static-force', 'nan', '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--static-force' in err[0]


def test_fit_json_records_the_velocity_range_and_runs_beyond_it_say_so(tmp_path):
    from dssa_mujoco.damper.dampers import extrapolation_note
    out = tmp_path / 'fit'
    assert main(['fit', str(_sheet(tmp_path, SIX)), '--model', 'piecewise', '--out', str(out),
                 '--quiet']) == 0
    info = json.loads((out / 'fit.json').read_text())
    assert info['data']['velocity_range_mps'] == [-0.832, 0.832]
    assert '-0.832 to 0.832 m/s' in info['notes']['velocity_range']
    assert '-0.832 to 0.832 m/s' in (out / 'fitted.toml').read_text()
    scn, _ = load_scenario('bump_30kmh', params_files=[out / 'fitted.toml'])
    damper = make_damper(scn.damper)
    rng = info['data']['velocity_range_mps']
    note = extrapolation_note(damper, 2.67, rng)
    assert note and '2.67 m/s' in note and 'extrapolated' in note
    assert extrapolation_note(damper, 0.8, rng) is None
    assert extrapolation_note(damper, 2.67) is None          # no range known
    table = tmp_path / 'table.csv'
    table.write_text('vel_mps,force_N\n-1.0,-800\n0,0\n0.5,600\n1.0,1700\n')
    t = make_damper(dataclasses.replace(scn.damper, mode='table', table=dataclasses.replace(
        scn.damper.table, path=str(table))))
    assert extrapolation_note(t, 0.99) is None
    assert '-1 to 1 m/s' in extrapolation_note(t, 1.2)


def test_a_road_run_of_a_fitted_damper_beyond_its_data_says_it_extrapolates(tmp_path, capsys):
    out = tmp_path / 'fit'
    assert main(['fit', str(_sheet(tmp_path, SIX)), '--model', 'piecewise', '--out', str(out),
                 '--quiet']) == 0
    scn, _ = load_scenario('bump_30kmh', params_files=[out / 'fitted.toml'])
    assert scn.damper.data_velocity_range_mps == (-0.832, 0.832)
    fast, slow = tmp_path / 'fast', tmp_path / 'slow'
    assert main(['run', 'bump_30kmh', '--params', str(out / 'fitted.toml'), '--out', str(fast),
                 '--set', 'road.height_m=0.1', '--set', 'road.speed_kmh=60']) == 0
    m = json.loads((fast / 'metrics.json').read_text())
    assert m['damper_vel_max_mps'] > 0.832
    note = m['extrapolation_note']
    assert 'extrapolated' in note and '-0.832 to 0.832' in note
    assert 'note: ' in capsys.readouterr().err
    assert main(['run', 'bump_30kmh', '--params', str(out / 'fitted.toml'), '--out', str(slow),
                 '--quiet', '--set', 'road.height_m=0.01', '--set', 'road.speed_kmh=10']) == 0
    m = json.loads((slow / 'metrics.json').read_text())
    assert m['damper_vel_max_mps'] < 0.832 and 'extrapolation_note' not in m
