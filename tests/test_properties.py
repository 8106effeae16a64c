"""Property-based tests over the scenario schema (Hypothesis).

Invalid values for any key are input errors of one line that name the key;
valid scenarios run or stop with the time and the reason; nothing ends in a
traceback.  The schema (keys, types, ranges) is read from the parameter
dataclasses, so a new key is covered without editing this file.
"""

import dataclasses
import json
import math
import subprocess
import sys
import typing

import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from dssa_mujoco import params as P
from dssa_mujoco.damper.damper_params import DamperParams
from dssa_mujoco.damper.dyno import DynoParams
from dssa_mujoco.errors import InputError, SimulationError
from dssa_mujoco.scenario import OutputParams, ScenarioInfo, load_scenario
from dssa_mujoco.vehicles.roads import ROAD_TYPES
from dssa_mujoco.vehicles.vehicle import VehicleParams

FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
RUNS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclasses.dataclass(frozen=True)
class Key:
    dotted: str
    scalar: type          # int, float, str or bool
    is_tuple: bool
    meta: dict
    road_type: str | None  # the road type the key belongs to


def schema() -> list[Key]:
    keys = []

    def walk(cls, prefix, road_type=None):
        for f in dataclasses.fields(cls):
            tp = P._type_of(cls, f.name)
            dotted = f'{prefix}.{P.key_of(f)}'
            if dataclasses.is_dataclass(tp):
                walk(tp, dotted, road_type)
                continue
            is_tuple = typing.get_origin(tp) is tuple
            scalar = typing.get_args(tp)[0] if is_tuple else tp
            keys.append(Key(dotted, scalar, is_tuple, dict(f.metadata), road_type))
    for cls, prefix in ((ScenarioInfo, 'scenario'), (VehicleParams, 'vehicle'),
                        (DamperParams, 'damper'), (OutputParams, 'output'),
                        (DynoParams, 'dyno')):
        walk(cls, prefix)
    for name, cls in ROAD_TYPES.items():
        walk(cls, 'road', name)
    return [k for k in keys if k.dotted not in ('scenario.name', 'scenario.description',
                                                'road.type')]


SCHEMA = schema()


