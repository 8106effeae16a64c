"""Scenario input: layers, overrides, ranges, plausibility notes, CSV road columns."""

import dataclasses
import typing

import numpy as np
import pytest

from dssa_mujoco import params as P
from dssa_mujoco.apps.cli import main
from dssa_mujoco.damper.damper_params import DamperParams
from dssa_mujoco.damper.dyno import DynoParams
from dssa_mujoco.errors import InputError
from dssa_mujoco.scenario import OutputParams, ScenarioInfo, bundled, load_scenario
from dssa_mujoco.vehicles import roads
from dssa_mujoco.vehicles.roads import ROAD_TYPES
from dssa_mujoco.vehicles.vehicle import VehicleParams

SECTIONS = [(ScenarioInfo, 'scenario'), (OutputParams, 'output'), (VehicleParams, 'vehicle'),
            (DamperParams, 'damper'), (DynoParams, 'dyno')] + [
    (cls, 'road') for cls in ROAD_TYPES.values()]


def numeric_fields(cls, prefix, obj=None):
    """(dotted key, scalar type, metadata, default values) of every number of a
    parameter class, walking into its sub-tables."""
    obj = cls() if obj is None else obj
    for f in dataclasses.fields(cls):
        tp = P._type_of(cls, f.name)
        key = f'{prefix}.{P.key_of(f)}'
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(tp):
            yield from numeric_fields(tp, key, value)
            continue
        scalar = typing.get_args(tp)[0] if typing.get_origin(tp) is tuple else tp
        if scalar in (int, float):
            yield key, scalar, f.metadata, value if isinstance(value, tuple) else (value,)


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith('error: ') and 'Traceback' not in err[0]
    return err[0]


# --- every number has a valid range ---------------------------------------------

def test_every_number_has_a_lower_and_upper_bound():
    count = 0
    for cls, prefix in SECTIONS:
        for key, scalar, meta, defaults in numeric_fields(cls, prefix):
            count += 1
            assert {'gt', 'ge'} & set(meta), f'{key}: no lower bound'
            if scalar is int:      # floats have MAGNITUDE_MAX at least
                assert {'lt', 'le'} & set(meta), f'{key}: no upper bound'
            lo, hi = meta.get('plausible', (-np.inf, np.inf))
            for v in defaults:     # the defaults are valid and plausible
                P._check_range(v, meta, key, 'default')
                assert lo <= v <= hi, key
    assert count > 80


@pytest.mark.parametrize('override, expect', [
    ('scenario.seed=-5', 'scenario.seed = -5 must be >= 0'),
    ('scenario.seed=1.5', 'must be an integer'),
    ('scenario.duration_s=0', 'scenario.duration_s = 0.0 must be > 0'),
    ('scenario.duration_s=1e300', 'scenario.duration_s'),
    ('scenario.duration_s=nan', 'must be finite'),
    ('scenario.timestep_s=1e-300', 'scenario.timestep_s'),
    ('vehicle.body_mass_kg=inf', 'must be finite'),
    ('vehicle.body_mass_kg="heavy"', 'must be a number'),
    ('vehicle.body_mass_kg=true', 'must be a number'),
    ('vehicle.body_mass_kg=1' + '0' * 400, 'too large'),
    ('damper.hydraulic.bulk_modulus_Pa=1e13', 'beyond any vehicle'),
    ('vehicle.wheel_mass_kg=1e-9', 'vehicle.wheel_mass_kg'),
    ('output.sample_hz=1e-300', 'output.sample_hz'),
    ('output.size="0x0"', 'output.size'),
    ('damper.hydraulic.orifice.center_m=5', 'center_m'),
    ('dyno.cycles=1000000000', 'dyno.cycles'),
    ('damper.hydraulic={a = 1}', "unknown key 'damper.hydraulic'"),
    ('vehicle=3', "'vehicle'"),
])
def test_out_of_range_values_are_one_line_input_errors(override, expect, capsys, tmp_path):
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(tmp_path / 'x'),
                 '--set', override]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f'error: --set {override}: ') and expect in line
    assert not (tmp_path / 'x').exists()


def test_a_unit_slip_beyond_the_valid_range_says_which_unit(capsys, tmp_path):
    assert main(['run', 'bump_30kmh', '--quiet', '--set', 'road.height_m=80']) == 2
    assert 'if it was given in mm, that is 0.08 m' in one_error_line(capsys)


