"""The full car: static equilibrium, flat road, two-track roads, linear theory, signs."""

import json

import numpy as np
import pytest

from dssa_mujoco.damper.damper_params import DamperParams, LinearParams
from dssa_mujoco.damper.dampers import make_damper
from dssa_mujoco.errors import InputError
from dssa_mujoco.scenario import build as build_scenario
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.vehicles import full_car, roads
from dssa_mujoco.vehicles.full_car_linear import (HEAVE_INPUT, PITCH_INPUT, Q, ROLL_INPUT, matrices,
                                         response, stepped_sine)
from dssa_mujoco.vehicles.full_car_model import build
from dssa_mujoco.vehicles.full_car_params import CORNERS, FullCarParams

G = 9.81


def scenario(road: dict, *, duration_s=2.0, damper=None, vehicle=None):
    table = {'scenario': {'kind': 'full_car', 'duration_s': duration_s},
             'road': road, 'damper': damper or {'mode': 'dssa'}}
    if vehicle:
        table['vehicle'] = vehicle
    return build_scenario(table, 'test')


@pytest.fixture(scope='module')
def flat_run():
    return full_car.simulate(scenario({'type': 'flat'}, duration_s=2.0))


def test_flat_road_gives_zeros(flat_run):
    rec = flat_run
    assert rec.complete
    c = rec.columns
    moving = [k for k in c if k.endswith(('_z_m', '_rad', '_stroke_m', '_defl_m', '_vel_mps',
                                          '_radps'))]
    assert max(np.max(np.abs(c[k])) for k in moving) < 1e-9
    assert np.max(np.abs(c['body_acc_mps2'])) < 1e-6
    assert np.max(np.abs(c['driver_acc_mps2'])) < 1e-6
    for corner in CORNERS:
        static = rec.static['tire_N'][corner]
        assert np.max(np.abs(c[f'{corner}_tire_force_N'] - static)) < 1e-6 * static
        # The damper holds its gas force at rest.
        assert np.allclose(c[f'{corner}_damper_force_N'], rec.static['damper_N'][corner],
                           atol=1e-6)


def test_static_tire_forces_carry_the_weight_with_the_centre_of_mass_split(flat_run):
    v = FullCarParams()
    tire = flat_run.static['tire_N']
    assert sum(tire.values()) == pytest.approx(v.total_mass_kg * G, rel=1e-12)
    a, L = v.cg_to_front_axle_m, v.wheelbase_m
    front_parts = 2 * (v.front.wheel_mass_kg + v.front.tube_mass_kg + v.front.piston_mass_kg)
    rear_parts = 2 * (v.rear.wheel_mass_kg + v.rear.tube_mass_kg + v.rear.piston_mass_kg)
    assert tire['fl'] + tire['fr'] == pytest.approx(
        (v.body_mass_kg * (L - a) / L + front_parts) * G, rel=1e-12)
    assert tire['rl'] + tire['rr'] == pytest.approx(
        (v.body_mass_kg * a / L + rear_parts) * G, rel=1e-12)
    assert tire['fl'] == tire['fr'] and tire['rl'] == tire['rr']
    # And the model is in equilibrium there: no acceleration at the first step.
    assert np.max(np.abs(flat_run.columns['fl_wheel_vel_mps'])) < 1e-12


def test_cg_position_moves_the_load():
    rear_heavy = scenario({'type': 'flat'}, duration_s=0.01,
                          vehicle={'cg_to_front_axle_m': 1.8})
    rec = full_car.simulate(rear_heavy)
    assert rec.static['tire_N']['rl'] > rec.static['tire_N']['fl']
    assert np.max(np.abs(rec.columns['body_pitch_rad'])) < 1e-12


