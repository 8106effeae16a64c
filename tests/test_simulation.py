"""The MuJoCo quarter car and rig: equilibrium, convergence, linear theory."""

import copy

import mujoco
import numpy as np
import pytest
from conftest import anti_damper

from dssa_mujoco.analysis import linear
from dssa_mujoco.apps.runner import write_run
from dssa_mujoco.damper.dampers import make_damper
from dssa_mujoco.errors import InputError
from dssa_mujoco.mj.record import sample_every
from dssa_mujoco.vehicles.kinds import simulate
from dssa_mujoco.vehicles.quarter_car import PARTS, build
from dssa_mujoco.scenario import build as build_scenario, load_scenario
from dssa_mujoco.vehicles import roads
from dssa_mujoco.vehicles.vehicle import VehicleParams


def scenario(road=None, **info):
    info.setdefault('duration_s', 2.0)
    damper = {'mode': info.pop('mode', 'dssa')}
    return build_scenario({'scenario': info, 'road': road or {'type': 'flat'},
                           'damper': damper}, 'test')


@pytest.mark.parametrize('mode', ['dssa', 'passive', 'soft', 'hard', 'linear', 'piecewise'])
@pytest.mark.parametrize('kind', ['road', 'rig'])
def test_flat_road_gives_zeros(mode, kind):
    road = {'type': 'flat'} if kind == 'road' else {'type': 'sine', 'amplitude_m': 0.0}
    rec = simulate(scenario(road, mode=mode, kind=kind, duration_s=5.0))
    assert rec.complete
    for col in ('body_z_m', 'tube_z_m', 'piston_z_m', 'damper_stroke_m'):
        assert np.abs(rec[col]).max() < 1e-6
    assert np.abs(rec['body_acc_mps2']).max() < 1e-6
    f = rec['damper_force_N']
    assert np.ptp(f) < 1e-6
    if kind == 'road':
        assert np.ptp(rec['tire_force_N']) < 1e-6


def test_static_loads_add_up():
    v = VehicleParams()
    damper = make_damper(load_scenario('flat')[0].damper)
    model = build('quarter_car', v, damper.static_force(), 1e-3)
    total = (v.body_mass_kg + v.wheel_mass_kg + v.tube_mass_kg + v.piston_mass_kg) * 9.81
    assert model.loads.tire_N == pytest.approx(total)
    # The gas force carries part of the body: the spring carries the rest.
    assert model.loads.spring_N == pytest.approx(
        (v.body_mass_kg + v.piston_mass_kg) * 9.81 + damper.static_force())


@pytest.mark.parametrize('mode', ['dssa', 'passive', 'linear'])
def test_timestep_convergence_on_the_iso_road(mode):
    out = {}
    default = load_scenario('iso8608_C_60kmh')[0].scenario.timestep_s
    for dt in (default, default / 10):
        scn, _ = load_scenario('iso8608_C_60kmh', overrides=[
            'scenario.duration_s=10.0', f'scenario.timestep_s={dt}', f'damper.mode="{mode}"',
            'output.sample_hz=4000'])
        rec = simulate(scn)
        assert rec.complete
        f = rec['damper_force_N'] - rec.static['damper_N']
        tire = rec['tire_force_N'] - rec.static['tire_N']
        out[dt] = [np.sqrt(np.mean(x ** 2)) for x in (rec['body_acc_mps2'], f, tire)]
    for coarse, fine in zip(out[default], out[default / 10]):
        assert coarse == pytest.approx(fine, rel=0.01)


def _rms_values(rec):
    return np.array([np.sqrt(np.mean((rec[c] - rec[c].mean()) ** 2))
                     for c in ('body_acc_mps2', 'tire_force_N', 'damper_force_N')])


def test_stiff_mounts_and_a_light_piston_stay_accurate_and_stable():
    """A tenth of the piston mass, 20x the bush and 30x the washer stiffness
    (mount modes near 2 kHz): within 1 % of a 10x finer step at the default
    step, and stable at 4x the default step, where such modes are far beyond
    any explicit method's limit (omega h = 57)."""
    stiff = ['scenario.duration_s=6.0', 'vehicle.piston_mass_kg=0.1',
             'vehicle.bush_k_N_per_m=3e7', 'vehicle.washer_upper_k_N_per_m=2e7']
    rms = {}
    for dt in (1e-3, 1e-4, 4e-3):
        rec = simulate(load_scenario('iso8608_C_60kmh',
                                     overrides=stiff + [f'scenario.timestep_s={dt}'])[0])
        assert rec.complete
        rms[dt] = _rms_values(rec)
    np.testing.assert_allclose(rms[1e-3], rms[1e-4], rtol=0.01)
    np.testing.assert_allclose(rms[4e-3], rms[1e-4], rtol=0.5)   # bounded, not blown up