# --- overrides: applied together, checked once -------------------------------------

def test_switching_road_type_drops_the_old_keys_with_a_note():
    notes = []
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['road.type="sine"'], notes=notes)
    assert isinstance(scn.road, roads.SineRoad)
    assert scn.road.amplitude_m == roads.SineRoad().amplitude_m      # defaults of the new type
    assert scn.road.speed_mps == 16.667                               # shared key kept
    assert len(notes) == 1 and 'road.class' in notes[0] and 'road.type="sine"' in notes[0]


def test_switching_road_type_on_the_command_line(capsys, tmp_path):
    assert main(['run', 'iso8608_C_60kmh', '--quiet', '--out', str(tmp_path / 'r'),
                 '--set', 'road.type="sine"', '--set', 'road.frequency_hz=3',
                 '--set', 'scenario.duration_s=0.3']) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('note: ') and 'road.class' in err[0]
    assert 'frequency_hz = 3.0' in (tmp_path / 'r' / 'scenario.resolved.toml').read_text()


def test_keys_of_the_new_road_type_may_come_before_the_switch():
    a, _ = load_scenario('bump_30kmh', overrides=['road.class="D"', 'road.type="iso8608"'])
    b, _ = load_scenario('bump_30kmh', overrides=['road.type="iso8608"', 'road.class="D"'])
    assert a == b and a.road.road_class == 'D'


@pytest.mark.parametrize('order', [1, -1])
def test_override_order_does_not_matter(order, tmp_path, capsys):
    """The issue's example: mode first failed ("is required"), path first worked."""
    table = tmp_path / 'curve.csv'
    table.write_text('vel_mps,force_N\n-1,-800\n1,1500\n')
    sets = ['damper.mode="table"', f'damper.table.path="{table}"'][::order]
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(out),
                 '--set', 'scenario.duration_s=0.3'] + [a for s in sets for a in ('--set', s)]
                ) == 0, capsys.readouterr().err
    resolved = (out / 'scenario.resolved.toml').read_text()
    assert 'mode = "table"' in resolved and f'path = "{table}"' in resolved


def test_a_check_across_keys_names_the_override_that_broke_it():
    with pytest.raises(InputError, match=r'^--set damper.mode="table": damper.table.path'):
        load_scenario('bump_30kmh', overrides=['damper.mode="table"'])


def test_params_merge_before_every_set_with_the_same_checks(tmp_path):
    car = tmp_path / 'car.toml'
    car.write_text('[vehicle]\nbody_mass_kg = 450.0\nwheel_mass_kg = 45.0\n'
                   '[road]\ntype = "step"\nheight_m = 0.02\n')
    scn, _ = load_scenario('bump_30kmh', params_files=[car],
                           overrides=['vehicle.body_mass_kg=500'])
    assert scn.vehicle.body_mass_kg == 500.0 and scn.vehicle.wheel_mass_kg == 45.0
    assert isinstance(scn.road, roads.StepRoad) and scn.road.height_m == 0.02
    notes = []
    load_scenario('pothole_40kmh', params_files=[car], notes=notes)
    assert any(str(car) in n and 'road.depth_m' in n and 'road.edge_m' in n for n in notes)
    typo = tmp_path / 'typo.toml'
    typo.write_text('[vehicle]\nbody_mas_kg = 450.0\n')
    with pytest.raises(InputError, match=rf'^{typo}: unknown key .*closest: vehicle.body_mass_kg'):
        load_scenario('bump_30kmh', params_files=[typo])
    bad = tmp_path / 'bad.toml'
    bad.write_text('[vehicle]\nspring_k_N_per_m = -1.0\n')
    with pytest.raises(InputError, match=rf'^{bad}: vehicle.spring_k_N_per_m = -1.0'):
        load_scenario('bump_30kmh', params_files=[bad], overrides=['vehicle.body_mass_kg=500'])


def test_an_unknown_override_names_the_closest_keys():
    with pytest.raises(InputError, match=r'unknown key .road.hieght_m. \(closest: road.height_m'):
        load_scenario('bump_30kmh', overrides=['road.hieght_m=0.1'])
    with pytest.raises(InputError, match="unknown key 'damper.hydraulic'"):
        load_scenario('bump_30kmh', overrides=['damper.hydraulic={}'])


