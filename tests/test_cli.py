"""The command line: outputs of the contract, input errors, refusal to overwrite."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import anti_damper

from dssa_mujoco.apps.cli import main
from dssa_mujoco.files import read_csv

CONTRACT_COLUMNS = ('t_s, road_m, body_z_m, body_acc_mps2, wheel_z_m, tube_z_m, piston_z_m, '
                    'susp_defl_m, damper_stroke_m, damper_vel_mps, damper_force_N, '
                    'tire_force_N, p_comp_Pa, p_reb_Pa, p_res_Pa, ds_orifice_area_m2').split(', ')
CONTRACT_METRICS = ('body_acc_rms_mps2 body_acc_wk_rms_mps2 body_acc_vdv_mps1_75 susp_defl_rms_m '
                    'susp_defl_max_m damper_stroke_max_m tire_force_dyn_rms_N tire_force_min_N '
                    'tire_liftoff_s damper_force_max_N damper_energy_J complete sim_duration_s '
                    'timestep_s steps wall_s realtime_factor versions seed').split()


def test_run_writes_the_contract(tmp_path, capsys):
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--out', str(out), '--quiet',
                 '--set', 'scenario.duration_s=2.0']) == 0
    cols = read_csv(out / 'timeseries.csv')
    header = (out / 'timeseries.csv').read_text().splitlines()[0].split(',')
    assert header[:len(CONTRACT_COLUMNS)] == CONTRACT_COLUMNS
    assert len(cols['t_s']) == 2000          # 2 s at every 1 ms step (under 2 kHz)
    m = json.loads((out / 'metrics.json').read_text())
    for key in CONTRACT_METRICS:
        assert key in m, key
    assert m['complete'] is True and m['steps'] == 2000   # 1 ms steps
    assert m['realtime_factor'] == pytest.approx(m['sim_duration_s'] / m['wall_s'])
    assert set(m['versions']) >= {'package', 'mujoco', 'numpy', 'python'}
    # dissipative damper: the energy it took is positive, and F v >= 0 on average
    assert m['damper_energy_J'] > 0
    assert (out / 'scenario.resolved.toml').read_text().count('[damper.hydraulic.orifice]') == 1
    assert (out / 'plots' / 'time_histories.png').stat().st_size > 10000


def test_resolved_scenario_runs_again_identically(tmp_path):
    a, b = tmp_path / 'a', tmp_path / 'b'
    assert main(['run', 'iso8608_C_60kmh', '--out', str(a), '--quiet',
                 '--set', 'scenario.duration_s=1.5', '--set', 'road.class="D"']) == 0
    assert main(['run', str(a / 'scenario.resolved.toml'), '--out', str(b), '--quiet']) == 0
    assert (a / 'timeseries.csv').read_bytes() == (b / 'timeseries.csv').read_bytes()


def test_linear_mode_leaves_hydraulic_columns_empty(tmp_path):
    out = tmp_path / 'lin'
    assert main(['run', 'bump_30kmh', '--damper', 'linear', '--out', str(out), '--quiet',
                 '--set', 'scenario.duration_s=0.5']) == 0
    line = (out / 'timeseries.csv').read_text().splitlines()[1].split(',')
    assert line[12:16] == ['', '', '', '']


@pytest.mark.parametrize('args, expect', [
    (['run', 'bump_30kmh', '--set', 'vehicle.body_mas_kg=300'], 'vehicle.body_mass_kg'),
    (['run', 'bump_30kmh', '--set', 'vehicle.body_mass_kg=-3'], 'vehicle.body_mass_kg = -3'),
    (['run', 'bump_30kmh', '--set', 'road.class=C'], 'road.class'),
    (['run', 'bump_30kmh', '--damper', 'magic'], "damper.mode = 'magic'"),
    (['run', 'no_such_scenario'], 'no_such_scenario'),
    (['run', 'bump_30kmh', '--bogus'], 'unrecognized arguments'),
])
def test_input_errors_are_one_line_with_status_2(args, expect, capsys, tmp_path):
    assert main(args + ['--out', str(tmp_path / 'x'), '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error: ')
    assert expect in err[0]


def test_existing_results_are_not_overwritten(tmp_path, capsys):
    out = tmp_path / 'keep'
    out.mkdir()
    (out / 'mine.txt').write_text('precious')
    args = ['run', 'bump_30kmh', '--out', str(out), '--quiet', '--set', 'scenario.duration_s=0.2']
    assert main(args) == 2
    assert '--force' in capsys.readouterr().err
    assert (out / 'mine.txt').read_text() == 'precious'
    assert not (out / 'timeseries.csv').exists()
    assert main(args + ['--force']) == 0
    assert (out / 'timeseries.csv').exists()


def test_divergence_exits_1_and_keeps_partial_output(tmp_path, capsys):
    out = tmp_path / 'div'
    code = main(['run', 'bump_30kmh', '--out', str(out), '--quiet'] + anti_damper(tmp_path))
    assert code == 1
    err = capsys.readouterr().err
    assert err.startswith('error: simulation stopped at t = ')
    assert json.loads((out / 'metrics.json').read_text())['complete'] is False


def test_console_entry_point_and_module():
    r = subprocess.run([sys.executable, '-m', 'dssa_mujoco', 'scenarios'], capture_output=True,
                       text=True, check=True)
    assert 'iso8608_C_60kmh' in r.stdout and 'bump_30kmh' in r.stdout


def test_csv_round_trip_keeps_empty_fields_as_nan(tmp_path):
    from dssa_mujoco.files import write_csv
    cols = {'a': np.array([np.nan, 1.5, np.nan]), 'b': np.array([np.nan, np.nan, 2.0]),
            'c': np.array([np.nan, -3.0, np.nan]), 'd': np.array([1e-17, np.nan, np.nan])}
    write_csv(tmp_path / 'x.csv', cols)
    back = read_csv(tmp_path / 'x.csv')
    assert list(back) == list(cols)
    for name in cols:
        np.testing.assert_array_equal(back[name], cols[name])


@pytest.mark.parametrize('args, status', [(['scenarios'], 141), (['--help'], 0),
                                          (['run', '--help'], 0)])
def test_a_closed_pipe_ends_quietly(args, status):
    """`dssa scenarios | head -1`: the reader goes away before the output comes
    (141 = 128 + SIGPIPE as for any tool; argparse's help ignores the pipe)."""
    p = subprocess.Popen([sys.executable, '-m', 'dssa_mujoco'] + args, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.close()                  # before the child has written anything
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == status
    assert err == ''


def _options(p):
    import argparse
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from ((f'{name} {opt}', a) for opt, a in _options(sub))
        elif not isinstance(action, argparse._HelpAction):
            yield (action.option_strings or [action.dest])[0], action


def test_every_option_has_a_help_line_and_the_modes_are_listed():
    from dssa_mujoco.apps.cli import parser
    from dssa_mujoco.damper.damper_params import MODES
    options = list(_options(parser()))
    assert len(options) > 40
    for name, action in options:
        assert action.help and len(action.help) > 8, name
    for cmd in ('render --fps', 'render --size', 'render --start', 'render --end',
                'render --no-strip', 'render --quiet'):
        assert cmd in dict(options), cmd
    top = parser().format_help()
    for command in ('run', 'compare', 'dyno', 'validate'):
        help_text = [p for n, p in _subparsers(parser()) if n == command][0].format_help()
        if command != 'validate':
            assert all(mode in help_text for mode in MODES), command
    assert f'Damper modes: {", ".join(MODES)}' in ' '.join(top.split())


def _subparsers(p):
    import argparse
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.items()


def test_compare_defaults_to_the_four_damping_modes():
    from dssa_mujoco.apps.cli import parser
    assert parser().parse_args(['compare', 'flat']).dampers == 'passive,soft,hard,dssa'


@pytest.mark.slow
def test_a_run_whose_reader_went_away_keeps_its_results(tmp_path):
    out = tmp_path / 'r'
    p = subprocess.Popen([sys.executable, '-m', 'dssa_mujoco', 'run', 'flat', '--quiet',
                          '--out', str(out), '--set', 'scenario.duration_s=0.2'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == 141 and err == ''
    assert json.loads((out / 'metrics.json').read_text())['complete'] is True


def test_a_run_too_big_for_memory_is_one_line(capsys):
    from dssa_mujoco.apps import cli

    def greedy(args):
        raise MemoryError('Unable to allocate 7.28 TiB for an array')
    assert cli.execute(greedy, None) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error: the run does not fit in memory')
    assert '7.28 TiB' in err[0]


def test_run_help_names_every_vehicle_it_runs():
    from dssa_mujoco.apps.cli import parser
    run = dict(_subparsers(parser()))['run']
    text = ' '.join(run.format_help().split())
    assert 'road or rig scenario' not in text
    for words in ('quarter car', 'absorber rig', 'full car', 'kind = "full_car"',
                  'kind = "mjcf"'):
        assert words in text, words


def test_scenarios_list_lines_up_for_every_bundled_scenario(capsys):
    from dssa_mujoco.scenario import bundled, read_toml
    assert main(['scenarios']) == 0
    lines = capsys.readouterr().out.splitlines()
    names = bundled()
    assert len(lines) == len(names)
    kind_at, desc_at = set(), set()
    for line, (name, path) in zip(lines, names.items()):
        info = read_toml(path)['scenario']
        kind, desc = info.get('kind', 'road'), info.get('description', '')
        assert line.startswith(name + ' ')
        k = line.index('  ' + kind + ' ') + 2
        kind_at.add(k)
        desc_at.add(line.index(desc, k + len(kind)) if desc else None)
        assert line[k + len(kind):].strip() == desc
    assert len(kind_at) == 1          # one column for the kinds, full_car included
    assert len(desc_at - {None}) == 1


def test_the_table_is_as_wide_as_its_widest_cells():
    from dssa_mujoco.apps.cli import scenario_table
    lines = scenario_table([('a', 'road', 'x'), ('longer_name', 'full_car', 'y')])
    assert lines == ['a            road      x', 'longer_name  full_car  y']


def _fake_render(calls):
    def render_dir(folder, **kw):
        from pathlib import Path
        calls.append(Path(folder))
        (Path(folder) / 'video.mp4').write_bytes(b'not a video')
        return Path(folder) / 'video.mp4'
    return render_dir


@pytest.mark.parametrize('video', [True, False])
def test_the_resolved_scenario_says_whether_a_video_was_made(tmp_path, monkeypatch, video):
    import tomllib

    from dssa_mujoco.apps import render
    calls = []
    monkeypatch.setattr(render, 'render_dir', _fake_render(calls))
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--out', str(out), '--quiet',
                 '--set', 'scenario.duration_s=0.3'] + (['--video'] if video else [])) == 0
    resolved = tomllib.loads((out / 'scenario.resolved.toml').read_text())
    assert resolved['output']['video'] is video
    assert calls == ([out] if video else [])


def test_compare_with_video_records_it_in_every_run(tmp_path, monkeypatch):
    import tomllib

    from dssa_mujoco.apps import render
    calls = []
    monkeypatch.setattr(render, 'render_dir', _fake_render(calls))
    out = tmp_path / 'cmp'
    assert main(['compare', 'bump_30kmh', '--dampers', 'passive,linear', '--out', str(out),
                 '--quiet', '--workers', '1', '--set', 'scenario.duration_s=0.3',
                 '--video']) == 0
    runs = sorted(p.parent for p in out.glob('*/scenario.resolved.toml'))
    assert len(runs) == 2
    for run in runs:
        assert tomllib.loads((run / 'scenario.resolved.toml').read_text())['output']['video']
    assert calls == [out]


def test_relative_paths_on_the_command_line_are_taken_from_the_working_directory(
        tmp_path, monkeypatch, capsys):
    import tomllib
    work = tmp_path / 'work'
    work.mkdir()
    (work / 'sheet.csv').write_text('vel_mps,force_N\n-1,-800\n1,1500\n')
    (work / 'road.csv').write_text('x_m,z_mm\n' + ''.join(f'{x},{x % 3}\n' for x in range(40)))
    monkeypatch.chdir(work)
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(out), '--damper', 'table',
                 '--set', 'scenario.duration_s=0.3', '--set', 'damper.table.path=sheet.csv',
                 '--set', 'road.type="csv"', '--set', 'road.path="road.csv"']) == 0, \
        capsys.readouterr().err
    resolved = tomllib.loads((out / 'scenario.resolved.toml').read_text())
    assert resolved['damper']['table']['path'] == str(work / 'sheet.csv')
    assert resolved['road']['path'] == str(work / 'road.csv')


