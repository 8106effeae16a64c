"""Scenario files: TOML -> validated parameters.

A scenario is the bundled name or path of a TOML file with the tables of the
interface document (``[scenario]``, ``[road]``, ``[vehicle]``, ``[damper]``,
``[output]``).  ``load_scenario`` merges ``--params`` files and ``--set``
overrides over it, in that order, and validates after each layer so that an
error names the layer it came from.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import params as P
from .damper_params import DamperParams
from .dyno import DynoParams
from .errors import InputError
from .resources import scenarios_dir
from .roads import ROAD_TYPES, Profile, load_road, profile
from .vehicle import VehicleParams

KINDS = ('road', 'rig', 'dyno', 'full_car')
MODEL_OF_KIND = {'road': 'quarter_car', 'rig': 'absorber_rig', 'dyno': 'damper_dyno',
                 'full_car': 'full_car'}


@dataclass(frozen=True)
class ScenarioInfo:
    name: str = 'scenario'
    description: str = ''
    kind: str = field(default='road', metadata={'choices': KINDS})
    duration_s: float = field(default=10.0, metadata=P.positive)
    # 1 ms: every metric of every bundled scenario within 1 % of a 10x finer
    # step (`dssa validate`, docs/quarter_car.md).
    timestep_s: float = field(default=0.001, metadata={'gt': 0.0, 'le': 0.005})
    seed: int = 1


@dataclass(frozen=True)
class OutputParams:
    # Samples per second in timeseries.csv: every physics step up to this rate.
    sample_hz: float = field(default=2000.0, metadata=P.positive)
    video: bool = False
    fps: int = field(default=30, metadata={'gt': 0, 'le': 240})
    size: str = '960x540'

    def problems(self):
        try:
            w, h = (int(v) for v in self.size.lower().split('x'))
            assert w > 0 and h > 0
        except (ValueError, AssertionError):
            yield 'size', f'{self.size!r} must be WIDTHxHEIGHT, e.g. "960x540"'


@dataclass(frozen=True)
class Scenario:
    scenario: ScenarioInfo
    road: object
    vehicle: VehicleParams
    damper: DamperParams
    output: OutputParams
    dyno: DynoParams = field(default_factory=DynoParams)
    base_dir: Path | None = None   # for relative paths inside the file
    # full car: {'front': DamperParams, 'rear': DamperParams} ([damper.front], [damper.rear])
    axle_dampers: dict = field(default_factory=dict)

    @property
    def model_name(self) -> str:
        return MODEL_OF_KIND[self.scenario.kind]

    def to_table(self) -> dict:
        t = {'scenario': P.to_table(self.scenario)}
        if self.scenario.kind == 'dyno':
            t['dyno'] = P.to_table(self.dyno)
        else:
            t['road'] = P.to_table(self.road)
            t['vehicle'] = P.to_table(self.vehicle)
        t['damper'] = P.to_table(self.damper)
        for axle, d in self.axle_dampers.items():
            t['damper'][axle] = P.to_table(d)
        t['output'] = P.to_table(self.output)
        return t

    def road_profile(self, duration_s: float | None = None) -> Profile:
        """The height under the tire (for the rig: the base motion), enveloped
        over the tire's contact patch when it has one."""
        contact = self.vehicle.tire_contact_length_m if self.scenario.kind == 'road' else 0.0
        return profile(self.road, seed=self.scenario.seed, base_dir=self.base_dir,
                       duration_s=self.scenario.duration_s if duration_s is None else duration_s,
                       contact_length_m=contact)

    def with_damper_mode(self, mode: str) -> 'Scenario':
        import dataclasses
        return dataclasses.replace(self, damper=dataclasses.replace(self.damper, mode=mode),
                                   axle_dampers={a: dataclasses.replace(d, mode=mode)
                                                 for a, d in self.axle_dampers.items()})


SECTIONS = ('scenario', 'road', 'vehicle', 'damper', 'output', 'dyno')