def test_identical_tracks_give_no_roll():
    rec = full_car.simulate(scenario({'type': 'iso8608', 'class': 'D', 'speed_mps': 20.0,
                                      'track_coherence': 'identical'}, duration_s=3.0))
    c = rec.columns
    assert np.max(np.abs(c['body_pitch_rad'])) > 1e-3          # the road does excite
    # round-off: left and right pressure solves may stop one Newton step apart
    # (each within 0.1 Pa), 1e-9 of the pitch
    assert np.max(np.abs(c['body_roll_rad'])) < 1e-11
    assert np.array_equal(c['fl_road_m'], c['fr_road_m'])
    assert np.max(np.abs(c['fl_damper_stroke_m'] - c['fr_damper_stroke_m'])) < 1e-9


def test_rear_wheels_follow_the_front_ones_delayed_by_wheelbase_over_speed():
    v = FullCarParams()
    speed = 12.0
    for road in (roads.TwoTrackIso8608Road(speed_mps=speed),
                 roads.TwoTrackBumpRoad(speed_mps=speed, side='left'),
                 roads.SineRoad(speed_mps=speed)):
        p = roads.track_profiles(road, wheelbase_m=v.wheelbase_m, track_m=1.57,
                                 duration_s=4.0, seed=2)
        t = np.linspace(0.0, 3.0, 1001)
        delay = v.wheelbase_m / speed
        for front, rear in (('fl', 'rl'), ('fr', 'rr')):
            zf, vf = p[front].evaluate(t)
            zr, vr = p[rear].evaluate(t + delay)
            assert np.max(np.abs(zf)) > 0 or front == 'fr'
            np.testing.assert_allclose(zr, zf, atol=1e-12)
            np.testing.assert_allclose(vr, vf, atol=1e-10)
        # Before the rear wheels reach the start, the road under them is level.
        assert np.all(p['rl'].evaluate(np.linspace(0, 0.9 * delay, 50))[0] == 0.0) or \
            isinstance(road, roads.TwoTrackIso8608Road)


def test_the_simulated_rear_road_is_the_front_one_delayed():
    scn = scenario({'type': 'bump', 'speed_mps': 10.0, 'start_m': 1.0, 'side': 'both'},
                   duration_s=1.0)
    rec = full_car.simulate(scn)
    c = rec.columns
    lag = int(round(scn.vehicle.wheelbase_m / 10.0 / rec.sample_dt_s))
    np.testing.assert_allclose(c['rl_road_m'][lag:], c['fl_road_m'][:-lag], atol=2e-4)
    assert np.argmax(c['rl_road_m']) - np.argmax(c['fl_road_m']) == pytest.approx(lag, abs=1)


@pytest.mark.parametrize('inputs, column, dof', [(HEAVE_INPUT, 0, 'heave'),
                                                 (PITCH_INPUT, 1, 'pitch'),
                                                 (ROLL_INPUT, 2, 'roll')])
def test_stepped_sines_match_exact_linear_theory(inputs, column, dof):
    """Linear dampers on all four corners: heave, pitch and roll responses
    to in-phase, front/rear and left/right antiphase road sines against the
    exact frequency response of the same M, C, K (anti-roll bars included),
    within 1 %."""
    v = FullCarParams()
    c = 1500.0
    damper = make_damper(DamperParams(mode='linear', linear=LinearParams(c, c, 0.0)))
    car = build(v, dict.fromkeys(CORNERS, 0.0), 0.001)
    f = np.array([0.8, 1.3, 3.0, 9.0])
    sim = stepped_sine(car, dict.fromkeys(CORNERS, damper), f, inputs, 0.002, 0.001)[:, column]
    theory = response(v, dict.fromkeys(CORNERS, c), f, inputs)[:, Q[dof]]
    assert np.max(np.abs(sim / theory - 1)) < 0.01
    assert np.max(np.abs(sim)) > 0.5       # near the resonance, not a trivial response


