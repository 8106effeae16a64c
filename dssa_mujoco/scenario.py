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
from pathlib import Path

from . import params as P
from .errors import InputError
from .resources import scenarios_dir
from .scenario_tables import OutputParams, Scenario, ScenarioInfo
from .vehicles import kinds
from .vehicles.roads import ROAD_TYPES, SPEED_KEYS, replace_speed

__all__ = ['OutputParams', 'Scenario', 'ScenarioInfo', 'build', 'load_scenario', 'bundled',
           'resolve_path', 'read_toml', 'dumps', 'plausibility_notes']


def build(table: dict, source, base_dir: Path | None = None,
          default_name: str = 'scenario') -> Scenario:
    """Validate a complete scenario table: its kind (``[scenario] kind``, a
    kind of ``vehicles.kinds``) reads the rest.

    ``source`` names where the values came from: a string, or a callable
    giving it per dotted key (``Origins``).
    """
    info = table.get('scenario', {})
    if not isinstance(info, dict):
        raise InputError(f'{P.source_for(source, "scenario")}: scenario = {info!r} must be a '
                         'table')
    kind = kinds.get(info.get('kind', 'road'), source)
    return kind.load(table, source, base_dir, default_name)


def plausibility_notes(s: Scenario) -> list[str]:
    """Values of the sections a run of this kind uses that are far outside
    what vehicles have, one line each, naming the key and the likely unit."""
    return [note for where, obj in kinds.kind_of(s).plausibility_sections(s)
            for note in P.plausibility_notes(obj, where)]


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
    info = table.get('scenario', {})
    kind = kinds.get(info.get('kind', 'road') if isinstance(info, dict) else 'road', source)
    valid = kind.valid_keys(table)
    road = table.get('road', {})
    road_type = road.get('type', 'flat') if isinstance(road, dict) else 'flat'
    types = kind.road_types
    if types:
        valid |= set(P.valid_keys(types.get(road_type, types['flat']), 'road')) | {
            'road.speed_kmh'}
    if key not in valid:
        close = difflib.get_close_matches(key, sorted(valid), n=3, cutoff=0.6)
        hint = f' (closest: {", ".join(close)})' if close else ''
        raise InputError(f'{source}: unknown key {key!r}{hint}')


def dumps(s: Scenario) -> str:
    """The resolved scenario as TOML, every default filled in."""
    return P.dumps_toml(s.to_table(), header='Resolved scenario: every key, defaults filled in.')
