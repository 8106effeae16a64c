"""Parameter dataclasses from nested TOML tables, and back.

A parameter class is a frozen dataclass whose fields carry their unit in the
name and their admissible range in ``field(metadata=...)``::

    mass_kg: float = field(default=400.0, metadata=positive)

``load(cls, table, where=..., source=...)`` builds one from a dict, checking
every key and value; ``to_table(obj)`` gives the dict back with every default
filled in, and ``dumps_toml`` writes it.  Errors are ``InputError`` with one
line that names the file, the dotted key and the value.

The metadata of a numeric field holds two ranges:

* the valid range (``gt``, ``ge``, ``lt``, ``le``): outside it the value is an
  input error.  No float may exceed ``MAGNITUDE_MAX`` in size whatever its
  range says: nothing in a vehicle or a damper reaches 1e12 in SI units.
* the plausible range (``plausible = (low, high)``): what vehicles and
  dampers have.  Outside it the value is accepted with a note
  (``plausibility_notes``) that suggests the unit it was probably given in
  (``UNIT_SLIPS``, by the unit suffix of the key).

``bounds(...)`` builds such a dict.  A ``source`` may be a string or a
callable ``source(dotted_key) -> str`` naming where each key came from.

Inside ``with collecting() as found:`` a ``load`` reports every bad key and
value instead of the first: each error is recorded, the key takes its
default and the loading goes on (the checks across fields of a table with a
bad value are left out: they would judge a default; of a table without one,
the first that fails is reported: later ones often follow from it);
``found.check()`` raises them together (``InputErrors``).
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import difflib
import functools
import math
import types
import typing
from typing import Any

import numpy as np

from .errors import InputError, InputErrors

positive = {'gt': 0.0}
non_negative = {'ge': 0.0}

MAGNITUDE_MAX = 1e12

# Unit suffix of a key -> (the unit, the units a person may have typed the
# value in instead with the factor that converts them to the key's unit).
UNIT_SLIPS = {
    '_mps': ('m/s', (('km/h', 1 / 3.6),)),
    '_m': ('m', (('mm', 1e-3), ('cm', 1e-2))),
    '_kg': ('kg', (('g', 1e-3), ('t', 1e3))),
    '_N_per_m': ('N/m', (('N/mm', 1e3),)),
    '_Ns_per_m': ('N s/m', (('N s/mm', 1e3),)),
    '_Pa': ('Pa', (('bar', 1e5), ('MPa', 1e6), ('kPa', 1e3))),
    '_s': ('s', (('ms', 1e-3),)),
    '_m2': ('m^2', (('mm^2', 1e-6), ('cm^2', 1e-4))),
    '_m3': ('m^3', (('cm^3', 1e-6), ('l', 1e-3))),
    '_m3ps': ('m^3/s', (('l/s', 1e-3), ('l/min', 1e-3 / 60))),
}


def bounds(*, plausible: tuple[float, float] | None = None, **limits) -> dict:
    """Field metadata: the valid range (``gt``, ``ge``, ``lt``, ``le``) and the
    plausible one, e.g. ``bounds(gt=0.0, le=1e5, plausible=(30.0, 5000.0))``."""
    unknown = set(limits) - {'gt', 'ge', 'lt', 'le'}
    if unknown:
        raise TypeError(f'unknown bounds {sorted(unknown)}')
    meta = dict(limits)
    if plausible is not None:
        meta['plausible'] = (float(plausible[0]), float(plausible[1]))
    return meta


class Found:
    """The input errors found while ``collecting``, each once, in order."""

    def __init__(self):
        self.errors: list[str] = []

    def add(self, error) -> None:
        lines = error.errors if isinstance(error, InputErrors) else [str(error)]
        for line in lines:
            if line not in self.errors:
                self.errors.append(line)

    def __len__(self) -> int:
        return len(self.errors)

    def check(self) -> None:
        """Raise what was found: one ``InputError``, or ``InputErrors``."""
        if len(self.errors) == 1:
            raise InputError(self.errors[0])
        if self.errors:
            raise InputErrors(self.errors)


_FOUND: contextvars.ContextVar[Found | None] = contextvars.ContextVar('found', default=None)


@contextlib.contextmanager
def collecting():
    """Collect the input errors of every ``load`` inside (see the module)."""
    found = Found()
    token = _FOUND.set(found)
    try:
        yield found
    finally:
        _FOUND.reset(token)


def report(error: InputError, found: Found | None = None) -> None:
    """Record ``error`` while collecting; raise it otherwise."""
    found = found if found is not None else _FOUND.get()
    if found is None:
        raise error
    found.add(error)


def source_for(source, key: str) -> str:
    """The name of where ``key`` came from (``source`` a string or a callable)."""
    return source(key) if callable(source) else source


@functools.cache
def _type_hints(cls) -> dict:
    return typing.get_type_hints(cls)


def _type_of(cls, name: str):
    return _type_hints(cls)[name]


def key_of(f: dataclasses.Field) -> str:
    """The TOML key of a field (``metadata={'key': ...}`` renames, e.g. 'class')."""
    return f.metadata.get('key', f.name)


def _where(where: str, key: str) -> str:
    return f'{where}.{key}' if where else key


def _check_range(value, meta: dict, key: str, source) -> None:
    checks = (('gt', lambda v, b: v > b, '> {:g}'), ('ge', lambda v, b: v >= b, '>= {:g}'),
              ('lt', lambda v, b: v < b, '< {:g}'), ('le', lambda v, b: v <= b, '<= {:g}'))
    for name, ok, text in checks:
        if name in meta and not ok(value, meta[name]):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be '
                             f'{text.format(meta[name])}{_slip_hint(key, value, meta, "")}')
    if isinstance(value, float) and abs(value) > MAGNITUDE_MAX:
        raise InputError(f'{source_for(source, key)}: {key} = {value!r} is beyond any '
                         f'vehicle (|value| <= {MAGNITUDE_MAX:g} in SI units)')
    if 'choices' in meta and value not in meta['choices']:
        raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be one of '
                         f'{", ".join(map(repr, meta["choices"]))}')


def _coerce(value, tp, key: str, source):
    # where the value came from is named only in an error: finding it costs
    # a search of the scenario's layers for every key
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be a number')
        try:
            value = float(value)
        except OverflowError:
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} is too large') from None
        if not math.isfinite(value):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be finite')
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be an integer')
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be true or false')
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be a string')
        return value
    if origin in (typing.Union, types.UnionType):     # e.g. ``int | str``: the first that fits
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        for option in options:
            try:
                return _coerce(value, option, key, source)
            except InputError:
                continue
        words = {int: 'an integer', float: 'a number', str: 'a string', bool: 'true or false'}
        raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be '
                         f'{" or ".join(words.get(o, o.__name__) for o in options)}')
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(f'{source_for(source, key)}: {key} = {value!r} must be a list')
        (item,) = {a for a in typing.get_args(tp) if a is not Ellipsis}
        return tuple(_coerce(v, item, f'{key}[{i}]', source) for i, v in enumerate(value))
    raise TypeError(f'unsupported parameter type {tp!r} for {key}')


def unknown_key_error(key: str, valid, where: str, source) -> InputError:
    close = difflib.get_close_matches(key, list(valid), n=3, cutoff=0.5)
    hint = f' (closest: {", ".join(_where(where, c) for c in close)})' if close else (
        f' (valid keys: {", ".join(_where(where, v) for v in valid)})')
    full = _where(where, key)
    return InputError(f'{source_for(source, full)}: unknown key {full!r}{hint}')


def load(cls, table: dict | None, *, where: str = '', source='input'):
    """Build the dataclass ``cls`` from a nested dict, validating everything.

    Missing keys take the field default; a field without default is required.
    After construction, ``obj.problems()`` (if defined) may return
    ``(key, message)`` pairs for checks that involve several fields.
    """
    if table is None:
        table = {}
    if not isinstance(table, dict):
        raise InputError(f'{source_for(source, where)}: {where or "top level"} = {table!r} '
                         'must be a table')
    table = dict(table)
    kwargs = {}
    found = _FOUND.get()
    before = len(found) if found is not None else 0
    fields = {key_of(f): f for f in dataclasses.fields(cls) if f.init}
    for key in list(table):
        if key not in fields:
            report(unknown_key_error(key, fields, where, source), found)
            del table[key]
    bad: set[str] = set()       # fields with an error (collecting)
    for name, f in fields.items():
        count = len(found) if found is not None else 0
        try:
            _load_field(cls, f, name, table, kwargs, fields, where, source, bad)
            if found is not None and len(found) > count:
                bad.add(f.name)
        except InputError as e:
            has_default = (f.default is not dataclasses.MISSING
                           or f.default_factory is not dataclasses.MISSING)
            if found is None or not has_default:
                raise
            found.add(e)                # the key keeps its default; on to the next
            kwargs.pop(f.name, None)
            bad.add(f.name)
    obj = cls(**kwargs)
    if found is not None and len(found) > before:
        return obj                      # its checks across fields would judge defaults
    problems = getattr(obj, 'problems', None)
    # The first check across fields that fails: the later ones of the same
    # table often fail because of it.
    for name, message in (problems() if problems is not None else ()):
        key = _where(where, name)
        notes = plausibility_notes(obj, where)    # often the cause: a unit slip
        hint = f' (note: {"; ".join(notes)})' if notes else ''
        report(InputError(f'{source_for(source, key)}: {key}: {message}{hint}'), found)
        break
    return obj


def _load_field(cls, f, name, table, kwargs, fields, where, source, bad=()) -> None:
    """One field of ``load``: its value from ``table`` into ``kwargs`` (left
    out: the field's default); ``bad``: the fields already found bad."""
    tp = _type_of(cls, f.name)
    key = _where(where, name)
    if 'overrides' in f.metadata:
        # A table of optional overrides of another field's table: kept as
        # given, checked by loading that field's values with it merged in.
        sub = table.get(name, {})
        if not isinstance(sub, dict):
            raise InputError(f'{source_for(source, key)}: {key} must be a table, got {sub!r}')
        base = fields[f.metadata['overrides']]
        if base.name in kwargs and base.name not in bad:    # its errors: reported once
            load(_type_of(cls, base.name), merge(to_table(kwargs[base.name]), sub),
                 where=key, source=source)
        kwargs[f.name] = merge({}, sub)
        return
    if dataclasses.is_dataclass(tp):
        sub = table.get(name, {})
        if not isinstance(sub, dict):
            raise InputError(f'{source_for(source, key)}: {key} = {sub!r} must be a table')
        # The field's own default (e.g. a suction valve's values) is the
        # base that the table's keys override, not the class defaults.
        if f.default_factory is not dataclasses.MISSING:
            sub = merge(to_table(f.default_factory()), sub)
        kwargs[f.name] = load(tp, sub, where=key, source=source)
        return
    if name not in table:
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise InputError(f'{source_for(source, key)}: missing key {key!r}')
        return
    value = _coerce(table[name], tp, key, source)
    if isinstance(value, tuple):
        for i, item in enumerate(value):
            _check_range(item, f.metadata, f'{key}[{i}]', source)
    else:
        _check_range(value, f.metadata, key, source)
    kwargs[f.name] = value


def _unit(key: str) -> tuple[str, tuple[tuple[str, float], ...]]:
    """The unit of a key from its suffix, and the likely slips of it."""
    suffixes = [s for s in UNIT_SLIPS if key.endswith(s)]
    return UNIT_SLIPS[max(suffixes, key=len)] if suffixes else ('', ())


def plausibility_notes(obj, where: str = '') -> list[str]:
    """One line per value of ``obj`` (a parameter dataclass, walked into its
    sub-tables) outside its field's plausible range, with the unit the value
    was probably given in when converting from that unit lands in the range."""
    notes = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        key = _where(where, key_of(f))
        if dataclasses.is_dataclass(value):
            notes.extend(plausibility_notes(value, key))
            continue
        if 'plausible' not in f.metadata or isinstance(value, (bool, str)):
            continue
        lo, hi = f.metadata['plausible']
        for i, v in enumerate(value if isinstance(value, tuple) else (value,)):
            if lo <= v <= hi:
                continue
            name = f'{key}[{i}]' if isinstance(value, tuple) else key
            notes.append(f'{name} = {v:g} is {"above" if v > hi else "below"} the usual '
                         f'{lo:g} to {hi:g} {_unit(key)[0]}'
                         f'{_slip_hint(key, v, f.metadata, "; check its unit")}')
    return notes


def _slip_hint(key: str, value, meta: dict, otherwise: str) -> str:
    """'; if it was given in mm, that is 0.08 m' when converting ``value``
    from a likely wrong unit lands in the field's plausible range."""
    if 'plausible' not in meta or isinstance(value, bool) or not isinstance(value, (int, float)):
        return otherwise
    lo, hi = meta['plausible']
    unit, slips = _unit(key)
    for name, factor in slips:
        if lo <= value * factor <= hi:
            return f'; if it was given in {name}, that is {value * factor:.4g} {unit}'
    return otherwise


def to_table(obj) -> dict:
    """The dataclass as a nested dict of TOML-ready values."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out[key_of(f)] = to_table(value)
        elif isinstance(value, tuple):
            out[key_of(f)] = list(value)
        elif isinstance(value, dict):
            out[key_of(f)] = {k: to_table(v) if dataclasses.is_dataclass(v) else v
                              for k, v in merge({}, value).items()}
        else:
            out[key_of(f)] = value
    return out


def numeric_leaves(obj, prefix: str = '', skip=()):
    """(dotted key, values, field metadata) of every number and tuple of
    numbers of a parameter object, in declaration order, sub-tables
    included; ``skip``: top-level keys to leave out.  The order of the C
    core's parameter vector (``damper.damper_keys``)."""
    hints = _type_hints(type(obj))
    for f in dataclasses.fields(obj):
        key, tp = key_of(f), hints[f.name]
        value = getattr(obj, f.name)
        if not prefix and key in skip:
            continue
        if dataclasses.is_dataclass(tp):
            yield from numeric_leaves(value, f'{prefix}{key}.')
        elif typing.get_origin(tp) is tuple:
            yield f'{prefix}{key}', tuple(value), f.metadata
        elif tp is float:
            yield f'{prefix}{key}', (value,), f.metadata
        else:
            raise TypeError(f'{prefix}{key}: not a number, {tp!r}')


def valid_keys(cls, prefix: str = '') -> list[str]:
    """Every dotted leaf key of a parameter class."""
    return list(_valid_keys(cls, prefix))


@functools.lru_cache(maxsize=None)
def _valid_keys(cls, prefix: str) -> tuple[str, ...]:
    # a class's keys never change: every variant of a sweep asks for the same ones
    keys = []
    names = {key_of(f): f.name for f in dataclasses.fields(cls)}
    for f in dataclasses.fields(cls):
        tp = _type_of(cls, f.name)
        key = _where(prefix, key_of(f))
        if 'overrides' in f.metadata:     # the keys of the table it overrides
            tp = _type_of(cls, names[f.metadata['overrides']])
        keys.extend(_valid_keys(tp, key) if dataclasses.is_dataclass(tp) else [key])
    return tuple(keys)


def plain(value, *, nonfinite_as_none: bool = False):
    """``value`` with NumPy scalars made Python ones, through nested dicts,
    lists and tuples (for TOML and JSON); with ``nonfinite_as_none``, NaN
    and infinities become None (JSON's null)."""
    if isinstance(value, dict):
        return {k: plain(v, nonfinite_as_none=nonfinite_as_none) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v, nonfinite_as_none=nonfinite_as_none) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return None if nonfinite_as_none and not math.isfinite(value) else float(value)
    return value


def _toml_value(value) -> str:
    if hasattr(value, 'dtype') and getattr(value, 'shape', None) == ():
        value = value.item()     # a NumPy scalar: its plain Python value
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ('nan' if math.isnan(value) else
                                                         ('inf' if value > 0 else '-inf'))
    if isinstance(value, str):
        escaped = value.replace('\\', '\\\\').replace('"', '\\"').replace('\n', '\\n')
        return f'"{escaped}"'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_toml_value(v) for v in value) + ']'
    raise TypeError(f'cannot write {value!r} as TOML')