def test_linear_theory_mass_matrix_is_mujocos():
    import mujoco
    v = FullCarParams()
    car = build(v, dict.fromkeys(CORNERS, 0.0), 0.001)
    d = mujoco.MjData(car.model)
    mujoco.mj_forward(car.model, d)
    mj = np.zeros((car.model.nv, car.model.nv))
    mujoco.mj_fullM(car.model, mj, d.qM) if hasattr(d, 'qM') else mujoco.mj_fullM(
        car.model, d, mj)
    M = matrices(v, dict.fromkeys(CORNERS, 0.0))[0]
    assert np.max(np.abs(mj - M)) < 1e-4


@pytest.mark.parametrize('side, sign', [('left', 1.0), ('right', -1.0)])
def test_one_sided_bump_rolls_the_body_with_the_iso8855_sign(side, sign):
    rec = full_car.simulate(scenario({'type': 'bump', 'speed_mps': 11.0, 'height_m': 0.04,
                                      'start_m': 1.0, 'side': side}, duration_s=1.2))
    c = rec.columns
    roll = c['body_roll_rad']
    first = roll[np.argmax(np.abs(roll) > 1e-3)]
    assert sign * first > 0          # the side on the bump rises first: + left side up
    bumped, other = ('fl', 'fr') if side == 'left' else ('fr', 'fl')
    assert np.max(c[f'{other}_road_m']) == 0.0
    assert np.max(c[f'{bumped}_tire_force_N']) > np.max(c[f'{other}_tire_force_N'])
    assert np.min(c[f'{bumped}_damper_stroke_m']) < np.min(c[f'{other}_damper_stroke_m'])


def test_pitch_sign_nose_down_when_the_front_drops():
    rec = full_car.simulate(scenario({'type': 'step', 'speed_mps': 10.0, 'height_m': -0.03,
                                      'start_m': 1.0}, duration_s=0.4))
    pitch = rec.columns['body_pitch_rad']
    assert pitch[np.argmax(np.abs(pitch) > 1e-4)] > 0


def _coherency(zl, zr, dx, nperseg):
    from scipy.signal import csd, welch
    n, p_lr = csd(zl, zr, fs=1.0 / dx, nperseg=nperseg)
    _, p_ll = welch(zl, fs=1.0 / dx, nperseg=nperseg)
    _, p_rr = welch(zr, fs=1.0 / dx, nperseg=nperseg)
    return n, p_lr / np.sqrt(p_ll * p_rr), p_ll


def test_isotropic_tracks_have_the_coherence_of_the_isotropic_model():
    """Kamash & Robson's isotropic coherency gamma = 2 pi n B K1(2 pi n B),
    estimated from generated tracks (Welch, 8 roads of 4 km)."""
    road = roads.Iso8608Road(road_class='C', n_min_per_m=0.011, n_max_per_m=2.83)
    B = 1.57
    acc, auto = [], []
    for seed in range(8):
        x, zl, zr = roads.iso8608_track_heights(road, 4096.0, seed, B, 'isotropic')
        n, g, p_ll = _coherency(zl, zr, x[1] - x[0], 4096)
        acc.append(g)
        auto.append(p_ll)
    g = np.mean(acc, axis=0)
    model = roads.isotropic_coherency(n, B)
    band = (n >= 0.03) & (n <= 1.5)
    # In twelve log-spaced bands (a single bin's estimate scatters by ~0.03).
    edges = np.geomspace(0.03, 1.5, 13)
    which = np.digitize(n, edges) - 1
    est = np.array([g.real[which == b].mean() for b in range(12)])
    ref = np.array([model[which == b].mean() for b in range(12)])
    assert np.max(np.abs(est - ref)) < 0.02
    assert np.max(np.abs([g.imag[which == b].mean() for b in range(12)])) < 0.04  # no phase
    # It spans the interesting range: nearly one for long waves, small for short ones.
    assert ref.max() > 0.85 and ref.min() < 0.05
    # Both tracks keep the class's spectrum.
    p = np.mean(auto, axis=0)
    ratio = p[band] / roads.iso8608_spectrum('C', n[band])
    assert np.exp(np.mean(np.log(ratio))) == pytest.approx(1.0, rel=0.05)


