"""The registry of scenario kinds: one object per kind, like dm_control's suite.

Every command asks the scenario's kind (``kind_of(scn)``) what it needs and
never compares kind names: how its file is read (``load``, ``valid_keys``),
how it runs (``simulate``: the vehicle on its posts, stepped by MuJoCo),
what it records (``columns``) and how the analysis reads it (``layout``:
its corners and comfort sites).  The bundled quarter car (``road``), the
seed's rig (``rig``), the full car (``full_car``) and a MuJoCo vehicle of the
user's own (``mjcf``) are vehicles on a post rig; the damper bench
(``dyno``) is a bench, with no vehicle.

A new kind is one ``Kind`` subclass added to ``KINDS``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .. import params as P
from ..damper.damper_params import HYDRAULIC_MODES, DamperParams
from ..damper.dyno import DynoParams
from ..errors import InputError
from ..scenario_tables import OutputParams, Scenario, ScenarioInfo
from .roads import ROAD_TYPES, TWO_TRACK_ROAD_TYPES, load_road
from .vehicle import VehicleParams

HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')


# -- How the analysis reads a vehicle's columns ---------------------------------

@dataclass(frozen=True)
class CornerLayout:
    """One corner's columns: ``prefix`` + the quarter car's per-corner names.

    ``damper``: its damper's parameters; ``tire``: whether it has a tire
    force (a rig's base has none); ``parts``: which of ``body_z_m``,
    ``tube_z_m`` and ``wheel_z_m`` it records (the resonance estimates).
    """

    name: str
    prefix: str
    damper: DamperParams
    tire: bool = True
    parts: tuple[str, ...] = ('body_z_m', 'tube_z_m', 'wheel_z_m')

    def column(self, key: str) -> str:
        return self.prefix + key


@dataclass(frozen=True)
class SiteLayout:
    """A comfort site: its vertical acceleration and height columns, and
    where it is in words (``title``; default: the site's name)."""

    name: str
    acc: str
    z: str
    title: str = ''

    @property
    def where(self) -> str:
        return self.title or f'the {self.name.replace("_", " ")}'


@dataclass(frozen=True)
class Layout:
    """How a vehicle's columns read: its corners, its comfort sites (the first
    one the ``body_acc_*`` metrics') and its body angles (``*_rad``)."""

    corners: tuple[CornerLayout, ...]
    sites: tuple[SiteLayout, ...]
    angles: tuple[str, ...] = ()
    total_mass_kg: float | None = None
    # The seed paper's claims apply (its quarter car and rig).
    seed_claims: bool = False
    # The site whose ISO 2631 comfort band a report gives (an index of sites).
    comfort_site: int = 0

    @property
    def single(self) -> bool:
        """One corner with unprefixed columns (the quarter car, the rig)."""
        return len(self.corners) == 1 and not self.corners[0].prefix


def _section(table: dict, name: str, source) -> dict:
    value = table.get(name, {})
    if not isinstance(value, dict):
        raise InputError(f'{P.source_for(source, name)}: {name} = {value!r} must be a table')
    return value


def _check_sections(table: dict, allowed, source) -> None:
    for key in table:
        if key not in allowed:
            P.report(P.unknown_key_error(key, allowed, '', source))


def _info(table: dict, source, default_name: str) -> ScenarioInfo:
    info = dict(_section(table, 'scenario', source))
    info.setdefault('name', default_name)
    return P.load(ScenarioInfo, info, where='scenario', source=source)


def _road(table: dict, source, types: dict):
    road = _section(table, 'road', source)
    kind = road.get('type', 'flat')
    if kind not in types:
        raise InputError(f'{P.source_for(source, "road.type")}: road.type = {kind!r} must be '
                         f'one of {", ".join(map(repr, types))}')
    return load_road(road, source, types)


def _one_damper(table: dict, source) -> dict:
    """The ``[damper]``, ``[output]`` and ``[dyno]`` tables of a scenario with one
    damper, validated: ``Scenario`` fields."""
    return {'damper': P.load(DamperParams, _section(table, 'damper', source), where='damper',
                             source=source),
            'output': P.load(OutputParams, _section(table, 'output', source), where='output',
                             source=source),
            'dyno': P.load(DynoParams, _section(table, 'dyno', source), where='dyno',
                           source=source)}


def _check_samples(scn: Scenario, source) -> Scenario:
    info, out = scn.scenario, scn.output
    if info.duration_s < 2 * max(info.timestep_s, 1 / out.sample_hz):
        raise InputError(f'{P.source_for(source, "scenario.duration_s")}: scenario.duration_s = '
                         f'{info.duration_s!r} holds fewer than two output samples at '
                         f'output.sample_hz = {out.sample_hz!r}')
    return scn


class Kind:
    """A kind of scenario.  Subclasses set the names and implement the parts."""

    name: str = ''
    title: str = ''
    road_types: dict = ROAD_TYPES
    sections: tuple[str, ...] = ('scenario', 'road', 'vehicle', 'damper', 'output')
    # Bytes per physics step a run holds for the whole run (the road under
    # each corner: height and rate, float64 each).
    bytes_per_corner_step: float = 16.0

    def load(self, table: dict, source, base_dir: Path | None,
             default_name: str) -> Scenario:
        raise NotImplementedError

    def valid_keys(self, table: dict) -> set[str]:
        raise NotImplementedError

    def simulate(self, scn, *, progress: bool = False, on_chunk=None, should_stop=None):
        """Run the scenario: a ``simulation.Record``."""
        raise InputError(f'{scn.scenario.name}: scenario.kind = {self.name!r} is a bench, '
                         'not a vehicle on a road (`dssa dyno` runs it)')

    def columns(self, scn) -> tuple[str, ...]:
        raise NotImplementedError

    def layout(self, scn) -> Layout:
        raise NotImplementedError

    def group_dampers(self, scn) -> dict[str, DamperParams]:
        """Each corner's damper, by corner prefix ('' for one corner)."""
        return {c.prefix: c.damper for c in self.layout(scn).corners}

    def output_columns(self, scn, chunk: dict) -> dict:
        """A chunk as written: hydraulic columns empty (NaN) for corners whose
        damper has no hydraulics, and flags as numbers."""
        out = dict(chunk)
        for c in self.layout(scn).corners:
            if c.damper.mode not in HYDRAULIC_MODES:
                for k in HYDRAULIC_COLUMNS:
                    out[c.column(k)] = out[c.column(k)] * float('nan')
            key = c.column('cavitating')
            out[key] = out[key].astype(float) if c.prefix else out[key]
        return out

    def bytes_per_step(self, scn) -> float:
        return self.bytes_per_corner_step * len(self.layout(scn).corners)

    def road_description(self, scn) -> str:
        """The road in words, e.g. for a report's summary."""
        return scn.road_profile(1.0).description

    def mode_label(self, scn) -> str:
        """The damper modes of the run in words: one mode, or each group's."""
        modes = {d.mode for d in scn.axle_dampers.values()} or {scn.damper.mode}
        if len(modes) == 1:
            return modes.pop()
        return '+'.join(f'{g}-{d.mode}' for g, d in scn.axle_dampers.items())

    def plausibility_sections(self, scn) -> list[tuple[str, object]]:
        return [('scenario', scn.scenario), ('damper', scn.damper), ('output', scn.output),
                ('road', scn.road), ('vehicle', scn.vehicle)]


class QuarterCar(Kind):
    """The bundled quarter car (``models/quarter_car.xml``) on one tire."""

    name, title = 'road', 'quarter car'
    model = 'quarter_car'
    tire = True
    # A [dyno] table is validated too (one file can run on the road and the bench).
    sections = ('scenario', 'road', 'vehicle', 'damper', 'output', 'dyno')

    def load(self, table, source, base_dir, default_name):
        _check_sections(table, self.sections, source)
        vehicle = P.load(VehicleParams, _section(table, 'vehicle', source), where='vehicle',
                         source=source)
        scn = Scenario(
            scenario=_info(table, source, default_name), road=_road(table, source, ROAD_TYPES),
            vehicle=vehicle, **_one_damper(table, source), base_dir=base_dir,
            tire_contact_length_m=vehicle.tire_contact_length_m if self.tire else 0.0)
        return _check_samples(scn, source)

    def valid_keys(self, table):
        return set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(VehicleParams, 'vehicle')
                   + P.valid_keys(DamperParams, 'damper') + P.valid_keys(OutputParams, 'output')
                   + P.valid_keys(DynoParams, 'dyno'))

    def simulate(self, scn, *, progress=False, on_chunk=None, should_stop=None):
        from .quarter_car import simulate
        return simulate(scn, self.model, progress=progress, on_chunk=on_chunk,
                        should_stop=should_stop)

    def columns(self, scn):
        from .quarter_car import COLUMNS
        return COLUMNS

    def layout(self, scn):
        parts = ('body_z_m', 'tube_z_m') + (('wheel_z_m',) if self.tire else ())
        return Layout((CornerLayout('', '', scn.damper, self.tire, parts),),
                      (SiteLayout('body', 'body_acc_mps2', 'body_z_m'),), seed_claims=True)

    def group_dampers(self, scn):
        return {'': scn.damper}


class Rig(QuarterCar):
    """The seed's absorber rig (``models/absorber_rig.xml``): the base is driven."""

    name, title = 'rig', 'absorber rig'
    model = 'absorber_rig'
    tire = False


class FullCar(Kind):
    """The bundled full car (``models/full_car.xml``) on four tires."""

    name, title = 'full_car', 'full car'
    road_types = TWO_TRACK_ROAD_TYPES

    def load(self, table, source, base_dir, default_name):
        from .full_car_params import FullCarParams, load_dampers
        _check_sections(table, self.sections, source)
        damper, axles = load_dampers(table.get('damper'), source)
        scn = Scenario(
            scenario=_info(table, source, default_name),
            road=_road(table, source, TWO_TRACK_ROAD_TYPES),
            vehicle=P.load(FullCarParams, table.get('vehicle'), where='vehicle', source=source),
            damper=damper, axle_dampers=axles,
            output=P.load(OutputParams, table.get('output'), where='output', source=source),
            base_dir=base_dir)
        return scn

    def valid_keys(self, table):
        from .full_car_params import valid_keys
        return set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(DamperParams, 'damper')
                   + P.valid_keys(OutputParams, 'output') + valid_keys())

    def simulate(self, scn, *, progress=False, on_chunk=None, should_stop=None):
        from .full_car import simulate
        return simulate(scn, progress=progress, on_chunk=on_chunk, should_stop=should_stop)

    def columns(self, scn):
        from .full_car import COLUMNS
        return COLUMNS

    def layout(self, scn):
        from .full_car_params import AXLE_OF, CORNERS
        return Layout(tuple(CornerLayout(c, f'{c}_', scn.axle_dampers[AXLE_OF[c]])
                            for c in CORNERS),
                      (SiteLayout('body', 'body_acc_mps2', 'body_z_m', 'the centre of mass'),
                       SiteLayout('driver', 'driver_acc_mps2', 'driver_z_m',
                                  "the driver's seat")),
                      angles=('body_pitch_rad', 'body_roll_rad'),
                      total_mass_kg=scn.vehicle.total_mass_kg, comfort_site=1)

    def road_description(self, scn):
        from .full_car import road_description
        return road_description(scn)


