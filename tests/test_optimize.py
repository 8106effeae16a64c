"""dssa optimize: the study file, the optimiser, the front and its designs."""

import csv
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from dssa_mujoco.apps import optimize as O
from dssa_mujoco.apps.cli import main
from dssa_mujoco.apps.study import load_study
from dssa_mujoco.apps.sweep import run_metrics

ROOT = Path(__file__).resolve().parents[1]
LINEAR = '''
[study]
name = "tied"
scenario = "iso8608_C_60kmh"
budget = {budget}
seed = 3

[study.set]
"damper.mode" = "linear"
"scenario.duration_s" = 8.0

[[variable]]
keys = ["damper.linear.c_rebound_Ns_per_m", "damper.linear.c_compression_Ns_per_m"]
low = 200.0
high = 3000.0
log = true

[[objective]]
metric = "body_acc_wk_rms_mps2"
goal = "min"
'''

TWO = '''
[study]
name = "two"
scenario = "bump_30kmh"
budget = 10
seed = 2

[study.set]
"damper.mode" = "dssa"
"scenario.duration_s" = 2.0

[[variable]]
key = "damper.hydraulic.orifice.width_m"
low = 0.3e-3
high = 5e-3

[[variable]]
key = "damper.hydraulic.orifice.soft_half_length_m"
low = 0.001
high = 0.03

[[objective]]
metric = "body_acc_wk_rms_mps2"
goal = "min"

[[objective]]
metric = "tire_force_dyn_rms_N"
goal = "min"

[[constraint]]
metric = "damper_stroke_max_m"
max = {travel}
'''


def rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def wk_of(c: float) -> float:
    keys = ('damper.linear.c_rebound_Ns_per_m', 'damper.linear.c_compression_Ns_per_m')
    m = run_metrics('iso8608_C_60kmh', ['damper.mode="linear"', 'scenario.duration_s=8.0']
                    + [f'{k}={c!r}' for k in keys])
    return m['body_acc_wk_rms_mps2']


@pytest.mark.slow
def test_one_tied_coefficient_finds_the_known_optimum_and_a_second_call_runs_nothing(tmp_path):
    """The best linear damper for comfort: the optimiser's best against a
    bounded scalar minimisation of the same objective, within 1 %."""
    truth = minimize_scalar(lambda lc: wk_of(math.exp(lc)), bounds=(math.log(200), math.log(3000)),
                            method='bounded', options={'xatol': 1e-3})
    c_true, wk_true = math.exp(truth.x), truth.fun
    assert 300.0 < c_true < 1500.0          # a soft damper, as theory says (about 650 N s/m)
    study = tmp_path / 'tied.toml'
    study.write_text(LINEAR.format(budget=24))
    out = tmp_path / 'out'
    assert main(['optimize', str(study), '--out', str(out), '--workers', '2', '--quiet']) == 0
    best = tomllib.loads((out / 'best.toml').read_text())['damper']['linear']
    assert best['c_rebound_Ns_per_m'] == best['c_compression_Ns_per_m']
    assert wk_of(best['c_rebound_Ns_per_m']) <= wk_true * 1.01
    trials = rows(out / 'trials.csv')
    assert len(trials) == 24 and trials[0]['trial'] == '0'
    before = (out / 'trials.csv').read_text()
    assert main(['optimize', str(study), '--out', str(out), '--quiet']) == 0
    assert (out / 'trials.csv').read_text() == before          # no new trial


def _dominated(a, b):
    return all(x <= y for x, y in zip(b, a)) and any(x < y for x, y in zip(b, a))


