"""The hydraulic damper: conservation, dissipation, steady state, convergence."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from dssa_mujoco.damper import hydraulics as hy
from dssa_mujoco.damper.damper_params import DamperParams, HydraulicParams, MODES, TableParams
from dssa_mujoco.damper.dampers import make_damper, run_stroke
from dssa_mujoco.damper.valves import series_area
from dssa_mujoco.errors import InputError
from dssa_mujoco.params import load

from conftest import last_cycle, sine_stroke

HYD = ('dssa', 'passive', 'soft', 'hard')


@pytest.mark.parametrize('mode', HYD)
def test_fluid_is_conserved_over_many_cycles(hparams, mode):
    carr = hparams.constants(mode)
    dt = 1e-3
    _, x = sine_stroke(0.03, 3.0, 12, dt)
    s = hy.static_state(carr)
    content0 = hy.fluid_content(carr, s, x[0])
    worst = 0.0
    for k in range(1, len(x)):
        s = hy.step(carr, s, x[k - 1], x[k], dt)
        assert min(s.p_comp, s.p_reb) > carr[0]['p_vap'], 'test must not cavitate'
        worst = max(worst, abs(hy.fluid_content(carr, s, x[k]) - content0))
    rod_volume = carr[0]['a_rod'] * 0.06
    assert worst < 1e-9 * rod_volume


@pytest.mark.parametrize('mode', HYD)
def test_the_coupled_step_conserves_fluid_over_many_cycles(hparams, mode):
    """The coupled step carries the oil contents and advances them by the
    balances: their sum stays put to round-off, and the contents its
    pressures imply within the Python step's bar."""
    carr = hparams.constants(mode)
    dt = 1e-3
    _, x = sine_stroke(0.03, 3.0, 12, dt)
    w = hy.new_workspace(carr, x[0])
    m = hy.W_M
    total0 = w[m] + w[m + 1] - w[m + 2]
    implied0 = hy.fluid_content(carr, hy.State(*w[:3]), x[0])
    drift = implied = 0.0
    for k in range(1, len(x)):
        hy.coupled_step(carr, w, x[k - 1], x[k], (x[k] - x[k - 1]) / dt, dt)
        drift = max(drift, abs(w[m] + w[m + 1] - w[m + 2] - total0))
        implied = max(implied, abs(hy.fluid_content(carr, hy.State(*w[:3]), x[k]) - implied0))
    rod_volume = carr[0]['a_rod'] * 0.06
    assert w[hy.W_STATUS] == 0.0
    assert drift < 1e-12 * rod_volume
    assert implied < 1e-9 * rod_volume


def test_seal_friction_adds_its_law_to_the_forces_and_the_tangent():
    """Friction acts on the rod, not on the oil: driven through the same
    stroke, a damper with seal friction has the pressures of one without,
    and its force now, its predicted force and its tangent differ by
    F_c tanh(v / v_s) + c_v v and its derivative, at the step's rate v."""
    fc, cv, vs = 40.0, 120.0, 0.005
    plain = HydraulicParams()
    sealed = dataclasses.replace(plain, friction_coulomb_N=fc, friction_viscous_Ns_per_m=cv,
                                 friction_smoothing_mps=vs)
    carrs = [h.constants('dssa') for h in (plain, sealed)]
    dt = 1e-3
    t = np.arange(0.0, 1.0, dt)
    x = 0.02 * np.sin(2 * np.pi * 1.5 * t)
    ws = [hy.new_workspace(c, x[0]) for c in carrs]
    for k in range(1, len(x)):
        v = (x[k] - x[k - 1]) / dt
        for c, w in zip(carrs, ws):
            hy.coupled_step(c, w, x[k - 1], x[k], v, dt)
        a, b = ws
        np.testing.assert_array_equal(b[hy.W_PC:hy.W_PC + 3], a[hy.W_PC:hy.W_PC + 3])
        th = math.tanh(v / vs)
        f, df = fc * th + cv * v, fc * (1.0 - th * th) / vs + cv
        for key, expect in ((hy.W_FORCE, f), (hy.W_F_PRED, f), (hy.W_TANGENT, df)):
            assert b[key] - a[key] == pytest.approx(expect, rel=1e-9, abs=1e-6), (k, key)