# --- plausibility notes ------------------------------------------------------------

@pytest.mark.parametrize('override, expect', [
    ('road.speed_mps=100', 'road.speed_mps = 100 is above the usual 0 to 70 m/s; '
                           'if it was given in km/h, that is 27.78 m/s'),
    ('road.height_m=0.5', 'road.height_m = 0.5 is above the usual -0.35 to 0.35 m'),
    ('vehicle.body_mass_kg=400000', 'if it was given in g, that is 400 kg'),
    ('vehicle.spring_k_N_per_m=25', 'vehicle.spring_k_N_per_m = 25 is below the usual 2000 '
                                    'to 1e+06 N/m; if it was given in N/mm, that is 2.5e+04'),
    ('vehicle.tire_k_N_per_m=1e9', 'vehicle.tire_k_N_per_m = 1e+09 is above'),
])
def test_implausible_values_load_with_one_note_each(override, expect):
    notes = []
    scn, _ = load_scenario('bump_30kmh', overrides=[override], notes=notes)
    assert len(notes) == 1 and expect in notes[0], notes
    assert notes[0].startswith(override.split('=')[0])


def test_bundled_scenarios_have_no_notes():
    for name in bundled():
        notes = []
        load_scenario(name, notes=notes)
        assert notes == [], (name, notes)


def test_notes_go_to_stderr_and_the_run_goes_on(capsys, tmp_path):
    out = tmp_path / 'fast'
    assert main(['run', 'flat', '--quiet', '--out', str(out), '--set', 'road.speed_mps=90',
                 '--set', 'scenario.duration_s=0.2']) == 0
    captured = capsys.readouterr()
    assert captured.err.strip().splitlines() == [
        'note: road.speed_mps = 90 is above the usual 0 to 70 m/s; if it was given in km/h, '
        'that is 25 m/s']
    assert captured.out.strip() == str(out)


def test_notes_are_not_printed_for_input_that_fails(capsys, tmp_path):
    assert main(['run', 'bump_30kmh', '--quiet', '--set', 'road.speed_mps=90',
                 '--set', 'vehicle.body_mass_kg=-1']) == 2
    one_error_line(capsys)


# --- CSV roads: the documented columns ---------------------------------------------

def csv_profile(tmp_path, text, **keys):
    path = tmp_path / 'road.csv'
    path.write_text(text)
    road = roads.load_road({'type': 'csv', 'path': str(path), 'speed_mps': 1.0, **keys}, 't')
    return roads.profile(road, duration_s=3.0, seed=0)


@pytest.mark.parametrize('header, scale, timed', [
    ('x_m,z_m', 1.0, False), ('x_m,z_mm', 1e-3, False), ('x_mm,z_m', 1.0, False),
    ('t_s,z_mm', 1e-3, True), ('t_s,x_m,z_m', 1.0, False)])
def test_csv_road_columns_are_found_with_their_units(tmp_path, header, scale, timed):
    axis = np.array([0.0, 1.0, 2.0, 3.0, 4.0]) * (1000.0 if header.startswith('x_mm') else 1.0)
    z = [0.0, 5.0, 2.0, 0.0, 0.0]
    cols = header.split(',')
    rows = [','.join(str(a if c != 'z_m' and c != 'z_mm' else zz) for c in cols)
            for a, zz in zip(axis, z)]
    prof = csv_profile(tmp_path, header + '\n' + '\n'.join(rows) + '\n',
                       speed_mps=0.5 if timed else 1.0)
    # at 1 m/s (or in time) the height at t = 1 s is the second row
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(5.0 * scale)


def test_csv_road_column_errors_name_the_key(tmp_path):
    with pytest.raises(InputError, match='both z_m and z_mm'):
        csv_profile(tmp_path, 'x_m,z_m,z_mm\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n4,0,0\n')
    with pytest.raises(InputError, match='no z_m or z_mm column .*road.z_column'):
        csv_profile(tmp_path, 'x_m,height\n0,0\n1,0\n2,0\n3,0\n4,0\n')
    with pytest.raises(InputError, match="road.z_column = 'h_mm' is not a column"):
        csv_profile(tmp_path, 'x_m,z_mm\n0,0\n1,0\n2,0\n3,0\n4,0\n', z_column='h_mm')
    prof = csv_profile(tmp_path, 'x_m,z_m,z_mm\n0,0,0\n1,1,7\n2,0,0\n3,0,0\n4,0,0\n',
                       z_column='z_mm')
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(0.007)


