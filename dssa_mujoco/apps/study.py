"""The study file of ``dssa optimize``: what to vary, what to optimise, what to respect.

    [study]
    name = "soft_zone"
    scenario = "iso8608_C_60kmh"       # bundled name or path (relative to this file)
    # scenarios = [{scenario = "iso8608_C_60kmh", weight = 2.0}, {scenario = "bump_30kmh"}]
    budget = 40                        # evaluations
    seed = 1
    algorithm = "nsga2"                # optional: "tpe", "nsga2", "random"

    [study.set]                        # fixed overrides, as --set
    "damper.mode" = "dssa"

    [[variable]]
    key = "damper.hydraulic.orifice.width_m"     # or keys = [...]: several tied to one value
    low = 0.5e-3
    high = 4e-3
    log = true                                   # optional
    # choices = [...]                            # instead of low and high

    [[objective]]
    metric = "body_acc_wk_rms_mps2"
    goal = "min"

    [[constraint]]
    metric = "damper_stroke_max_m"
    max = 0.05                                   # and/or min

With several scenarios, an objective is the weighted mean of its metric over
them and a constraint holds on every one (the worst value is compared).
Every error names the file, the key and the value (``InputError``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..params import parse_value
from ..scenario import load_scenario, read_toml, resolve_path


class Goal(enum.Enum):
    MIN = 'min'
    MAX = 'max'


class Algorithm(enum.Enum):
    TPE = 'tpe'          # Optuna's tree-structured Parzen estimator (one objective)
    NSGA2 = 'nsga2'      # Optuna's NSGA-II (several objectives)
    RANDOM = 'random'


@dataclass(frozen=True)
class Variable:
    """A design variable: one value for every key of ``keys``."""

    keys: tuple[str, ...]
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple | None = None

    @property
    def name(self) -> str:
        return self.keys[0]


@dataclass(frozen=True)
class Objective:
    metric: str
    goal: Goal


@dataclass(frozen=True)
class Constraint:
    metric: str
    max: float | None = None
    min: float | None = None

    def violation(self, value: float) -> float:
        """<= 0 when the constraint holds (Optuna's convention), in the metric's unit."""
        v = -math.inf
        if self.max is not None:
            v = max(v, value - self.max)
        if self.min is not None:
            v = max(v, self.min - value)
        return v


@dataclass(frozen=True)
class Study:
    name: str
    scenarios: tuple[tuple[str, float], ...]    # (reference, weight)
    budget: int
    seed: int
    algorithm: Algorithm
    fixed: tuple[tuple[str, object], ...]
    variables: tuple[Variable, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    source: str

    def overrides(self, values: dict) -> list[str]:
        """The ``--set`` strings of a design: the fixed settings, then each
        variable's value on each of its keys."""
        out = [f'{k}={_toml(v)}' for k, v in self.fixed]
        for var in self.variables:
            out += [f'{k}={_toml(values[var.name])}' for k in var.keys]
        return out

    def design_table(self, values: dict) -> dict:
        """Everything a design changes in the scenario, as a nested table."""
        from ..params import set_dotted
        table: dict = {}
        for k, v in self.fixed:
            set_dotted(table, k, v, self.source)
        for var in self.variables:
            for k in var.keys:
                set_dotted(table, k, values[var.name], self.source)
        return table


def _toml(v) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return '"' + v.replace('\\', '\\\\').replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _known(table: dict, allowed: set, where: str, path) -> None:
    for k in table:
        if k not in allowed:
            raise InputError(f'{path}: unknown key {where}{k!r} (valid: {", ".join(sorted(allowed))})')


def _number(table: dict, key: str, where: str, path, *, required=True):
    if key not in table:
        if required:
            raise InputError(f'{path}: {where}.{key} is required')
        return None
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f'{path}: {where}.{key} = {v!r} must be a finite number')
    return float(v)


def _list_of_tables(table: dict, key: str, path) -> list[dict]:
    v = table.get(key, [])
    if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
        raise InputError(f'{path}: {key} must be an array of tables ([[{key}]])')
    return v


