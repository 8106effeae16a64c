"""A MuJoCo vehicle of the user's own on the virtual post rig (``kind = "mjcf"``):
the half car of ``examples/half_car`` against the exact linear theory of
that model, its static loads, the road's delay between the posts, and the
commands that take it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy import signal

from dssa_mujoco.errors import InputError
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.vehicles import kinds
from dssa_mujoco.vehicles.post_rig import RIDE_KEY, build

EXAMPLE = Path(__file__).resolve().parents[1] / 'examples' / 'half_car' / 'half_car.toml'
C_DAMPER = 1500.0          # N s/m, both directions: a linear damper
K_TIRE = 220000.0          # the example's tendon stiffness, N/m
SPRING = {'front': 25000.0, 'rear': 22000.0}
BUMP = ['road.type="bump"', 'road.height_m=0.02', 'road.length_m=1.0', 'road.start_m=2.0',
        'road.speed_mps=10.0']


def half_car(*overrides):
    scn, _ = load_scenario(str(EXAMPLE), overrides=[
        'damper.mode="linear"', f'damper.linear.c_rebound_Ns_per_m={C_DAMPER}',
        f'damper.linear.c_compression_Ns_per_m={C_DAMPER}', 'output.sample_hz=1000.0',
        *overrides])
    return scn


def exact_linear(scn, t: np.ndarray, z_road: dict) -> dict:
    """The half car's exact linear response to the road under each post.

    The model's own mass matrix and kinematic rows at the ride pose; the
    springs, the linear dampers on the strokes and the tire springs from the
    model file's numbers: ``M q'' + C q' + K q = sum_c k_t r_c z_c(t)``,
    solved by ``scipy.signal.lsim`` (first-order hold of the road, exact for
    the piecewise-linear input sampled at 0.1 ms).
    """
    dampers = {c: None for c in scn.vehicle.corners}
    from dssa_mujoco.damper.dampers import make_damper
    dampers = {c: make_damper(d) for c, d in scn.axle_dampers.items()}
    v = build(scn.vehicle, dampers, base_dir=scn.base_dir, timestep_s=None)
    m = v.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(RIDE_KEY).id)
    mujoco.mj_forward(m, d)
    nv = m.nv
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, M)

    def site_row(name):
        jac = np.zeros((3, nv))
        mujoco.mj_jacSite(m, d, jac, None, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name))
        return jac[2]
    K, C, B = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros((nv, 2))
    for i, c in enumerate(('front', 'rear')):
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f'{c}_susp')]
        K[dof, dof] += SPRING[c]
        C[dof, dof] += C_DAMPER
        r = site_row(f'{c}_hub')
        K += K_TIRE * np.outer(r, r)
        B[:, i] = K_TIRE * r
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [-Minv @ K, -Minv @ C]])
    Bs = np.vstack([np.zeros((nv, 2)), Minv @ B])
    seat = site_row('seat')
    rows = {'seat_z_m': np.concatenate([seat, np.zeros(nv)])}
    for c in ('front', 'rear'):
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f'{c}_susp')]
        e = np.zeros(2 * nv)
        e[dof] = 1.0
        rows[f'{c}_damper_stroke_m'] = e
    Cs = np.array(list(rows.values()))
    fine = np.arange(0.0, t[-1] + 1e-9, 1e-4)
    u = np.column_stack([np.interp(fine, t, z_road['front']), np.interp(fine, t, z_road['rear'])])
    _, y, _ = signal.lsim((A, Bs, Cs, np.zeros((len(rows), 2))), u, fine, interp=True)
    return {k: np.interp(t, fine, y[:, i]) for i, k in enumerate(rows)}


@pytest.mark.slow
def test_the_half_car_matches_exact_linear_theory_and_the_rear_post_follows_the_front():
    scn = half_car(*BUMP, 'scenario.duration_s=3.0', 'scenario.timestep_s=0.0005')
    rec = kinds.simulate(scn)
    assert rec.complete
    t = rec['t_s']
    z = {c: rec[f'{c}_road_m'] for c in ('front', 'rear')}
    # The rear post meets the bump wheelbase / speed later: 2.7 m at 10 m/s.
    lag = t[np.argmax(z['rear'] > 1e-4)] - t[np.argmax(z['front'] > 1e-4)]
    assert lag == pytest.approx(2.7 / 10.0, abs=2e-3)
    want = exact_linear(scn, t, z)
    for key, exact in want.items():
        peak = np.max(np.abs(exact))
        assert peak > 1e-3
        err = np.max(np.abs(rec[key] - exact)) / peak
        assert err < 0.02, (key, err)


def test_the_posts_carry_the_static_load_and_the_car_stays_at_rest():
    scn = half_car('scenario.duration_s=1.0', 'road.type="flat"')
    rec = kinds.simulate(scn)
    g = 9.81
    # Each post's share by the moment balance about the other axle (1.2 m
    # and 1.5 m from the centre of mass), plus its wheel.
    front = (700.0 * 1.5 / 2.7 + 40.0) * g
    rear = (700.0 * 1.2 / 2.7 + 35.0) * g
    assert rec.static['tire_N']['front'] == pytest.approx(front, rel=0.01)
    assert rec.static['tire_N']['rear'] == pytest.approx(rear, rel=0.01)
    assert sum(rec.static['tire_N'].values()) == pytest.approx(775.0 * g, rel=1e-9)
    for c, static in rec.static['tire_N'].items():
        np.testing.assert_allclose(rec[f'{c}_tire_force_N'], static, rtol=1e-6)
        np.testing.assert_allclose(rec[f'{c}_damper_stroke_m'], 0.0, atol=1e-9)
    np.testing.assert_allclose(rec['seat_z_m'], 0.0, atol=1e-9)


def test_a_contact_tire_on_the_post_is_carried_too(tmp_path):
    """A front wheel resting on its post by MuJoCo contact (no tendon): the
    post carries its share of the weight, from the contact force."""
    xml = (EXAMPLE.parent / 'half_car.xml').read_text()
    post = xml.index('<geom class="post"/>', xml.index('name="front_post"'))
    xml = (xml[:post] + '<geom class="post" contype="1" conaffinity="1"/>'
           + xml[post + len('<geom class="post"/>'):])
    cyl = xml.index('<geom type="cylinder"', xml.index('name="front_wheel"'))
    end = xml.index('/>', cyl) + 2
    xml = xml[:cyl] + '<geom type="sphere" size="0.3" rgba="0.15 0.15 0.15 1"/>' + xml[end:]
    a = xml.index('<spatial name="front_tire"')
    b = xml.index('</spatial>', a) + len('</spatial>')
    xml = xml[:a] + xml[b:]
    assert 'front_tire' not in xml
    (tmp_path / 'contact.xml').write_text(xml)
    toml = EXAMPLE.read_text().replace('model = "half_car.xml"', 'model = "contact.xml"')
    (tmp_path / 'contact.toml').write_text(toml)
    scn, _ = load_scenario(str(tmp_path / 'contact.toml'),
                           overrides=['road.type="flat"', 'scenario.duration_s=0.5'])
    rec = kinds.simulate(scn)
    loads = rec.static['tire_N']
    assert sum(loads.values()) == pytest.approx(775.0 * 9.81, rel=1e-3)
    assert loads['front'] == pytest.approx((700.0 * 1.5 / 2.7 + 40.0) * 9.81, rel=0.01)
    np.testing.assert_allclose(rec['front_tire_force_N'], loads['front'], rtol=1e-3)


def test_a_bad_vehicle_table_names_the_key_and_value(tmp_path):
    toml = EXAMPLE.read_text()
    (tmp_path / 'half_car.xml').write_text((EXAMPLE.parent / 'half_car.xml').read_text())
    for old, new, words in (
            ('post = "rear_post"', 'post = "rear_wheel"',
             "vehicle.corners.rear.post = 'rear_wheel' is not a mocap body"),
            ('damper = "front_damper"', 'damper = "front_spring"',
             "vehicle.corners.front.damper = 'front_spring' is not an actuator"),
            ('comfort_sites = ["seat"]', 'comfort_sites = ["chair"]',
             "vehicle.comfort_sites[0] = 'chair' is not a site"),
            ('model = "half_car.xml"', 'model = "nowhere.xml"',
             "vehicle.model = 'nowhere.xml': no such file")):
        (tmp_path / 'bad.toml').write_text(toml.replace(old, new))
        with pytest.raises(InputError, match=words.replace('[', r'\[').replace(']', r'\]')):
            load_scenario(str(tmp_path / 'bad.toml'))


@pytest.mark.slow
def test_compare_and_validate_take_the_half_car(tmp_path):
    short = ['--set', 'scenario.duration_s=8.0']
    out = tmp_path / 'cmp'
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco.apps.cli', 'compare', str(EXAMPLE),
                        '--dampers', 'dssa,passive', '--out', str(out), '--quiet', *short],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = (out / 'comparison.csv').read_text().splitlines()
    header = rows[0].split(',')
    for key in ('body_acc_wk_rms_mps2', 'seat_acc_wk_rms_mps2', 'front_tire_force_dyn_rms_N',
                'rear_damper_stroke_max_m', 'tire_force_dyn_rms_N'):
        assert key in header
    assert (out / 'report.html').is_file() and (out / 'plots' / 'time_histories.png').is_file()
    m = json.loads((out / 'dssa' / 'metrics.json').read_text())
    assert m['body_acc_wk_rms_mps2'] == m['seat_acc_wk_rms_mps2'] > 0
    assert m['tire_force_dyn_rms_N'] == max(m['front_tire_force_dyn_rms_N'],
                                            m['rear_tire_force_dyn_rms_N'])
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco.apps.cli', 'validate', str(EXAMPLE),
                        '--out', str(tmp_path / 'val'), *short], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    checks = json.loads((tmp_path / 'val' / 'validation.json').read_text())
    names = {c['name']: c for c in checks['checks']}
    assert names['static load']['passed'] and names['timestep convergence']['passed']


@pytest.mark.slow
def test_render_draws_the_users_model_moving(tmp_path):
    """``dssa render`` of a post-rig run: the model itself, posed from the run
    done again, moving over the bump."""
    from test_render import _decode, _render_or_skip
    out = tmp_path / 'run'
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco.apps.cli', 'run', str(EXAMPLE),
                        '--out', str(out), '--quiet', '--set', 'scenario.duration_s=2.0',
                        *[x for b in BUMP for x in ('--set', b)]],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    path = _render_or_skip(out, fps=10, size='320x240', start=0.0, end=1.9)
    _, frames = _decode(path)
    assert frames.shape[1:] == (240, 320, 3) and len(frames) == 19
    assert frames.std() > 20, 'frames are blank'
    # the posts rise under the wheels and the body follows: the picture changes
    assert np.abs(frames[5].astype(int) - frames[0].astype(int)).mean() > 0.2


@pytest.mark.slow
def test_a_sweep_takes_the_half_car(tmp_path):
    (tmp_path / 'half_car.xml').write_text((EXAMPLE.parent / 'half_car.xml').read_text())
    (tmp_path / 'half_car.toml').write_text(EXAMPLE.read_text())
    (tmp_path / 's.toml').write_text('''
[sweep]
base = "half_car.toml"
kind = "grid"
[sweep.set]
"scenario.duration_s" = 3.0
[sweep.grid]
"damper.hydraulic.orifice.width_m" = [1e-3, 3e-3]
''')
    out = tmp_path / 'out'
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco.apps.cli', 'sweep',
                        str(tmp_path / 's.toml'), '--out', str(out), '--quiet', '--workers', '1'],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import csv
    rows = list(csv.DictReader(open(out / 'results.csv')))
    assert [r['status'] for r in rows] == ['ok', 'ok']
    assert 'seat_acc_wk_rms_mps2' in rows[0] and 'end_stop_force_max_N' in rows[0]
    a, b = (float(r['body_acc_wk_rms_mps2']) for r in rows)
    assert a > 0 and b > 0 and a != b               # the orifice changed the ride
    assert float(rows[0]['body_acc_wk_rms_mps2']) == float(rows[0]['seat_acc_wk_rms_mps2'])