# --- regressions: input that used to pass the checks and fail in the run ----------

@pytest.mark.parametrize('overrides, expect', [
    (['road.speed_mps=0'], 'must be > 0 for an iso8608 road'),
    (['output.sample_hz=10', 'scenario.duration_s=0.15'], 'fewer than two output samples'),
    (['scenario.duration_s=0.0015'], 'at least two steps'),
])
def test_input_that_cannot_run_is_refused_when_loaded(overrides, expect):
    with pytest.raises(InputError, match=expect):
        load_scenario('iso8608_C_60kmh', overrides=overrides)


def test_damper_geometry_in_millimetres_is_noted():
    notes = []
    load_scenario('bump_30kmh', overrides=['damper.hydraulic.piston_diameter_m=36'],
                  notes=notes)
    assert len(notes) == 1 and notes[0].startswith('damper.hydraulic.piston_diameter_m = 36 ')
    assert 'if it was given in mm, that is 0.036 m' in notes[0]


def test_a_check_across_keys_carries_the_unit_slip_that_caused_it():
    with pytest.raises(InputError) as info:
        load_scenario('bump_30kmh', overrides=['damper.hydraulic.rod_diameter_m=20'])
    message = str(info.value)
    assert message.startswith('--set damper.hydraulic.rod_diameter_m=20: ')
    assert '(note: damper.hydraulic.rod_diameter_m = 20 is above' in message
    assert 'if it was given in mm, that is 0.02 m' in message and '\n' not in message


BAD_FILE = '''
[scenario]
duration_s = -1
timestep_s = 0.5

[road]
type = "bump"
height_m = "high"
lenght_m = 3

[vehicle]
body_mass_kg = -300

[damper]
mode = "magic"

[output]
fps = 0
'''
BAD_LINES = ('scenario.duration_s = -1.0 must be > 0', 'scenario.timestep_s = 0.5 must be <=',
             "unknown key 'road.lenght_m'", "road.height_m = 'high' must be a number",
             'vehicle.body_mass_kg = -300.0 must be >=', "damper.mode = 'magic' must be one of",
             'output.fps = 0 must be > 0')


def test_every_bad_key_and_value_of_a_file_is_reported_at_once(tmp_path):
    path = tmp_path / 'bad.toml'
    path.write_text(BAD_FILE)
    with pytest.raises(InputError) as info:
        load_scenario(str(path), overrides=['vehicle.bogus_kg=1', 'output.sample_hz=-1'])
    lines = str(info.value).splitlines()
    assert len(lines) == len(BAD_LINES) + 2 and len(set(lines)) == len(lines)
    for want in BAD_LINES:
        (line,) = [ln for ln in lines if want in ln]
        assert line.startswith(f'{path}: ')
    (line,) = [ln for ln in lines if 'vehicle.bogus_kg' in ln]     # reported once
    assert line.startswith('--set vehicle.bogus_kg=1: unknown key')
    (line,) = [ln for ln in lines if 'output.sample_hz' in ln]
    assert line.startswith('--set output.sample_hz=-1: output.sample_hz = -1.0 must be >= 1')


def test_one_bad_value_is_still_one_line_and_a_check_across_keys_of_a_bad_table_is_not_run(
        tmp_path):
    path = tmp_path / 'one.toml'
    # n_max_per_m is out of range: the check n_max > n_min would judge its default
    path.write_text('[road]\ntype = "iso8608"\nn_min_per_m = 5.0\nn_max_per_m = 500.0\n')
    with pytest.raises(InputError) as info:
        load_scenario(str(path))
    assert str(info.value) == f'{path}: road.n_max_per_m = 500.0 must be <= 100'
    assert type(info.value) is InputError


def test_outside_a_scenario_the_first_error_is_raised_as_before():
    with pytest.raises(InputError, match='output.sample_hz = -1') as info:
        P.load(OutputParams, {'fps': 0, 'sample_hz': -1}, where='output', source='x.toml')
    assert '\n' not in str(info.value)


