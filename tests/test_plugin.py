"""DamperPlugin: the damper as MuJoCo's control callback in any model."""

import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from dssa_mujoco import DamperPlugin
from dssa_mujoco.damper.damper_params import MODES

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


def compiled(xml, names):
    spec = mujoco.MjSpec.from_string(xml)
    DamperPlugin.prepare(spec, names)
    return spec.compile()


def run(m, plugin, steps, v0=0.1, data=None, between=None):
    d = data or mujoco.MjData(m)
    d.qvel[:] = v0
    qpos = np.empty((steps, m.nq))
    with plugin.installed():
        for n in range(steps):
            mujoco.mj_step(m, d)
            if between:
                between(m, d)
            qpos[n] = d.qpos
    return qpos, d


@pytest.fixture
def table_csv(tmp_path):
    path = tmp_path / 'table.csv'
    path.write_text('vel_mps,force_N\n-1,-800\n0,0\n1,1500\n')
    return path


def test_a_linear_damper_matches_linear_theory_to_second_order():
    """m x'' + c x' = 0 from x' = v0: within 0.1 % of the closed form at
    1 ms, and the error falls by about four when the step is halved.  (A
    joint spring would add MuJoCo's own first-order error: docs/plugin.md.)
    MuJoCo's ``qvel`` is the rate over the last step, so the initial one is
    the exact rate half a step before t = 0."""
    c = 2000.0
    errs = []
    for dt in (1e-3, 5e-4):
        m = compiled(sliders(['d'], timestep=dt, stiffness=0.0), ['d'])
        plugin = DamperPlugin(m, {'d': {'mode': 'linear', 'linear': {
            'c_rebound_Ns_per_m': c, 'c_compression_Ns_per_m': c}}})
        steps = int(round(1.0 / dt))
        qpos, _ = run(m, plugin, steps, v0=0.1 * math.exp(c * dt / (2 * MASS)))
        t = dt * np.arange(1, steps + 1)
        exact = 0.1 * MASS / c * (1 - np.exp(-c * t / MASS))
        errs.append(np.sqrt(np.mean((qpos[:, 0] - exact) ** 2) / np.mean(exact ** 2)))
    assert errs[0] < 1e-3, errs
    assert 3.0 < errs[0] / errs[1] < 5.0, errs


def test_every_mode_on_its_own_actuator_dissipates_and_follows_its_curve(table_csv):
    names = list(MODES)
    m = compiled(sliders(names), names)
    config = {n: n for n in names}
    config['table'] = {'mode': 'table', 'table': {'path': str(table_csv)}}
    plugin = DamperPlugin(m, config)
    d = mujoco.MjData(m)
    d.qvel[:] = 0.3
    energy = dict.fromkeys(names, 0.0)
    with plugin.installed():
        for _ in range(400):
            mujoco.mj_step(m, d)
            for n, r in plugin.read(d).items():
                energy[n] += r['force_N'] * r['vel_mps'] * m.opt.timestep
    out = plugin.read(d)
    for i, n in enumerate(names):
        assert energy[n] > 0.0, n
        # Slower than undamped: the damper took energy out.
        assert 0.5 * MASS * d.qvel[i] ** 2 + 0.5 * STIFFNESS * d.qpos[i] ** 2 < \
            0.5 * MASS * 0.3 ** 2, n
        hydraulic = n in ('dssa', 'passive', 'soft', 'hard')
        assert math.isnan(out[n]['p_comp_Pa']) != hydraulic
    for n in ('linear', 'piecewise', 'table'):
        damper = plugin.dampers[n]
        f = damper.curve(out[n]['vel_mps'])[0]
        assert out[n]['force_N'] == pytest.approx(f, rel=0.02, abs=1.0), n