class PostRig(Kind):
    """A MuJoCo vehicle of the user's own on a virtual post rig (``post_rig``)."""

    name, title = 'mjcf', 'MuJoCo vehicle'
    road_types = TWO_TRACK_ROAD_TYPES

    def load(self, table, source, base_dir, default_name):
        from .post_rig import load_dampers, load_vehicle
        _check_sections(table, self.sections, source)
        vehicle = load_vehicle(_section(table, 'vehicle', source), source, base_dir)
        info_table = dict(_section(table, 'scenario', source))
        if 'timestep_s' not in info_table:    # the model's own
            import mujoco
            spec = mujoco.MjSpec.from_file(str(vehicle.model_path(base_dir)))
            info_table['timestep_s'] = spec.option.timestep
        damper, corners = load_dampers(table.get('damper'), vehicle.corners, source)
        scn = Scenario(
            scenario=_info(dict(table, scenario=info_table), source, default_name),
            road=_road(table, source, TWO_TRACK_ROAD_TYPES), vehicle=vehicle,
            damper=damper, axle_dampers=corners,
            output=P.load(OutputParams, table.get('output'), where='output', source=source),
            base_dir=base_dir)
        return _check_samples(scn, source)

    def valid_keys(self, table):
        from .post_rig import MjcfVehicleParams, PostCorner, valid_keys
        corners = (table.get('vehicle') or {}).get('corners') or {}
        named = {c: PostCorner(damper='', post='') for c in corners}
        params = MjcfVehicleParams('', corners=named)
        return set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(DamperParams, 'damper')
                   + P.valid_keys(OutputParams, 'output') + valid_keys(params))

    def simulate(self, scn, *, progress=False, on_chunk=None, should_stop=None):
        from .post_rig import simulate
        return simulate(scn, progress=progress, on_chunk=on_chunk, should_stop=should_stop)

    def columns(self, scn):
        from .post_rig import columns_of
        return columns_of(scn.vehicle)

    def layout(self, scn):
        sites = tuple(SiteLayout(s, f'{s}_acc_mps2', f'{s}_z_m')
                      for s in scn.vehicle.comfort_sites)
        return Layout(tuple(CornerLayout(c, f'{c}_', scn.axle_dampers[c], True, ())
                            for c in scn.vehicle.corners), sites)

    def road_description(self, scn):
        from .roads import Post, post_profiles
        p = post_profiles(scn.road, {'one': Post(0.0, 'left')}, track_m=1.0,
                          duration_s=scn.scenario.duration_s, seed=scn.scenario.seed,
                          base_dir=scn.base_dir)['one']
        side = getattr(scn.road, 'side', 'both')
        return p.description + ('' if side == 'both' else f', {side} side only')


