"""The MuJoCo coupling against an independent solve_ivp integration."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
from reference_ode import solve  # noqa: E402

from dssa_mujoco.vehicles.kinds import simulate  # noqa: E402
from dssa_mujoco.vehicles.quarter_car import simulate_many  # noqa: E402
from dssa_mujoco.scenario import load_scenario  # noqa: E402


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.slow
@pytest.mark.parametrize('mode', ['dssa', 'passive'])
def test_agrees_with_solve_ivp_on_a_short_road(mode):
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=[
        'scenario.duration_s=1.5', f'damper.mode="{mode}"'])
    rec = simulate(scn)
    ref, _ = solve(scn, method='LSODA', rtol=1e-5, t_eval=rec['t_s'])
    assert rms(rec['body_acc_mps2']) == pytest.approx(rms(ref['body_acc_mps2']), rel=0.01)
    f, fr = rec['damper_force_N'], ref['damper_force_N']
    assert rms(f - f.mean()) == pytest.approx(rms(fr - fr.mean()), rel=0.01)
    # pointwise the first-order coupling lags by a fraction of a step: within 6 %
    assert np.abs(rec['body_z_m'] - ref['body_z_m']).max() < 0.06 * np.abs(ref['body_z_m']).max()


def test_threads_give_the_same_results_as_one_at_a_time():
    scns = [load_scenario('bump_30kmh', overrides=['scenario.duration_s=1.0',
                                                   f'road.height_m={h}'])[0]
            for h in (0.02, 0.04, 0.06)]
    together = simulate_many(scns, threads=2)
    for scn, rec in zip(scns, together):
        alone = simulate(scn)
        np.testing.assert_array_equal(alone['body_acc_mps2'], rec['body_acc_mps2'])