@pytest.mark.slow
def test_the_front_is_the_feasible_non_dominated_set_and_its_designs_reproduce(tmp_path):
    study = tmp_path / 'two.toml'
    study.write_text(TWO.format(travel=0.022))
    out = tmp_path / 'out'
    assert main(['optimize', str(study), '--out', str(out), '--workers', '2', '--quiet']) == 0
    trials = rows(out / 'trials.csv')
    objs = ('body_acc_wk_rms_mps2', 'tire_force_dyn_rms_N')
    ok = [r for r in trials if r['status'] == 'ok']
    for r in ok:
        assert (r['feasible'] == 'true') == (float(r['damper_stroke_max_m']) <= 0.022)
    feasible = [r for r in ok if r['feasible'] == 'true']
    assert 0 < len(feasible) < len(ok), 'the constraint should cut some trials'
    points = {r['trial']: [float(r[k]) for k in objs] for r in feasible}
    want = {t for t, p in points.items()
            if not any(_dominated(p, q) for s, q in points.items() if s != t)}
    front = rows(out / 'pareto.csv')
    assert {r['trial'] for r in front} == want
    for r in front[:2]:
        design = out / r['params']
        run = tmp_path / f'run{r["trial"]}'
        assert main(['run', 'bump_30kmh', '--params', str(design), '--out', str(run),
                     '--quiet']) == 0
        m = json.loads((run / 'metrics.json').read_text())
        for k in objs:
            assert m[k] == pytest.approx(float(r[k]), rel=1e-6), k
    best = (out / 'best.toml').read_text()
    assert 'knee of the front' in best
    assert (out / 'pareto.png').stat().st_size > 0 and (out / 'report.html').stat().st_size > 0


def failing(scenarios, overrides, metrics):
    """A task that fails for wide orifices, as a diverging run would."""
    width = next(float(o.split('=')[1]) for o in overrides if 'width_m' in o)
    if width > 2e-3:
        raise RuntimeError('stopped at t = 0.1 s: the state diverged')
    return O.evaluate(scenarios, overrides, metrics)


def test_a_failed_trial_is_a_row_and_the_study_goes_on(tmp_path):
    path = tmp_path / 'two.toml'
    path.write_text(TWO.format(travel=1.0))
    study = load_study(path)
    trials = O.run_study(study, tmp_path, workers=2, quiet=True, task=failing)
    assert len(trials) == study.budget
    failed = [t for t in trials if t.status == 'failed']
    assert failed and all('diverged' in t.error for t in failed)
    assert any(t.status == 'ok' for t in trials)
    table = rows(tmp_path / 'trials.csv')
    assert {r['status'] for r in table} == {'ok', 'failed'}
    assert all(r['feasible'] == 'false' for r in table if r['status'] == 'failed')


@pytest.mark.slow
def test_the_dask_path_gives_a_study(tmp_path):
    import distributed
    path = tmp_path / 'two.toml'
    path.write_text(TWO.format(travel=1.0).replace('budget = 10', 'budget = 4'))
    study = load_study(path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        trials = O.run_study(study, tmp_path, scheduler=cluster.scheduler_address, quiet=True)
    assert len(trials) == 4 and all(t.status == 'ok' for t in trials)


def test_a_study_on_threads_gives_the_metrics_of_processes(tmp_path):
    path = tmp_path / 'two.toml'
    path.write_text(TWO.format(travel=1.0).replace('budget = 10', 'budget = 3'))
    study = load_study(path)
    (tmp_path / 'threads').mkdir()
    (tmp_path / 'processes').mkdir()
    threads = O.run_study(study, tmp_path / 'threads', workers=2, threads=True, quiet=True)
    processes = O.run_study(study, tmp_path / 'processes', workers=1, quiet=True)
    assert len(threads) == 3 and all(t.status == 'ok' for t in threads)
    first = {t.number: t for t in threads}[0], {t.number: t for t in processes}[0]
    assert first[0].values == first[1].values            # the study's start values
    assert first[0].metrics == first[1].metrics


BAD = [
    ('[study]\nscenario = "bump_30kmh"\nbudget = 0\n', r"study.budget = 0 must be a positive"),
    ('[study]\nscenario = "bump_30kmh"\nbudget = 4\nfoo = 1\n', r"unknown key study.'foo'"),
    ('[study]\nscenario = "nowhere"\nbudget = 4\n', r"nowhere: not a scenario"),
    ('[study]\nscenario = "bump_30kmh"\nbudget = 4\n[[variable]]\nkey = "damper.linear.c_rebound_Ns_per_m"\n'
     'low = 10.0\nhigh = 5.0\n[[objective]]\nmetric = "body_acc_wk_rms_mps2"\n',
     r"variable\[0\].high = 5.0 must exceed low = 10.0"),
    ('[study]\nscenario = "bump_30kmh"\nbudget = 4\n[[variable]]\nkey = "damper.linear.c_rebound_Nspm"\n'
     'low = 10.0\nhigh = 50.0\n[[objective]]\nmetric = "body_acc_wk_rms_mps2"\n',
     r"unknown key 'damper.linear.c_rebound_Nspm'"),
    ('[study]\nscenario = "bump_30kmh"\nbudget = 4\n[[variable]]\nkey = "damper.linear.c_rebound_Ns_per_m"\n'
     'low = 10.0\nhigh = 50.0\n[[objective]]\nmetric = "body_acc_wk_rms_mps2"\ngoal = "least"\n',
     r'objective\[0\].goal = .least. must be "min" or "max"'),
    ('[study]\nscenario = "bump_30kmh"\nbudget = 4\n[[variable]]\nkey = "damper.linear.c_rebound_Ns_per_m"\n'
     'low = 10.0\nhigh = 50.0\n[[objective]]\nmetric = "body_acc_wk_rms_mps2"\n[[constraint]]\n'
     'metric = "susp_defl_max_m"\n', r"constraint\[0\] needs max and/or min"),
]


@pytest.mark.parametrize('text, message', BAD)
def test_a_bad_study_file_is_exit_2_naming_the_key(tmp_path, text, message):
    path = tmp_path / 'bad.toml'
    path.write_text(text)
    out = subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'optimize', str(path), '--out',
                          str(tmp_path / 'o'), '--quiet'], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(path) in lines[0], out.stderr
    import re
    assert re.search(message, lines[0]), lines[0]
    assert not (tmp_path / 'o').exists()