def test_a_missing_command_line_path_names_the_working_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(tmp_path / 'run'),
                 '--set', 'road.type="csv"', '--set', 'road.path="nowhere.csv"']) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / 'nowhere.csv') in err and 'road.path' in err


def test_paths_in_a_scenario_or_params_file_are_taken_from_its_folder(tmp_path, monkeypatch,
                                                                        capsys):
    import tomllib
    scn_dir, params_dir = tmp_path / 'scn', tmp_path / 'params'
    scn_dir.mkdir()
    params_dir.mkdir()
    (scn_dir / 'road.csv').write_text('x_m,z_m\n' + ''.join(f'{x},0\n' for x in range(40)))
    (scn_dir / 'mine.toml').write_text('[scenario]\nduration_s = 0.3\n'
                                       '[road]\ntype = "csv"\npath = "road.csv"\n')
    (params_dir / 'sheet.csv').write_text('vel_mps,force_N\n-1,-800\n1,1500\n')
    (params_dir / 'mine.toml').write_text('[damper]\nmode = "table"\n'
                                          '[damper.table]\npath = "sheet.csv"\n')
    monkeypatch.chdir(tmp_path)
    out = tmp_path / 'run'
    assert main(['run', 'scn/mine.toml', '--params', 'params/mine.toml', '--quiet',
                 '--out', str(out)]) == 0, capsys.readouterr().err
    resolved = tomllib.loads((out / 'scenario.resolved.toml').read_text())
    assert resolved['road']['path'] == str(scn_dir / 'road.csv')
    assert resolved['damper']['table']['path'] == str(params_dir / 'sheet.csv')
