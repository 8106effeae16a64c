"""The README says what the code does: its examples run, its lists are complete."""

import re
import shlex
from pathlib import Path

import pytest

from dssa_mujoco.apps.cli import main
from dssa_mujoco.apps.sweep import load_sweep
from dssa_mujoco.damper.damper_params import MODES
from dssa_mujoco.scenario import bundled, read_toml

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / 'README.md').read_text()


def section(title: str) -> str:
    start = README.index(f'\n## {title}\n')
    end = README.find('\n## ', start + 1)
    return README[start:end if end > 0 else None]


def toml_blocks(text: str) -> list[str]:
    return re.findall(r'```toml\n(.*?)```', text, flags=re.S)


def bundled_table() -> str:
    rows = []
    for name, path in bundled().items():
        info = read_toml(path)['scenario']
        rows.append(f"| `{name}` | {info.get('kind', 'road')} | {info.get('description', '')} |")
    return '| scenario | kind | what it is |\n|---|---|---|\n' + '\n'.join(rows) + '\n'


def test_readme_lists_every_bundled_scenario():
    table = bundled_table()
    assert len(bundled()) >= 9 and 'dyno_sine_series' in table
    assert table in section('Scenarios'), f'README.md, section Scenarios, should hold:\n{table}'


def test_readme_names_every_damper_mode():
    text = section('Using it')
    for mode in MODES:
        assert f'`{mode}`' in text, mode


@pytest.mark.parametrize('i', range(3))
def test_the_sweep_file_forms_in_the_readme_load(i, tmp_path):
    block = toml_blocks(section('Sweep files'))[i]
    kind = re.search(r'kind = "(\w+)"', block).group(1)
    path = tmp_path / f'{kind}.toml'
    path.write_text(f'[sweep]\nbase = "iso8608_C_60kmh"\nkind = "{kind}"\n\n{block}')
    sweep = load_sweep(path)
    assert len(sweep.variants) == {'grid': 9, 'list': 2, 'lhs': 50}[kind]
    assert sweep.swept and all(k in block for k in sweep.swept)


# --- the "Using it" commands, in order, in a fresh folder ---------------------------

def using_it_commands() -> list[str]:
    lines = [line.strip() for line in section('Using it').splitlines()
             if line.startswith('    dssa ')]
    return [re.split(r'\s+#', line)[0].strip() for line in lines]


def shorter(args: list[str]) -> list[str]:
    """The same command with a short run: the test's only change to it."""
    command = args[0]
    if command in ('run', 'validate'):
        return args + ['--set', 'scenario.duration_s=0.6']
    if command == 'compare':
        return args + ['--set', 'scenario.duration_s=1.6', '--set', 'output.size="320x180"']
    if command == 'dyno':
        return args + ['--set', 'dyno.amplitudes_m=[0.012]',
                       '--set', 'dyno.peak_velocities_mps=[0.26, 0.52]']
    if command == 'render':
        return args + ['--fps', '10']
    return args


def short_sweep(text: str) -> str:
    """A sweep file with two values per swept key and 0.5 s runs."""
    text = re.sub(r'("scenario.duration_s" = )[0-9.]+', r'\g<1>0.5', text)
    return re.sub(r'= \[([^,\]]+), ([^,\]]+),[^\]]*\]', r'= [\1, \2]', text)


def short_study(text: str) -> str:
    """A study file with four trials of 2 s runs."""
    text = re.sub(r'budget = [0-9]+', 'budget = 4', text)
    return re.sub(r'("scenario.duration_s" = )[0-9.]+', r'\g<1>2.0', text)


@pytest.mark.slow
def test_the_using_it_examples_run(tmp_path, monkeypatch, capsys):
    """Each command through ``main`` (what the ``dssa`` script calls), in one
    process to spare the start-up of each."""
    commands = using_it_commands()
    assert len(commands) >= 10 and commands[0] == 'dssa scenarios'
    blocks = toml_blocks(section('Using it'))
    (tmp_path / 'my_road.toml').write_text(blocks[0])
    (tmp_path / 'my_car.toml').write_text(blocks[1])
    (tmp_path / 'sweeps').mkdir()
    for sweep in (ROOT / 'sweeps').glob('*.toml'):
        (tmp_path / 'sweeps' / sweep.name).write_text(short_sweep(sweep.read_text()))
    (tmp_path / 'studies').mkdir()
    for study in (ROOT / 'studies').glob('*.toml'):
        (tmp_path / 'studies' / study.name).write_text(short_study(study.read_text()))
    monkeypatch.chdir(tmp_path)
    for line in commands:
        args = shorter(shlex.split(line)[1:])
        status = main(args)
        out, err = capsys.readouterr()
        if args[0] == 'render' and status == 1 and 'OpenGL' in err:
            continue             # no OpenGL library on this machine: nothing to render with
        assert status == 0, (line, err)
        assert out.strip(), line
    assert (tmp_path / 'runs' / 'pothole' / 'report.html').is_file()
    assert (tmp_path / 'runs' / 'fit' / 'fitted.toml').is_file()
    assert (tmp_path / 'runs' / 'mine' / 'metrics.json').is_file()
    results = next((tmp_path / 'runs').glob('sweep_orifice_grid_*')) / 'results.csv'
    assert len(results.read_text().splitlines()) == 1 + 4
    trials = next((tmp_path / 'runs').glob('study_soft_zone*')) / 'trials.csv'
    assert len(trials.read_text().splitlines()) == 1 + 4