def test_an_unknown_metric_fails_each_trial_with_the_metrics_it_has(tmp_path):
    path = tmp_path / 'm.toml'
    path.write_text(TWO.format(travel=1.0).replace('budget = 10', 'budget = 2')
                    .replace('"tire_force_dyn_rms_N"', '"tire_load_rms"'))
    trials = O.run_study(load_study(path), tmp_path, workers=1, quiet=True)
    assert all(t.status == 'failed' and "'tire_load_rms'" in t.error and 'tire_force_dyn_rms_N'
               in t.error for t in trials)


def test_the_example_study_is_valid():
    study = load_study(ROOT / 'studies' / 'soft_zone.toml')
    assert len(study.objectives) == 2 and len(study.constraints) == 2
    assert np.isfinite([v.low for v in study.variables]).all()


def test_a_stopped_study_keeps_its_trials_and_continues(tmp_path):
    path = tmp_path / 'two.toml'
    path.write_text(TWO.format(travel=1.0))
    study = load_study(path)
    stop_after = 3

    def should_stop():
        return len(rows(tmp_path / 'trials.csv')) >= stop_after
    with pytest.raises(O.StudyInterrupted):
        O.run_study(study, tmp_path, workers=1, quiet=True, should_stop=should_stop)
    kept = rows(tmp_path / 'trials.csv')
    assert len(kept) >= stop_after and all(r['status'] == 'ok' for r in kept)
    trials = O.run_study(study, tmp_path, workers=2, quiet=True)
    assert len(trials) == study.budget
    again = rows(tmp_path / 'trials.csv')
    assert again[:len(kept)] == kept           # the finished ones, untouched
    assert sorted(int(r['trial']) for r in again) == list(range(study.budget))


@pytest.mark.slow
def test_a_full_car_study_varies_its_axles(tmp_path):
    path = tmp_path / 'fc.toml'
    path.write_text('''
[study]
name = "fc"
scenario = "full_car_bump_30kmh"
budget = 3
seed = 1
[study.set]
"scenario.duration_s" = 1.5
[[variable]]
key = "damper.front.hydraulic.orifice.width_m"
low = 0.5e-3
high = 3e-3
[[variable]]
key = "damper.rear.hydraulic.orifice.width_m"
low = 0.5e-3
high = 3e-3
[[objective]]
metric = "driver_acc_wk_rms_mps2"
goal = "min"
''')
    out = tmp_path / 'out'
    assert main(['optimize', str(path), '--out', str(out), '--workers', '2', '--quiet']) == 0
    trials = rows(out / 'trials.csv')
    assert [r['status'] for r in trials] == ['ok'] * 3
    assert len({r['driver_acc_wk_rms_mps2'] for r in trials}) > 1    # the axles matter
    best = tomllib.loads((out / 'best.toml').read_text())['damper']
    assert set(best) == {'front', 'rear'}
