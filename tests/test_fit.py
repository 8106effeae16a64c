"""Fitting damper models to measured data."""

import dataclasses
import json

import numpy as np
import pytest

from dssa_mujoco import fit, hydraulics as hy
from dssa_mujoco.cli import main
from dssa_mujoco.damper_params import HydraulicParams
from dssa_mujoco.dampers import piecewise_force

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