def toml(v) -> str:
    """A value as the TOML text of a --set."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return 'nan' if math.isnan(v) else ('inf' if v == math.inf else
                                             '-inf' if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return '[' + ', '.join(toml(x) for x in v) + ']'
    if isinstance(v, dict):
        return '{' + ', '.join(f'{k} = {toml(x)}' for k, x in v.items()) + '}'
    return repr(v)


def context(key: Key) -> list[str]:
    """Overrides that make ``key`` a key of the scenario (its road type)."""
    if key.road_type is None:
        return []
    extra = ['road.path="profile.csv"'] if key.road_type == 'csv' else []
    return [f'road.type="{key.road_type}"'] + extra


@st.composite
def invalid_number(draw, key: Key):
    """A value outside the key's valid range, non-finite, huge, tiny or of
    the wrong type."""
    m = key.meta
    wrong_type = [st.sampled_from(['text', True, {'a': 1}]),
                  st.just(1.0 if key.is_tuple else [1.0])]
    ranged = []
    if key.scalar is float:
        ranged.append(st.sampled_from([math.nan, math.inf, -math.inf]))
        ranged.append(st.tuples(st.floats(P.MAGNITUDE_MAX * 1.01, 1e300),
                                st.sampled_from([1.0, -1.0])).map(lambda t: t[0] * t[1]))
    else:
        ranged.append(st.floats(0.5, 100.0).filter(lambda x: x != int(x)))   # not an integer
    scale = st.floats(1e-12, 1e6)
    if 'gt' in m:
        ranged.append(scale.map(lambda d: m['gt'] - d))
        ranged.append(st.just(m['gt']))
    if 'ge' in m:
        ranged.append(scale.map(lambda d: m['ge'] - max(d, abs(m['ge']) * 1e-12)
                                ).filter(lambda v: v < m['ge']))
        if m['ge'] > 0:
            ranged.append(st.floats(1e-300, m['ge'] * 0.999))                # tiny
    for bound in ('le', 'lt'):
        if bound in m:
            ranged.append(scale.map(lambda d, b=m[bound]: b + max(d, abs(b) * 1e-12)
                                    ).filter(lambda v, b=m[bound]: v > b))
    if 'lt' in m:
        ranged.append(st.just(m['lt']))
    if draw(st.integers(0, 3)) == 0:
        return draw(st.one_of(wrong_type))
    value = draw(st.one_of(ranged))
    if key.scalar is int and math.isfinite(value) and value == int(value):
        value = int(value)
    return [value] if key.is_tuple else value


@st.composite
def invalid_override(draw):
    key = draw(st.sampled_from(SCHEMA))
    if key.scalar in (int, float):
        value = draw(invalid_number(key))
    elif 'choices' in key.meta:
        value = draw(st.one_of(st.text(max_size=8).filter(lambda t: t not in key.meta['choices']),
                               st.just(3)))
    elif key.scalar is bool:
        value = draw(st.sampled_from(['yes', 1, 0.0]))
    elif int in typing.get_args(key.scalar):   # a column's name or index
        value = draw(st.sampled_from([1.5, [1], {'a': 1}]))
    else:  # free strings
        value = draw(st.sampled_from([3, 1.5, True, [1]]))
    return key, value


def assert_input_error(err: InputError, key: Key, text: str) -> None:
    message = str(err)
    assert '\n' not in message
    assert message.startswith(f'--set {key.dotted}={text}: ')
    assert key.dotted.split('.')[-1] in message


@FAST
@given(invalid_override())
@example((Key('scenario.seed', int, False, {'ge': 0}, None), -5))
@example((Key('scenario.duration_s', float, False, {}, None), 1e300))
@example((Key('scenario.timestep_s', float, False, {}, None), 1e-300))
@example((Key('vehicle.body_mass_kg', float, False, {}, None), 10 ** 400))
@example((Key('damper.hydraulic.piston_valve.compression.port_area_m2', float, False, {},
             None), 1e-300))
@example((Key('damper.hydraulic.compression_chamber_length_m', float, False, {}, None), 1e-300))
@example((Key('damper.hydraulic.gas_volume_m3', float, False, {}, None), 5e-324))
def test_invalid_values_are_input_errors_naming_the_key(case):
    key, value = case
    text = toml(value)
    with pytest.raises(InputError) as info:
        load_scenario('bump_30kmh', overrides=context(key) + [f'{key.dotted}={text}'])
    assert_input_error(info.value, key, text)


@FAST
@given(st.sampled_from(SCHEMA), st.text(alphabet='abcdefghijklmnopqrstuvwxyz_', min_size=1,
                                         max_size=12))
def test_unknown_keys_are_input_errors(key, junk):
    dotted = f'{key.dotted}{junk}'
    assume(dotted not in {k.dotted for k in SCHEMA})
    with pytest.raises(InputError, match='unknown key'):
        load_scenario('bump_30kmh', overrides=context(key) + [f'{dotted}=1.0'])


def around(default: float, lo: float, hi: float):
    """Values within a factor of two of a default, inside [lo, hi]."""
    return st.floats(max(lo, default / 2), min(hi, default * 2)) if default > 0 else \
        st.floats(lo, hi)


@st.composite
def valid_scenario(draw):
    """A short road or rig scenario with values from the plausible ranges."""
    road = draw(st.sampled_from(['flat', 'iso8608', 'bump', 'pothole', 'step', 'sine',
                                 'chirp']))
    kind = draw(st.sampled_from(['road', 'road', 'rig']))
    mode = draw(st.sampled_from(['dssa', 'passive', 'soft', 'hard', 'linear', 'piecewise']))
    sets = [f'scenario.kind="{kind}"', f'road.type="{road}"', f'damper.mode="{mode}"',
            f'scenario.duration_s={draw(st.floats(0.05, 0.4))!r}',
            f'scenario.seed={draw(st.integers(0, 2 ** 63 - 1))}',
            f'output.sample_hz={draw(st.floats(50.0, 4000.0))!r}',
            f'road.speed_mps={draw(st.floats(0.5, 40.0))!r}']
    vehicle = VehicleParams()
    for name in draw(st.lists(st.sampled_from(
            [f.name for f in dataclasses.fields(VehicleParams)]), max_size=4, unique=True)):
        lo, hi = VehicleParams.__dataclass_fields__[name].metadata['plausible']
        sets.append(f'vehicle.{name}={draw(around(getattr(vehicle, name), lo, hi))!r}')
    if road in ('bump', 'step'):
        sets.append(f'road.height_m={draw(st.floats(-0.08, 0.08))!r}')
        sets.append('road.start_m=0.5')
    if road == 'pothole':
        sets.append(f'road.depth_m={draw(st.floats(0.005, 0.08))!r}')
        sets.append('road.start_m=0.5')
    return sets


def run_or_stop(sets):
    from dssa_mujoco.analysis.metrics import road_metrics
    from dssa_mujoco.vehicles.kinds import simulate
    scn, _ = load_scenario('flat', overrides=sets)
    rec = simulate(scn)
    if rec.complete:
        m = road_metrics(rec, scn)
        assert m['complete'] is True and math.isfinite(m['body_acc_rms_mps2'])
    else:
        assert isinstance(rec.failure, SimulationError) and rec.failure.reason
        assert rec.error.startswith('simulation stopped at t = ')


@RUNS
@given(valid_scenario())
def test_valid_scenarios_run_or_stop_with_a_reason(sets):
    run_or_stop(sets)


# Keys of the hydraulic geometry with a physical lower bound (an area, a length, a
# volume, a flow): the smallest valid values give a run or a clean input error.
FLOOR_KEYS = [k for k in SCHEMA if k.dotted.startswith('damper.hydraulic.')
              and k.meta.get('ge', 0.0) > 0.0 and k.dotted.endswith(('_m2', '_m', '_m3', '_m3ps'))]


def test_the_hydraulic_geometry_has_physical_lower_bounds():
    from dssa_mujoco.damper import damper_params as D
    floors = {k.dotted: k.meta['ge'] for k in FLOOR_KEYS}
    assert floors['damper.hydraulic.piston_valve.compression.port_area_m2'] == D.AREA_MIN_M2
    assert floors['damper.hydraulic.rod_diameter_m'] == D.LENGTH_MIN_M
    assert floors['damper.hydraulic.gas_volume_m3'] == D.VOLUME_MIN_M3
    assert all(k.endswith('_m3ps') or k in floors for k in (
        f'damper.hydraulic.{v}.{a}.port_area_m2' for v in ('piston_valve', 'body_valve')
        for a in ('rebound', 'compression')))


@RUNS
@given(st.sampled_from(FLOOR_KEYS), st.floats(1.0, 100.0), st.sampled_from(['dssa', 'passive']))
def test_the_smallest_valid_geometry_runs_or_is_an_input_error(key, factor, mode):
    """A tiny area, length or volume at (or just above) its lower bound: a valid
    run, a run stopped with its reason, or an input error of one line that
    names a key, never another exception."""
    value = key.meta['ge'] * factor
    sets = [f'damper.mode="{mode}"', 'road.type="bump"', 'road.start_m=0.2',
            'scenario.duration_s=0.1', f'{key.dotted}={value!r}']
    try:
        run_or_stop(sets)
    except InputError as e:
        message = str(e)
        assert '\n' not in message and 'damper.' in message


# --- through the command line: exit status and stderr, never a traceback ----------

def dssa(*args, cwd):
    return subprocess.run([sys.executable, '-m', 'dssa_mujoco', *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize('override', [
    'scenario.seed=-5', 'scenario.duration_s=1e300', 'scenario.duration_s=-1',
    'vehicle.body_mass_kg=nan', 'road.speed_mps=-inf', 'output.sample_hz=0',
    'damper.hydraulic.bulk_modulus_Pa="stiff"', 'dyno.cycles=1e3'])
def test_invalid_values_through_the_command_line(override, tmp_path):
    r = dssa('run', 'bump_30kmh', '--quiet', '--out', str(tmp_path / 'x'), '--set', override,
             cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith('error: '), r.stderr
    assert 'Traceback' not in r.stderr and override.split('=')[0] in lines[0]
    assert not (tmp_path / 'x').exists()


@pytest.mark.parametrize('sets', [
    ['scenario.kind="rig"', 'road.type="chirp"', 'damper.mode="piecewise"',
     'scenario.duration_s=0.3', 'scenario.seed=9223372036854775807'],
    ['road.type="step"', 'road.height_m=-0.08', 'road.start_m=0.5', 'road.speed_mps=30',
     'damper.mode="soft"', 'scenario.duration_s=0.4', 'output.sample_hz=100'],
])
@pytest.mark.slow
def test_valid_scenarios_through_the_command_line(sets, tmp_path):
    args = [a for s in sets for a in ('--set', s)]
    r = dssa('run', 'flat', '--quiet', '--out', str(tmp_path / 'r'), *args, cwd=tmp_path)
    assert 'Traceback' not in r.stderr
    assert r.returncode in (0, 1), r.stderr
    if r.returncode == 1:
        assert r.stderr.startswith('error: simulation stopped at t = ')
    m = json.loads((tmp_path / 'r' / 'metrics.json').read_text())
    assert m['complete'] is (r.returncode == 0)