@pytest.mark.parametrize('mode', ('dssa', 'passive'))
def test_commit_and_prediction_agree_with_solves_from_afar(hparams, mode):
    """The coupled step ends its solves early on a small step inside one
    regime of the valve laws (100 Pa for the committed step, 3 Pa for the
    prediction): they stay within 1 Pa and 0.05 Pa (of pressures near 1 MPa)
    of Newton's method run from 20 kPa away."""
    carr = hparams.constants(mode)
    dt = 1e-3
    t = np.arange(0.0, 3.0, dt)
    x = 0.02 * np.sin(2 * np.pi * 1.2 * t) + 0.004 * np.sin(2 * np.pi * 11.0 * t)
    w = hy.new_workspace(carr, x[0])
    worst = {'commit': 0.0, 'prediction': 0.0}
    for k in range(1, len(x)):
        v = (x[k] - x[k - 1]) / dt
        before = w[hy.W_PC:hy.W_PC + 3].copy()
        hy.coupled_step(carr, w, x[k - 1], x[k], v, dt)
        now = w[hy.W_PC:hy.W_PC + 3]
        full = hy.implicit_step(carr, *before, x[k - 1], x[k], dt, *(before - 2e4))
        worst['commit'] = max(worst['commit'], np.max(np.abs(np.array(full[:3]) - now)))
        full = hy.implicit_step(carr, *now, x[k], x[k] + v * dt, dt, *(now - 2e4))
        pred = w[hy.W_PRED:hy.W_PRED + 3]
        worst['prediction'] = max(worst['prediction'], np.max(np.abs(np.array(full[:3]) - pred)))
    assert w[hy.W_STATUS] == 0.0
    assert worst['commit'] < 1.0 and worst['prediction'] < 0.05, worst


def test_blow_off_full_opening_pressure_drop(hparams):
    """``piston_full_dp``/``body_full_dp`` (the regimes' boundaries): at that
    total drop the valve behind the shared port is just fully open."""
    for mode in ('passive', 'hard'):
        c = hparams.constants(mode)[0]
        s = hy.piston_flow(hparams.constants(mode), c['piston_full_dp'], 0.3)[3]
        assert s == pytest.approx(c['piston_rebound'][3], abs=0.05)
        s = hy.body_flow(hparams.constants(mode), -c['body_full_dp'])[2]
        assert s == pytest.approx(c['body_compression'][3], abs=0.05)
        assert c['piston_full_dp'] > c['piston_open_dp'] > 0.0
        assert c['body_full_dp'] > c['body_open_dp'] > 0.0


def test_gas_takes_the_rod_volume(hparams):
    carr = hparams.constants('passive')
    s = hy.static_state(carr)
    x = np.linspace(0.0, -0.05, 2001)     # slow compression
    for k in range(1, len(x)):
        s = hy.step(carr, s, x[k - 1], x[k], 1e-3)
    c = carr[0]
    v_g = hy.gas_volume(c, s.p_res)
    assert v_g == pytest.approx(c['v_g0'] - c['a_rod'] * 0.05, rel=1e-3)
    assert s.p_res == pytest.approx(c['p_g0'] * c['v_g0'] / v_g, rel=1e-9)


@pytest.mark.parametrize('mode', MODES[:-1])
def test_energy_per_cycle_is_positive(mode):
    damper = make_damper(DamperParams(), mode)
    dt = 5e-4
    t, x = sine_stroke(0.02, 2.0, 3, dt)
    r = run_stroke(damper, x, dt)
    m = last_cycle(t, 2.0)
    work = np.sum(r['force_N'][m] * r['vel_mps'][m]) * dt
    assert work > 5.0


