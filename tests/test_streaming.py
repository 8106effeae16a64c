"""Streamed runs: chunked accumulators equal the whole-array results, a
streamed folder equals the in-memory run, and what the metrics state."""

import json
import tomllib

import numpy as np
import pytest

from dssa_mujoco.analysis import iso2631, metrics as M, spectra
from dssa_mujoco.analysis.accumulators import Moments, PlotSamples, WelchSpectra, WkFilter, wk_sos
from dssa_mujoco import files
from dssa_mujoco.damper.damper_params import HYDRAULIC_MODES
from dssa_mujoco.apps.runner import write_run
from dssa_mujoco.errors import SimulationError
from dssa_mujoco.mj.driver import CHUNK_STEPS
from dssa_mujoco.mj.record import Record
from dssa_mujoco.vehicles.kinds import simulate
from dssa_mujoco.vehicles.quarter_car import COLUMNS
from dssa_mujoco.scenario import load_scenario


def chunks(n, rng):
    """Random cut points of range(n), including empty chunks."""
    cuts = np.sort(rng.integers(0, n + 1, size=7))
    return [slice(a, b) for a, b in zip(np.r_[0, cuts], np.r_[cuts, n])]


def test_moments_match_numpy_whatever_the_chunking():
    rng = np.random.default_rng(1)
    x = 3000.0 + 40.0 * rng.normal(size=5000)       # a large static part, as a tire force
    m = Moments()
    for s in chunks(len(x), rng):
        m.add(x[s])
    assert m.n == len(x)
    assert m.rms() == pytest.approx(np.sqrt(np.mean(x ** 2)), rel=1e-12)
    assert m.rms(about=3000.0) == pytest.approx(np.sqrt(np.mean((x - 3000.0) ** 2)), rel=1e-9)
    assert (m.lo, m.hi, m.abs_max) == (x.min(), x.max(), np.abs(x).max())
    assert np.isnan(Moments().rms())


def test_wk_filter_carries_its_state_across_chunks_and_matches_the_analog_weighting():
    fs = 1000.0
    rng = np.random.default_rng(2)
    a = rng.normal(size=60000)
    whole = WkFilter(fs)(a)
    f = WkFilter(fs)
    parts = np.concatenate([f(a[s]) for s in chunks(len(a), rng)])
    assert np.array_equal(parts, whole)
    # the same rms as the exact analog weighting (FFT), on broadband input
    # band-limited to what a body feels (below 30 Hz)
    spec = np.fft.rfft(a)
    spec[np.fft.rfftfreq(len(a), 1 / fs) > 30] = 0
    a = np.fft.irfft(spec, len(a))
    assert M.rms(WkFilter(fs)(a)) == pytest.approx(M.rms(iso2631.weight(a, fs)), rel=2e-3)
    # its response: the analog one at the bilinear transform's warped frequency
    from scipy import signal
    fq = np.array([0.5, 1.0, 4.0, 8.0, 12.5, 20.0])
    _, h = signal.sosfreqz(wk_sos(fs), worN=fq, fs=fs)
    warped = fs / np.pi * np.tan(np.pi * fq / fs)
    assert np.allclose(h, iso2631.wk_response(warped), rtol=1e-9)


