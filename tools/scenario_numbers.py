"""Every bundled scenario's numbers, to check that a refactor keeps them.

    python tools/scenario_numbers.py save before.npz      # on the old code
    python tools/scenario_numbers.py compare before.npz   # on the new code

Runs each bundled road, rig and full-car scenario (the first 4 s of the long
ones) with the dampers dssa, passive, linear and piecewise, and each dyno
scenario with dssa and passive; ``compare`` prints the largest relative
difference per run and column (relative to the column's largest magnitude).
Columns of round-off alone are left out: below 1e-12 everywhere, or below
ROUND_OFF of the largest column of the run in the same unit (the last word
of the name), as a symmetric car's roll beside its pitch.
"""

from __future__ import annotations

import sys

import numpy as np

MODES = ('dssa', 'passive', 'linear', 'piecewise')
SECONDS = 4.0
ROUND_OFF = 1e-9


def runs():
    from dssa_mujoco.scenario import bundled, load_scenario
    for name in sorted(bundled()):
        scn, _ = load_scenario(name)
        kind = scn.scenario.kind
        if kind == 'dyno':
            from dssa_mujoco.mj.dyno_bench import run_dyno
            for mode in ('dssa', 'passive'):
                tests = run_dyno(scn, mode)
                yield f'{name}/{mode}', {f'{i}_force_N': t.force_N for i, t in enumerate(tests)}
            continue
        for mode in MODES:
            over = [f'damper.mode={mode}',
                    f'scenario.duration_s={min(SECONDS, scn.scenario.duration_s)}']
            scn, _ = load_scenario(name, overrides=over)
            if kind == 'full_car':
                from dssa_mujoco.vehicles.full_car import simulate
            else:
                from dssa_mujoco.vehicles.kinds import simulate
            rec = simulate(scn)
            cols = {k: np.asarray(v, dtype=float) for k, v in rec.columns.items()}
            cols['damper_energy_J'] = np.array([rec.damper_energy_J])
            yield f'{name}/{mode}', cols


def save(path: str) -> None:
    out = {}
    for run, cols in runs():
        print(run, flush=True)
        for k, v in cols.items():
            out[f'{run}|{k}'] = v
    np.savez_compressed(path, **out)


def compare(path: str) -> int:
    before = np.load(path)
    worst_all = 0.0
    for run, cols in runs():
        worst, where = 0.0, ''
        largest = {}     # unit -> the largest magnitude of the run's columns in it
        for k in cols:
            b = before.get(f'{run}|{k}')
            if b is not None and np.isfinite(b).any():
                unit = k.rsplit('_', 1)[-1]
                largest[unit] = max(largest.get(unit, 0.0), float(np.nanmax(np.abs(b))))
        for k, v in cols.items():
            key = f'{run}|{k}'
            if key not in before:
                continue
            b = before[key]
            if b.shape != v.shape:
                print(f'{run}: {k} has {v.shape} samples, was {b.shape}')
                worst = np.inf
                continue
            if not np.isfinite(b).any():
                continue      # an empty column
            scale = np.nanmax(np.abs(b))
            if scale < 1e-12 or scale < ROUND_OFF * largest[k.rsplit('_', 1)[-1]]:
                continue      # round-off alone (a symmetric car's roll)
            diff = np.abs(np.nan_to_num(v - b)) / scale
            d = float(diff.max()) if diff.size else 0.0
            if d > worst:
                worst, where = d, k
        print(f'{run:45s} {worst:9.2e}  {where}', flush=True)
        worst_all = max(worst_all, worst)
    print(f'largest relative difference: {worst_all:.3g}')
    return 0 if worst_all <= 1e-9 else 1


if __name__ == '__main__':
    verb, path = sys.argv[1:3]
    sys.exit(save(path) if verb == 'save' else compare(path))