@pytest.mark.parametrize('mode', MODES[:-1])
def test_steady_force_opposes_velocity(mode):
    damper = make_damper(DamperParams(), mode)
    f0 = damper.static_force()
    for v in np.concatenate([-np.geomspace(1e-3, 2.0, 25), np.geomspace(1e-3, 2.0, 25)]):
        assert (damper.steady_force(v) - f0) * v > 0


def _triangle(v, dt, hold_s=0.3, x_start=0.0):
    n = int(hold_s / dt)
    return x_start + v * dt * np.arange(n)


@pytest.mark.parametrize('mode', HYD)
@pytest.mark.parametrize('v', [0.05, 0.3, 1.0, -0.05, -0.3, -1.0])
def test_constant_velocity_force_matches_closed_form(mode, v):
    damper = make_damper(DamperParams(), mode)
    dt = 2e-4
    x = _triangle(v, dt, hold_s=0.05)
    r = run_stroke(damper, x, dt)
    k = len(x) - 1
    expected = hy.steady_force(damper.constants, v, x[k])
    assert r['force_N'][k] == pytest.approx(expected, rel=5e-3, abs=1.0)


def test_bleed_regime_against_hand_formula(hparams):
    """Low-speed rebound of the hard damper: the piston passes only its bleed,
    through the rebound ports it shares with the blow-off (seed eqs. 13-15)."""
    carr = hparams.constants('hard')
    v = 0.05
    s = hy.steady_state(carr, v)
    pv = hparams.piston_valve
    q = (math.pi / 4 * (hparams.piston_diameter_m ** 2 - hparams.rod_diameter_m ** 2)) * v
    a_eff = series_area(series_area(pv.bleed_area_m2, pv.bleed_port_area_m2),
                        pv.rebound.port_area_m2)
    dp = hparams.oil_density_kg_per_m3 / 2 * (q / (hparams.discharge_coefficient * a_eff)) ** 2
    assert dp < pv.rebound.crack_Pa
    assert s.p_reb - s.p_comp == pytest.approx(dp, rel=1e-3)


def _energy(mode, amplitude, offset=0.0, params=None):
    damper = make_damper(params or DamperParams(), mode)
    dt = 5e-4
    t, x = sine_stroke(amplitude, 1.5, 3, dt, offset)
    r = run_stroke(damper, x, dt)
    m = last_cycle(t, 1.5)
    return np.sum(r['force_N'][m] * r['vel_mps'][m]) * dt


def test_soft_below_dssa_below_hard_at_small_stroke():
    amp = 0.014       # crosses the transient zone (8 to 14 mm)
    e_soft, e_dssa, e_hard = (_energy(m, amp) for m in ('soft', 'dssa', 'hard'))
    assert e_soft < 0.97 * e_dssa
    assert e_dssa < 0.97 * e_hard


def test_dssa_equals_hard_outside_the_orifice_zone():
    amp, offset = 0.01, 0.04    # strokes 30 to 50 mm, all in the hard zone
    assert _energy('dssa', amp, offset) == pytest.approx(_energy('hard', amp, offset), rel=1e-12)


def test_dssa_equals_soft_inside_the_soft_zone():
    assert _energy('dssa', 0.006) == pytest.approx(_energy('soft', 0.006), rel=1e-12)


def _loop_area(mode, frequency, peak_velocity, bulk):
    params = DamperParams(hydraulic=dataclasses.replace(HydraulicParams(), bulk_modulus_Pa=bulk))
    damper = make_damper(params, mode)
    dt = 2e-5
    amp = peak_velocity / (2 * np.pi * frequency)
    t, x = sine_stroke(amp, frequency, 2, dt)
    r = run_stroke(damper, x, dt)
    m = last_cycle(t, frequency)
    v, f = r['vel_mps'][m], r['force_N'][m]
    return abs(0.5 * np.sum(v * np.roll(f, -1) - np.roll(v, -1) * f))


