"""Design optimisation (``dssa optimize``): the damper for a car and its roads.

A study (``study`` module) names design variables, objectives and
constraints; Optuna chooses the designs and each is simulated on the
process pool or a Dask cluster, as sweeps run (``sweep.executor``).

Why Optuna: ask/tell (trials are asked in batches of the worker count and
told as they finish, so the pool never waits on the optimiser), TPE for one
objective and NSGA-II for several, constraints in both, seeded samplers,
and finished trials can be handed back to a new study, which is how a study
resumes from its own ``trials.csv``.  (pymoo has NSGA-II/III too, but runs
its own generation loop.)

The study folder:

* ``trials.csv``: one row per evaluation, rewritten as each finishes:
  ``trial, status, error``, each variable by its key, each objective and
  constraint metric by its name, ``feasible``, ``wall_s``; the first trial is
  the starting design (the scenario's own values).
* ``pareto.csv``: exactly the feasible non-dominated trials, with
  ``params``, each one's design file (``designs/trial_NNNN.toml``: the
  study's fixed settings and the variables, so that
  ``dssa run SCENARIO --params designs/trial_NNNN.toml`` reproduces it).
* ``best.toml``: the best design (one objective) or the knee of the front
  (``pareto.KNEE_RULE``), saying which and how it was chosen.
* ``pareto.png`` and ``report.html``.

A second call into the same folder continues from ``trials.csv`` and runs
no trial twice; Ctrl-C keeps every finished trial; a failed run is a row with
its status; a worker that dies loses its own trial only.
"""

from __future__ import annotations

import csv
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis import pareto
from ..errors import InputError, Interrupted
from ..params import dumps_toml, plain
from .. import files
from .study import Algorithm, Goal, Study, start_values
from .sweep import executor, run_metrics


class Status:
    OK = 'ok'
    FAILED = 'failed'


class StudyInterrupted(Interrupted):
    def __init__(self, done: int, budget: int):
        super().__init__(None)
        self.done, self.budget = done, budget

    def __str__(self) -> str:
        return (f'interrupted: {self.done} of {self.budget} trials finished and kept '
                '(run the same command again to continue)')


