"""`dssa validate` on every bundled scenario, and on a setting that must fail."""

import json

import pytest

from dssa_mujoco.cli import main
from dssa_mujoco.scenario import bundled

SCENARIOS = sorted(bundled())


@pytest.mark.parametrize('name', SCENARIOS)
def test_bundled_scenarios_pass_validation(name, tmp_path, capsys):
    short = [] if name.startswith('dyno') else ['--set', 'scenario.duration_s=4.0']
    out = tmp_path / 'v'
    code = main(['validate', name, '--out', str(out), '--quiet'] + short)
    report = json.loads((out / 'validation.json').read_text())
    failed = [c for c in report['checks'] if not c['passed']]
    assert code == 0, failed
    names = {c['name'] for c in report['checks']}
    assert {'bench steady state', 'ISO 2631 Wk weighting'} <= names
    if not name.startswith('dyno'):
        assert {'timestep convergence', 'fluid conservation', 'energy balance',
                'linear limit'} <= names
    assert 'pass' in (out / 'validation.html').read_text()


def test_a_coarse_step_fails_with_a_one_line_summary(tmp_path, capsys):
    code = main(['validate', 'bump_30kmh', '--out', str(tmp_path / 'v'), '--quiet',
                 '--set', 'scenario.timestep_s=0.005', '--set', 'scenario.duration_s=3.0'])
    assert code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error: ') and 'timestep convergence' in err[0]