def test_identical_and_independent_tracks():
    road = roads.Iso8608Road()
    _, zl, zr = roads.iso8608_track_heights(road, 2048.0, 4, 1.57, 'identical')
    assert np.array_equal(zl, zr)
    x, zl, zr = roads.iso8608_track_heights(road, 4096.0, 4, 1.57, 'independent')
    n, g, _ = _coherency(zl, zr, x[1] - x[0], 2048)
    band = (n >= 0.03) & (n <= 1.5)
    assert np.mean(np.abs(g[band])) < 0.15
    # The left track is the one-track road of the same seed.
    x1, z1 = roads.iso8608_heights(road, 4096.0, 4)
    assert np.array_equal(z1, zl)


def test_csv_road_with_left_and_right_columns(tmp_path):
    x = np.linspace(0.0, 100.0, 501)
    path = tmp_path / 'two_tracks.csv'
    path.write_text('x_m,left_mm,right_mm\n' + ''.join(
        f'{a},{10 * np.sin(a)},{-5 * np.sin(a)}\n' for a in x))
    road = {'type': 'csv', 'path': str(path), 'speed_mps': 10.0, 'z_left_column': 'left_mm',
            'z_right_column': 'right_mm'}
    scn = scenario(road, duration_s=0.5)
    p = full_car.road_inputs(scn, 500, 0.001)[0]
    assert np.max(p[0]) == pytest.approx(0.010, abs=2e-4)
    np.testing.assert_allclose(p[1], -0.5 * p[0], atol=1e-12)


def test_scenario_keys_axle_dampers_and_errors():
    scn = scenario({'type': 'flat'}, damper={'mode': 'dssa', 'rear': {'mode': 'linear'},
                                             'front': {'hydraulic': {'orifice': {
                                                 'soft_half_length_m': 0.01}}}})
    assert scn.axle_dampers['front'].mode == 'dssa'
    assert scn.axle_dampers['rear'].mode == 'linear'
    assert scn.axle_dampers['front'].hydraulic.orifice.soft_half_length_m == 0.01
    assert scn.axle_dampers['rear'].hydraulic.orifice.soft_half_length_m != 0.01
    both = scn.with_damper_mode('passive')
    assert {d.mode for d in both.axle_dampers.values()} == {'passive'}
    # The resolved table reads back to the same scenario.
    again = build_scenario(scn.to_table(), 'resolved')
    assert again.axle_dampers == scn.axle_dampers and again.vehicle == scn.vehicle
    with pytest.raises(InputError, match='vehicle.front.sprng_k_N_per_m'):
        scenario({'type': 'flat'}, vehicle={'front': {'sprng_k_N_per_m': 1.0}})
    with pytest.raises(InputError, match="road.side = 'middle'"):
        scenario({'type': 'bump', 'side': 'middle'})
    with pytest.raises(InputError, match='cg_to_front_axle_m'):
        scenario({'type': 'flat'}, vehicle={'cg_to_front_axle_m': 3.0})
    s, _ = load_scenario('full_car_bump_30kmh', overrides=[
        'vehicle.rear.spring_k_N_per_m=30000', 'damper.front.mode="soft"'])
    assert s.vehicle.rear.spring_k_N_per_m == 30000.0
    assert s.axle_dampers['front'].mode == 'soft' and s.axle_dampers['rear'].mode == 'dssa'
    with pytest.raises(InputError, match='closest'):
        load_scenario('full_car_bump_30kmh', overrides=['vehicle.rear.spring_k=1'])


def test_quarter_car_scenarios_refuse_the_two_track_keys():
    with pytest.raises(InputError, match='side'):
        build_scenario({'road': {'type': 'bump', 'side': 'left'}}, 'test')