@pytest.mark.parametrize('n', [5000, 20000, 50001])
def test_welch_accumulator_is_the_whole_array_estimate(n):
    """At half overlap, whatever the chunking; a run shorter than one segment
    is one segment of its own length."""
    fs = 1000.0        # one segment is 8192 samples: 5000 is shorter than one
    rng = np.random.default_rng(n)
    x = rng.normal(size=n)
    y = np.convolve(x, [0.5, 0.3, 0.2], mode='same') + 0.1 * rng.normal(size=n)
    acc = WelchSpectra([('x', 'x'), ('y', 'y'), ('x', 'y')], fs)
    for s in chunks(n, rng):
        acc.add({'x': x[s], 'y': y[s]})
    f, s, segments = acc.result()
    nperseg = min(n, 8192)
    assert segments == 1 + (n - nperseg) // (nperseg // 2)
    for (a, b), got in s.items():
        fw, want = spectra.cross_spectrum({'x': x, 'y': y}[a], {'x': x, 'y': y}[b], fs,
                                          nperseg, nperseg // 2)
        assert np.array_equal(f, fw)
        assert np.allclose(got, want, rtol=1e-10, atol=1e-14 * np.abs(want).max())


def test_plot_samples_keep_every_peak_in_bounded_memory():
    n = 1_000_000
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(3)
    y = rng.normal(size=n)
    y[123457] = 50.0                         # one spike
    p = PlotSamples(n, points=4000)
    for s in chunks(n, rng):
        p.add({'t_s': t[s], 'y': y[s], 'flag': y[s] > 0})
    env, rows = p.envelope(), p.rows()
    assert len(env['t_s']) <= 2 * 4000 + 2 and len(rows['t_s']) <= 1.01 * 4 * 4000
    assert env['y'].max() == 50.0 and env['y'].min() == y.min()
    assert np.all(np.diff(env['t_s']) >= 0) and env['t_s'][0] == 0 and env['t_s'][-1] == t[-1]
    # the rows are real rows, a fixed stride apart
    assert np.array_equal(rows['y'], y[np.searchsorted(t, rows['t_s'])])
    assert len(set(np.round(np.diff(rows['t_s']), 9))) == 1
    short = PlotSamples(5000)
    short.add({'t_s': t[:5000], 'y': y[:5000]})
    assert np.array_equal(short.envelope()['y'], y[:5000])


def assert_same_metrics(a, b):
    """Equal but for the run facts, and for floats to rounding (sums in
    another order)."""
    facts = ('wall_s', 'realtime_factor', 'versions')
    assert a.keys() == b.keys()
    for k in a.keys() - set(facts):
        if '_resonance_' in k:      # Welch segments placed differently: tested below
            continue
        if isinstance(a[k], float):
            assert b[k] == pytest.approx(a[k], rel=1e-12, abs=1e-300), k
        else:
            assert a[k] == b[k], k


@pytest.mark.parametrize('name, duration_s', [('iso8608_C_60kmh', 12.0), ('rig_sine', 3.0)])
def test_streamed_folder_equals_the_run_in_memory(tmp_path, name, duration_s):
    scn, _ = load_scenario(name, overrides=[f'scenario.duration_s={duration_s}'])
    rec, m = write_run(scn, tmp_path, plots=False)
    assert all(len(v) == 0 for v in rec.columns.values())       # nothing held
    whole = simulate(scn)
    assert_same_metrics(m, M.road_metrics(whole, scn))
    cols = dict(whole.columns)
    if scn.damper.mode not in HYDRAULIC_MODES:
        for c in ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2'):
            cols[c] = cols[c] * np.nan
    assert (tmp_path / 'timeseries.csv').read_text() == files.csv_text(cols, COLUMNS)
    stroke = whole['damper_stroke_m']    # signed: extension positive
    assert m['damper_stroke_max_m'] == stroke.max() > 0
    assert m['damper_stroke_min_m'] == stroke.min() < 0


def test_resonances_of_a_streamed_run_are_those_of_the_run_in_memory(tmp_path):
    """The same modes, within the 0.122 Hz resolution, from the accumulated
    spectra (segments at half overlap) as from the record (segments spread
    to its end)."""
    scn, _ = load_scenario('iso8608_C_60kmh')
    _, m = write_run(scn, tmp_path, plots=False)
    want = M.resonances(simulate(scn))
    assert want['sprung_resonance_hz'] is not None and want['unsprung_resonance_hz'] is not None
    for key, value in want.items():
        if key.endswith('_hz'):
            assert (m[key] is None) == (value is None), key
            if value is not None:
                assert m[key] == pytest.approx(value, abs=1000.0 / 8192), key
        else:
            assert m[key].split(' (')[0] == value.split(' (')[0], key


def test_resolved_scenario_states_the_sample_rate_used(tmp_path):
    scn, _ = load_scenario('bump_30kmh', overrides=['scenario.duration_s=0.5',
                                                    'output.sample_hz=2000.0'])
    _, m = write_run(scn, tmp_path, plots=False)
    resolved = tomllib.loads((tmp_path / 'scenario.resolved.toml').read_text())
    assert m['sample_hz'] == resolved['output']['sample_hz'] == 1000.0   # 1 ms steps
    again, _ = load_scenario(str(tmp_path / 'scenario.resolved.toml'))
    assert again.output.sample_hz == 1000.0
    scn, _ = load_scenario('bump_30kmh', overrides=['scenario.duration_s=0.5',
                                                    'output.sample_hz=300.0'])
    (tmp_path / 'b').mkdir()
    _, m = write_run(scn, tmp_path / 'b', plots=False)
    resolved = tomllib.loads((tmp_path / 'b' / 'scenario.resolved.toml').read_text())
    assert m['sample_hz'] == resolved['output']['sample_hz'] == pytest.approx(1000.0 / 3)
    assert len(files.read_run_table(tmp_path / 'b')['t_s']) == 167


def test_a_run_stopped_at_step_zero_gives_null_metrics():
    scn, _ = load_scenario('bump_30kmh')
    empty = {c: np.empty(0) for c in COLUMNS}
    rec = Record(empty, 1e-3, 1e-3, 0, 0.0, SimulationError(0.0, 'the state diverged'),
                 static={'tire_N': 3000.0, 'damper_N': 100.0})
    m = M.road_metrics(rec, scn)
    assert m['complete'] is False and m['error'].startswith('simulation stopped at t = 0')
    for key in ('body_acc_rms_mps2', 'body_acc_wk_rms_mps2', 'body_acc_vdv_mps1_75',
                'damper_stroke_max_m', 'damper_stroke_min_m', 'tire_force_min_N',
                'tire_liftoff_s', 'time_soft_s', 'p_comp_max_Pa', 'sprung_resonance_hz',
                'realtime_factor'):
        assert m[key] is None, key
    json.dumps(m, allow_nan=False)       # writable as metrics.json


def last_time(table) -> float:
    """t_s of the last complete row of a timeseries.csv being written."""
    with open(table, 'rb') as f:
        f.seek(max(f.seek(0, 2) - 65536, 0))
        tail = f.read()
    complete = tail[:tail.rindex(b'\n')].split(b'\n')
    return float(complete[-1].split(b',')[0])


@pytest.mark.slow
@pytest.mark.parametrize('signum', ['SIGINT', 'SIGTERM'])
def test_an_interrupted_run_writes_what_it_simulated_and_exits_130(tmp_path, signum):
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / 'run'
    proc = subprocess.Popen([sys.executable, '-m', 'dssa_mujoco', 'run', 'bump_30kmh',
                             '--set', 'scenario.duration_s=3000', '--out', str(out), '--quiet'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    table = out / 'timeseries.csv'
    while time.monotonic() < deadline and not (table.is_file() and table.stat().st_size > 1e6):
        time.sleep(0.05)
    t_written = last_time(table)        # the rows are written chunk by chunk, flushed
    proc.send_signal(getattr(signal, signum))
    t0 = time.monotonic()
    stdout, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    # Generous for a loaded machine: the loop stops at its next chunk, then
    # the metrics and plots of what it simulated (a complete run of 3000 s
    # takes minutes more).
    assert time.monotonic() - t0 < 60
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: interrupted at t = '), err
    m = json.loads((out / 'metrics.json').read_text())
    assert m['complete'] is False and m['error'] == lines[0][len('error: '):]
    t_stop = float(m['error'].split('= ')[1].split(' s')[0])
    assert 0 < t_stop < 3000 and m['sim_duration_s'] == pytest.approx(t_stop)
    # Whatever the load, the loop stops at the end of the chunk it runs when
    # the signal comes: at most the chunk being written and the next one
    # beyond the rows on disk then, in simulated time.
    dt = tomllib.loads((out / 'scenario.resolved.toml').read_text())['scenario']['timestep_s']
    chunk_s = CHUNK_STEPS * dt
    assert t_written < t_stop <= t_written + 2 * chunk_s + dt, (t_written, t_stop)
    rows = files.read_run_table(out)
    assert len(rows['t_s']) == m['steps'] and rows['t_s'][-1] < t_stop
    assert m['body_acc_wk_rms_mps2'] > 0 and (out / 'plots' / 'time_histories.png').is_file()


def test_resonance_peak_is_fed_the_accumulated_welch_spectra(tmp_path, monkeypatch):
    """A streamed run hands ``spectra.resonance_peak`` the Welch auto and
    cross spectra of the whole run, for the body, the wheel and the tube."""
    calls = []

    def resonance_peak(f, p_in, p_out, p_cross, n_segments, band_hz):
        calls.append((f, p_in, p_out, p_cross, n_segments, band_hz))
        return 1.25, ''
    monkeypatch.setattr(spectra, 'resonance_peak', resonance_peak)
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=20.0'])
    _, m = write_run(scn, tmp_path, plots=False)
    assert m['sprung_resonance_hz'] == m['unsprung_resonance_hz'] == 1.25
    assert m['sprung_resonance_note'].startswith('peak of |H1| road -> body displacement')
    whole = simulate(scn)
    fs = 1.0 / whole.sample_dt_s
    nperseg = 8192
    assert len(calls) == 3
    for (f, p_in, p_out, p_cross, segments, band), y, want_band in zip(
            calls, ('body_z_m', 'wheel_z_m', 'tube_z_m'),
            (M.SPRUNG_BAND_HZ, M.UNSPRUNG_BAND_HZ, (30.0, 0.4 * fs))):
        road = whole['road_m']
        _, sxx = spectra.cross_spectrum(road, road, fs, nperseg, nperseg // 2)
        _, syy = spectra.cross_spectrum(whole[y], whole[y], fs, nperseg, nperseg // 2)
        fw, sxy = spectra.cross_spectrum(road, whole[y], fs, nperseg, nperseg // 2)
        assert np.array_equal(f, fw) and segments == 1 + (20000 - nperseg) // (nperseg // 2)
        assert band == want_band
        for got, want in ((p_in, sxx.real), (p_out, syy.real), (p_cross, sxy)):
            assert np.allclose(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())


def test_wall_s_leaves_out_what_the_chunk_callback_spends():
    import time

    from dssa_mujoco.apps.runner import LoopTime
    scn, _ = load_scenario('bump_30kmh', overrides=['scenario.duration_s=25.0'])
    chunks_seen = []
    slow = LoopTime(lambda c: (chunks_seen.append(len(c['t_s'])), time.sleep(0.05)))
    rec = simulate(scn, on_chunk=slow)
    assert sum(chunks_seen) == 25000 and len(chunks_seen) >= 2
    assert slow.spent_s >= 0.05 * len(chunks_seen)
    assert rec.wall_s >= slow.spent_s          # the hook's clock includes the callback
    assert slow.loop_wall_s(rec) == pytest.approx(rec.wall_s - slow.spent_s)


@pytest.mark.slow
def test_streamed_full_car_folder_equals_the_run_in_memory(tmp_path):
    """Every key of the full car's metrics, from the accumulators fed chunk
    by chunk, equals the whole-record formulas: the quarter car's metrics on
    each corner's view and on the body's, numpy for pitch and roll, and the
    exact (FFT) Wk weighting at the seat within the IIR filter's 0.03 %."""
    import dataclasses

    from dssa_mujoco.vehicles import full_car, kinds
    from dssa_mujoco.vehicles.full_car_params import CORNERS
    scn, _ = load_scenario('full_car_iso8608_C_60kmh', overrides=['scenario.duration_s=25.0'])
    rec, m = write_run(scn, tmp_path, plots=True)
    assert all(len(v) == 0 for v in rec.columns.values())       # nothing held
    assert (tmp_path / 'plots' / 'time_histories.png').is_file()
    assert json.loads((tmp_path / 'metrics.json').read_text()) == json.loads(json.dumps(m))
    whole = full_car.simulate(scn)
    assert_same_metrics(m, M.run_metrics(whole, scn))
    c = whole.columns
    layout = kinds.kind_of(scn).layout(scn)
    fl, fl_scn = full_car.corner_view(whole, scn, 'fl')
    body = M.road_metrics(dataclasses.replace(
        fl, columns=M.site_columns(c, layout.corners[0], layout.sites[0])), fl_scn)
    want = {k: v for k, v in body.items() if k not in M.CORNER_KEYS + ('kind', 'damper_mode')}
    for corner in CORNERS:
        one = M.road_metrics(*full_car.corner_view(whole, scn, corner))
        want.update({f'{corner}_{k}': one[k] for k in M.CORNER_KEYS})
    want['body_pitch_rms_rad'] = M.rms(c['body_pitch_rad'])
    want['body_roll_max_rad'] = float(np.max(np.abs(c['body_roll_rad'])))
    want['driver_acc_rms_mps2'] = M.rms(c['driver_acc_mps2'])
    want['damper_energy_J'] = sum(whole.static['damper_energy_J'].values())
    want['tire_force_min_N'] = min(np.min(c[f'{k}_tire_force_N']) for k in CORNERS)
    want['damper_stroke_max_m'] = max(np.max(c[f'{k}_damper_stroke_m']) for k in CORNERS)
    assert_same_metrics({k: m[k] for k in want}, want)
    fs = 1.0 / whole.sample_dt_s
    a_d = iso2631.weight(c['driver_acc_mps2'], fs)
    assert m['driver_acc_wk_rms_mps2'] == pytest.approx(M.rms(a_d), rel=3e-4)
    assert m['driver_acc_vdv_mps1_75'] == pytest.approx(iso2631.vdv(a_d, fs), rel=3e-4)
    assert m['driver_comfort_iso2631'] == iso2631.comfort(M.rms(a_d))
    assert (tmp_path / 'timeseries.csv').read_text() == files.csv_text(
        kinds.kind_of(scn).output_columns(scn, c), full_car.COLUMNS)


@pytest.mark.slow
def test_a_stopped_full_car_run_writes_what_it_streamed(tmp_path):
    from dssa_mujoco.errors import Interrupted
    scn, _ = load_scenario('full_car_iso8608_C_60kmh', overrides=['scenario.duration_s=60.0'])
    asked = []
    with pytest.raises(Interrupted):
        write_run(scn, tmp_path, plots=False, should_stop=lambda: asked.append(1) or
                  len(asked) >= 2)
    m = json.loads((tmp_path / 'metrics.json').read_text())
    rows = files.read_run_table(tmp_path, ['t_s', 'fl_tire_force_N'])
    assert m['complete'] is False and m['steps'] == len(rows['t_s']) == 20000
    assert m['fl_tire_force_min_N'] == pytest.approx(rows['fl_tire_force_N'].min(), rel=1e-9)


def test_a_short_bump_run_says_its_input_is_not_broadband(tmp_path):
    scn, _ = load_scenario('bump_30kmh', overrides=['scenario.duration_s=1.2'])
    _, m = write_run(scn, tmp_path, plots=False)
    assert m['sprung_resonance_hz'] is None
    assert 'not broadband' in m['sprung_resonance_note']
    assert 'does not move' not in m['sprung_resonance_note']
