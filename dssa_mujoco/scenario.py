"""Scenario files: TOML -> validated parameters.

A scenario is the bundled name or path of a TOML file with the tables of the
interface document (``[scenario]``, ``[road]``, ``[vehicle]``, ``[damper]``,
``[output]``).  ``load_scenario`` merges ``--params`` files over it, in
order, then every ``--set`` override, and validates the result once: the
order of the overrides does not matter, and an error names the layer that set
the offending key (``Origins``); every bad key and value is reported at
once (``params.collecting``), one line each.  A layer that changes ``road.type`` drops the
keys only the old road type had (a note says which); the new type's other
keys take their defaults.  A valid scenario with values far outside what
vehicles have loads with a note per value (``params.plausibility_notes``).
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import params as P
from .damper.damper_params import DamperParams
from .damper.dyno import DynoParams
from .errors import InputError
from .resources import scenarios_dir
from .vehicles.roads import ROAD_TYPES, SPEED_KEYS, Profile, load_road, profile, replace_speed
from .vehicles.vehicle import VehicleParams

KINDS = ('road', 'rig', 'dyno', 'full_car')
SEED_MAX = 2 ** 63 - 1
MODEL_OF_KIND = {'road': 'quarter_car', 'rig': 'absorber_rig', 'dyno': 'damper_dyno',
                 'full_car': 'full_car'}


@dataclass(frozen=True)
class ScenarioInfo:
    name: str = 'scenario'
    description: str = ''
    kind: str = field(default='road', metadata={'choices': KINDS})
    # Up to a year of simulated time; what fits on disk is the outputs' concern.
    duration_s: float = field(default=10.0, metadata=P.bounds(gt=0.0, le=3.2e7))
    # 1 ms: every metric of every bundled scenario within 1 % of a 10x finer
    # step (`dssa validate`, docs/quarter_car.md).
    timestep_s: float = field(default=0.001, metadata=P.bounds(ge=1e-6, le=0.005))
    # NumPy's generators take seeds >= 0.
    seed: int = field(default=1, metadata=P.bounds(ge=0, le=SEED_MAX))

    def problems(self):
        if self.duration_s < 2 * self.timestep_s:
            yield 'duration_s', (f'{self.duration_s!r} must be at least two steps '
                                 f'(timestep_s = {self.timestep_s!r})')


@dataclass(frozen=True)
class OutputParams:
    # Samples per second in timeseries.csv: every physics step up to this rate.
    sample_hz: float = field(default=2000.0, metadata=P.bounds(ge=1.0, le=1e6))
    # timeseries.csv, or timeseries.parquet (needs the parquet extra: pyarrow).
    format: str = field(default='csv', metadata={'choices': ('csv', 'parquet')})
    video: bool = False
    fps: int = field(default=30, metadata=P.bounds(gt=0, le=240))
    size: str = '960x540'

    def problems(self):
        try:
            w, h = (int(v) for v in self.size.lower().split('x'))
            assert 16 <= w <= 7680 and 16 <= h <= 4320
        except (ValueError, AssertionError):
            yield 'size', (f'{self.size!r} must be WIDTHxHEIGHT, from 16x16 to 7680x4320, '
                           'e.g. "960x540"')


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


def _section(table: dict, name: str, source) -> dict:
    value = table.get(name, {})
    if not isinstance(value, dict):
        raise InputError(f'{P.source_for(source, name)}: {name} = {value!r} must be a table')
    return value


def build(table: dict, source, base_dir: Path | None = None,
          default_name: str = 'scenario') -> Scenario:
    """Validate a complete scenario table.

    ``source`` names where the values came from: a string, or a callable
    giving it per dotted key (``Origins``).
    """
    if isinstance(table.get('scenario'), dict) and table['scenario'].get('kind') == 'full_car':
        from .vehicles.full_car_params import build_scenario
        return build_scenario(table, source, base_dir, default_name)
    for key in table:
        if key not in SECTIONS:
            P.report(P.unknown_key_error(key, SECTIONS, '', source))
    info = dict(_section(table, 'scenario', source))
    info.setdefault('name', default_name)
    road = _section(table, 'road', source)
    kind = road.get('type', 'flat')
    if kind not in ROAD_TYPES:
        raise InputError(f'{P.source_for(source, "road.type")}: road.type = {kind!r} must be '
                         f'one of {", ".join(map(repr, ROAD_TYPES))}')
    scn = Scenario(
        scenario=P.load(ScenarioInfo, info, where='scenario', source=source),
        road=load_road(road, source),
        vehicle=P.load(VehicleParams, _section(table, 'vehicle', source), where='vehicle',
                       source=source),
        damper=P.load(DamperParams, _section(table, 'damper', source), where='damper',
                      source=source),
        output=P.load(OutputParams, _section(table, 'output', source), where='output',
                      source=source),
        dyno=P.load(DynoParams, _section(table, 'dyno', source), where='dyno', source=source),
        base_dir=base_dir)
    info, out = scn.scenario, scn.output
    if info.kind != 'dyno' and info.duration_s < 2 * max(info.timestep_s, 1 / out.sample_hz):
        raise InputError(f'{P.source_for(source, "scenario.duration_s")}: scenario.duration_s = '
                         f'{info.duration_s!r} holds fewer than two output samples at '
                         f'output.sample_hz = {out.sample_hz!r}')
    return scn


def plausibility_notes(s: Scenario) -> list[str]:
    """Values of the sections a run of this kind uses that are far outside
    what vehicles have, one line each, naming the key and the likely unit."""
    sections = (('scenario', s.scenario), ('damper', s.damper), ('output', s.output))
    sections += ((('dyno', s.dyno),) if s.scenario.kind == 'dyno' else
                 (('road', s.road), ('vehicle', s.vehicle)))
    return [note for where, obj in sections for note in P.plausibility_notes(obj, where)]


class Origins:
    """Where each dotted key of a merged scenario came from.

    Called with a key, gives the layer that set it last; for a key no layer
    set (a check across several keys, a default), the last layer that set a
    key sharing the longest dotted prefix with it.  ``str()`` is the
    scenario file.
    """

    def __init__(self, default: str):
        self.default = default
        self._set: dict[str, tuple[int, str]] = {}   # key -> (order, source)
        self._count = 0

    def set(self, key: str, source: str) -> None:
        self._count += 1
        self._set[key] = (self._count, source)

    def record(self, table: dict, source: str, prefix: str = '') -> None:
        """Every leaf key of ``table`` as set by ``source``."""
        for k, v in table.items():
            key = f'{prefix}.{k}' if prefix else k
            if isinstance(v, dict) and v:
                self.record(v, source, key)
            else:
                self.set(key, source)

    def __call__(self, key: str) -> str:
        key = key.split('[', 1)[0]
        if key in self._set:
            return self._set[key][1]
        parts = key.split('.')

        def shared(k):
            n = 0
            for a, b in zip(parts, k.split('.')):
                if a != b:
                    break
                n += 1
            return n
        best = max(self._set.items(), key=lambda kv: (shared(kv[0]), kv[1][0]), default=None)
        return best[1][1] if best is not None and shared(best[0]) else self.default

    def __str__(self) -> str:
        return self.default


def merge_layer(table: dict, layer: dict, source: str, notes: list[str] | None = None) -> dict:
    """``layer`` merged over ``table``; a new ``road.type`` drops the keys only
    the old type had (with a note)."""
    road, new_road = table.get('road'), layer.get('road')
    if isinstance(road, dict) and isinstance(new_road, dict) and 'type' in new_road:
        old_type, new_type = road.get('type', 'flat'), new_road['type']
        if new_type != old_type and new_type in ROAD_TYPES:
            keep = set(P.valid_keys(ROAD_TYPES[new_type])) | set(SPEED_KEYS)
            dropped = [k for k in road if k not in keep]
            if dropped:
                table = dict(table, road={k: v for k, v in road.items() if k in keep})
                if notes is not None:
                    notes.append(f'{source}: road.type {old_type!r} -> {new_type!r} drops '
                                 + ', '.join(f'road.{k}' for k in dropped)
                                 + f' (keys a {new_type} road does not have)')
    road = table.get('road')
    if isinstance(road, dict) and isinstance(new_road, dict):
        table = dict(table, road=replace_speed(road, new_road))   # km/h or m/s: the later
    return P.merge(table, layer)


def _overrides_layer(overrides, damper_mode: str | None,
                     paths_from: Path | None = None) -> tuple[dict, list[tuple[str, str]]]:
    """The ``--set`` overrides (and ``--damper``) as one table, and their
    (key, source) pairs; relative file paths made absolute against
    ``paths_from`` when given."""
    layer, keys = {}, []
    for item in overrides:
        if '=' not in item:
            raise InputError(f'--set {item!r}: expected KEY=VALUE')
        key, value = item.split('=', 1)
        key = key.strip()
        source = f'--set {item}'
        value = P.parse_value(value.strip())
        if paths_from is not None:
            value = P.absolute_path(key, value, paths_from)
        P.set_dotted(layer, key, value, source)
        keys.append((key, source))
    if damper_mode is not None:
        P.set_dotted(layer, 'damper.mode', damper_mode, '--damper')
        keys.append(('damper.mode', f'--damper {damper_mode}'))
    return layer, keys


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


def load_scenario(ref: str, *, params_files=(), overrides=(), damper_mode: str | None = None,
                  notes: list[str] | None = None,
                  paths_from: Path | str | None = None) -> tuple[Scenario, dict]:
    """Load, merge and validate a scenario.

    Args:
      ref: bundled name or TOML path.
      params_files: TOML fragments merged over the scenario, in order.
      overrides: ``KEY=VALUE`` strings (values parsed as TOML), applied
        together after the fragments; a later one for the same key wins.
      damper_mode: shorthand for ``damper.mode=...``, applied with them.
      notes: if given, receives one line per note: dropped road keys and
        implausible values (``plausibility_notes``).
      paths_from: the folder relative file paths of the overrides are
        taken from (the command line's: the working directory); None: the
        scenario file's, as for the paths inside it.  Those of a params file
        are taken from its own folder.

    Returns:
      (the scenario, the merged raw table).
    """
    path = resolve_path(ref)
    base = path.resolve().parent
    origins = Origins(str(path))
    layers = [(str(path), read_toml(path))]
    layers += [(str(pf), P.absolute_paths(read_toml(Path(pf)), Path(pf).resolve().parent))
               for pf in params_files]
    over, set_keys = _overrides_layer(overrides, damper_mode, paths_from)
    pending: list[str] = []
    table: dict = {}
    for source, layer in layers:
        table = merge_layer(table, layer, source, pending)
        origins.record(layer, source)
    with P.collecting() as found:     # every error of the input, not only the first
        if over:
            type_source = next((src for k, src in set_keys if k == 'road.type'), '--set')
            table = merge_layer(table, over, type_source, pending)
            for key, source in set_keys:
                origins.set(key, source)
            for key, source in set_keys:
                try:
                    _check_override_key(table, key, source)
                except InputError as e:
                    found.add(e)
                    table = P.without_dotted(table, key)    # reported once, here
        try:
            scn = build(table, origins, base, path.stem)
        except InputError as e:     # one that stops the building, after those found
            found.add(e)
        found.check()
    if notes is not None:
        notes.extend(pending + plausibility_notes(scn))
    return scn, table


def _check_override_key(table: dict, key: str, source: str) -> None:
    """An override must name a leaf key; suggest the closest valid ones."""
    valid = set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(VehicleParams, 'vehicle')
                + P.valid_keys(DamperParams, 'damper') + P.valid_keys(OutputParams, 'output')
                + P.valid_keys(DynoParams, 'dyno'))
    road = table.get('road', {})
    road_type = road.get('type', 'flat') if isinstance(road, dict) else 'flat'
    types = ROAD_TYPES
    if table.get('scenario', {}).get('kind') == 'full_car':
        from .vehicles.full_car_params import valid_keys
        from .vehicles.roads import TWO_TRACK_ROAD_TYPES as types
        valid = (valid - set(P.valid_keys(VehicleParams, 'vehicle'))) | set(valid_keys())
    valid |= set(P.valid_keys(types.get(road_type, types['flat']), 'road')) | {'road.speed_kmh'}
    if key not in valid:
        close = difflib.get_close_matches(key, sorted(valid), n=3, cutoff=0.6)
        hint = f' (closest: {", ".join(close)})' if close else ''
        raise InputError(f'{source}: unknown key {key!r}{hint}')


def dumps(s: Scenario) -> str:
    """The resolved scenario as TOML, every default filled in."""
    return P.dumps_toml(s.to_table(), header='Resolved scenario: every key, defaults filled in.')