def test_the_command_line_prints_every_error_one_line_each(tmp_path, capsys):
    path = tmp_path / 'bad.toml'
    path.write_text(BAD_FILE)
    out = tmp_path / 'out'
    assert main(['run', str(path), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == len(BAD_LINES)
    assert all(line.startswith(f'error: {path}: ') for line in err)
    assert not out.exists()


# --- road speed in km/h ----------------------------------------------------------

def test_road_speed_may_be_given_in_kmh(tmp_path):
    scn, _ = load_scenario('bump_30kmh', overrides=['road.speed_kmh=36'])
    assert scn.road.speed_mps == pytest.approx(10.0)
    path = tmp_path / 'kmh.toml'
    path.write_text('[road]\ntype = "iso8608"\nspeed_kmh = 90\n')
    scn, _ = load_scenario(str(path))
    assert scn.road.speed_mps == pytest.approx(25.0)
    # a later layer's speed replaces the other key of an earlier one
    again, _ = load_scenario(str(path), overrides=['road.speed_mps=5.0'])
    assert again.road.speed_mps == 5.0
    scn, _ = load_scenario('full_car_bump_30kmh', overrides=['road.speed_kmh=72'])
    assert scn.road.speed_mps == pytest.approx(20.0)


def test_road_speed_in_both_units_is_an_error_naming_both(tmp_path):
    path = tmp_path / 'both.toml'
    path.write_text('[road]\ntype = "bump"\nspeed_kmh = 30\nspeed_mps = 8.0\n')
    with pytest.raises(InputError) as info:
        load_scenario(str(path))
    message = str(info.value)
    assert message.startswith(f'{path}: ') and '\n' not in message
    assert 'road.speed_kmh = 30' in message and 'road.speed_mps = 8.0' in message
    with pytest.raises(InputError, match='road.speed_kmh = 30 and road.speed_mps = 2'):
        load_scenario('bump_30kmh', overrides=['road.speed_kmh=30', 'road.speed_mps=2'])


@pytest.mark.parametrize('value, expect', [('-5', 'road.speed_kmh = -5 must be >= 0'),
                                           ('"fast"', "road.speed_kmh = 'fast' must be"),
                                           ('5000', 'road.speed_kmh = 5000 must be')])
def test_a_bad_speed_in_kmh_names_the_key(value, expect):
    with pytest.raises(InputError, match=expect):
        load_scenario('bump_30kmh', overrides=[f'road.speed_kmh={value}'])


def test_the_resolved_scenario_states_the_speed_in_mps(tmp_path):
    import tomllib
    out = tmp_path / 'run'
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(out), '--set',
                 'scenario.duration_s=0.3', '--set', 'road.speed_kmh=18']) == 0
    road = tomllib.loads((out / 'scenario.resolved.toml').read_text())['road']
    assert road['speed_mps'] == pytest.approx(5.0) and 'speed_kmh' not in road
    scn, _ = load_scenario(str(out / 'scenario.resolved.toml'))
    assert scn.road.speed_mps == pytest.approx(5.0)


# --- CSV roads without a header, columns by index ---------------------------------

ROWS = [(0.0, 0.0), (1.0, 5.0), (2.0, 2.0), (3.0, 0.0), (4.0, 0.0)]


def headerless(tmp_path, rows=ROWS, **keys):
    return csv_profile(tmp_path, ''.join(f'{a},{z}\n' for a, z in rows), **keys)


def test_a_headerless_csv_road_is_read_with_header_false(tmp_path):
    prof = headerless(tmp_path, header=False)        # distance in column 0, height in 1, m
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(5.0)
    swapped = [(z, a) for a, z in ROWS]
    prof = headerless(tmp_path, swapped, header=False, x_column=1, z_column=0)
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(5.0)
    timed = headerless(tmp_path, header=False, t_column=0, speed_mps=0.0)
    assert timed.evaluate(np.array([2.0]))[0][0] == pytest.approx(2.0)


def test_a_headerless_csv_without_header_false_says_what_to_set(tmp_path):
    with pytest.raises(InputError, match='the first row is numbers: .*road.header = false'):
        headerless(tmp_path)