class Dyno(Kind):
    """The damper bench (``models/damper_dyno.xml``): no vehicle, no road."""

    name, title = 'dyno', 'damper bench'
    sections = ('scenario', 'damper', 'output', 'dyno')
    road_types: dict = {}

    def load(self, table, source, base_dir, default_name):
        _check_sections(table, self.sections, source)
        return Scenario(scenario=_info(table, source, default_name), road=None,
                        vehicle=VehicleParams(), **_one_damper(table, source),
                        base_dir=base_dir, sections=('dyno',))

    def valid_keys(self, table):
        return set(P.valid_keys(ScenarioInfo, 'scenario') + P.valid_keys(DamperParams, 'damper')
                   + P.valid_keys(OutputParams, 'output') + P.valid_keys(DynoParams, 'dyno'))

    def plausibility_sections(self, scn):
        return [('scenario', scn.scenario), ('damper', scn.damper), ('output', scn.output),
                ('dyno', scn.dyno)]


KINDS: dict[str, Kind] = {k.name: k for k in (QuarterCar(), Rig(), FullCar(), PostRig(), Dyno())}
VEHICLE_KINDS = tuple(name for name, k in KINDS.items() if not isinstance(k, Dyno))


def get(name, source='scenario') -> Kind:
    """The kind called ``name`` (``scenario.kind``).

    Raises:
      InputError: naming the registered kinds.
    """
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise InputError(f'{P.source_for(source, "scenario.kind")}: scenario.kind = {name!r} '
                         f'must be one of {", ".join(map(repr, KINDS))}') from None


def kind_of(scn) -> Kind:
    """The kind of a validated scenario."""
    return get(scn.scenario.kind)


def is_vehicle(scn) -> bool:
    """Whether the scenario is a vehicle on a road (not a bench)."""
    return not isinstance(kind_of(scn), Dyno)


__all__ = ['Kind', 'KINDS', 'VEHICLE_KINDS', 'Layout', 'CornerLayout', 'SiteLayout', 'get',
           'kind_of', 'is_vehicle', 'simulate']


def simulate(scn, *, progress: bool = False, on_chunk=None, should_stop=None):
    """Run a vehicle scenario of any kind: its kind's ``simulate``."""
    return kind_of(scn).simulate(scn, progress=progress, on_chunk=on_chunk,
                                 should_stop=should_stop)
