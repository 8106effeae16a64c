"""Parameter sweeps: variants, resuming, failures, workers, Dask."""

import csv

import numpy as np
import pytest

from dssa_mujoco import sweep as SW
from dssa_mujoco.cli import main
from dssa_mujoco.errors import InputError
from dssa_mujoco.plots import pareto_front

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


def test_sweep_runs_resumes_and_keeps_going_after_a_failure(tmp_path):
    # a 0.6 m bump bottoms the damper out: those two variants fail
    text = GRID.replace('"vehicle.body_mass_kg" = [350.0, 450.0]', '"road.height_m" = [0.05, 0.6]')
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


def test_results_do_not_depend_on_workers_or_on_dask(tmp_path):
    (tmp_path / 'g.toml').write_text(GRID)
    import distributed
    sw = SW.load_sweep(tmp_path / 'g.toml')
    for name in ('one', 'two', 'dask'):
        (tmp_path / name).mkdir()
    one = SW.run_sweep(sw, tmp_path / 'one', workers=1, quiet=True)
    two = SW.run_sweep(sw, tmp_path / 'two', workers=2, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        dask = SW.run_sweep(sw, tmp_path / 'dask', scheduler=cluster.scheduler_address,
                            quiet=True)
    texts = [(tmp_path / d / 'results.csv').read_text() for d in ('one', 'two', 'dask')]

    def strip_wall(text):
        rows = list(csv.reader(text.splitlines()))
        i = rows[0].index('wall_s')
        return [r[:i] + r[i + 1:] for r in rows]
    assert strip_wall(texts[0]) == strip_wall(texts[1]) == strip_wall(texts[2])
    assert len(one) == len(two) == len(dask) == 4


def test_pareto_front():
    x = np.array([1.0, 2.0, 3.0, 1.5, 2.5])
    y = np.array([5.0, 3.0, 1.0, 6.0, 3.5])
    assert pareto_front(x, y).tolist() == [0, 1, 2]
