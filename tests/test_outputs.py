"""Output folders and files: --force, input errors, the folder lock, the
Parquet format, and runs refused up front when their outputs would not fit."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dssa_mujoco import files
from dssa_mujoco.apps import outputs
from dssa_mujoco.apps.cli import main
from dssa_mujoco.errors import InputError

SHORT = ['--quiet', '--set', 'scenario.duration_s=0.3']


# Input errors found only once the run starts (reading the road or the table).
LATE_ERRORS = {
    'missing road file': '[road]\ntype = "csv"\npath = "no_such_road.csv"\nspeed_mps = 10.0\n',
    'wrong road column': '[road]\ntype = "csv"\npath = "road.csv"\nspeed_mps = 10.0\n',
    'missing table': '[damper]\nmode = "table"\n[damper.table]\npath = "no_such.csv"\n',
}


def late_error(folder, what):
    (folder / 'road.csv').write_text('x_m,z\n0,0\n100,0\n')
    path = folder / 'bad.toml'
    path.write_text('[scenario]\nduration_s = 0.3\n' + LATE_ERRORS[what])
    return str(path)


@pytest.mark.slow
def test_force_replaces_the_folder_contents(tmp_path, capsys):
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--out', str(out)] + SHORT) == 0
    (out / 'notes_of_the_old_run.txt').write_text('stale')
    (out / 'plots' / 'old_plot.png').write_bytes(b'png')
    first = json.loads((out / 'metrics.json').read_text())
    assert main(['run', 'bump_30kmh', '--out', str(out)] + SHORT) == 2      # no --force
    assert main(['run', 'bump_30kmh', '--out', str(out), '--force', '--damper', 'linear']
                + SHORT) == 0
    names = sorted(p.relative_to(out).as_posix() for p in out.rglob('*'))
    assert names == ['metrics.json', 'plots', 'plots/force_velocity.png',
                     'plots/time_histories.png', 'scenario.resolved.toml', 'timeseries.csv']
    m = json.loads((out / 'metrics.json').read_text())
    assert m['damper_mode'] == 'linear' != first['damper_mode']


def test_force_into_a_folder_of_the_user_removes_none_of_its_files(tmp_path, capsys):
    mine = tmp_path / 'mine'
    mine.mkdir()
    (mine / 'thesis.tex').write_text('precious')
    assert main(['run', late_error(tmp_path, 'missing table'), '--out', str(mine), '--force',
                 '--quiet']) == 2
    assert [p.name for p in mine.iterdir()] == ['thesis.tex']     # what it wrote is gone
    assert main(['run', 'bump_30kmh', '--out', str(mine), '--force'] + SHORT) == 0
    assert (mine / 'thesis.tex').read_text() == 'precious' and (mine / 'metrics.json').is_file()


@pytest.mark.parametrize('what', LATE_ERRORS)
def test_an_input_error_leaves_no_folder_behind(tmp_path, capsys, what):
    out = tmp_path / 'new' / 'run'
    assert main(['run', late_error(tmp_path, what), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err
    assert err.startswith('error:') and err.count('\n') == 1
    assert not (tmp_path / 'new').exists()
    # a corrected re-run is not refused
    assert main(['run', 'bump_30kmh', '--out', str(out)] + SHORT) == 0


def test_an_input_error_with_force_keeps_the_old_run(tmp_path, capsys):
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--out', str(out)] + SHORT) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob('*') if p.is_file()}
    assert main(['run', late_error(tmp_path, 'missing road file'), '--out', str(out),
                 '--force', '--quiet']) == 2
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob('*') if p.is_file()}
    assert after == before


def test_an_empty_folder_of_the_user_stays(tmp_path, capsys):
    out = tmp_path / 'given'
    out.mkdir()
    assert main(['run', late_error(tmp_path, 'missing table'), '--out', str(out),
                 '--quiet']) == 2
    assert out.is_dir() and not any(out.iterdir())


def _dead_pid():
    p = subprocess.Popen([sys.executable, '-c', 'pass'])
    p.wait()
    return p.pid


def test_a_folder_locked_by_a_live_process_is_refused_a_stale_lock_taken(tmp_path, capsys):
    out = tmp_path / 'run'
    out.mkdir()
    sleeper = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])
    try:
        (out / outputs.LOCK_NAME).write_text(f'{sleeper.pid}\n')
        assert main(['run', 'bump_30kmh', '--out', str(out), '--force'] + SHORT) == 2
        err = capsys.readouterr().err
        assert f'another dssa process (pid {sleeper.pid})' in err and err.count('\n') == 1
        assert [p.name for p in out.iterdir()] == [outputs.LOCK_NAME]
    finally:
        sleeper.kill()
        sleeper.wait()
    (out / outputs.LOCK_NAME).write_text(f'{_dead_pid()}\n')
    assert main(['run', 'bump_30kmh', '--out', str(out), '--force'] + SHORT) == 0
    assert not (out / outputs.LOCK_NAME).exists()        # released at the end
    assert (out / 'metrics.json').is_file()


@pytest.mark.slow
def test_two_runs_into_one_folder_the_second_refuses(tmp_path):
    out = tmp_path / 'run'
    first = subprocess.Popen([sys.executable, '-m', 'dssa_mujoco', 'run', 'bump_30kmh', '--out',
                              str(out), '--quiet', '--set', 'scenario.duration_s=3000'],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (out / 'timeseries.csv').is_file():
            time.sleep(0.05)
        second = subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'run', 'bump_30kmh',
                                 '--out', str(out), '--force'] + SHORT,
                                capture_output=True, text=True)
        assert second.returncode == 2
        assert second.stderr.startswith('error:') and 'another dssa process' in second.stderr
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert first.returncode == 130
    m = json.loads((out / 'metrics.json').read_text())
    assert m['scenario'] == 'bump_30kmh' and m['complete'] is False
    rows = files.read_run_table(out)
    assert len(rows['t_s']) == m['steps']               # one run's rows, nothing interleaved
    assert np.all(np.diff(rows['t_s']) > 0)
    assert not (out / outputs.LOCK_NAME).exists()


def test_parquet_holds_the_same_rows_as_the_run(tmp_path):
    pytest.importorskip('pyarrow')     # the optional extra; CI's test extra installs it
    from dssa_mujoco.apps.runner import write_run
    from dssa_mujoco.vehicles.kinds import simulate
    from dssa_mujoco.vehicles.quarter_car import COLUMNS
    from dssa_mujoco.scenario import load_scenario
    scn, _ = load_scenario('rig_sine', overrides=['scenario.duration_s=3.0',
                                                  'damper.mode="linear"'])
    (tmp_path / 'pq').mkdir()
    (tmp_path / 'csv').mkdir()
    _, m = write_run(scn, tmp_path / 'pq', fmt='parquet', plots=False)
    _, m_csv = write_run(scn, tmp_path / 'csv', fmt='csv', plots=False)
    assert not (tmp_path / 'pq' / 'timeseries.csv').exists()
    back = files.read_run_table(tmp_path / 'pq')
    assert list(back) == list(COLUMNS)
    whole = simulate(scn)
    for c in COLUMNS:
        want = np.asarray(whole[c], dtype=float)
        if c in ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2', 'wheel_z_m',
                 'tire_force_N'):     # no hydraulics in linear mode; no tire on the rig
            assert np.isnan(back[c]).all(), c
        else:
            assert np.array_equal(back[c], want, equal_nan=True), c
    csv = files.read_run_table(tmp_path / 'csv', ['t_s', 'damper_force_N'])
    assert np.allclose(csv['damper_force_N'], back['damper_force_N'], rtol=1e-9)
    assert m['body_acc_wk_rms_mps2'] == m_csv['body_acc_wk_rms_mps2']
    with pytest.raises(InputError, match='no column nope'):
        files.read_run_table(tmp_path / 'pq', ['t_s', 'nope'])


@pytest.mark.slow
def test_compare_reads_parquet_runs(tmp_path, monkeypatch):
    pytest.importorskip('pyarrow')
    from dssa_mujoco.apps import runner
    from dssa_mujoco.apps.compare import compare
    from dssa_mujoco.scenario import load_scenario
    monkeypatch.setattr(runner, 'table_format', lambda scn: 'parquet')
    scn, _ = load_scenario('bump_30kmh', overrides=['scenario.duration_s=1.0'])
    out = compare(scn, ['passive', 'dssa'], out=tmp_path / 'cmp', quiet=True, workers=1)
    assert (out / 'dssa' / 'timeseries.parquet').is_file()
    assert not list(out.rglob('timeseries.csv'))
    assert (out / 'report.html').stat().st_size > 10000
    assert 'dssa' in (out / 'comparison.csv').read_text()


def test_parquet_without_pyarrow_is_an_input_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, 'pyarrow', None)      # as if not installed
    with pytest.raises(InputError, match=r'output.format = "parquet".*dssa_mujoco\[parquet\]'):
        files.check_format('parquet')
    with pytest.raises(InputError, match='must be one of csv, parquet'):
        files.check_format('xlsx')


@pytest.mark.slow
def test_an_absurd_duration_is_refused_up_front_with_the_estimate(tmp_path):
    out = tmp_path / 'huge'
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'run', 'iso8608_C_60kmh', '--set',
                        'scenario.duration_s=3e7', '--out', str(out)],   # a year
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    from dssa_mujoco.apps.runner import BYTES_PER_VALUE, COLUMNS
    size = 3e10 * len(COLUMNS) * BYTES_PER_VALUE['csv'] / 1e12        # a row a step: TB
    assert r.stderr.startswith('error: scenario.duration_s = 30000000.0: the time series '
                               f'would take about {size:.3g} TB (3e+10 rows')
    assert r.stderr.count('\n') == 1
    assert 'Traceback' not in r.stderr and not out.exists()


def test_the_size_estimate_is_the_size_written_and_refuses_a_full_disk(tmp_path, monkeypatch):
    import shutil
    from collections import namedtuple

    from dssa_mujoco.apps import runner
    from dssa_mujoco.scenario import load_scenario
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=5.0'])
    runner.write_run(scn, tmp_path, plots=False)
    estimate = runner.expected_rows(scn) * len(runner.COLUMNS) * runner.BYTES_PER_VALUE['csv']
    assert (tmp_path / 'timeseries.csv').stat().st_size == pytest.approx(estimate, rel=0.1)
    usage = namedtuple('usage', 'total used free')
    monkeypatch.setattr(shutil, 'disk_usage', lambda p: usage(10 ** 9, 10 ** 9 - 10 ** 5, 10 ** 5))
    with pytest.raises(InputError, match=r'would take about 1.5[0-9]* MB \(5e\+03 rows at '
                                         r'output.sample_hz = 1000 Hz.* has 100 kB free'):
        runner.check_fits(scn, tmp_path / 'not' / 'yet')
    monkeypatch.setattr(runner, '_available_memory', lambda: 5e4)
    with pytest.raises(InputError, match=r'hold about 80 kB in memory \(5e\+03 steps'):
        runner.check_fits(scn)


@pytest.mark.slow
def test_a_full_car_run_too_big_for_the_disk_is_refused_with_its_own_row_size(tmp_path):
    from dssa_mujoco.vehicles.full_car import COLUMNS as FULL_CAR_COLUMNS
    out = tmp_path / 'huge'
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'run', 'full_car_iso8608_C_60kmh',
                        '--set', 'scenario.duration_s=3e7', '--out', str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count('\n') == 1 and 'Traceback' not in r.stderr
    row = len(FULL_CAR_COLUMNS) * 13      # bytes a row in CSV
    assert f'about {row} bytes a row in csv' in r.stderr and not out.exists()
