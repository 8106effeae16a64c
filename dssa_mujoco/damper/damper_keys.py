"""The ``[damper]`` table as the C core's parameter vector.

The compiled core (``_native/dssa_params.c``, the engine plugin's
configuration) knows the damper's numeric keys by their place in a vector,
in the order the parameter classes declare them: every numeric leaf of
``DamperParams`` (the mode, ``passive`` and ``table`` aside), then
``passive.*``, a copy of the ``hydraulic`` keys that overrides them for the
passive mode.  ``tools/gen_damper_keys.py`` writes that order, with the
defaults and valid ranges, into ``_native/dssa_keys.h``.
"""

from __future__ import annotations

import dataclasses
import functools
import typing

import numpy as np

from ..params import numeric_leaves, to_table
from .damper_params import DamperParams, HydraulicParams

SKIP = ('mode', 'passive', 'table', 'data_velocity_range_mps')   # not numbers of the core


@dataclasses.dataclass(frozen=True)
class Key:
    """A numeric key: dotted name, first index in the vector, number of values,
    defaults and field metadata (the valid range)."""

    name: str
    index: int
    count: int
    defaults: tuple[float, ...]
    meta: typing.Mapping


@functools.cache
def keys() -> tuple[Key, ...]:
    """Every key of the vector, in order."""
    out, index = [], 0
    leaves = list(numeric_leaves(DamperParams(), skip=SKIP))
    leaves += [(f'passive.{k}', d, m) for k, d, m in numeric_leaves(HydraulicParams())]
    for name, defaults, meta in leaves:
        out.append(Key(name, index, len(defaults), defaults, meta))
        index += len(defaults)
    return tuple(out)


def size() -> int:
    last = keys()[-1]
    return last.index + last.count


def _flat(table: dict, prefix: str = ''):
    for k, v in table.items():
        if isinstance(v, dict):
            yield from _flat(v, f'{prefix}{k}.')
        else:
            yield f'{prefix}{k}', v


def vector(p: DamperParams) -> tuple[np.ndarray, np.ndarray]:
    """(values, given) of a damper's parameters; ``given`` marks the passive
    overrides that are set (the others take the hydraulic values)."""
    values = np.zeros(size())
    given = np.zeros(size(), dtype=np.uint8)
    table = dict(_flat(to_table(p)))
    passive = {f'passive.{k}': v for k, v in _flat(p.passive)}
    for key in keys():
        if key.name.startswith('passive.'):
            value = passive.get(key.name, table['hydraulic.' + key.name[len('passive.'):]])
            given[key.index:key.index + key.count] = key.name in passive
        else:
            value = table[key.name]
        values[key.index:key.index + key.count] = value
    return values, given


def config(p: DamperParams) -> dict[str, str]:
    """The engine plugin's configuration of a damper: every numeric key that
    differs from its default, as text that reads back exactly (``repr``)."""
    values, given = vector(p)
    out = {'mode': p.mode}
    for key in keys():
        v = values[key.index:key.index + key.count]
        if key.name.startswith('passive.') and not given[key.index]:
            continue
        if tuple(v) != key.defaults or key.name.startswith('passive.'):
            out[key.name] = ' '.join(repr(float(x)) for x in v)
    return out


def from_config(config: dict[str, str], source: str) -> DamperParams:
    """The damper parameters of an engine-plugin configuration (``config``'s
    inverse; the table mode's points are not part of ``DamperParams``)."""
    from ..params import load
    table: dict = {'mode': config.get('mode', 'dssa')}
    if table['mode'] == 'table':   # its points are in the configuration, maybe no file
        table['table'] = {'path': config.get('table.path', '(the points in the model)')}
    for key in keys():
        if key.name not in config:
            continue
        values = [float(v) for v in config[key.name].replace(',', ' ').split()]
        node = table
        *path, leaf = key.name.split('.')
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = tuple(values) if key.count > 1 else values[0]
    return load(DamperParams, table, where='damper', source=source)