def dumps_toml(table: dict, header: str = '') -> str:
    """Write a nested dict as TOML: scalars first, then sub-tables."""
    lines = []
    if header:
        lines.extend(f'# {line}' if line else '#' for line in header.splitlines())
        lines.append('')

    def emit(t: dict, prefix: str):
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)}
        if prefix and (scalars or not t):
            lines.append(f'[{prefix}]')
        for k, v in scalars.items():
            lines.append(f'{k} = {_toml_value(v)}')
        if prefix and scalars:
            lines.append('')
        for k, v in t.items():
            if isinstance(v, dict):
                emit(v, _where(prefix, k))

    emit(table, '')
    return '\n'.join(lines).rstrip() + '\n'


def parse_value(text: str) -> Any:
    """A command-line value as TOML; a bare word stays a string."""
    import tomllib
    try:
        return tomllib.loads(f'v = {text}')['v']
    except tomllib.TOMLDecodeError:
        return text


def is_path_key(key: str) -> bool:
    """Whether a dotted key holds a file path (``road.path``,
    ``damper.table.path``, ``*_path``, ``*_file``, ``vehicle.mjcf``)."""
    leaf = key.rsplit('.', 1)[-1]
    return leaf in ('path', 'file', 'mjcf') or leaf.endswith(('_path', '_file'))