def build(table: dict, source: str, base_dir: Path | None = None,
          default_name: str = 'scenario') -> Scenario:
    """Validate a complete scenario table."""
    if isinstance(table.get('scenario'), dict) and table['scenario'].get('kind') == 'full_car':
        from .full_car_params import build_scenario
        return build_scenario(table, source, base_dir, default_name)
    for key in table:
        if key not in SECTIONS:
            raise P.unknown_key_error(key, SECTIONS, '', source)
    info = dict(table.get('scenario', {}))
    info.setdefault('name', default_name)
    road = table.get('road', {})
    if not isinstance(road, dict):
        raise InputError(f'{source}: road must be a table')
    return Scenario(
        scenario=P.load(ScenarioInfo, info, where='scenario', source=source),
        road=load_road(road, source),
        vehicle=P.load(VehicleParams, table.get('vehicle'), where='vehicle', source=source),
        damper=P.load(DamperParams, table.get('damper'), where='damper', source=source),
        output=P.load(OutputParams, table.get('output'), where='output', source=source),
        dyno=P.load(DynoParams, table.get('dyno'), where='dyno', source=source),
        base_dir=base_dir)


def bundled() -> dict[str, Path]:
    """Bundled scenarios by name."""
    return {p.stem: p for p in sorted(scenarios_dir().glob('*.toml'))}


def resolve_path(ref: str) -> Path:
    """A scenario path from a path or a bundled name."""
    path = Path(ref)
    if path.suffix == '.toml' or path.exists():
        if not path.is_file():
            raise InputError(f'{ref}: no such scenario file')
        return path
    names = bundled()
    if ref in names:
        return names[ref]
    close = difflib.get_close_matches(ref, list(names), n=3, cutoff=0.4)
    hint = f'; closest: {", ".join(close)}' if close else ''
    raise InputError(f'{ref}: not a scenario file nor a bundled scenario '
                     f'(`dssa scenarios` lists them{hint})')


def read_toml(path: Path) -> dict:
    try:
        with open(path, 'rb') as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f'{path}: TOML syntax: {e}') from None
    except OSError as e:
        raise InputError(f'{path}: {e.strerror}') from None


def load_scenario(ref: str, *, params_files=(), overrides=(), damper_mode: str | None = None
                  ) -> tuple[Scenario, dict]:
    """Load, merge and validate a scenario.

    Args:
      ref: bundled name or TOML path.
      params_files: TOML fragments merged over the scenario, in order.
      overrides: ``KEY=VALUE`` strings (values parsed as TOML), applied last.
      damper_mode: shorthand for ``damper.mode=...``.

    Returns:
      (the scenario, the merged raw table).
    """
    path = resolve_path(ref)
    base = path.resolve().parent
    table = read_toml(path)
    build(table, str(path), base, path.stem)
    for pf in params_files:
        table = P.merge(table, read_toml(Path(pf)))
        build(table, str(pf), base, path.stem)
    for item in overrides:
        if '=' not in item:
            raise InputError(f'--set {item!r}: expected KEY=VALUE')
        key, value = item.split('=', 1)
        key = key.strip()
        P.set_dotted(table, key, P.parse_value(value.strip()), f'--set {item}')
        _check_override_key(table, key, item)
        build(table, f'--set {item}', base, path.stem)
    if damper_mode is not None:
        P.set_dotted(table, 'damper.mode', damper_mode, '--damper')
        build(table, f'--damper {damper_mode}', base, path.stem)
    return build(table, str(path), base, path.stem), table


def _check_override_key(table: dict, key: str, item: str) -> None:
    """An override must name a leaf key; suggest the closest valid ones."""
    valid = set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(VehicleParams, 'vehicle')
                + P.valid_keys(DamperParams, 'damper') + P.valid_keys(OutputParams, 'output')
                + P.valid_keys(DynoParams, 'dyno'))
    road_type = table.get('road', {}).get('type', 'flat')
    types = ROAD_TYPES
    if table.get('scenario', {}).get('kind') == 'full_car':
        from .full_car_params import valid_keys
        from .roads import TWO_TRACK_ROAD_TYPES as types
        valid = (valid - set(P.valid_keys(VehicleParams, 'vehicle'))) | set(valid_keys())
    valid |= set(P.valid_keys(types.get(road_type, types['flat']), 'road'))
    if key not in valid:
        close = difflib.get_close_matches(key, sorted(valid), n=3, cutoff=0.6)
        hint = f' (closest: {", ".join(close)})' if close else ''
        raise InputError(f'--set {item}: unknown key {key!r}{hint}')


def dumps(s: Scenario) -> str:
    """The resolved scenario as TOML, every default filled in."""
    return P.dumps_toml(s.to_table(), header='Resolved scenario: every key, defaults filled in.')