def test_columns_by_index_in_a_file_with_a_header_take_the_unit_of_the_name(tmp_path):
    text = 'distance,h_mm,height\n' + ''.join(f'{a},{1000 * z},{z}\n' for a, z in ROWS)
    prof = csv_profile(tmp_path, text, x_column=0, z_column=1)
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(5.0)    # mm -> m
    prof = csv_profile(tmp_path, text, x_column=0, z_column=2)            # no unit: m
    assert prof.evaluate(np.array([1.0]))[0][0] == pytest.approx(5.0)


@pytest.mark.parametrize('keys, expect', [
    ({'header': False, 'z_column': 2}, 'road.z_column = 2 is beyond the last column'),
    ({'header': False, 'x_column': 'x_m'}, "road.x_column: 'x_m' names a column, but"),
    ({'header': False, 'z_column': -1}, 'road.z_column: -1 must be >= 0'),
    ({'header': False, 'z_column': 1.5}, 'road.z_column = 1.5 must be a string or an integer'),
    ({'header': 'no'}, "road.header = 'no' must be true or false"),
])
def test_bad_column_indices_name_the_key(tmp_path, keys, expect):
    with pytest.raises(InputError, match=expect):
        headerless(tmp_path, **keys)


def test_a_headerless_road_from_a_scenario_file_runs_and_resolves(tmp_path, capsys):
    import tomllib
    (tmp_path / 'road.csv').write_text(''.join(f'{x},{(x % 3) / 100}\n' for x in range(40)))
    (tmp_path / 'mine.toml').write_text(
        '[scenario]\nduration_s = 0.5\n[road]\ntype = "csv"\npath = "road.csv"\n'
        'header = false\nx_column = 0\nz_column = 1\nspeed_kmh = 36\n')
    out = tmp_path / 'run'
    assert main(['run', str(tmp_path / 'mine.toml'), '--quiet', '--out', str(out)]) == 0, \
        capsys.readouterr().err
    road = tomllib.loads((out / 'scenario.resolved.toml').read_text())['road']
    assert road['header'] is False and road['x_column'] == 0 and road['z_column'] == 1
    assert road['speed_mps'] == pytest.approx(10.0)
    again, _ = load_scenario(str(out / 'scenario.resolved.toml'))
    assert again.road.z_column == 1 and again.road.header is False


def test_a_full_car_reads_both_tracks_of_a_headerless_file_by_index(tmp_path):
    path = tmp_path / 'tracks.csv'
    path.write_text(''.join(f'{x},{0.001 * x},{0.002 * x}\n' for x in range(60)))
    scn, _ = load_scenario('full_car_bump_30kmh', overrides=[
        'road.type="csv"', f'road.path="{path}"', 'road.header=false', 'road.x_column=0',
        'road.z_left_column=1', 'road.z_right_column=2', 'road.speed_mps=10.0',
        'scenario.duration_s=1.0'])
    tracks = roads.track_profiles(scn.road, wheelbase_m=2.0, track_m=1.5, duration_s=1.0,
                                  seed=0)
    fl, fr = (tracks[w].evaluate(np.array([0.5]))[0][0] for w in ('fl', 'fr'))
    assert fl == pytest.approx(0.005) and fr == pytest.approx(0.010)

@pytest.mark.parametrize('override, bound', [
    ('damper.hydraulic.piston_valve.compression.port_area_m2=1e-300', '>= 1e-12'),
    ('damper.hydraulic.body_valve.bleed_area_m2=1e-13', '>= 1e-12'),
    ('damper.hydraulic.rebound_chamber_length_m=1e-9', '>= 1e-06'),
    ('damper.hydraulic.orifice.width_m=5e-324', '>= 1e-06'),
    ('damper.hydraulic.gas_volume_m3=1e-12', '>= 1e-09'),
    ('damper.hydraulic.piston_valve.rebound.max_flow_m3ps=1e-20', '>= 1e-09'),
])
def test_degenerate_areas_lengths_and_volumes_are_input_errors(override, bound, tmp_path,
                                                                capsys):
    """Below a physical floor the model degenerates (a port coefficient that
    overflows, a chamber of nothing): exit 2, one line with the key and the range."""
    assert main(['run', 'bump_30kmh', '--quiet', '--out', str(tmp_path / 'r'),
                 '--set', override]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    key = override.split('=')[0]
    assert len(err) == 1 and err[0].startswith('error: ') and key in err[0] and bound in err[0]
    assert not (tmp_path / 'r').exists()