def test_the_step_is_second_order_accurate():
    """A smooth road (8 Hz sine) with a symmetric linear damper: halving the
    step divides the error by about four, and at the default step it is
    under 0.2 % (the first-order coupling this replaced was 2-5 % off)."""
    def run(dt):
        return simulate(build_scenario({
            'scenario': {'duration_s': 2.0, 'timestep_s': dt},
            'road': {'type': 'sine', 'amplitude_m': 0.005, 'frequency_hz': 8.0,
                     'fade_in_s': 1.0},
            'damper': {'mode': 'linear', 'linear': {'c_compression_Ns_per_m': 1700.0}},
            'output': {'sample_hz': 1000.0}}, 'test'))
    ref = run(2e-5)
    err = {}
    for dt in (1e-3, 5e-4):
        rec = run(dt)
        err[dt] = np.array([np.sqrt(np.mean((rec[c] - ref[c]) ** 2) / np.mean(ref[c] ** 2))
                            for c in ('body_acc_mps2', 'wheel_z_m', 'damper_force_N')])
    assert (err[1e-3] < 0.002).all(), err[1e-3]
    assert (3.0 < err[1e-3] / err[5e-4]).all() and (err[1e-3] / err[5e-4] < 5.0).all()


def test_heights_are_the_parts_positions_in_mujoco():
    """The chain's joints map to the parts' heights as MuJoCo places them."""
    for name in ('quarter_car', 'absorber_rig'):
        vehicle = build(name, VehicleParams(), 0.0, 1e-3)
        m = vehicle.model
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        z0 = d.xpos[:, 2].copy()
        d.qpos[:] = np.random.default_rng(3).normal(0.0, 0.05, m.nq)
        mujoco.mj_kinematics(m, d)
        z = vehicle.heights @ d.qpos
        for row, part in enumerate(PARTS):
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, part)
            if b >= 0:
                assert z[row] == pytest.approx(d.xpos[b, 2] - z0[b], abs=1e-12)
            else:
                assert z[row] == 0.0


def test_same_seed_same_bytes(tmp_path):
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=3.0'])
    for name in ('a', 'b'):
        (tmp_path / name).mkdir()
        write_run(scn, tmp_path / name, plots=False)
    assert (tmp_path / 'a' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'b' / 'timeseries.csv').read_bytes()
    other, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=3.0',
                                                           'scenario.seed=7'])
    (tmp_path / 'c').mkdir()
    write_run(other, tmp_path / 'c', plots=False)
    assert (tmp_path / 'c' / 'timeseries.csv').read_bytes() != \
        (tmp_path / 'a' / 'timeseries.csv').read_bytes()


def _mujoco_linearisation(vehicle, c):
    # The damper actuator without its plugin: an affine gain, force
    # ctrl (g0 - c v) with ctrl = 1, its static force g0 and tangent c; the
    # tire's stiffness and damping travel in the controls of their
    # affine-gain actuators, as in the simulation.
    m = copy.copy(vehicle.model)
    a = vehicle.act_damper
    m.actuator_plugin[a] = -1
    m.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_AFFINE
    m.actuator_gainprm[a, :3] = (-vehicle.loads.washers_N + vehicle.params.piston_mass_kg * 9.81,
                                 0.0, -c)
    d = mujoco.MjData(m)
    if vehicle.has_tire:
        p = vehicle.params
        d.ctrl[vehicle.act_tire_k] = -p.tire_k_N_per_m
        d.ctrl[vehicle.act_tire_c] = -p.tire_c_Ns_per_m
        d.ctrl[vehicle.act_input] = vehicle.loads.tire_N
    d.ctrl[a] = 1.0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    K = np.zeros((m.nv, m.nv))
    C = np.zeros((m.nv, m.nv))
    h = 1e-7
    for j in range(m.nv):
        for A, field in ((K, 'qpos'), (C, 'qvel')):
            vals = []
            for sgn in (1, -1):
                getattr(d, field)[:] = 0
                getattr(d, field)[j] = sgn * h
                mujoco.mj_forward(m, d)
                vals.append(d.qfrc_smooth.copy())
            A[:, j] = -(vals[0] - vals[1]) / (2 * h)
    return M, C, K


