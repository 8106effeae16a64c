"""The damper as MuJoCo's engine plugin dssa.damper, and its Python front DamperPlugin."""

import math
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco import rollout

import dssa_mujoco
from dssa_mujoco import DamperPlugin
from dssa_mujoco.damper.damper_params import MODES
from dssa_mujoco.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
MASS, STIFFNESS = 300.0, 20000.0


def sliders(names, integrator='implicitfast', timestep=0.001, extra='', stiffness=STIFFNESS):
    """One mass on a spring per name, each with a force actuator of that name."""
    bodies = ''.join(
        f'<body name="{n}"><joint name="{n}" type="slide" axis="0 0 1" stiffness="{stiffness}"/>'
        f'<inertial pos="0 0 0" mass="{MASS}" diaginertia="1 1 1"/></body>' for n in names)
    actuators = ''.join(f'<motor name="{n}" joint="{n}" ctrlrange="-1 1"/>' for n in names)
    return (f'<mujoco><option timestep="{timestep}" integrator="{integrator}" gravity="0 0 0"/>'
            f'<worldbody>{bodies}{extra}</worldbody><actuator>{actuators}</actuator></mujoco>')


def compiled(xml, dampers, **kw):
    spec = mujoco.MjSpec.from_string(xml)
    DamperPlugin.prepare(spec, dampers, **kw)
    return spec.compile()


def run(m, steps, v0=0.1, data=None, between=None):
    d = data or mujoco.MjData(m)
    d.qvel[:] = v0
    qpos = np.empty((steps, m.nq))
    for n in range(steps):
        mujoco.mj_step(m, d)
        if between:
            between(m, d)
        qpos[n] = d.qpos
    return qpos, d


def declared(mode='dssa', config='', actuator_class=' class="dssa_damper"', name='d'):
    """A model file's own dampers: the MJCF of the interface document."""
    return f"""
<mujoco>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 0"/>
  <extension><plugin plugin="dssa.damper">
    <instance name="front_left"><config key="mode" value="{mode}"/>{config}</instance>
  </plugin></extension>
  <default><default class="dssa_damper"><general gaintype="affine" gainprm="0 0 1"/></default>
  </default>
  <worldbody><body><joint name="s" type="slide" axis="0 0 1" stiffness="{STIFFNESS}"/>
    <inertial pos="0 0 0" mass="{MASS}" diaginertia="1 1 1"/></body></worldbody>
  <actuator><plugin name="{name}" plugin="dssa.damper" instance="front_left" joint="s"
    {actuator_class}/></actuator>
</mujoco>"""


@pytest.fixture
def table_csv(tmp_path):
    path = tmp_path / 'table.csv'
    path.write_text('vel_mps,force_N\n-1,-800\n0,0\n1,1500\n')
    return path


def test_a_linear_damper_matches_linear_theory_to_second_order():
    """m x'' + c x' = 0 from x' = v0 through the engine plugin: within 0.1 %
    of the closed form at 1 ms, and the error falls by about four when the
    step is halved.  MuJoCo's ``qvel`` is the rate over the last step, so the
    initial one is the exact rate half a step before t = 0."""
    c = 2000.0
    errs = []
    for dt in (1e-3, 5e-4):
        m = compiled(sliders(['d'], timestep=dt, stiffness=0.0), {'d': {
            'mode': 'linear', 'linear': {'c_rebound_Ns_per_m': c, 'c_compression_Ns_per_m': c}}})
        steps = int(round(1.0 / dt))
        qpos, _ = run(m, steps, v0=0.1 * math.exp(c * dt / (2 * MASS)))
        t = dt * np.arange(1, steps + 1)
        exact = 0.1 * MASS / c * (1 - np.exp(-c * t / MASS))
        errs.append(np.sqrt(np.mean((qpos[:, 0] - exact) ** 2) / np.mean(exact ** 2)))
    assert errs[0] < 1e-3, errs
    assert 3.0 < errs[0] / errs[1] < 5.0, errs