def test_metrics_per_corner_and_the_worst_corner(tmp_path):
    from dssa_mujoco.analysis.metrics import run_metrics as metrics
    scn = scenario({'type': 'bump', 'speed_mps': 11.0, 'height_m': 0.04, 'start_m': 1.0,
                    'side': 'left'}, duration_s=1.5)
    rec = full_car.simulate(scn)
    m = metrics(rec, scn)
    assert m['kind'] == 'full_car'
    assert m['vehicle_mass_kg'] == pytest.approx(scn.vehicle.total_mass_kg)
    assert m['body_roll_rms_rad'] > 0 and m['body_pitch_rms_rad'] > 0
    assert m['driver_acc_wk_rms_mps2'] > 0
    for key in ('tire_force_dyn_rms_N', 'damper_stroke_max_m', 'damper_energy_J'):
        assert all(m[f'{c}_{key}'] is not None for c in CORNERS)
    assert m['fl_tire_force_dyn_rms_N'] > m['fr_tire_force_dyn_rms_N']
    assert m['tire_force_dyn_rms_N'] == max(m[f'{c}_tire_force_dyn_rms_N'] for c in CORNERS)
    assert m['damper_energy_J'] == pytest.approx(sum(m[f'{c}_damper_energy_J']
                                                     for c in CORNERS))
    # Dissipative dampers: every corner's energy is positive.
    assert all(m[f'{c}_damper_energy_J'] > 0 for c in CORNERS)
    assert m['fl_tire_force_static_N'] == pytest.approx(rec.static['tire_N']['fl'])


def test_on_chunk_and_should_stop():
    scn = scenario({'type': 'flat'}, duration_s=25.0)
    chunks = []
    rec = full_car.simulate(scn, on_chunk=lambda cols: chunks.append(len(cols['t_s'])),
                            should_stop=lambda: len(chunks) >= 2)
    assert not rec.complete and 'interrupted' in rec.error
    assert len(rec.columns['t_s']) == 0
    assert sum(chunks) == rec.steps == 20000


def test_the_bump_stops_hold_a_big_step_and_a_car_without_them_bottoms():
    road = {'type': 'step', 'speed_mps': 10.0, 'height_m': 0.4, 'start_m': 1.0, 'ramp_m': 0.1}
    rec = full_car.simulate(scenario(road, duration_s=1.0))
    assert rec.complete
    travel = 0.98 * 0.15         # the default compression chamber, less 2 %
    for c in CORNERS:
        stroke = rec.columns[f'{c}_damper_stroke_m']
        assert -travel < stroke.min() < -0.07            # past the bump stop's contact
        assert rec.columns[f'{c}_end_stop_force_N'].max() > 1000.0
    no_stops = {a: {'bump_stop_travel_m': 5.0, 'rebound_stop_travel_m': 5.0}
                for a in ('front', 'rear')}
    rec = full_car.simulate(scenario(road, duration_s=1.0, vehicle=no_stops))
    assert not rec.complete
    assert 'fl damper' in rec.error and 'bottomed' in rec.error
    assert 0.09 < rec.failure.time_s < 0.3
    assert len(rec.columns['t_s']) > 50


@pytest.fixture(scope='module')
def compared(tmp_path_factory):
    from dssa_mujoco.apps.cli import main
    out = tmp_path_factory.mktemp('full_car') / 'cmp'
    assert main(['compare', 'full_car_left_bump_40kmh', '--dampers', 'passive,dssa', '--out',
                 str(out), '--quiet', '--set', 'scenario.duration_s=1.2']) == 0
    return out