def evaluate(scenarios: tuple, overrides: list[str], metrics: tuple[str, ...]) -> dict:
    """Each needed metric on each scenario, ``{metric: [value per scenario]}``
    (runs in a worker)."""
    t0 = time.perf_counter()
    out: dict = {m: [] for m in metrics}
    for ref, _ in scenarios:
        m = run_metrics(ref, overrides)
        for name in metrics:
            v = m.get(name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise KeyError(f'metric {name!r} is not a number of this run\'s metrics.json '
                               f'(numbers: {", ".join(k for k, x in m.items() if _num(x))})')
            out[name].append(float(v))
    out['wall_s'] = time.perf_counter() - t0
    return out


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


@dataclass
class Trial:
    """A finished evaluation."""

    number: int
    values: dict              # variable name -> value
    status: str
    error: str = ''
    metrics: dict | None = None    # metric -> combined value over the scenarios
    wall_s: float = 0.0

    def objective_vector(self, study: Study) -> list[float]:
        return [self.metrics[o.metric] for o in study.objectives]

    def violations(self, study: Study) -> list[float]:
        return [c.violation(self.metrics[c.metric]) for c in study.constraints]

    def feasible(self, study: Study) -> bool:
        return self.status == Status.OK and all(v <= 0 for v in self.violations(study))


def metric_names(study: Study) -> tuple[str, ...]:
    """The metrics the study's objectives and constraints name, each once,
    objectives first."""
    names = [o.metric for o in study.objectives] + [c.metric for c in study.constraints]
    return tuple(dict.fromkeys(names))


def combine(study: Study, per_scenario: dict) -> dict:
    """One value per metric: the weighted mean for objectives, the worst over
    the scenarios for a constraint (its max for a ``max`` bound, else min)."""
    weights = np.array([w for _, w in study.scenarios])
    out = {}
    for o in study.objectives:
        out[o.metric] = float(np.dot(weights, per_scenario[o.metric]) / weights.sum())
    for c in study.constraints:
        values = per_scenario[c.metric]
        out.setdefault(c.metric, float(max(values) if c.max is not None else min(values)))
    return out


# trials.csv ---------------------------------------------------------------------------------

def header(study: Study) -> list[str]:
    return (['trial', 'status', 'error'] + [v.name for v in study.variables]
            + list(metric_names(study)) + ['feasible', 'wall_s'])


_cell = files.csv_cell      # floats by repr: a resumed study reads its designs back exactly


def write_trials(path: Path, study: Study, trials: list[Trial]) -> None:
    cols = header(study)
    lines = [','.join(cols)]
    for t in sorted(trials, key=lambda t: t.number):
        row = {'trial': t.number, 'status': t.status, 'error': t.error, 'wall_s': t.wall_s,
               **t.values, 'feasible': t.feasible(study)}
        if t.metrics:
            row.update(t.metrics)
        lines.append(','.join(_cell(row.get(c)) for c in cols))
    files.write_text(path, '\n'.join(lines) + '\n')


def read_trials(path: Path, study: Study) -> list[Trial]:
    """The finished trials of an earlier call (``write_trials``' rows)."""
    if not path.is_file():
        return []
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    if rows and set(header(study)) - set(rows[0]):
        raise InputError(f'{path}: its columns are not this study\'s (another study in the '
                         'same folder?); use --force to start again or another --out')
    out = []
    for r in rows:
        values = {}
        for v in study.variables:
            text = r[v.name]
            values[v.name] = (next((c for c in v.choices if _cell(c) == text), text)
                              if v.choices else float(text))
        metrics = None
        if r['status'] == Status.OK:
            metrics = {m: float(r[m]) for m in metric_names(study)}
        out.append(Trial(int(r['trial']), values, r['status'], r['error'], metrics,
                         float(r['wall_s'] or 0.0)))
    return out


# Optuna -------------------------------------------------------------------------------------

def _distributions(study: Study) -> dict:
    from optuna.distributions import CategoricalDistribution, FloatDistribution
    return {v.name: (CategoricalDistribution(v.choices) if v.choices
                     else FloatDistribution(v.low, v.high, log=v.log))
            for v in study.variables}


def _constraint_keys(study: Study) -> list[str]:
    return [f'{i}:{c.metric}' for i, c in enumerate(study.constraints)]


def optuna_study(study: Study):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # The constraints travel with each trial (Trial.set_constraint): <= 0 holds.
    if study.algorithm == Algorithm.TPE:
        sampler = optuna.samplers.TPESampler(seed=study.seed, multivariate=True,
                                             n_startup_trials=min(10, max(2, study.budget // 4)))
    elif study.algorithm == Algorithm.NSGA2:
        sampler = optuna.samplers.NSGAIISampler(
            seed=study.seed, population_size=max(4, min(50, study.budget // 4)))
    else:
        sampler = optuna.samplers.RandomSampler(seed=study.seed)
    directions = ['minimize' if o.goal == Goal.MIN else 'maximize' for o in study.objectives]
    return optuna.create_study(directions=directions, sampler=sampler)


def _told(study: Study, t: Trial):
    """An earlier trial as Optuna's record (to continue from it)."""
    import optuna
    dist = _distributions(study)
    if t.status != Status.OK:
        return optuna.trial.create_trial(params=t.values, distributions=dist,
                                         state=optuna.trial.TrialState.FAIL)
    return optuna.trial.create_trial(
        params=t.values, distributions=dist, values=t.objective_vector(study),
        constraints=dict(zip(_constraint_keys(study), t.violations(study))) or None)


# the loop -----------------------------------------------------------------------------------

def run_study(study: Study, out: Path, *, workers: int = 0, scheduler: str | None = None,
              threads: bool = False, quiet: bool = False, should_stop=None,
              task=evaluate) -> list[Trial]:
    """Run the study's remaining evaluations; every trial, old and new.

    ``workers`` local processes (default one per core) or threads of this
    process (``threads``), or the Dask cluster at ``scheduler``."""
    import optuna

    from ..progress import Progress
    path = out / 'trials.csv'
    trials = read_trials(path, study)
    stop = should_stop or (lambda: False)
    workers = workers or os.cpu_count() or 1
    ost = optuna_study(study)
    if trials:
        ost.add_trials([_told(study, t) for t in trials])
    else:
        ost.enqueue_trial(start_values(study))
    todo = study.budget - len(trials)
    if not quiet:
        print(f'{study.name}: {study.budget} trials, {len(trials)} already done, running '
              f'{max(todo, 0)} on {workers if not scheduler else scheduler}', flush=True)
    write_trials(path, study, trials)
    names = metric_names(study)
    dist = _distributions(study)
    next_number = max((t.number for t in trials), default=-1) + 1

    def record(trial, number, values, result, error):
        if error is None:
            metrics = combine(study, result)
            t = Trial(number, values, Status.OK, '', metrics, result['wall_s'])
            for key, v in zip(_constraint_keys(study), t.violations(study)):
                trial.set_constraint(key, v)
            ost.tell(trial, t.objective_vector(study))
        else:
            t = Trial(number, values, Status.FAILED, f'{type(error).__name__}: {error}')
            ost.tell(trial, state=optuna.trial.TrialState.FAIL)
        trials.append(t)
        write_trials(path, study, trials)      # row by row: nothing finished is lost
        bar.update(len(trials) - (study.budget - todo))

    with Progress(max(todo, 0), 'optimising', enabled=not quiet, unit='trials',
                  delay_s=0.0) as bar:
        pool, client = executor(workers, scheduler, threads)
        pending: dict = {}
        try:
            while not stop():
                while (len(pending) < workers and len(trials) + len(pending) < study.budget):
                    trial = ost.ask(dist)
                    values = dict(trial.params)
                    fut = pool.submit(task, study.scenarios, study.overrides(values), names)
                    pending[fut] = (trial, next_number, values)
                    next_number += 1
                if not pending:
                    break
                done, _ = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                for f in done:
                    trial, number, values = pending.pop(f)
                    try:
                        result = f.result()
                    except BrokenProcessPool:
                        result = _alone(task, study, values, names)
                        if isinstance(result, BaseException):
                            record(trial, number, values, None, result)
                        else:
                            record(trial, number, values, result, None)
                        pool.shutdown(wait=False)
                        pool, _ = executor(workers, None)
                        for other in list(pending):     # lost with the pool: again
                            t2, n2, v2 = pending.pop(other)
                            pending[pool.submit(task, study.scenarios, study.overrides(v2),
                                                names)] = (t2, n2, v2)
                    except BaseException as e:  # noqa: BLE001 - one trial never stops the study
                        if stop():
                            break
                        record(trial, number, values, None, e)
                    else:
                        record(trial, number, values, result, None)
        finally:
            for f in pending:
                f.cancel()
            if stop():
                for p in list((getattr(pool, '_processes', None) or {}).values()):
                    p.terminate()
            pool.shutdown(wait=not stop())
            if client is not None:
                client.close()
    write_trials(path, study, trials)
    if stop():
        raise StudyInterrupted(len(trials), study.budget)
    return trials


def _alone(task, study, values, names):
    """Run one trial in a process of its own (after a worker died): its
    result, or the exception that says it killed its worker too."""
    with ProcessPoolExecutor(max_workers=1) as pool:
        try:
            return pool.submit(task, study.scenarios, study.overrides(values), names).result()
        except BrokenProcessPool:
            return RuntimeError('the worker process running this trial died (killed, out of '
                                'memory or crashed)')
        except BaseException as e:  # noqa: BLE001
            return e


# results ------------------------------------------------------------------------------------

def front(study: Study, trials: list[Trial]) -> list[Trial]:
    """The feasible non-dominated trials, in trial order."""
    ok = [t for t in trials if t.feasible(study)]
    if not ok:
        return []
    sign = np.array([1.0 if o.goal == Goal.MIN else -1.0 for o in study.objectives])
    points = np.array([t.objective_vector(study) for t in ok]) * sign
    mask = pareto.non_dominated(points)
    return sorted((t for t, keep in zip(ok, mask) if keep), key=lambda t: t.number)


def best(study: Study, on_front: list[Trial]) -> tuple[Trial | None, str]:
    """The chosen design and how it was chosen."""
    if not on_front:
        return None, 'no trial is feasible'
    if len(study.objectives) == 1:
        o = study.objectives[0]
        pick = (min if o.goal == Goal.MIN else max)(on_front, key=lambda t: t.metrics[o.metric])
        return pick, f'the feasible trial with the {"least" if o.goal == Goal.MIN else "most"} {o.metric}'
    sign = np.array([1.0 if o.goal == Goal.MIN else -1.0 for o in study.objectives])
    points = np.array([t.objective_vector(study) for t in on_front]) * sign
    return on_front[pareto.knee(points)], f'the knee of the front: {pareto.KNEE_RULE}'


def design_name(t: Trial) -> str:
    return f'trial_{t.number:04d}.toml'


def write_results(study: Study, trials: list[Trial], out: Path) -> tuple[Trial | None, list]:
    """pareto.csv, designs/, best.toml; returns (the chosen trial, the front)."""
    on_front = front(study, trials)
    designs = out / 'designs'
    if designs.is_dir():
        for old in designs.glob('trial_*.toml'):
            old.unlink()
    designs.mkdir(exist_ok=True)
    cols = (['trial', 'params'] + [v.name for v in study.variables] + list(metric_names(study)))
    lines = [','.join(cols)]
    scen = ', '.join(ref for ref, _ in study.scenarios)
    for t in on_front:
        name = design_name(t)
        text = dumps_toml(plain(study.design_table(t.values)),
                          header=f'{study.name}, trial {t.number}: dssa run {scen} --params '
                                 f'designs/{name}')
        files.write_text(designs / name, text)
        row = {'trial': t.number, 'params': f'designs/{name}', **t.values, **t.metrics}
        lines.append(','.join(_cell(row.get(c)) for c in cols))
    files.write_text(out / 'pareto.csv', '\n'.join(lines) + '\n')
    chosen, how = best(study, on_front)
    best_path = out / 'best.toml'
    if chosen is None:
        if best_path.exists():
            best_path.unlink()
    else:
        metrics = ', '.join(f'{k} = {v:.6g}' for k, v in chosen.metrics.items())
        files.write_text(best_path, dumps_toml(
            plain(study.design_table(chosen.values)),
            header=(f'{study.name}: trial {chosen.number}, {how}.\n{metrics}\n'
                    f'dssa run {scen} --params best.toml')))
    return chosen, on_front

