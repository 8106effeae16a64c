"""The damper test bench."""

import json

import numpy as np
import pytest

from dssa_mujoco.apps.cli import main
from dssa_mujoco.files import read_csv
from dssa_mujoco.damper import hydraulics as hy
from dssa_mujoco.damper.dampers import make_damper
from dssa_mujoco.damper.dyno import DEFAULT_PEAK_VELOCITIES, bench_step, loop_area
from dssa_mujoco.mj.dyno_bench import LoadCell, run_dyno
from dssa_mujoco.scenario import load_scenario


def test_load_cell_reads_the_damper_force():
    cell = LoadCell(2e-4)
    f = np.array([-800.0, 0.0, 350.0])
    np.testing.assert_allclose(cell.read(np.array([0.01, 0.0, -0.02]), np.zeros(3), f), f,
                               atol=1e-9)


@pytest.fixture(scope='module')
def series():
    scn, _ = load_scenario('dyno_sine_series', overrides=[
        'dyno.amplitudes_m=[0.005, 0.05]', 'dyno.peak_velocities_mps=[0.13, 0.52]'])
    return {m: run_dyno(scn, m) for m in ('dssa', 'soft', 'hard')}


def test_small_strokes_soft_large_strokes_approach_hard(series):
    def rebound(mode, amp, v):
        t = next(t for t in series[mode] if t.amplitude_m == amp and
                 abs(t.peak_vel_mps - v) < 1e-9)
        return t.force_N.max()
    # inside the soft zone the DSSA is the soft damper
    assert rebound('dssa', 0.005, 0.52) == pytest.approx(rebound('soft', 0.005, 0.52), rel=1e-6)
    # a 50 mm stroke spends most of each cycle in the hard zone: its peak force
    # (at mid-stroke, in the soft zone) stays soft, but the energy approaches hard
    energy = {m: next(t for t in series[m] if t.amplitude_m == 0.05 and
                      abs(t.peak_vel_mps - 0.52) < 1e-9).energy_per_cycle_J for m in series}
    assert energy['soft'] < energy['dssa'] < energy['hard']
    assert (energy['hard'] - energy['dssa']) < 0.5 * (energy['hard'] - energy['soft'])


def test_peak_forces_follow_the_steady_characteristic(series):
    carr = make_damper(load_scenario('dyno_sine_series')[0].damper, 'hard').constants
    for t in series['hard']:
        if t.frequency_hz < 2:   # quasi-static
            assert t.force_N.max() == pytest.approx(hy.steady_force(carr, t.peak_vel_mps),
                                                    rel=0.03)
            assert t.force_N.min() == pytest.approx(hy.steady_force(carr, -t.peak_vel_mps),
                                                    rel=0.03)


def test_hysteresis_loop_opens_with_frequency(series):
    loops = sorted(series['hard'], key=lambda t: t.frequency_hz)
    slow = next(t for t in loops if t.amplitude_m == 0.05 and abs(t.peak_vel_mps - 0.52) < 1e-9)
    fast = next(t for t in loops if t.amplitude_m == 0.005 and abs(t.peak_vel_mps - 0.52) < 1e-9)
    assert fast.frequency_hz > 9.9 * slow.frequency_hz
    assert loop_area(fast) > loop_area(slow)


def test_dyno_command_writes_the_contract(tmp_path):
    out = tmp_path / 'd'
    assert main(['dyno', 'dyno_sine_series', '--out', str(out), '--quiet', '--set',
                 'dyno.amplitudes_m=[0.01]', '--set', 'dyno.peak_velocities_mps=[0.1, 0.5]']) == 0
    loops = (out / 'loops.csv').read_text().splitlines()[0]
    assert loops == 'amplitude_m,frequency_hz,t_s,stroke_m,vel_mps,force_N'
    ch = read_csv(out / 'characteristic.csv')
    assert list(ch) == ['amplitude_m', 'frequency_hz', 'peak_vel_mps', 'force_rebound_N',
                        'force_compression_N', 'energy_per_cycle_J', 'static_force_N',
                        'force_rebound_gas_compensated_N',
                        'force_compression_gas_compensated_N']
    assert (ch['force_compression_N'] < 0).all() and (ch['energy_per_cycle_J'] > 0).all()
    assert json.loads((out / 'metrics.json').read_text())['tests'] == 2
    for p in ('force_velocity', 'characteristic', 'restoring_force_surface', 'pressures'):
        assert (out / 'plots' / f'{p}.png').exists()


def test_random_test_covers_the_phase_plane(tmp_path):
    scn, _ = load_scenario('dyno_random', overrides=['dyno.random_duration_s=4.0'])
    (t,) = run_dyno(scn)
    assert np.sqrt(np.mean(t.stroke_m ** 2)) == pytest.approx(0.004, rel=0.2)
    spec = np.abs(np.fft.rfft(t.stroke_m)) ** 2
    f = np.fft.rfftfreq(len(t.stroke_m), t.t_s[1] - t.t_s[0])
    assert spec[(f > 2) & (f < 30)].sum() > 0.99 * spec.sum()


def test_dyno_rejects_road_scenarios(capsys):
    assert main(['dyno', 'bump_30kmh', '--quiet']) == 2
    assert 'dyno scenarios' in capsys.readouterr().err


