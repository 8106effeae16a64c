"""Parameter dataclasses from nested TOML tables, and back.

A parameter class is a frozen dataclass whose fields carry their unit in the
name and their admissible range in ``field(metadata=...)``::

    mass_kg: float = field(default=400.0, metadata=positive)

``load(cls, table, where=..., source=...)`` builds one from a dict, checking
every key and value; ``to_table(obj)`` gives the dict back with every default
filled in, and ``dumps_toml`` writes it.  Errors are ``InputError`` with one
line that names the file, the dotted key and the value.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import typing
from typing import Any

from .errors import InputError

positive = {'gt': 0.0}
non_negative = {'ge': 0.0}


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


def _check_range(value, meta: dict, key: str, source: str) -> None:
    checks = (('gt', lambda v, b: v > b, '> {}'), ('ge', lambda v, b: v >= b, '>= {}'),
              ('lt', lambda v, b: v < b, '< {}'), ('le', lambda v, b: v <= b, '<= {}'))
    for name, ok, text in checks:
        if name in meta and not ok(value, meta[name]):
            raise InputError(f'{source}: {key} = {value!r} must be {text.format(meta[name])}')
    if 'choices' in meta and value not in meta['choices']:
        raise InputError(f'{source}: {key} = {value!r} must be one of '
                         f'{", ".join(map(repr, meta["choices"]))}')


def _coerce(value, tp, key: str, source: str):
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f'{source}: {key} = {value!r} must be a number')
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f'{source}: {key} = {value!r} must be finite')
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f'{source}: {key} = {value!r} must be an integer')
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f'{source}: {key} = {value!r} must be true or false')
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f'{source}: {key} = {value!r} must be a string')
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(f'{source}: {key} = {value!r} must be a list')
        (item,) = {a for a in typing.get_args(tp) if a is not Ellipsis}
        return tuple(_coerce(v, item, f'{key}[{i}]', source) for i, v in enumerate(value))
    raise TypeError(f'unsupported parameter type {tp!r} for {key}')


def unknown_key_error(key: str, valid, where: str, source: str) -> InputError:
    close = difflib.get_close_matches(key, list(valid), n=3, cutoff=0.5)
    hint = f' (closest: {", ".join(_where(where, c) for c in close)})' if close else (
        f' (valid keys: {", ".join(_where(where, v) for v in valid)})')
    return InputError(f'{source}: unknown key {_where(where, key)!r}{hint}')


def load(cls, table: dict | None, *, where: str = '', source: str = 'input'):
    """Build the dataclass ``cls`` from a nested dict, validating everything.

    Missing keys take the field default; a field without default is required.
    After construction, ``obj.problems()`` (if defined) may return
    ``(key, message)`` pairs for checks that involve several fields.
    """
    table = dict(table or {})
    if not isinstance(table, dict):
        raise InputError(f'{source}: {where or "top level"} must be a table')
    kwargs = {}
    fields = {key_of(f): f for f in dataclasses.fields(cls) if f.init}
    for key in table:
        if key not in fields:
            raise unknown_key_error(key, fields, where, source)
    for name, f in fields.items():
        tp = _type_of(cls, f.name)
        key = _where(where, name)
        if 'overrides' in f.metadata:
            # A table of optional overrides of another field's table: kept as
            # given, checked by loading that field's values with it merged in.
            sub = table.get(name, {})
            if not isinstance(sub, dict):
                raise InputError(f'{source}: {key} must be a table, got {sub!r}')
            base = fields[f.metadata['overrides']]
            load(_type_of(cls, base.name), merge(to_table(kwargs[base.name]), sub), where=key,
                 source=source)
            kwargs[f.name] = merge({}, sub)
            continue
        if dataclasses.is_dataclass(tp):
            sub = table.get(name, {})
            if not isinstance(sub, dict):
                raise InputError(f'{source}: {key} must be a table, got {sub!r}')
            # The field's own default (e.g. a suction valve's values) is the
            # base that the table's keys override, not the class defaults.
            if f.default_factory is not dataclasses.MISSING:
                sub = merge(to_table(f.default_factory()), sub)
            kwargs[f.name] = load(tp, sub, where=key, source=source)
            continue
        if name not in table:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise InputError(f'{source}: missing key {key!r}')
            continue
        value = _coerce(table[name], tp, key, source)
        if isinstance(value, tuple):
            for i, item in enumerate(value):
                _check_range(item, f.metadata, f'{key}[{i}]', source)
        else:
            _check_range(value, f.metadata, key, source)
        kwargs[f.name] = value
    obj = cls(**kwargs)
    problems = getattr(obj, 'problems', None)
    if problems is not None:
        for name, message in problems():
            raise InputError(f'{source}: {_where(where, name)}: {message}')
    return obj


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
            out[key_of(f)] = merge({}, value)
        else:
            out[key_of(f)] = value
    return out


def valid_keys(cls, prefix: str = '') -> list[str]:
    """Every dotted leaf key of a parameter class."""
    keys = []
    names = {key_of(f): f.name for f in dataclasses.fields(cls)}
    for f in dataclasses.fields(cls):
        tp = _type_of(cls, f.name)
        key = _where(prefix, key_of(f))
        if 'overrides' in f.metadata:     # the keys of the table it overrides
            tp = _type_of(cls, names[f.metadata['overrides']])
        keys.extend(valid_keys(tp, key) if dataclasses.is_dataclass(tp) else [key])
    return keys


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


def merge(base: dict, over: dict) -> dict:
    """Deep merge of nested dicts; values of ``over`` win."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out