def test_hysteresis_grows_as_bulk_modulus_falls():
    stiff = _loop_area('hard', 5.0, 0.3, 1.5e9)
    soft = _loop_area('hard', 5.0, 0.3, 2e8)
    assert soft > 2.0 * stiff


def test_hysteresis_grows_with_frequency():
    low = _loop_area('hard', 2.0, 0.3, 1e9)
    high = _loop_area('hard', 10.0, 0.3, 1e9)
    assert high > 1.25 * low


@pytest.mark.parametrize('mode', HYD)
def test_timestep_convergence_on_a_2hz_50mm_sine(mode):
    damper = make_damper(DamperParams(), mode)
    results = {}
    for dt in (1e-3, 1e-5):
        t, x = sine_stroke(0.05, 2.0, 2, dt)
        r = run_stroke(damper, x, dt)
        m = last_cycle(t, 2.0)
        f = r['force_N'][m]
        results[dt] = (np.sqrt(np.mean(f ** 2)), f.max(), f.min())
    for coarse, fine in zip(results[1e-3], results[1e-5]):
        assert coarse == pytest.approx(fine, rel=0.01)


def test_stable_at_a_coarse_step():
    damper = make_damper(DamperParams(), 'dssa')
    dt = 2e-3
    t, x = sine_stroke(0.05, 8.0, 4, dt)
    r = run_stroke(damper, x, dt)
    assert np.isfinite(r['force_N']).all()
    assert np.abs(r['force_N']).max() < 2e4


def test_cavitation_is_floored_and_flagged():
    weak = dataclasses.replace(HydraulicParams(), gas_precharge_Pa=1.2e5)
    damper = make_damper(DamperParams(hydraulic=weak), 'hard')
    dt = 5e-4
    t, x = sine_stroke(0.04, 6.0, 3, dt)
    r = run_stroke(damper, x, dt)
    assert r['cavitating'].any()
    assert r['p_comp_Pa'].min() >= weak.vapour_pressure_Pa
    assert r['p_reb_Pa'].min() >= weak.vapour_pressure_Pa


@pytest.mark.parametrize('table, key', [
    ({'hydraulic': {'piston_valve': {'bleed_area_m2': -1e-6}}},
     'damper.hydraulic.piston_valve.bleed_area_m2'),
    ({'hydraulic': {'body_valve': {'compression': {'crack_Pa': 3e6}}}},
     'damper.hydraulic.body_valve.compression.full_open_Pa'),
    ({'hydraulic': {'orifice': {'taper_length_m': 0.0}}}, 'damper.hydraulic.orifice.taper_length_m'),
    ({'hydraulic': {'piston_diamter_m': 0.03}}, 'damper.hydraulic.piston_diameter_m'),
    ({'mode': 'magic'}, 'damper.mode'),
    ({'hydraulic': {'rod_diameter_m': 0.04}}, 'damper.hydraulic.rod_diameter_m'),
])
def test_bad_parameters_name_the_key(table, key):
    with pytest.raises(InputError, match=key.replace('.', r'\.')):
        load(DamperParams, table, where='damper', source='s.toml')


def test_table_damper_interpolates(tmp_path):
    path = tmp_path / 'fv.csv'
    path.write_text('vel_mps,force_N\n-1,-800\n0,0\n0.5,900\n1,1300\n')
    d = make_damper(DamperParams(mode='table', table=TableParams(str(path))))
    assert d.curve(0.25)[0] == pytest.approx(450.0)
    assert d.curve(2.0)[0] == pytest.approx(2100.0)
    assert d.curve(-0.5) == pytest.approx((-400.0, 800.0))


