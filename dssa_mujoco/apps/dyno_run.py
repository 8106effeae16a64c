"""``dssa dyno``: a bench programme with one or more dampers, to a folder."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..analysis import plots as P
from ..analysis.metrics import versions
from ..damper.dampers import extrapolation_note, make_damper
from ..damper.dyno import characteristic_table, loop_area, loops_table
from ..mj.dyno_bench import run_dyno
from ..params import dumps_toml
from .. import files


def write_dyno(scn, mode: str, out: Path) -> list:
    """Run the programme with one mode and write its files; returns the tests."""
    s = scn.with_damper_mode(mode)
    files.write_text(out / 'scenario.resolved.toml', dumps_toml(
        s.to_table(), header='Resolved scenario: every key, defaults filled in.'))
    t0 = time.perf_counter()
    tests = run_dyno(s)
    wall = time.perf_counter() - t0
    files.write_csv(out / 'loops.csv', loops_table(tests))
    ch = characteristic_table(tests)
    files.write_csv(out / 'characteristic.csv', ch)
    m = {
        'scenario': s.scenario.name, 'kind': 'dyno', 'damper_mode': mode, 'test': s.dyno.test,
        'tests': len(tests), 'cycles_recorded': s.dyno.cycles,
        'settle_cycles_discarded': s.dyno.settle_cycles,
        'force_rebound_max_N': float(ch['force_rebound_N'].max()),
        'force_compression_min_N': float(ch['force_compression_N'].min()),
        'energy_per_cycle_max_J': float(ch['energy_per_cycle_J'].max()),
        'loop_area_max_Nmps': max(loop_area(t) for t in tests),
        'complete': True, 'timestep_s': s.scenario.timestep_s,
        'timestep_min_s': min(float(t.t_s[1] - t.t_s[0]) for t in tests), 'wall_s': wall,
        'seed': s.scenario.seed, 'versions': versions(),
    }
    note = extrapolation_note(make_damper(s.damper, base_dir=s.base_dir),
                              max(float(np.abs(t.vel_mps).max()) for t in tests))
    if note:
        m['extrapolation_note'] = note
    files.write_json(out / 'metrics.json', m)
    title = f'{s.scenario.name}: {mode} damper'
    pl = out / 'plots'
    P.dyno_loops(tests, pl / 'force_velocity.png', title)
    P.dyno_characteristic({mode: tests}, pl / 'characteristic.png', title)
    P.restoring_force_surface(tests, pl / 'restoring_force_surface.png',
                              f'{title}: restoring force surface')
    if np.isfinite(tests[0].pressures).all():
        biggest = max(tests, key=lambda t: (t.amplitude_m, -abs(t.peak_vel_mps - 0.5)))
        P.dyno_pressures(biggest, pl / 'pressures.png',
                         f'{title}: ±{1000 * biggest.amplitude_m:g} mm at '
                         f'{biggest.peak_vel_mps:.2f} m/s')
    return tests


def dyno(scn, modes, out: Path, *, quiet: bool = False) -> Path:
    """One mode: the contract's files in ``out``; several: ``out/<mode>/`` each
    and overlay plots in ``out/plots``."""
    if len(modes) == 1:
        write_dyno(scn, modes[0], out)
        return out
    by_mode = {}
    for mode in modes:
        (out / mode).mkdir(parents=True, exist_ok=True)
        by_mode[mode] = write_dyno(scn, mode, out / mode)
        if not quiet:
            print(f'  {mode} done', flush=True)
    P.dyno_characteristic(by_mode, out / 'plots' / 'characteristic.png',
                          f'{scn.scenario.name}: {" vs ".join(modes)}')
    return out