def load_study(path: str | Path) -> Study:
    """Read and check a study file; a scenario with every variable at its
    bounds is built, so keys and values are checked before anything runs."""
    path = Path(path)
    table = read_toml(path)
    _known(table, {'study', 'variable', 'objective', 'constraint'}, '', path)
    s = table.get('study')
    if not isinstance(s, dict):
        raise InputError(f'{path}: needs a [study] table')
    _known(s, {'name', 'scenario', 'scenarios', 'budget', 'seed', 'algorithm', 'set'}, 'study.', path)
    name = s.get('name', path.stem)
    if not isinstance(name, str) or not name:
        raise InputError(f'{path}: study.name = {name!r} must be a non-empty string')
    scenarios = _scenarios(s, path)
    budget = s.get('budget')
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise InputError(f'{path}: study.budget = {budget!r} must be a positive integer '
                         '(the number of evaluations)')
    seed = s.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f'{path}: study.seed = {seed!r} must be a non-negative integer')
    fixed = s.get('set', {})
    if not isinstance(fixed, dict):
        raise InputError(f'{path}: study.set must be a table of KEY = VALUE overrides')
    variables = tuple(_variable(t, i, path) for i, t in enumerate(_list_of_tables(
        table, 'variable', path)))
    if not variables:
        raise InputError(f'{path}: needs at least one [[variable]]')
    names = [k for v in variables for k in v.keys]
    twice = {k for k in names if names.count(k) > 1} | (set(names) & set(fixed))
    if twice:
        raise InputError(f'{path}: key {sorted(twice)[0]!r} is set twice (variables and study.set)')
    objectives = tuple(_objective(t, i, path) for i, t in enumerate(_list_of_tables(
        table, 'objective', path)))
    if not objectives:
        raise InputError(f'{path}: needs at least one [[objective]]')
    constraints = tuple(_constraint(t, i, path) for i, t in enumerate(_list_of_tables(
        table, 'constraint', path)))
    default = Algorithm.TPE if len(objectives) == 1 else Algorithm.NSGA2
    algo = s.get('algorithm', default.value)
    try:
        algorithm = Algorithm(algo)
    except ValueError:
        raise InputError(f'{path}: study.algorithm = {algo!r} must be one of '
                         f'{", ".join(a.value for a in Algorithm)}') from None
    study = Study(name, scenarios, budget, seed, algorithm, tuple(fixed.items()), variables,
                  objectives, constraints, str(path))
    _check_designs(study, path)
    return study


def _scenarios(s: dict, path: Path) -> tuple[tuple[str, float], ...]:
    if ('scenario' in s) == ('scenarios' in s):
        raise InputError(f'{path}: [study] needs scenario (one) or scenarios (a list), not '
                         f'{"both" if "scenario" in s else "neither"}')
    items = [{'scenario': s['scenario']}] if 'scenario' in s else s['scenarios']
    if not isinstance(items, list) or not items:
        raise InputError(f'{path}: study.scenarios must be a non-empty list of '
                         '{scenario = ..., weight = ...}')
    out = []
    for i, item in enumerate(items):
        where = 'study.scenario' if 'scenario' in s else f'study.scenarios[{i}]'
        if isinstance(item, str):
            item = {'scenario': item}
        if not isinstance(item, dict) or not isinstance(item.get('scenario'), str):
            raise InputError(f'{path}: {where} = {item!r} must name a scenario')
        _known(item, {'scenario', 'weight'}, f'{where}.', path)
        weight = _number(item, 'weight', where, path, required=False)
        weight = 1.0 if weight is None else weight
        if weight <= 0:
            raise InputError(f'{path}: {where}.weight = {weight!r} must be > 0')
        ref = item['scenario']
        candidate = path.parent / ref
        ref = str(candidate) if candidate.suffix == '.toml' and candidate.exists() else ref
        try:
            resolve_path(ref)    # an unknown scenario is an input error now
        except InputError as e:
            raise InputError(f'{path}: {where} = {item["scenario"]!r}: {e}') from None
        out.append((ref, weight))
    return tuple(out)