def test_a_toml_file_a_table_and_a_ride_keyframe(tmp_path):
    """A TOML file's [damper] table gives what the same dict gives; strokes
    are measured from the ride keyframe's pose."""
    table = {'mode': 'linear', 'linear': {'c_rebound_Ns_per_m': 3000.0,
                                          'c_compression_Ns_per_m': 1000.0}}
    path = tmp_path / 'damper.toml'
    path.write_text('[damper]\nmode = "linear"\n[damper.linear]\n'
                    'c_rebound_Ns_per_m = 3000.0\nc_compression_Ns_per_m = 1000.0\n')
    m = compiled(sliders(['a', 'b']), ['a', 'b'])
    by_file, _ = run(m, DamperPlugin(m, {'a': str(path), 'b': table}), 100)
    np.testing.assert_array_equal(by_file[:, 0], by_file[:, 1])
    spec = mujoco.MjSpec.from_string(sliders(['a']))
    spec.add_key(name='ride', qpos=[0.02])
    DamperPlugin.prepare(spec, ['a'])
    m = spec.compile()
    plugin = DamperPlugin(m, {'a': 'dssa'}, ride_keyframe='ride')
    d = mujoco.MjData(m)
    d.qpos[:] = 0.05
    _, d = run(m, plugin, 1, v0=0.0, data=d)
    assert plugin.read(d)['a']['stroke_m'] == pytest.approx(0.03, abs=1e-12)
    with pytest.raises(ValueError, match="ride_keyframe 'nope'"):
        DamperPlugin(m, {'a': 'dssa'}, ride_keyframe='nope')


def test_extra_forward_calls_change_nothing():
    m = compiled(sliders(['a', 'b']), ['a', 'b'])
    plugin = DamperPlugin(m, {'a': 'dssa', 'b': 'linear'})
    plain, d1 = run(m, plugin, 300)

    def forward_twice(m, d):
        mujoco.mj_forward(m, d)
        mujoco.mj_forward(m, d)
    viewed, d2 = run(m, plugin, 300, between=forward_twice)
    np.testing.assert_array_equal(plain, viewed)
    with plugin.installed():      # the first forward at a new time commits the step
        mujoco.mj_forward(m, d1)
    np.testing.assert_array_equal(d1.userdata, d2.userdata)


def test_time_going_back_or_reset_restarts_at_rest():
    m = compiled(sliders(['a']), ['a'])
    plugin = DamperPlugin(m, {'a': 'dssa'})
    first, d = run(m, plugin, 200)
    mujoco.mj_resetData(m, d)
    d.userdata[:] = 1e3       # whatever was left: time going back restarts anyway
    again, _ = run(m, plugin, 200, data=d)
    np.testing.assert_array_equal(first, again)
    # reset: at rest at the current stroke, whatever the state was.
    d2 = mujoco.MjData(m)
    d2.qpos[:] = 0.01
    d2.qvel[:] = 0.1
    ref, _ = run(m, plugin, 50, data=d2)
    d3 = mujoco.MjData(m)
    run(m, plugin, 70, v0=0.5, data=d3)
    d3.qpos[:], d3.time = 0.01, 0.0
    plugin.reset(d3)
    d3.qvel[:] = 0.1
    mine, _ = run(m, plugin, 50, data=d3)
    np.testing.assert_array_equal(ref, mine)