def test_a_damped_oscillator_of_the_users_own_matches_exact_theory():
    """A corner of the user's own (a mass on a joint spring, a linear damper
    declared in its MJCF) against the exact free response of
    m x'' + c x' + k x = 0: within 0.5 % rms of the signal at 1 ms."""
    c = 3000.0
    config = (f'<config key="linear.c_rebound_Ns_per_m" value="{c}"/>'
              f'<config key="linear.c_compression_Ns_per_m" value="{c}"/>')
    m = mujoco.MjModel.from_xml_string(declared('linear', config))
    d = mujoco.MjData(m)
    d.qpos[0] = 0.05
    dt, steps = m.opt.timestep, 2000
    x = np.empty(steps)
    for n in range(steps):
        x[n] = d.qpos[0]
        mujoco.mj_step(m, d)
    w0 = math.sqrt(STIFFNESS / MASS)
    zeta = c / (2 * math.sqrt(STIFFNESS * MASS))
    wd = w0 * math.sqrt(1 - zeta ** 2)
    t = dt * np.arange(steps)
    exact = 0.05 * np.exp(-zeta * w0 * t) * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))
    assert np.sqrt(np.mean((x - exact) ** 2)) < 0.005 * np.sqrt(np.mean(exact ** 2))


def test_every_mode_on_its_own_actuator_dissipates_and_follows_its_curve(table_csv):
    names = list(MODES)
    config = {n: n for n in names}
    config['table'] = {'mode': 'table', 'table': {'path': str(table_csv)}}
    m = compiled(sliders(names), config)
    plugin = DamperPlugin(m, config)
    d = mujoco.MjData(m)
    d.qvel[:] = 0.3
    energy = dict.fromkeys(names, 0.0)
    for _ in range(400):
        mujoco.mj_step(m, d)
        for n, r in plugin.read(d).items():
            energy[n] += r['force_N'] * r['vel_mps'] * m.opt.timestep
    out = plugin.read(d)
    for i, n in enumerate(names):
        assert energy[n] > 0.0, n
        # slower than undamped: the damper took energy out
        assert 0.5 * MASS * d.qvel[i] ** 2 + 0.5 * STIFFNESS * d.qpos[i] ** 2 < \
            0.5 * MASS * 0.3 ** 2, n
        hydraulic = n in ('dssa', 'passive', 'soft', 'hard')
        assert math.isnan(out[n]['p_comp_Pa']) != hydraulic
    for n in ('linear', 'piecewise', 'table'):
        f = plugin.dampers[n].curve(out[n]['vel_mps'])[0]
        assert out[n]['force_N'] == pytest.approx(f, rel=0.02, abs=1.0), n


def test_a_model_file_carries_its_dampers_and_its_errors_name_instance_key_and_value():
    m = mujoco.MjModel.from_xml_string(declared(config='<config key="hydraulic.orifice.width_m" '
                                                       'value="0.002"/>'))
    plugin = DamperPlugin(m)
    assert plugin.names == ['d']
    assert plugin.dampers['d'].params.orifice.width_m == 0.002
    qpos, d = run(m, 200)
    assert plugin.read(d)['d']['p_comp_Pa'] > 1e5
    bad = [('<config key="hydraulic.orifice.width_m" value="-1"/>',
            r"front_left.*hydraulic.orifice.width_m = -1 must be >= 1e-06"),
           ('<config key="linear.c_rebound_Ns_per_m" value="fast"/>',
            r"front_left.*linear.c_rebound_Ns_per_m = 'fast' must be 1 number"),
           ('<config key="hydraulic.orfice.width_m" value="0.002"/>',
            r"unrecognized attribute 'plugin:hydraulic.orfice.width_m'"),
           ('<config key="hydraulic.rod_diameter_m" value="0.04"/>',
            r"front_left.*rod_diameter_m = 0.04 must be smaller than piston_diameter_m")]
    for config, message in bad:
        with pytest.raises(ValueError, match=message):
            mujoco.MjModel.from_xml_string(declared(config=config))
    with pytest.raises(ValueError, match=r"mode = 'dssaa' is not a damper mode \(dssa, passive"):
        mujoco.MjModel.from_xml_string(declared(mode='dssaa'))


def test_the_tangent_reaches_the_integrator_only_through_the_affine_gain():
    """Without gainprm (0, 0, 1) the plugin still runs, explicitly coupled; a
    stiff damper on a light mass then falls apart, and with the gain it does not."""
    stiff = ('<config key="linear.c_rebound_Ns_per_m" value="2e6"/>'
             '<config key="linear.c_compression_Ns_per_m" value="2e6"/>')
    ok = mujoco.MjModel.from_xml_string(declared('linear', stiff))
    explicit = mujoco.MjModel.from_xml_string(declared('linear', stiff, actuator_class=''))
    assert ok.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_AFFINE
    assert explicit.actuator_gaintype[0] != mujoco.mjtGain.mjGAIN_AFFINE
    fine, _ = run(ok, 100)
    wild, _ = run(explicit, 100)
    assert np.abs(fine).max() < 1e-4          # c dt / m = 6.7: damped at once
    assert np.abs(wild).max() > 1.0           # explicit: beyond 2, an unstable step