def test_piecewise_is_continuous_with_its_slopes():
    d = make_damper(DamperParams(), 'piecewise')
    p = DamperParams().piecewise
    for knee in p.rebound_knees_mps:
        assert d.curve(knee - 1e-9)[0] == pytest.approx(d.curve(knee + 1e-9)[0], abs=1e-4)
    assert d.curve(0.01)[1] == p.rebound_slopes_Ns_per_m[0]
    assert d.curve(-1.0)[1] == p.compression_slopes_Ns_per_m[2]


def _constant_velocity_force(params, mode, v, hold_s=0.06, dt=2e-5):
    """Time-domain force at the end of a constant-velocity stroke across the
    travel (from +90 mm in compression, from -90 mm in rebound)."""
    damper = make_damper(DamperParams(hydraulic=params), mode)
    x_start = -0.09 if v > 0 else 0.09
    x = x_start + v * dt * np.arange(int(hold_s / dt))
    x = x[np.abs(x) <= 0.095]
    r = run_stroke(damper, x, dt)
    return r['force_N'][-1], damper, x[-1]


@pytest.mark.parametrize('v', [1.0, 2.0, 3.0, -1.0, -2.0, -3.0])
def test_constant_velocity_force_does_not_depend_on_bulk_modulus(v):
    """Each content flow carries its upstream chamber's density, so the
    steady force is the same for stiff and very stiff oil (it was +3.8 %
    at 3 m/s for 1 GPa against 1e11 Pa with reference-density flows).

    In rebound the piston passes exactly A_r v of rebound-chamber oil, so
    only the gas volume feels K (< 0.05 %).  In compression a genuine
    O(dp/K) effect remains: oil leaving the compression chamber at 100 bar
    expands into the rebound chamber, so the body valve passes
    A_rod v + A_r v (p_c - p_r)/K: 0.3 % of force at 3 m/s with 1 GPa.
    """
    forces = {}
    for bulk in (1e9, 1e11):
        h = dataclasses.replace(HydraulicParams(), bulk_modulus_Pa=bulk)
        forces[bulk] = _constant_velocity_force(h, 'hard', v)[0]
        damper = make_damper(DamperParams(hydraulic=h), 'hard')
        forces[bulk, 'steady'] = hy.steady_force(damper.constants, v, 0.0)
    tol = 5e-4 if v > 0 else 4e-3
    assert forces[1e9] == pytest.approx(forces[1e11], rel=tol)
    assert forces[1e9, 'steady'] == pytest.approx(forces[1e11, 'steady'], rel=tol)


@pytest.mark.parametrize('precharge', [1.2e5, 2e5, 5e5])
def test_steady_state_never_below_vapour_pressure(precharge):
    h = dataclasses.replace(HydraulicParams(), gas_precharge_Pa=precharge)
    for mode in ('hard', 'soft'):
        carr = h.constants(mode)
        for v in np.concatenate([-np.geomspace(0.01, 3.0, 12), np.geomspace(0.01, 3.0, 12)]):
            s = hy.steady_state(carr, v)
            assert min(s.p_comp, s.p_reb) >= h.vapour_pressure_Pa
            assert s.p_res > 0


@pytest.mark.parametrize('precharge, v', [(1.2e5, 1.5), (1.2e5, 3.0), (5e5, 3.0), (5e5, 2.0),
                                          (5e5, -3.0)])
def test_steady_force_matches_the_time_domain_when_cavitating(precharge, v):
    h = dataclasses.replace(HydraulicParams(), gas_precharge_Pa=precharge)
    f, damper, x_end = _constant_velocity_force(h, 'hard', v)
    s = hy.steady_state(damper.constants, v, x_end)
    if v >= 3.0:
        assert s.p_comp == h.vapour_pressure_Pa      # this case does cavitate
    assert hy.steady_force(damper.constants, v, x_end) == pytest.approx(f, rel=2e-3)


def _readme_snippet():
    text = (Path(__file__).parents[1] / 'README.md').read_text()
    block = text[text.index('From Python'):]
    start = block.index('```python') + len('```python')
    return block[start:block.index('```', start)]