def absolute_path(key: str, value, base) -> Any:
    """``value`` of ``key`` with a relative file path made absolute against
    the folder ``base``; any other value unchanged."""
    from pathlib import Path
    if not is_path_key(key) or not isinstance(value, str) or not value:
        return value
    path = Path(value).expanduser()
    return value if path.is_absolute() else str(Path(base).resolve() / path)


def absolute_paths(table: dict, base, prefix: str = '') -> dict:
    """``table`` with every relative file path (``is_path_key``) made
    absolute against ``base``: for a fragment whose paths are relative to
    its own folder, merged over a scenario from elsewhere."""
    out = {}
    for k, v in table.items():
        key = _where(prefix, k)
        out[k] = (absolute_paths(v, base, key) if isinstance(v, dict)
                  else absolute_path(key, v, base))
    return out


def set_dotted(table: dict, key: str, value, source: str) -> None:
    """Set ``a.b.c = value`` in a nested dict, creating tables on the way."""
    parts = key.split('.')
    if not all(parts):
        raise InputError(f'{source}: bad key {key!r}')
    node = table
    for part in parts[:-1]:
        nxt = node.setdefault(part, {})
        if not isinstance(nxt, dict):
            raise InputError(f'{source}: {key!r}: {part!r} is a value, not a table')
        node = nxt
    node[parts[-1]] = value


def without_dotted(table: dict, key: str) -> dict:
    """``table`` without the dotted ``key`` (the tables on its way copied,
    ``table`` itself unchanged)."""
    head, _, rest = key.partition('.')
    if head not in table:
        return table
    out = dict(table)
    if not rest:
        del out[head]
    elif isinstance(out[head], dict):
        out[head] = without_dotted(out[head], rest)
    return out


def merge(base: dict, over: dict) -> dict:
    """Deep merge of nested dicts; values of ``over`` win."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out