def test_a_table_toml_file_and_a_ride_keyframe(tmp_path, table_csv):
    """A TOML file's [damper] table gives what the same dict gives; a table's
    points travel in the configuration; strokes are measured from the ride
    keyframe's pose."""
    table = {'mode': 'linear', 'linear': {'c_rebound_Ns_per_m': 3000.0,
                                          'c_compression_Ns_per_m': 1000.0}}
    path = tmp_path / 'damper.toml'
    path.write_text('[damper]\nmode = "linear"\n[damper.linear]\n'
                    'c_rebound_Ns_per_m = 3000.0\nc_compression_Ns_per_m = 1000.0\n')
    m = compiled(sliders(['a', 'b']), {'a': str(path), 'b': table})
    by_file, _ = run(m, 100)
    np.testing.assert_array_equal(by_file[:, 0], by_file[:, 1])
    m = compiled(sliders(['t']), {'t': {'mode': 'table', 'table': {'path': str(table_csv)}}})
    table_csv.unlink()             # the model holds the points, not the path
    plugin = DamperPlugin(m)
    assert plugin.dampers['t'].curve(0.5)[0] == pytest.approx(750.0)
    spec = mujoco.MjSpec.from_string(sliders(['a']))
    spec.add_key(name='ride', qpos=[0.02])
    DamperPlugin.prepare(spec, {'a': 'dssa'}, ride_keyframe='ride')
    m = spec.compile()
    plugin = DamperPlugin(m, ride_keyframe='ride')
    d = mujoco.MjData(m)
    d.qpos[:] = 0.05
    _, d = run(m, 1, v0=0.0, data=d)
    assert plugin.read(d)['a']['stroke_m'] == pytest.approx(0.03, abs=1e-12)
    with pytest.raises(ValueError, match="ride_keyframe 'nope'"):
        compiled(sliders(['a']), {'a': 'dssa'}, ride_keyframe='nope')


def test_extra_forward_calls_change_nothing():
    m = compiled(sliders(['a', 'b']), {'a': 'dssa', 'b': 'linear'})
    plain, d1 = run(m, 300)

    def forward_twice(m, d):
        mujoco.mj_forward(m, d)
        mujoco.mj_forward(m, d)
    viewed, d2 = run(m, 300, between=forward_twice)
    np.testing.assert_array_equal(plain, viewed)
    mujoco.mj_forward(m, d1)       # the first forward at a new time commits the step
    np.testing.assert_array_equal(d1.plugin_state, d2.plugin_state)


def test_reset_data_and_time_going_back_restart_at_rest():
    m = compiled(sliders(['a']), {'a': 'dssa'})
    plugin = DamperPlugin(m)
    first, d = run(m, 200)
    mujoco.mj_resetData(m, d)
    assert not d.plugin_state.any()
    again, _ = run(m, 200, data=d)
    np.testing.assert_array_equal(first, again)
    d.time = 0.0                   # time went back: at rest at the current stroke
    d.qpos[:], d.qvel[:] = 0.0, 0.1
    back, _ = run(m, 200, data=d)
    np.testing.assert_array_equal(first, back)
    d2 = mujoco.MjData(m)
    run(m, 70, v0=0.5, data=d2)
    d2.qpos[:], d2.time = 0.0, 0.0
    plugin.reset(d2)
    mine, _ = run(m, 200, data=d2)
    np.testing.assert_array_equal(first, mine)


def test_copy_data_and_the_plugin_state_continue_a_run_bit_for_bit():
    m = compiled(sliders(['a']), {'a': 'dssa'})
    _, d = run(m, 100)
    copy = mujoco.MjData(m)
    mujoco.mj_copyData(copy, m, d)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    restored = mujoco.MjData(m)
    mujoco.mj_setState(m, restored, state, spec)
    for _ in range(100):
        for data in (d, copy, restored):
            mujoco.mj_step(m, data)
    for data in (copy, restored):
        np.testing.assert_array_equal(d.qpos, data.qpos)
        np.testing.assert_array_equal(d.plugin_state, data.plugin_state)