@pytest.mark.parametrize('mode', MODES)
def test_the_readme_python_snippet_works_for_every_mode(mode, tmp_path, capsys):
    code = _readme_snippet()
    assert "make_damper(DamperParams(), 'dssa')" in code
    if mode == 'table':
        # Without its CSV the table damper is a clear error, not "Is a directory".
        with pytest.raises(InputError, match='damper.table.path'):
            exec(code.replace("'dssa'", "'table'"), {})
        path = tmp_path / 'fv.csv'
        path.write_text('vel_mps,force_N\n-1,-800\n0,0\n1,1300\n')
        code = code.replace('DamperParams()', f'DamperParams(table=TableParams({str(path)!r}))')
        code = 'from dssa_mujoco.damper.damper_params import TableParams\n' + code
    exec(code.replace("'dssa'", repr(mode)), {})
    rows = [line.split() for line in capsys.readouterr().out.strip().splitlines()]
    assert len(rows) == 5
    for v, f_reb, f_comp in rows:
        assert float(f_reb) > float(f_comp)       # rebound above compression
        assert np.isfinite(float(f_reb)) and np.isfinite(float(f_comp))


def test_passive_overrides_apply_to_the_passive_mode_only(tmp_path):
    from dssa_mujoco.apps.cli import main
    from dssa_mujoco.damper.damper_params import describe_passive
    from dssa_mujoco.scenario import load_scenario
    override = 'damper.passive.piston_valve.bleed_area_m2=2.4e-6'
    scn, _ = load_scenario('bump_30kmh', overrides=[override,
                                                    'damper.hydraulic.gas_precharge_Pa=4e5'])
    p = scn.damper
    forces = {m: make_damper(p, m).steady_force(0.05) for m in ('passive', 'hard', 'dssa')}
    plain, _ = load_scenario('bump_30kmh', overrides=['damper.hydraulic.gas_precharge_Pa=4e5'])
    assert forces['hard'] == make_damper(plain.damper, 'hard').steady_force(0.05)
    assert forces['passive'] != pytest.approx(forces['hard'], rel=0.05)   # a bigger bleed
    assert make_damper(p, 'passive').params.piston_valve.bleed_area_m2 == 2.4e-6
    # the [damper.hydraulic] values not overridden still apply to the passive mode
    assert make_damper(p, 'passive').params.gas_precharge_Pa == 4e5
    assert describe_passive(p) == ("the DSSA's twin-tube damper with the orifice closed and "
                                   "the overrides piston_valve.bleed_area_m2 = 2.4e-06")
    assert 'orifice closed' in describe_passive(plain.damper)
    assert make_damper(plain.damper, 'passive').steady_force(0.3) == make_damper(
        plain.damper, 'hard').steady_force(0.3)
    # the resolved scenario shows the overrides, and reads back to the same damper
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--damper', 'passive', '--out', str(out), '--quiet',
                 '--set', override, '--set', 'scenario.duration_s=0.3']) == 0
    text = (out / 'scenario.resolved.toml').read_text()
    assert '[damper.passive.piston_valve]\nbleed_area_m2 = 2.4e-06' in text
    again, _ = load_scenario(str(out / 'scenario.resolved.toml'))
    assert again.damper.passive == {'piston_valve': {'bleed_area_m2': 2.4e-6}}


def test_a_bad_passive_override_names_its_key():
    with pytest.raises(InputError, match=r'damper\.passive\.piston_valve\.bleed_aera_m2'):
        load(DamperParams, {'passive': {'piston_valve': {'bleed_aera_m2': 1e-6}}},
             where='damper', source='s.toml')
    with pytest.raises(InputError, match=r'damper\.passive\.rod_diameter_m'):
        load(DamperParams, {'passive': {'rod_diameter_m': 0.05}}, where='damper',
             source='s.toml')