@pytest.mark.parametrize('name', ['absorber_rig', 'quarter_car'])
def test_mujoco_model_matches_the_derived_linear_equations(name):
    v = VehicleParams()
    c = 1500.0
    vehicle = build(name, v, 0.0, 1e-3)
    M, C, K = _mujoco_linearisation(vehicle, c)
    if name == 'absorber_rig':
        order = ['body', 'tube', 'piston']
        M_, C_, K_, _, _ = linear.rig_matrices(v, c)
    else:
        order = ['wheel', 'tube', 'piston', 'body']
        M_, C_, K_, _, _ = linear.quarter_car_matrices(v, c)
    # MuJoCo's coordinates are the chain's joints; the derived equations use
    # the parts' heights z = H q, so A_z = H^-T A_q H^-1.
    h_inv = np.linalg.inv(vehicle.heights[[PARTS.index(p) for p in order]])
    M, C, K = (h_inv.T @ A @ h_inv for A in (M, C, K))
    np.testing.assert_allclose(M, M_, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(K, K_, rtol=1e-6, atol=1e-3 * np.abs(K_).max() * 1e-6)
    np.testing.assert_allclose(C, C_, rtol=1e-6, atol=1e-6)


def test_rig_matrices_follow_from_the_energy_functions():
    """K and C are the Hessians of E and D (seed eqs. 2-3, corrected)."""
    v = VehicleParams()
    c = 1200.0
    M, C, K, b_k, b_c = linear.rig_matrices(v, c)
    ku = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cu = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m

    def energy(x, x0):
        x1, x2, x3 = x
        return 0.5 * (v.spring_k_N_per_m * (x2 - x1) ** 2 + ku * (x3 - x1) ** 2
                      + v.bush_k_N_per_m * (x2 - x0) ** 2)

    def dissipation(xd, x0d):
        x1, x2, x3 = xd
        return 0.5 * (cu * (x3 - x1) ** 2 + c * (x3 - x2) ** 2
                      + v.bush_c_Ns_per_m * (x2 - x0d) ** 2)

    h = 1e-3
    for fun, A, b in ((energy, K, b_k), (dissipation, C, b_c)):
        for i in range(3):
            for j in range(3):
                e = np.eye(3)
                hess = (fun(h * (e[i] + e[j]), 0) - fun(h * (e[i] - e[j]), 0)
                        - fun(h * (e[j] - e[i]), 0) + fun(-h * (e[i] + e[j]), 0)) / (4 * h * h)
                assert A[i, j] == pytest.approx(hess, rel=1e-6, abs=1e-6)
            mixed = -(fun(h * e[i], h) - fun(h * e[i], -h) - fun(-h * e[i], h)
                      + fun(-h * e[i], -h)) / (4 * h * h)
            assert b[i] == pytest.approx(mixed, rel=1e-6, abs=1e-6)


def test_divergence_stops_with_time_and_reason(tmp_path):
    args = anti_damper(tmp_path)
    scn, _ = load_scenario('bump_30kmh', damper_mode='table', overrides=[args[-1]])
    from dssa_mujoco.errors import SimulationError
    with pytest.raises(SimulationError) as err:
        write_run(scn, tmp_path, plots=False)
    assert err.value.time_s is not None and err.value.time_s < scn.scenario.duration_s
    import json
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['complete'] is False and 'stopped at t =' in m['error']
    assert (tmp_path / 'timeseries.csv').exists()


def test_pothole_lifts_the_wheel_and_tire_force_never_goes_negative():
    scn, _ = load_scenario('pothole_40kmh', overrides=['road.depth_m=0.08', 'road.length_m=1.0'])
    rec = simulate(scn)
    tire = rec['tire_force_N']
    assert tire.min() == 0.0
    assert np.sum(tire == 0.0) * rec.sample_dt_s > 0.005
    assert (tire >= 0).all()


def test_iso8608_profile_has_the_class_psd():
    road = roads.Iso8608Road(road_class='D')
    x, z = roads.iso8608_heights(road, 4096.0, seed=3)
    from scipy import signal
    n, p = signal.welch(z, fs=1 / (x[1] - x[0]), nperseg=8192)
    band = (n > 0.05) & (n < 2.0)
    ratio = p[band] / roads.iso8608_spectrum('D', n[band])
    assert np.exp(np.mean(np.log(ratio))) == pytest.approx(1.0, rel=0.15)
    # class C is a quarter of class D
    assert roads.iso8608_spectrum('C', 0.1) == pytest.approx(256e-6)


def test_road_profile_rate_is_the_derivative_of_height():
    for table in ({'type': 'iso8608'}, {'type': 'bump'}, {'type': 'pothole'},
                  {'type': 'step'}, {'type': 'sine'}, {'type': 'chirp'}):
        r = roads.load_road(table, 'test')
        prof = roads.profile(r, duration_s=10.0, seed=1)
        t = np.linspace(0.2, 9.5, 400001)
        z, dz = prof.evaluate(t)
        fd = np.gradient(z, t)
        scale = np.abs(dz).max()
        assert scale > 0
        assert np.abs(fd - dz)[5:-5].max() < 0.02 * scale, table['type']


@pytest.mark.parametrize('road', ['iso8608', 'bump', 'pothole', 'step'])
def test_enveloped_profile_rate_is_the_derivative_of_height(road):
    r = roads.load_road({'type': road}, 'test')
    prof = roads.profile(r, duration_s=10.0, seed=1, contact_length_m=0.15)
    t = np.linspace(0.2, 9.5, 400001)
    z, dz = prof.evaluate(t)
    fd = np.gradient(z, t)
    assert np.abs(fd - dz)[5:-5].max() < 0.005 * np.abs(dz).max()
    assert 'enveloped over 150 mm' in prof.description


def test_enveloping_fills_in_what_is_shorter_than_the_contact_patch():
    """A 50 mm x 0.1 m bump under a 0.25 m patch peaks at its area over the
    patch length; a 10 m wave is left as it was (within the filter's sinc)."""
    bump = roads.load_road({'type': 'bump', 'height_m': 0.05, 'length_m': 0.1,
                            'speed_mps': 10.0}, 'test')
    t = np.linspace(0.0, 1.0, 200001)
    z = roads.profile(bump, duration_s=1.0, seed=1, contact_length_m=0.25).evaluate(t)[0]
    assert z.max() == pytest.approx(0.05 * 0.1 / 2 / 0.25, rel=1e-5)
    L, k = 0.25, 2 * np.pi / 10.0
    prof = roads.enveloped(lambda s: (0.01 * np.sin(k * s), 0.01 * k * np.cos(k * s)), L)
    x = np.linspace(0.0, 100.0, 10001)
    # a moving mean of a sine is the sine times sinc(L / wavelength)
    np.testing.assert_allclose(prof(x)[0], 0.01 * np.sin(k * x) * np.sinc(L / 10.0),
                               atol=1e-9)


def test_a_contact_patch_softens_the_pothole_hit():
    peaks = []
    for length in (0.0, 0.2):
        rec = simulate(load_scenario('pothole_40kmh', overrides=[
            'scenario.duration_s=1.5', f'vehicle.tire_contact_length_m={length}'])[0])
        peaks.append((rec['tire_force_N'] - rec.static['tire_N']).max())
    assert peaks[1] < 0.9 * peaks[0]


def test_csv_road_is_checked(tmp_path):
    good = tmp_path / 'road.csv'
    good.write_text('x_m,z_mm\n0,0\n1,2\n2,1\n3,0\n200,0\n')
    prof = roads.profile(roads.load_road({'type': 'csv', 'path': str(good), 'z_column': 'z_mm',
                                          'speed_mps': 1.0}, 't'), duration_s=100, seed=0)
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(0.002)
    bad = tmp_path / 'bad.csv'
    bad.write_text('x_m,z_m\n0,0\n2,0\n1,0\n3,0\n')
    with pytest.raises(InputError, match='increase'):
        roads.profile(roads.load_road({'type': 'csv', 'path': str(bad)}, 't'), duration_s=0.1,
                      seed=0)
    nounit = tmp_path / 'nounit.csv'
    nounit.write_text('x,z_m\n0,0\n1,0\n2,0\n3,0\n')
    with pytest.raises(InputError, match='road.x_column'):
        roads.profile(roads.load_road({'type': 'csv', 'path': str(nounit), 'x_column': 'x'},
                                      't'), duration_s=0.1, seed=0)


def test_on_chunk_streams_every_sample_and_the_record_keeps_none():
    from dssa_mujoco.mj.driver import CHUNK_STEPS
    from dssa_mujoco.vehicles.quarter_car import COLUMNS
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=25.0'])
    whole = simulate(scn)
    chunks = []
    streamed = simulate(scn, on_chunk=chunks.append)
    n_steps = int(round(25.0 / scn.scenario.timestep_s))
    assert len(chunks) == -(-n_steps // CHUNK_STEPS) >= 3
    for name in COLUMNS:
        assert len(streamed[name]) == 0
        assert all(c[name].dtype == whole[name].dtype for c in chunks)
        np.testing.assert_array_equal(np.concatenate([c[name] for c in chunks]), whole[name])
    assert streamed.steps == whole.steps and streamed.complete
    assert streamed.damper_energy_J == whole.damper_energy_J
    assert streamed.static == whole.static


def test_should_stop_interrupts_after_a_chunk():
    from dssa_mujoco.errors import Interrupted
    from dssa_mujoco.mj.driver import CHUNK_STEPS
    scn, _ = load_scenario('iso8608_C_60kmh')
    asked = []
    rec = simulate(scn, should_stop=lambda: asked.append(1) or len(asked) == 2)
    dt = scn.scenario.timestep_s
    assert isinstance(rec.failure, Interrupted) and not rec.complete
    assert rec.steps == 2 * CHUNK_STEPS
    assert str(rec.failure) == f'interrupted at t = {2 * CHUNK_STEPS * dt:.3f} s'
    every = sample_every(dt, scn.output.sample_hz)
    assert len(rec['t_s']) == -(-2 * CHUNK_STEPS // every)
    assert rec['t_s'][-1] < rec.failure.time_s