def test_rollout_on_two_threads_equals_serial_loops():
    m = compiled(sliders(['a', 'b']), {'a': 'dssa', 'b': 'hard'})
    size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.zeros((4, size))
    d = mujoco.MjData(m)
    for i in range(4):
        d.qvel[:] = 0.05 * (i + 1)
        mujoco.mj_getState(m, d, states[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    steps = 300
    serial = [run(m, steps, v0=0.05 * (i + 1))[0] for i in range(4)]
    datas = [mujoco.MjData(m) for _ in range(2)]
    out, _ = rollout.rollout([m] * 4, datas, states, nstep=steps)
    for i in range(4):
        np.testing.assert_array_equal(out[i, :, 1:1 + m.nq], serial[i])


def test_a_changed_timestep_is_honoured():
    dampers = {'a': 'dssa'}
    coarse = compiled(sliders(['a']), dampers)
    coarse.opt.timestep = 0.0005
    fine = compiled(sliders(['a'], timestep=0.0005), dampers)
    np.testing.assert_array_equal(run(coarse, 400)[0], run(fine, 400)[0])


def test_a_control_callback_of_the_users_own_still_runs():
    m = compiled(sliders(['a', 'b']), {'a': 'dssa'})
    calls = []

    def push(model, data):
        calls.append(data.time)
        data.ctrl[1] = 1.0
    mujoco.set_mjcb_control(push)
    try:
        qpos, d = run(m, 50, v0=0.0)
    finally:
        mujoco.set_mjcb_control(None)
    assert len(calls) >= 50 and qpos[-1, 1] > 0.0
    assert DamperPlugin(m).read(d)['a']['force_N'] != 0.0


def test_misuse_says_what_is_wrong():
    m = compiled(sliders(['a']), {'a': 'dssa'})
    with pytest.raises(ValueError, match=r"'nope' is not an actuator.*damper actuators: a"):
        DamperPlugin(m, {'nope': 'dssa'})
    with pytest.raises(ValueError, match=r"compiled with another damper \(dssa\).*prepare"):
        DamperPlugin(m, {'a': 'passive'})
    with pytest.raises(ValueError, match=r"'dssa:a': the integrator must be implicitfast or"):
        compiled(sliders(['a'], integrator='RK4'), {'a': 'dssa'})
    rk4 = compiled(sliders(['a']), {'a': 'dssa'})
    rk4.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    with pytest.raises(ValueError, match=r"integrator mjINT_RK4.*implicitfast or implicit"):
        DamperPlugin(rk4)
    with pytest.raises(ValueError, match=r"no dssa.damper actuators.*prepare"):
        DamperPlugin(mujoco.MjModel.from_xml_string(sliders(['a'])))
    with pytest.raises(InputError, match=r"'dssaa' is not a damper mode \(dssa, passive"):
        compiled(sliders(['a']), {'a': 'dssaa'})
    other = compiled(sliders(['a', 'b']), {'a': 'dssa'})
    with pytest.raises(ValueError, match='another model'):
        DamperPlugin(m).read(mujoco.MjData(other))
    ball = ('<body name="r"><joint name="ball" type="ball"/>'
            '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>')
    spec = mujoco.MjSpec.from_string(sliders(['a'], extra=ball))
    act = spec.add_actuator(name='knee', target='ball')
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    DamperPlugin.prepare(spec, {'knee': 'dssa'})
    with pytest.raises(ValueError, match=r"actuator 'knee'.*not a scalar length"):
        spec.compile()
    with pytest.raises(ValueError, match=r"'nope' is not an actuator of the spec"):
        DamperPlugin.prepare(mujoco.MjSpec.from_string(sliders(['a'])), ['nope'])


def test_installed_is_a_harmless_context():
    m = compiled(sliders(['a']), {'a': 'linear'})
    plugin = DamperPlugin(m)
    plain, _ = run(m, 100)
    with plugin.installed():
        inside, _ = run(m, 100)
    np.testing.assert_array_equal(plain, inside)


@pytest.mark.parametrize('load', ['mujoco.mj_loadPluginLibrary(sys.argv[1])', 'pass'])
def test_a_process_of_mujoco_alone_runs_the_bundled_quarter_car(load):
    """With the library's path, or with nothing: ``import mujoco`` loads the
    plugin through the package's mujoco.plugins entry point (as for
    ``python -m mujoco.viewer``)."""
    script = textwrap.dedent(f"""
        import sys, mujoco, numpy as np
        {load}
        m = mujoco.MjModel.from_xml_path({str(ROOT / 'models' / 'quarter_car.xml')!r})
        d = mujoco.MjData(m)
        d.qvel[:] = 0.2
        forces = []
        for _ in range(100):
            mujoco.mj_step(m, d)
            forces.append(d.actuator_force[0])
        print(float(np.abs(forces).max()))
        """)
    out = subprocess.run([sys.executable, '-c', script, dssa_mujoco.plugin_library()],
                         capture_output=True, text=True, check=True)
    assert float(out.stdout) > 10.0


def _wheel_mujoco():
    here = Path(mujoco.__file__).parent
    lib = sorted(here.glob('libmujoco.so.*')) + sorted(here.glob('libmujoco*.dylib'))
    return here / 'include', lib[0] if lib else None


@pytest.mark.skipif(sys.platform == 'win32' or shutil.which(sysconfig.get_config_var('CC')
                                                            .split()[0] if sysconfig.get_config_var('CC') else 'cc') is None,
                    reason='needs a C compiler')
def test_a_c_host_gives_the_same_forces_as_python(tmp_path):
    include, lib = _wheel_mujoco()
    cc = (sysconfig.get_config_var('CC') or 'cc').split()[0]
    exe = tmp_path / 'step_model'
    subprocess.run([cc, '-O2', '-o', str(exe), str(ROOT / 'tests' / 'hosts' / 'step_model.c'),
                    f'-I{include}', str(lib), f'-Wl,-rpath,{lib.parent}', '-lm'], check=True)
    model = tmp_path / 'model.xml'
    model.write_text(declared())
    out = subprocess.run([str(exe), dssa_mujoco.plugin_library(), str(model), '300', '0.2'],
                         capture_output=True, text=True, check=True)
    c_forces = np.array([float(line) for line in out.stdout.split()])
    m = mujoco.MjModel.from_xml_string(declared())
    d = mujoco.MjData(m)
    d.qvel[:] = 0.2
    py = []
    for _ in range(300):
        mujoco.mj_step(m, d)
        py.append(d.actuator_force[0])
    np.testing.assert_array_equal(c_forces, py)
    assert np.abs(py).max() > 50.0


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.slow
@pytest.mark.parametrize('mode', ['dssa', 'passive'])
def test_the_quarter_car_through_the_plugin_agrees_with_an_independent_integration(mode):
    """The project's quarter car (its damper the engine plugin inside
    mj_step) against the same equations by solve_ivp (bench/reference_ode.py):
    rms within 0.3 %, pointwise within 2 % rms of the signal (0.5 % for the
    body's height)."""
    sys.path.insert(0, str(ROOT / 'bench'))
    from reference_ode import solve

    from dssa_mujoco.vehicles.kinds import simulate
    from dssa_mujoco.scenario import load_scenario
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=[
        'scenario.duration_s=1.5', f'damper.mode="{mode}"'])
    rec = simulate(scn)
    ref, _ = solve(scn, method='LSODA', rtol=1e-7, t_eval=rec['t_s'])
    for col, pointwise in (('body_acc_mps2', 0.02), ('damper_force_N', 0.02),
                           ('body_z_m', 0.005)):
        a, b = rec[col], ref[col]
        assert rms(a - a.mean()) == pytest.approx(rms(b - b.mean()), rel=0.003), col
        assert rms(a - b) < pointwise * rms(b - b.mean()), col


def test_the_bundled_models_declare_their_dampers():
    for name, n in (('quarter_car', 1), ('absorber_rig', 1), ('damper_dyno', 1),
                    ('full_car', 4)):
        m = mujoco.MjModel.from_xml_path(str(ROOT / 'models' / f'{name}.xml'))
        plugin = DamperPlugin(m)
        assert len(plugin.names) == n, name
        for a in plugin.actuators.values():
            assert m.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_AFFINE, name
            assert list(m.actuator_gainprm[a, :3]) == [0.0, 0.0, 1.0], name


def test_the_example_runs_headless(tmp_path):
    sys.path.insert(0, str(ROOT / 'examples'))
    import two_corner_dssa as ex
    model, plugin = ex.load()
    series = ex.headless(model, plugin, duration_s=1.5)
    for name in ex.DAMPERS:
        f = series[name]
        assert np.isfinite(f).all() and np.abs(f).max() > 500.0
        # settled: the gas force alone, pushing the rod out
        static = plugin.dampers[name].static_force()
        assert f[-1] == pytest.approx(static, rel=0.2)
    assert not np.array_equal(series['damper_left'], series['damper_right'])
    ex.plot(series, tmp_path / 'force.png')
    assert (tmp_path / 'force.png').stat().st_size > 0


def test_a_prepared_spec_written_as_mjcf_keeps_its_dampers_and_their_tangent():
    spec = mujoco.MjSpec.from_string(sliders(['a']))
    DamperPlugin.prepare(spec, {'a': {'mode': 'linear', 'linear': {'c_rebound_Ns_per_m': 2500.0}}})
    direct = spec.compile()
    again = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert again.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_AFFINE
    np.testing.assert_array_equal(run(direct, 200)[0], run(again, 200)[0])
    assert DamperPlugin(again).dampers['a'].params.c_rebound_Ns_per_m == 2500.0