@pytest.mark.parametrize('amplitude', [0.005, 0.0001])
def test_the_bench_step_resolves_a_30hz_loop(amplitude):
    """At 30 Hz a 1 ms step is 33 samples a cycle (4 % high work at 5 mm,
    14-31 % low at 0.1 mm): the bench picks a finer step from the frequency,
    and its work per cycle is within 1 % of a ten times finer step."""
    overrides = ['dyno.peak_velocities_mps=[]', 'dyno.frequencies_hz=[30.0]',
                 f'dyno.amplitudes_m=[{amplitude}]', 'scenario.timestep_s=0.001']
    scn, _ = load_scenario('dyno_sine_series', overrides=overrides)
    (chosen,) = run_dyno(scn, 'dssa')
    dt = chosen.t_s[1] - chosen.t_s[0]
    assert dt == pytest.approx(bench_step(30.0, 1e-3)) and dt < 1e-3
    fine_scn, _ = load_scenario('dyno_sine_series', overrides=overrides[:-1] + [
        f'scenario.timestep_s={dt / 10}'])
    (fine,) = run_dyno(fine_scn, 'dssa')
    assert fine.t_s[1] - fine.t_s[0] == pytest.approx(dt / 10)
    assert chosen.energy_per_cycle_J == pytest.approx(fine.energy_per_cycle_J, rel=0.01)


def test_frequencies_hz_run_those_frequencies():
    scn, _ = load_scenario('dyno_sine_series', overrides=[
        'dyno.peak_velocities_mps=[]', 'dyno.frequencies_hz=[1.0, 3.0]',
        'dyno.amplitudes_m=[0.01]'])
    assert [t.frequency_hz for t in run_dyno(scn, 'linear')] == [1.0, 3.0]


def test_frequencies_without_peak_velocities_in_a_scenario_file(tmp_path):
    path = tmp_path / 'my_dyno.toml'
    path.write_text('[scenario]\nname = "my_dyno"\nkind = "dyno"\n\n[dyno]\n'
                    'amplitudes_m = [0.01]\nfrequencies_hz = [1.0, 3.0]\n')
    scn, _ = load_scenario(str(path))
    assert [t.frequency_hz for t in run_dyno(scn, 'linear')] == [1.0, 3.0]
    default, _ = load_scenario(str(path), overrides=['dyno.frequencies_hz=[]'])
    assert [round(t.peak_vel_mps, 9) for t in run_dyno(default, 'linear')] == list(
        DEFAULT_PEAK_VELOCITIES)


def test_frequencies_and_peak_velocities_together_are_an_input_error(capsys):
    assert main(['dyno', 'dyno_sine_series', '--quiet', '--set',
                 'dyno.frequencies_hz=[1.0, 3.0]']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error:')
    assert 'dyno.frequencies_hz' in err[0] and 'peak_velocities_mps' in err[0]


def test_a_table_damper_run_beyond_its_table_says_it_extrapolates(tmp_path):
    table = tmp_path / 'sheet.csv'
    table.write_text('vel_mps,force_N\n-0.3,-500\n-0.1,-250\n0,0\n0.1,300\n0.3,700\n')
    common = ['--quiet', '--set', 'damper.mode="table"', '--set',
              f'damper.table.path="{table}"', '--set', 'dyno.amplitudes_m=[0.01]']
    out = tmp_path / 'beyond'
    assert main(['dyno', 'dyno_sine_series', '--out', str(out), '--set',
                 'dyno.peak_velocities_mps=[0.1, 0.6]'] + common) == 0
    note = json.loads((out / 'metrics.json').read_text())['extrapolation_note']
    assert 'beyond the table damper' in note and '-0.3 to 0.3 m/s' in note
    inside = tmp_path / 'inside'
    assert main(['dyno', 'dyno_sine_series', '--out', str(inside), '--set',
                 'dyno.peak_velocities_mps=[0.1, 0.2]'] + common) == 0
    assert 'extrapolation_note' not in json.loads((inside / 'metrics.json').read_text())


def test_the_characteristic_has_gas_compensated_forces(tmp_path):
    """A dyno reports the damping without the gas force: at 0.05 m/s the passive
    damper's raw rebound force (+60 N) is smaller than its compression force
    (-248 N) because the gas pushes the rod out; less the static force, both
    directions damp."""
    out = tmp_path / 'd'
    assert main(['dyno', 'dyno_sine_series', '--damper', 'passive', '--out', str(out),
                 '--quiet', '--set', 'dyno.amplitudes_m=[0.025]', '--set',
                 'dyno.peak_velocities_mps=[0.05, 0.5]']) == 0
    ch = read_csv(out / 'characteristic.csv')
    scn, _ = load_scenario('dyno_sine_series')
    damper = make_damper(scn.damper, 'passive')
    h = damper.params
    gas = -(h.gas_precharge_Pa - h.atmospheric_pressure_Pa) * np.pi / 4 * h.rod_diameter_m ** 2
    np.testing.assert_allclose(ch['static_force_N'], damper.static_force(), rtol=1e-6)
    assert ch['static_force_N'][0] == pytest.approx(gas, rel=0.02)
    np.testing.assert_allclose(ch['force_rebound_gas_compensated_N'],
                               ch['force_rebound_N'] - ch['static_force_N'], rtol=1e-6)
    np.testing.assert_allclose(ch['force_compression_gas_compensated_N'],
                               ch['force_compression_N'] - ch['static_force_N'], rtol=1e-6)
    slow = int(np.argmin(ch['peak_vel_mps']))
    assert ch['force_rebound_N'][slow] < -ch['force_compression_N'][slow]
    assert ch['force_rebound_gas_compensated_N'][slow] > 0 > \
        ch['force_compression_gas_compensated_N'][slow]
