"""Parameter sweeps: variants, resuming, failures, workers, Dask."""

import csv

import numpy as np
import pytest

from dssa_mujoco.analysis.plots import pareto_front
from dssa_mujoco.apps import sweep as SW
from dssa_mujoco.apps.cli import main
from dssa_mujoco.errors import InputError

GRID = '''
[sweep]
base = "bump_30kmh"
kind = "grid"
[sweep.set]
"scenario.duration_s" = 0.8
[sweep.grid]
"damper.hydraulic.orifice.width_m" = [1e-3, 2e-3]
"vehicle.body_mass_kg" = [350.0, 450.0]
'''


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def test_grid_list_and_lhs_variants(tmp_path):
    (tmp_path / 'g.toml').write_text(GRID)
    g = SW.load_sweep(tmp_path / 'g.toml')
    assert len(g.variants) == 4 and len({v.key for v in g.variants}) == 4
    (tmp_path / 'l.toml').write_text('[sweep]\nbase = "bump_30kmh"\nkind = "list"\n'
                                     '[[sweep.variants]]\n"road.height_m" = 0.02\n'
                                     '[[sweep.variants]]\n"road.height_m" = 0.06\n')
    assert len(SW.load_sweep(tmp_path / 'l.toml').variants) == 2
    (tmp_path / 'h.toml').write_text('[sweep]\nbase = "bump_30kmh"\nkind = "lhs"\n'
                                     '[sweep.lhs]\nsamples = 10\nseed = 4\n[sweep.lhs.ranges]\n'
                                     '"road.height_m" = [0.01, 0.05]\n')
    h = SW.load_sweep(tmp_path / 'h.toml')
    x = np.sort([v.overrides[0][1] for v in h.variants])
    # one sample in each of the ten strata
    assert np.array_equal(np.floor((x - 0.01) / 0.004).astype(int), np.arange(10))


def test_bad_variant_is_rejected_before_running(tmp_path):
    (tmp_path / 'b.toml').write_text(GRID.replace('[1e-3, 2e-3]', '[1e-3, -2e-3]'))
    with pytest.raises(InputError, match='variant 2: .*width_m'):
        SW.load_sweep(tmp_path / 'b.toml')


@pytest.mark.slow
def test_sweep_runs_resumes_and_keeps_going_after_a_failure(tmp_path):
    # a 0.6 m bump bottoms the damper out with no bump stop: those two variants fail
    text = GRID.replace('"vehicle.body_mass_kg" = [350.0, 450.0]', '"road.height_m" = [0.05, 0.6]')
    text = text.replace('"scenario.duration_s" = 0.8', '"scenario.duration_s" = 0.8\n'
                        '"vehicle.bump_stop_travel_m" = 5.0')
    (tmp_path / 's.toml').write_text(text)
    out = tmp_path / 'out'
    assert main(['sweep', str(tmp_path / 's.toml'), '--out', str(out), '--quiet',
                 '--workers', '2']) == 1
    rows = _rows(out / 'results.csv')
    assert len(rows) == 4
    status = {r['variant']: r['status'] for r in rows}
    assert sorted(status.values()) == ['failed', 'failed', 'ok', 'ok']
    failed = [r for r in rows if r['status'] == 'failed']
    assert all('simulation stopped at t =' in r['error'] for r in failed)
    before = (out / 'results.csv').read_text()
    # a re-run retries only the failed ones (which fail again) and keeps the rest
    assert main(['sweep', str(tmp_path / 's.toml'), '--out', str(out), '--quiet']) == 1
    ok_lines = [ln for ln in before.splitlines() if ',ok,' in ln]
    after = (out / 'results.csv').read_text()
    assert all(ln in after for ln in ok_lines)
    assert (out / 'plots' / 'pareto.png').exists()


