"""Parameter sweeps (``dssa sweep``): a base scenario and overrides mapped onto
an executor.

A sweep file::

    [sweep]
    base = "iso8608_C_60kmh"          # bundled name or path (relative to this file)
    kind = "grid"                     # "grid", "list" or "lhs"
    damper_mode = "dssa"              # optional shorthand for damper.mode

    [sweep.set]                       # overrides applied to every variant
    "scenario.duration_s" = 30.0

    [sweep.grid]                      # kind = "grid": every combination
    "damper.hydraulic.orifice.width_m" = [1e-3, 1.5e-3, 2e-3]
    "damper.hydraulic.orifice.soft_half_length_m" = [0.004, 0.008, 0.012]

    [[sweep.variants]]                # kind = "list": one table per variant
    "road.class" = "B"

    [sweep.lhs]                       # kind = "lhs": seeded Latin hypercube
    samples = 100
    seed = 1
    [sweep.lhs.ranges]
    "damper.hydraulic.orifice.width_m" = [0.5e-3, 3e-3]

Every variant is validated before anything runs.  Variants run on local
processes (``--workers``, default all cores) or on a Dask cluster
(``--scheduler ADDRESS``) through the same ``concurrent.futures`` executor
interface; results do not depend on which.  ``results.csv`` is rewritten as
each variant finishes; a re-run into the same folder runs only the variants
that are missing or failed.

Faults: a variant that raises is a failed row with the error.  A local worker
process that dies (killed, out of memory, a crash in compiled code) breaks
the process pool without saying which variant killed it; the variants it
left unfinished then run again, each in a pool of its own, so that the one
that kills its worker again is recorded as failed with that reason and the
others finish.  On a Dask cluster the scheduler re-runs the tasks of a lost
worker itself (and fails them after repeated losses).  SIGINT or SIGTERM
(``should_stop``) cancels what has not finished and keeps every finished row.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, Interrupted
from ..scenario import load_scenario, read_toml
from .. import files

METRIC_KEYS = ('body_acc_rms_mps2', 'body_acc_wk_rms_mps2', 'body_acc_vdv_mps1_75',
               'susp_defl_rms_m', 'susp_defl_max_m', 'damper_stroke_max_m', 'damper_stroke_min_m',
               'tire_force_dyn_rms_N', 'tire_force_min_N', 'tire_liftoff_s',
               'damper_force_max_N', 'damper_energy_J', 'time_soft_s', 'time_hard_s',
               'cavitation_s', 'end_stop_force_max_N', 'complete', 'wall_s')


def metric_keys(scn) -> tuple[str, ...]:
    """The columns of a sweep of ``scn``'s vehicle: ``METRIC_KEYS``, and for
    a vehicle of several corners its body angles' and other comfort sites'
    (``body_pitch_rms_rad``, ``driver_acc_wk_rms_mps2``, ...)."""
    from ..vehicles.kinds import kind_of
    layout = kind_of(scn).layout(scn)
    extra = tuple(f'{a[:-len("_rad")]}_rms_rad' for a in layout.angles)
    extra += tuple(f'{s.name}_acc_wk_rms_mps2' for s in layout.sites if s.name != 'body')
    return METRIC_KEYS[:-2] + extra + METRIC_KEYS[-2:]


@dataclass(frozen=True)
class Variant:
    id: int
    overrides: tuple[tuple[str, object], ...]

    @property
    def key(self) -> str:
        text = json.dumps(self.overrides, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def set_args(self) -> list[str]:
        return [f'{k}={_toml(v)}' for k, v in self.overrides]


def _toml(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(_toml(x) for x in v) + ']'
    return repr(v)


def _lhs(ranges: dict, samples: int, seed: int):
    rng = np.random.default_rng(seed)
    keys = list(ranges)
    cols = []
    for key in keys:
        lo, hi = ranges[key]
        u = (rng.permutation(samples) + rng.uniform(size=samples)) / samples
        cols.append(lo + u * (hi - lo))
    return [tuple((k, float(c[i])) for k, c in zip(keys, cols)) for i in range(samples)]


@dataclass
class Sweep:
    path: Path
    base: str
    fixed: tuple[tuple[str, object], ...]
    variants: list[Variant]
    swept: list[str]
    travel_limit_m: float | None = None
    metrics: tuple[str, ...] = METRIC_KEYS     # the columns of its results (``metric_keys``)


def load_sweep(path: str | Path) -> Sweep:
    """Read a sweep file and validate every variant."""
    path = Path(path)
    t = read_toml(path)
    if 'sweep' not in t:
        raise InputError(f'{path}: no [sweep] table')
    s = t['sweep']
    allowed = {'base', 'kind', 'damper_mode', 'set', 'grid', 'variants', 'lhs',
               'travel_limit_m'}
    for k in s:
        if k not in allowed:
            raise InputError(f'{path}: unknown key sweep.{k} ({", ".join(sorted(allowed))})')
    if 'base' not in s:
        raise InputError(f'{path}: missing key sweep.base')
    base = s['base']
    if (path.parent / base).is_file():
        base = str(path.parent / base)
    kind = s.get('kind', 'grid')
    fixed = dict(s.get('set', {}))
    if 'damper_mode' in s:
        fixed['damper.mode'] = s['damper_mode']
    if kind == 'grid':
        grid = s.get('grid', {})
        if not grid:
            raise InputError(f'{path}: sweep.kind = "grid" needs a [sweep.grid] table')
        for k, v in grid.items():
            if not isinstance(v, list) or not v:
                raise InputError(f'{path}: sweep.grid."{k}" = {v!r} must be a non-empty list')
        keys = list(grid)
        combos = [tuple(zip(keys, values)) for values in itertools.product(*grid.values())]
    elif kind == 'list':
        combos = [tuple(v.items()) for v in s.get('variants', [])]
        if not combos:
            raise InputError(f'{path}: sweep.kind = "list" needs [[sweep.variants]] tables')
        keys = sorted({k for c in combos for k, _ in c})
    elif kind == 'lhs':
        lhs = s.get('lhs', {})
        ranges = lhs.get('ranges', {})
        if not ranges:
            raise InputError(f'{path}: sweep.kind = "lhs" needs [sweep.lhs.ranges]')
        for k, v in ranges.items():
            if not (isinstance(v, list) and len(v) == 2 and v[0] < v[1]):
                raise InputError(f'{path}: sweep.lhs.ranges."{k}" = {v!r} must be [low, high]')
        samples = lhs.get('samples', 20)
        if not isinstance(samples, int) or samples < 1:
            raise InputError(f'{path}: sweep.lhs.samples = {samples!r} must be a positive integer')
        combos = _lhs(ranges, samples, lhs.get('seed', 1))
        keys = list(ranges)
    else:
        raise InputError(f'{path}: sweep.kind = {kind!r} must be "grid", "list" or "lhs"')
    limit = s.get('travel_limit_m')
    if limit is not None and not (isinstance(limit, (int, float)) and limit > 0):
        raise InputError(f'{path}: sweep.travel_limit_m = {limit!r} must be a positive number')
    sweep = Sweep(path, base, tuple(fixed.items()),
                  [Variant(i, c) for i, c in enumerate(combos)], keys, limit)
    from .runner import check_fits
    for v in sweep.variants:     # validate everything before running anything
        try:
            scn, _ = load_scenario(base, overrides=variant_overrides(sweep, v))
            check_fits(scn)
        except InputError as e:
            raise InputError(f'{path}: variant {v.id}: {e}') from None
    return dataclasses.replace(sweep, metrics=metric_keys(scn))


def variant_overrides(sweep: Sweep, v: Variant) -> list[str]:
    return Variant(-1, sweep.fixed).set_args() + v.set_args()


class SweepInterrupted(Interrupted):
    """A sweep stopped on request; its finished rows are in results.csv."""

    def __init__(self, done: int, total: int):
        Exception.__init__(self, f'interrupted: {done} of {total} variants done; run the '
                                 'same command again to run the rest')
        self.time_s, self.reason = None, 'interrupted'

    def __str__(self) -> str:
        return self.args[0]


class WorkerDied(RuntimeError):
    """The process running a variant died without a result."""


def run_metrics(base: str, overrides: list[str]) -> dict:
    """Simulate one variant and return every number of its ``metrics.json``
    (runs in a worker; the metrics are accumulated as it runs, no rows are
    held).  A run that stops early raises ``RuntimeError`` with the reason."""
    from ..analysis.metrics import accumulator
    from ..vehicles.kinds import simulate
    from .runner import LoopTime, sample_dt_s
    scn, _ = load_scenario(base, overrides=overrides)
    acc = accumulator(scn, sample_dt_s(scn))    # several corners: the worst one's values
    timed = LoopTime(acc.add)
    rec = simulate(scn, on_chunk=timed)
    rec.wall_s = timed.loop_wall_s(rec)
    if not rec.complete:
        raise RuntimeError(rec.error)
    return acc.finalize(rec)


def run_variant(base: str, overrides: list[str]) -> dict:
    """The sweep's metrics of one variant (``run_metrics``): every number of
    its ``metrics.json``."""
    m = run_metrics(base, overrides)
    return {k: v for k, v in m.items() if not isinstance(v, dict)}


def _read_results(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    with open(path, newline='') as f:
        return {r['variant_key']: r for r in csv.DictReader(f)}


def _write_results(path: Path, sweep: Sweep, rows: dict[str, dict]) -> None:
    header = ['variant', 'variant_key', 'status', 'error'] + sweep.swept + list(sweep.metrics)
    lines = [','.join(header)]
    for v in sweep.variants:
        r = rows.get(v.key)
        if r is None:
            continue
        lines.append(','.join(_cell(r.get(h)) for h in header))
    files.write_text(path, '\n'.join(lines) + '\n')


def _cell(v) -> str:
    return files.csv_cell(v, '{:.10g}'.format)


def executor(workers: int, scheduler: str | None, threads: bool = False):
    """A ``concurrent.futures`` executor: local processes, threads of this
    process, or a Dask cluster.

    Threads share this process's imports and compiled libraries, so a
    variant costs its simulation alone: MuJoCo and the compiled stepper
    release the GIL while they step, and each variant has its own model and
    data (the results are those of processes, bit for bit)."""
    if scheduler and threads:
        raise InputError('--threads and --scheduler: choose one')
    if threads:
        from ..mj import library
        library.load()      # once, before any thread needs it
        return ThreadPoolExecutor(max_workers=workers), None
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InputError('--scheduler needs the Dask "distributed" package '
                             '(pip install "dssa_mujoco[dask]")') from None
        try:
            client = Client(scheduler, timeout=10)
        except OSError as e:
            raise InputError(f'--scheduler {scheduler}: cannot connect ({e})') from None
        return client.get_executor(), client
    return ProcessPoolExecutor(max_workers=workers), None


def run_sweep(sweep: Sweep, out: Path, *, workers: int = 0, scheduler: str | None = None,
              threads: bool = False, quiet: bool = False, should_stop=None,
              task=run_variant) -> dict[str, dict]:
    """Run the missing or failed variants; returns every row by variant key.

    ``workers`` local processes (default one per core), or as many threads
    of this process (``threads``), or the Dask cluster at ``scheduler``.

    ``task(base, overrides) -> metrics`` runs one variant (``run_variant``);
    ``should_stop()`` true ends the sweep with ``SweepInterrupted`` once the
    finished rows are written.
    """
    from ..progress import Progress
    results = out / 'results.csv'
    rows = {k: r for k, r in _read_results(results).items() if r.get('status') == 'ok'}
    todo = [v for v in sweep.variants if v.key not in rows]
    stop = should_stop or (lambda: False)
    if not quiet:
        print(f'{len(sweep.variants)} variants, {len(sweep.variants) - len(todo)} already done, '
              f'running {len(todo)}', flush=True)
    workers = workers or os.cpu_count() or 1
    _write_results(results, sweep, rows)
    with Progress(len(todo), 'sweeping', enabled=not quiet, unit='variants',
                  delay_s=0.0) as bar:
        finished = 0

        def record(v: Variant, metrics: dict | None, error: BaseException | None) -> None:
            nonlocal finished
            row = {'variant': v.id, 'variant_key': v.key, **dict(v.overrides)}
            if error is None:
                row.update(metrics, status='ok', error='')
            else:
                row.update(status='failed', error=f'{type(error).__name__}: {error}')
            rows[v.key] = row
            _write_results(results, sweep, rows)     # row by row: nothing finished is lost
            finished += 1
            bar.update(finished)

        if scheduler or threads:
            pool, client = executor(workers, scheduler, threads)
            try:
                _drain({pool.submit(task, sweep.base, variant_overrides(sweep, v)): v
                              for v in todo}, record, stop)
            finally:
                if client is not None:
                    pool.shutdown(wait=not stop())
                    client.close()
                else:   # threads cannot be killed: a stop cancels the waiting variants
                    pool.shutdown(wait=True, cancel_futures=stop())   # and lets one each end
        else:
            _run_local(sweep, todo, workers, task, record, stop)
    _write_results(results, sweep, rows)
    if stop():
        done = sum(1 for r in rows.values() if r['status'] == 'ok')
        raise SweepInterrupted(done, len(sweep.variants))
    return rows


def _drain(futures: dict, record, stop) -> list[Variant]:
    """Record each future's variant as it finishes, until all are done or
    ``stop()``; returns the variants lost to a broken process pool."""
    broken = []
    pending = set(futures)
    while pending and not stop():
        done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
        for f in done:
            v = futures[f]
            try:
                metrics = f.result()
            except BrokenProcessPool:
                broken.append(v)
            except BaseException as e:  # noqa: BLE001 - one variant never stops the others
                if not stop():          # not a worker's share of the interrupt
                    record(v, None, e)
            else:
                record(v, metrics, None)
    for f in pending:
        f.cancel()
    return broken


def _close(pool: ProcessPoolExecutor, kill: bool) -> None:
    if kill:    # stop now: nothing unfinished is kept, so end the running workers
        for p in list((getattr(pool, '_processes', None) or {}).values()):
            p.terminate()
    pool.shutdown(wait=not kill, cancel_futures=kill)


def _run_local(sweep: Sweep, todo: list, workers: int, task, record, stop) -> None:
    def submit(pool, v):
        return pool.submit(task, sweep.base, variant_overrides(sweep, v))
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        lost = _drain({submit(pool, v): v for v in todo}, record, stop)
    finally:
        _close(pool, stop())
    # A worker died: any of the variants in flight may have killed it.  Each
    # runs again in a pool of its own (``workers`` at a time), so a second
    # death names its variant.
    for i in range(0, len(lost), workers):
        if stop():
            return
        pools = {v: ProcessPoolExecutor(max_workers=1) for v in lost[i:i + workers]}
        try:
            dead = _drain({submit(p, v): v for v, p in pools.items()}, record, stop)
        finally:
            for p in pools.values():
                _close(p, stop())
        for v in dead:
            record(v, None, WorkerDied('the worker process running this variant died '
                                       '(killed, out of memory or crashed)'))


def plot(sweep: Sweep, rows: dict, out: Path) -> list:
    """The sweep's plots from its ok rows."""
    from ..analysis import plots as P
    ok = [rows[v.key] for v in sweep.variants if v.key in rows and rows[v.key]['status'] == 'ok']
    if not ok:
        return []

    def num(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return np.nan
    table = {k: [num(r.get(k)) for r in ok] for k in sweep.swept + list(sweep.metrics)}
    return P.sweep_plots(table, sweep.swept, out / 'plots', sweep.path.stem,
                         sweep.travel_limit_m)