def _variable(t: dict, i: int, path: Path) -> Variable:
    where = f'variable[{i}]'
    _known(t, {'key', 'keys', 'low', 'high', 'log', 'choices'}, f'{where}.', path)
    if ('key' in t) == ('keys' in t):
        raise InputError(f'{path}: {where} needs key (one) or keys (several tied to one value)')
    keys = [t['key']] if 'key' in t else t['keys']
    if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
        raise InputError(f'{path}: {where}.keys = {keys!r} must be a list of dotted keys')
    log = t.get('log', False)
    if not isinstance(log, bool):
        raise InputError(f'{path}: {where}.log = {log!r} must be true or false')
    if 'choices' in t:
        choices = t['choices']
        if 'low' in t or 'high' in t:
            raise InputError(f'{path}: {where} has choices and low/high: give one or the other')
        if not isinstance(choices, list) or len(choices) < 2:
            raise InputError(f'{path}: {where}.choices = {choices!r} must list two or more values')
        return Variable(tuple(keys), choices=tuple(choices))
    low = _number(t, 'low', where, path)
    high = _number(t, 'high', where, path)
    if not low < high:
        raise InputError(f'{path}: {where}.high = {high!r} must exceed low = {low!r}')
    if log and low <= 0:
        raise InputError(f'{path}: {where}.low = {low!r} must be > 0 with log = true')
    return Variable(tuple(keys), low, high, log)


def _objective(t: dict, i: int, path: Path) -> Objective:
    where = f'objective[{i}]'
    _known(t, {'metric', 'goal'}, f'{where}.', path)
    metric = t.get('metric')
    if not isinstance(metric, str):
        raise InputError(f'{path}: {where}.metric = {metric!r} must name a metrics.json number')
    goal = t.get('goal', 'min')
    try:
        return Objective(metric, Goal(goal))
    except ValueError:
        raise InputError(f'{path}: {where}.goal = {goal!r} must be "min" or "max"') from None


def _constraint(t: dict, i: int, path: Path) -> Constraint:
    where = f'constraint[{i}]'
    _known(t, {'metric', 'max', 'min'}, f'{where}.', path)
    metric = t.get('metric')
    if not isinstance(metric, str):
        raise InputError(f'{path}: {where}.metric = {metric!r} must name a metrics.json number')
    hi = _number(t, 'max', where, path, required=False)
    lo = _number(t, 'min', where, path, required=False)
    if hi is None and lo is None:
        raise InputError(f'{path}: {where} needs max and/or min')
    if hi is not None and lo is not None and not lo < hi:
        raise InputError(f'{path}: {where}.max = {hi!r} must exceed min = {lo!r}')
    return Constraint(metric, hi, lo)


def _check_designs(study: Study, path: Path) -> None:
    """Every scenario takes the fixed settings and each variable at its ends."""
    corners = [{v.name: (v.choices[0] if v.choices else v.low) for v in study.variables},
               {v.name: (v.choices[-1] if v.choices else v.high) for v in study.variables}]
    for ref, _ in study.scenarios:
        for values in corners:
            try:
                load_scenario(ref, overrides=study.overrides(values))
            except InputError as e:
                raise InputError(f'{path}: {e}') from None


def start_values(study: Study) -> dict:
    """The starting design: each variable at the scenario's own value (its
    first key's), or the middle of its range where the scenario's lies
    outside it."""
    from ..params import to_table
    scn, _ = load_scenario(study.scenarios[0][0], overrides=[f'{k}={_toml(v)}'
                                                            for k, v in study.fixed])
    table = {'damper': to_table(scn.damper), 'vehicle': to_table(scn.vehicle)}
    out = {}
    for v in study.variables:
        node = table
        try:
            for part in v.name.split('.'):
                node = node[part]
        except (KeyError, TypeError):
            node = None
        if v.choices:
            out[v.name] = node if node in v.choices else v.choices[0]
        elif isinstance(node, (int, float)) and v.low <= node <= v.high:
            out[v.name] = float(node)
        else:
            out[v.name] = math.sqrt(v.low * v.high) if v.log else 0.5 * (v.low + v.high)
    return out


__all__ = ['Study', 'Variable', 'Objective', 'Constraint', 'Goal', 'Algorithm', 'load_study',
           'start_values', 'parse_value']