@pytest.mark.slow
def test_results_do_not_depend_on_workers_or_on_dask(tmp_path):
    (tmp_path / 'g.toml').write_text(GRID)
    import distributed
    sw = SW.load_sweep(tmp_path / 'g.toml')
    for name in ('one', 'two', 'threads', 'dask'):
        (tmp_path / name).mkdir()
    one = SW.run_sweep(sw, tmp_path / 'one', workers=1, quiet=True)
    two = SW.run_sweep(sw, tmp_path / 'two', workers=2, quiet=True)
    threads = SW.run_sweep(sw, tmp_path / 'threads', workers=2, threads=True, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        dask = SW.run_sweep(sw, tmp_path / 'dask', scheduler=cluster.scheduler_address,
                            quiet=True)
    texts = [(tmp_path / d / 'results.csv').read_text()
             for d in ('one', 'two', 'dask', 'threads')]

    def strip_wall(text):
        rows = list(csv.reader(text.splitlines()))
        i = rows[0].index('wall_s')
        return [r[:i] + r[i + 1:] for r in rows]
    assert strip_wall(texts[0]) == strip_wall(texts[1]) == strip_wall(texts[2]) \
        == strip_wall(texts[3])
    assert len(one) == len(two) == len(dask) == len(threads) == 4


def test_threads_and_a_scheduler_are_refused_together(tmp_path):
    (tmp_path / 'g.toml').write_text(GRID)
    sw = SW.load_sweep(tmp_path / 'g.toml')
    with pytest.raises(InputError, match='--threads and --scheduler'):
        SW.run_sweep(sw, tmp_path, threads=True, scheduler='tcp://127.0.0.1:1', quiet=True)


def test_pareto_front():
    x = np.array([1.0, 2.0, 3.0, 1.5, 2.5])
    y = np.array([5.0, 3.0, 1.0, 6.0, 3.5])
    assert pareto_front(x, y).tolist() == [0, 1, 2]


def dies_on_light_bodies(base, overrides):
    """A variant task whose worker process dies (as if killed or crashed in
    compiled code) for the 350 kg variants."""
    import os
    if 'vehicle.body_mass_kg=350.0' in overrides:
        os._exit(3)
    return SW.run_variant(base, overrides)


def test_a_variant_whose_worker_dies_fails_and_the_sweep_goes_on(tmp_path):
    (tmp_path / 'g.toml').write_text(GRID)
    sw = SW.load_sweep(tmp_path / 'g.toml')
    (tmp_path / 'out').mkdir()
    rows = SW.run_sweep(sw, tmp_path / 'out', workers=2, quiet=True, task=dies_on_light_bodies)
    by_mass = {}
    for r in _rows(tmp_path / 'out' / 'results.csv'):
        by_mass.setdefault(float(r['vehicle.body_mass_kg']), []).append(r)
    assert len(rows) == 4
    assert [r['status'] for r in by_mass[350.0]] == ['failed', 'failed']
    assert all('WorkerDied' in r['error'] and 'died' in r['error'] for r in by_mass[350.0])
    assert [r['status'] for r in by_mass[450.0]] == ['ok', 'ok']
    assert all(float(r['body_acc_rms_mps2']) > 0 for r in by_mass[450.0])


@pytest.mark.slow
def test_a_dask_worker_killed_mid_sweep_loses_no_finished_rows(tmp_path):
    import os
    import signal
    import threading
    import time

    import distributed
    text = GRID.replace('[350.0, 450.0]', '[350.0, 400.0, 450.0]').replace(
        '[1e-3, 2e-3]', '[1e-3, 1.5e-3, 2e-3]')
    (tmp_path / 'g.toml').write_text(text)
    sw = SW.load_sweep(tmp_path / 'g.toml')
    out = tmp_path / 'out'
    out.mkdir()
    seen = {}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            pids = list(client.run(os.getpid).values())
        result = {}
        thread = threading.Thread(target=lambda: result.update(rows=SW.run_sweep(
            sw, out, scheduler=cluster.scheduler_address, quiet=True)))
        thread.start()
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not seen:
            time.sleep(0.05)
            if (out / 'results.csv').is_file():
                seen = {r['variant_key']: r for r in _rows(out / 'results.csv')}
        os.kill(pids[0], signal.SIGKILL)        # a worker lost mid-sweep
        thread.join(300)
    assert 0 < len(seen) < 9 and not thread.is_alive()
    final = {r['variant_key']: r for r in _rows(out / 'results.csv')}
    assert len(final) == 9 and len(result['rows']) == 9
    for key, row in seen.items():               # what had finished is still there, unchanged
        assert final[key] == row
    assert all(r['status'] == 'ok' for r in final.values())


SLOW = '''
[sweep]
base = "iso8608_C_60kmh"
kind = "grid"
[sweep.set]
"scenario.duration_s" = 4.0
[sweep.grid]
"vehicle.body_mass_kg" = [300.0, 320.0, 340.0, 360.0, 380.0, 400.0, 420.0, 440.0]
'''


@pytest.mark.slow
@pytest.mark.parametrize('how', [[], ['--threads']], ids=['processes', 'threads'])
def test_an_interrupted_sweep_keeps_its_rows_and_resumes(tmp_path, how):
    import signal
    import subprocess
    import sys
    import time
    (tmp_path / 's.toml').write_text(SLOW)
    out = tmp_path / 'out'
    cmd = [sys.executable, '-m', 'dssa_mujoco', 'sweep', str(tmp_path / 's.toml'), '--out',
           str(out), '--quiet', *how, '--workers', '1']
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        time.sleep(0.05)
        if (out / 'results.csv').is_file() and len(_rows(out / 'results.csv')) >= 1:
            break
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert time.monotonic() - t0 < 5
    assert err.strip().count('\n') == 0 and 'variants done' in err, err
    kept = _rows(out / 'results.csv')
    assert 1 <= len(kept) < 8 and all(r['status'] == 'ok' for r in kept)
    done = subprocess.run(cmd[:-2] + ['--workers', '2'], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    final = _rows(out / 'results.csv')
    assert len(final) == 8 and all(r['status'] == 'ok' for r in final)
    for r in kept:
        assert r in final


def test_a_variant_too_long_to_fit_is_refused_before_anything_runs(tmp_path, monkeypatch):
    from dssa_mujoco.apps import runner
    monkeypatch.setattr(runner, '_available_memory', lambda: 8e9)     # 8 GB free
    (tmp_path / 'g.toml').write_text(GRID.replace('"scenario.duration_s" = 0.8',
                                                  '"scenario.duration_s" = 1e6'))
    with pytest.raises(InputError, match=r'variant 0: scenario.duration_s = 1000000.0: '
                                         r'the run would hold about 16 GB in memory'):
        SW.load_sweep(tmp_path / 'g.toml')