def test_copy_data_carries_the_damper_state():
    m = compiled(sliders(['a']), ['a'])
    plugin = DamperPlugin(m, {'a': 'dssa'})
    _, d = run(m, plugin, 100)
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    copy = mujoco.MjData(m)
    mujoco.mj_setState(m, copy, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    with plugin.installed():
        for _ in range(100):
            mujoco.mj_step(m, d)
            mujoco.mj_step(m, copy)
    np.testing.assert_array_equal(d.qpos, copy.qpos)
    np.testing.assert_array_equal(d.userdata, copy.userdata)


def test_rollout_on_two_threads_equals_serial_loops():
    names = ['a', 'b']
    m = compiled(sliders(names), names)
    plugin = DamperPlugin(m, {'a': 'dssa', 'b': 'hard'})
    size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.zeros((4, size))
    d = mujoco.MjData(m)
    for i in range(4):
        d.qvel[:] = 0.05 * (i + 1)
        mujoco.mj_getState(m, d, states[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    steps = 300
    serial = []
    for i in range(4):
        qpos, _ = run(m, plugin, steps, v0=0.05 * (i + 1))
        serial.append(qpos)
    datas = [mujoco.MjData(m) for _ in range(2)]
    with plugin.installed():
        out, _ = rollout.rollout([m] * 4, datas, states, nstep=steps)
    for i in range(4):
        np.testing.assert_array_equal(out[i, :, 1:1 + m.nq], serial[i])


def test_two_plugins_in_one_process_and_models_it_does_not_know():
    m1 = compiled(sliders(['a']), ['a'])
    m2 = compiled(sliders(['a', 'b']), ['a', 'b'])
    p1 = DamperPlugin(m1, {'a': 'linear'})
    p2 = DamperPlugin(m2, {'a': 'dssa', 'b': 'passive'})
    alone1, _ = run(m1, p1, 200)
    alone2, _ = run(m2, p2, 200)
    other = mujoco.MjModel.from_xml_string(sliders(['x']))
    bare, _ = run(other, p1, 200)    # p1 installed, a model it does not know
    d_other = mujoco.MjData(other)
    d_other.qvel[:] = 0.1
    plain = np.empty((200, 1))
    for n in range(200):
        mujoco.mj_step(other, d_other)
        plain[n] = d_other.qpos
    np.testing.assert_array_equal(bare, plain)
    d1, d2 = mujoco.MjData(m1), mujoco.MjData(m2)
    d1.qvel[:] = d2.qvel[:] = 0.1
    both1, both2 = np.empty((200, 1)), np.empty((200, 2))
    with p1.installed(), p2.installed():
        for n in range(200):
            mujoco.mj_step(m1, d1)
            mujoco.mj_step(m2, d2)
            both1[n], both2[n] = d1.qpos, d2.qpos
    np.testing.assert_array_equal(alone1, both1)
    np.testing.assert_array_equal(alone2, both2)


def native_callback():
    """A native control callback that does nothing.  (Native: MuJoCo's Python
    bindings cannot call a Python one from inside a model's compilation.)"""
    import ctypes

    from numba import cfunc, types

    @cfunc(types.void(types.intp, types.intp))
    def nothing(m, d):
        pass
    pointer = ctypes.cast(nothing.address,
                          ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p))
    pointer.keep = nothing
    return pointer


def test_one_plugin_per_model_at_a_time():
    m = compiled(sliders(['a']), ['a'])
    first, second = DamperPlugin(m, {'a': 'linear'}), DamperPlugin(m, {'a': 'dssa'})
    with first.installed():
        with pytest.raises(ValueError, match='installed already'):
            with second.installed():
                pass
    with second.installed():
        pass


def test_installed_restores_the_previous_callback():
    m = compiled(sliders(['a']), ['a'])
    plugin = DamperPlugin(m, {'a': 'linear'})
    mine = native_callback()
    mujoco.set_mjcb_control(mine)
    try:
        with plugin.installed():
            assert mujoco.get_mjcb_control() is not mine
        assert mujoco.get_mjcb_control() is mine
    finally:
        mujoco.set_mjcb_control(None)


def test_errors_say_which_and_why():
    m = compiled(sliders(['a']), ['a'])
    with pytest.raises(ValueError, match=r"'nope' is not an actuator.*its actuators: a"):
        DamperPlugin(m, {'nope': 'dssa'})
    with pytest.raises(ValueError, match=r"integrator mjINT_RK4.*implicitfast or implicit"):
        DamperPlugin(compiled(sliders(['a'], integrator='RK4'), ['a']), {'a': 'dssa'})
    with pytest.raises(ValueError, match=r"actuator 'a'.*call DamperPlugin.prepare"):
        DamperPlugin(mujoco.MjModel.from_xml_string(sliders(['a'])), {'a': 'dssa'})
    edited = compiled(sliders(['a']), ['a'])
    edited.actuator_biastype[0] = mujoco.mjtBias.mjBIAS_AFFINE    # changed after prepare
    with pytest.raises(ValueError, match=r"actuator 'a'.*call DamperPlugin.prepare"):
        DamperPlugin(edited, {'a': 'dssa'})
    ball = ('<body name="r"><joint name="ball" type="ball"/>'
            '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>')
    spec = mujoco.MjSpec.from_string(sliders(['a'], extra=ball))
    act = spec.add_actuator(name='knee', target='ball')
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    DamperPlugin.prepare(spec, ['knee'])
    with pytest.raises(ValueError, match=r"actuator 'knee'.*mjJNT_BALL.*not a scalar length"):
        DamperPlugin(spec.compile(), {'knee': 'dssa'})
    with pytest.raises(ValueError, match=r"'nope' is not an actuator of the spec"):
        DamperPlugin.prepare(mujoco.MjSpec.from_string(sliders(['a'])), ['nope'])


def test_the_python_fallback_gives_the_same_results(tmp_path):
    script = textwrap.dedent(f"""
        import sys; sys.path.insert(0, {str(ROOT / 'tests')!r})
        import numpy as np
        from test_plugin import compiled, run, sliders
        from dssa_mujoco import DamperPlugin
        m = compiled(sliders(['a', 'b']), ['a', 'b'])
        qpos, d = run(m, DamperPlugin(m, {{'a': 'dssa', 'b': 'piecewise'}}), 150)
        np.save(sys.argv[1], np.concatenate([qpos.ravel(), d.userdata]))
        """)
    out = {}
    for jit in ('', '1'):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        env.pop('DSSA_NO_JIT', None)
        if jit:
            env['DSSA_NO_JIT'] = jit
        path = tmp_path / f'fallback{jit}.npy'
        subprocess.run([sys.executable, '-c', script, str(path)], env=env, check=True)
        out[jit] = np.load(path)
    np.testing.assert_allclose(out[''], out['1'], rtol=1e-12, atol=1e-12)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize('mode', ['dssa', 'passive'])
def test_the_quarter_car_through_the_plugin_agrees_with_an_independent_integration(mode):
    """The project's quarter car (its damper on the plugin's callback inside
    mj_step) against the same equations by solve_ivp (bench/reference_ode.py):
    rms within 0.3 %, pointwise within 2 % rms of the signal (0.5 % for the
    body's height); the first-order coupling this replaced was 6 % off."""
    sys.path.insert(0, str(ROOT / 'bench'))
    from reference_ode import solve

    from dssa_mujoco.mj.simulation import simulate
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


def test_a_run_leaves_the_callback_slot_as_it_found_it():
    from dssa_mujoco.mj.simulation import simulate
    from dssa_mujoco.scenario import load_scenario
    mine = native_callback()
    mujoco.set_mjcb_control(mine)
    try:
        rec = simulate(load_scenario('bump_30kmh', overrides=['scenario.duration_s=0.5'])[0])
        assert rec.complete and np.ptp(rec['damper_force_N']) > 100.0
        assert mujoco.get_mjcb_control() is mine
    finally:
        mujoco.set_mjcb_control(None)


def test_the_example_runs_headless(tmp_path):
    sys.path.insert(0, str(ROOT / 'examples'))
    import two_corner_dssa as ex
    model, plugin = ex.load()
    series = ex.headless(model, plugin, duration_s=1.5)
    for name in ex.DAMPERS:
        f = series[name]
        assert np.isfinite(f).all() and np.abs(f).max() > 500.0
        # Settled: the gas force alone, pushing the rod out.
        static = plugin.dampers[name].static_force()
        assert f[-1] == pytest.approx(static, rel=0.2)
    assert not np.array_equal(series['damper_left'], series['damper_right'])
    ex.plot(series, tmp_path / 'force.png')
    assert (tmp_path / 'force.png').stat().st_size > 0