@pytest.mark.slow
def test_compare_writes_the_full_car_report(compared):
    import csv
    import json
    html = (compared / 'report.html').read_text()
    for words in ('roll, rms', 'pitch, rms', "driver&#x27;s seat", 'fl dynamic tire load',
                  'rr damper stroke, max', 'data:image/png;base64',
                  'ISO 2631-1 comfort band at the driver&#x27;s seat'):
        assert words in html
    rows = list(csv.DictReader(open(compared / 'comparison.csv')))
    assert [r['damper_mode'] for r in rows] == ['passive', 'dssa']
    m = json.loads((compared / 'dssa' / 'metrics.json').read_text())
    for key in ('vehicle_mass_kg', 'body_pitch_rms_rad', 'body_roll_rms_rad',
                'driver_acc_wk_rms_mps2', 'fl_tire_force_dyn_rms_N', 'rr_damper_stroke_max_m',
                'complete', 'realtime_factor'):
        assert m[key] is not None, key
    header = (compared / 'dssa' / 'timeseries.csv').read_text().split('\n', 1)[0].split(',')
    assert header == list(full_car.COLUMNS)
    for c in CORNERS:
        assert f'{c}_p_comp_Pa' in header and f'{c}_tire_force_N' in header


def test_render_a_full_car_run(compared):
    from dssa_mujoco.apps.render import NoBackend, render_dir
    try:
        path = render_dir(compared / 'dssa', quiet=True, fps=10, size='320x240', start=0.2,
                          end=1.0)
    except NoBackend as e:
        pytest.skip(f'no OpenGL backend on this machine: {e}')
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta['size']
    frames = np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])
    assert frames.shape == (8, 240, 320, 3)
    assert frames.std() > 20
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.2


def test_mixed_modes_are_named_honestly(tmp_path):
    from dssa_mujoco.apps.cli import main
    from dssa_mujoco.analysis.metrics import run_metrics
    scn = scenario({'type': 'flat'}, duration_s=0.5, damper={'mode': 'dssa',
                                                             'rear': {'mode': 'hard'}})
    m = run_metrics(full_car.simulate(scn), scn)
    assert m['damper_mode'] == 'front-dssa+rear-hard'
    assert m['damper_modes'] == {'front': 'dssa', 'rear': 'hard'}
    assert main(['run', 'full_car_bump_30kmh', '--quiet', '--set', 'damper.rear.mode="hard"',
                 '--set', 'scenario.duration_s=0.5', '--out', str(tmp_path / 'r')]) == 0
    assert json.loads((tmp_path / 'r' / 'metrics.json').read_text())['damper_mode'] == \
        'front-dssa+rear-hard'


def test_the_model_files_placeholders_are_the_defaults():
    """models/full_car.xml holds the package defaults (the build replaces them)."""
    import mujoco

    from dssa_mujoco.resources import model_path
    spec = mujoco.MjSpec.from_file(str(model_path('full_car')))
    v = FullCarParams()
    for c in CORNERS:
        assert spec.tendon(f'{c}_spring').stiffness[0] == v.corner(c).spring_k_N_per_m
    assert tuple(spec.body('body').inertia) == (
        v.body_roll_inertia_kg_m2, v.body_pitch_inertia_kg_m2,
        v.body_roll_inertia_kg_m2 + v.body_pitch_inertia_kg_m2)


def test_a_full_car_sweep_has_its_angles_and_seat():
    from dssa_mujoco.apps.sweep import METRIC_KEYS, metric_keys
    scn = scenario({'type': 'flat'}, duration_s=0.5)
    keys = metric_keys(scn)
    assert set(METRIC_KEYS) <= set(keys)
    assert {'body_pitch_rms_rad', 'body_roll_rms_rad', 'driver_acc_wk_rms_mps2'} <= set(keys)
    quarter, _ = load_scenario('bump_30kmh')
    assert metric_keys(quarter) == METRIC_KEYS


def test_the_video_panel_names_its_corner():
    from dssa_mujoco.apps.full_car_render import FullCarScene
    from dssa_mujoco.apps.render_scene import Scene
    assert FullCarScene.labels[0] == 'fl damper' and Scene.labels[0] == 'damper force'
