"""Full-car parameters: the ``[vehicle]`` and ``[damper]`` tables of ``kind = "full_car"``.

Axes ISO 8855 (x forward, y left, z up), lengths from the sprung body's
centre of mass.  Defaults: a mid-size passenger saloon of about 1570 kg
(front-engined, 60 % of the sprung weight on the front axle); every number's
source or reasoning is in ``models/README.md``.

``[vehicle.front]`` and ``[vehicle.rear]`` hold the quarter car's corner keys
(both corners of an axle alike) and the axle's anti-roll bar.  ``[damper]``
is the quarter car's table for all four dampers; ``[damper.front]`` and
``[damper.rear]`` override any of its keys for one axle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .. import params as P
from ..damper.damper_params import DamperParams, load_groups
from ..damper.end_stops import EndStopParams
from .vehicle import VehicleParams

CORNERS = ('fl', 'fr', 'rl', 'rr')
AXLE_OF = {'fl': 'front', 'fr': 'front', 'rl': 'rear', 'rr': 'rear'}
SIDE_OF = {'fl': 'left', 'fr': 'right', 'rl': 'left', 'rr': 'right'}
# The corner keys are the quarter car's: the same valid and plausible ranges.
_QUARTER = {f.name: f.metadata for f in dataclasses.fields(VehicleParams)}


@dataclass(frozen=True)
class CornerParams(EndStopParams):
    """One axle's corners: the quarter car's corner keys (its end stops' first)
    and the anti-roll bar."""

    wheel_mass_kg: float = field(default=40.0, metadata=_QUARTER['wheel_mass_kg'])
    tube_mass_kg: float = field(default=2.5, metadata=_QUARTER['tube_mass_kg'])
    piston_mass_kg: float = field(default=1.0, metadata=_QUARTER['piston_mass_kg'])
    spring_k_N_per_m: float = field(default=25000.0, metadata=_QUARTER['spring_k_N_per_m'])
    tire_k_N_per_m: float = field(default=220000.0, metadata=_QUARTER['tire_k_N_per_m'])
    tire_c_Ns_per_m: float = field(default=100.0, metadata=_QUARTER['tire_c_Ns_per_m'])
    bush_k_N_per_m: float = field(default=1.5e6, metadata=_QUARTER['bush_k_N_per_m'])
    bush_c_Ns_per_m: float = field(default=1000.0, metadata=_QUARTER['bush_c_Ns_per_m'])
    washer_upper_k_N_per_m: float = field(default=6e5, metadata=_QUARTER['washer_upper_k_N_per_m'])
    washer_upper_c_Ns_per_m: float = field(default=300.0,
                                           metadata=_QUARTER['washer_upper_c_Ns_per_m'])
    washer_lower_k_N_per_m: float = field(default=6e5, metadata=_QUARTER['washer_lower_k_N_per_m'])
    washer_lower_c_Ns_per_m: float = field(default=300.0,
                                           metadata=_QUARTER['washer_lower_c_Ns_per_m'])
    tire_contact_length_m: float = field(default=0.0, metadata=_QUARTER['tire_contact_length_m'])
    # Roll stiffness of the axle's bar, N m per rad of body roll (wheels fixed).
    anti_roll_k_Nm_per_rad: float = field(default=20000.0, metadata=P.bounds(
        ge=0.0, plausible=(0.0, 2e5)))

    def quarter(self, sprung_mass_kg: float) -> VehicleParams:
        """The quarter car of one corner carrying ``sprung_mass_kg`` of the body."""
        keys = {f.name: getattr(self, f.name) for f in dataclasses.fields(VehicleParams)
                if f.name != 'body_mass_kg'}
        return VehicleParams(body_mass_kg=sprung_mass_kg, **keys)


def _rear_corner() -> CornerParams:
    # Lighter rear corner (no drive shaft), stiffer spring for the flat-ride
    # frequency ratio, a thinner bar.
    return CornerParams(wheel_mass_kg=35.0, spring_k_N_per_m=22000.0,
                        anti_roll_k_Nm_per_rad=8000.0)


@dataclass(frozen=True)
class FullCarParams:
    """The ``[vehicle]`` table of a full car."""

    body_mass_kg: float = field(default=1400.0, metadata=P.bounds(
        gt=0.0, le=1e5, plausible=(300.0, 6000.0)))
    body_pitch_inertia_kg_m2: float = field(default=2200.0, metadata=P.bounds(
        gt=0.0, le=1e6, plausible=(200.0, 20000.0)))
    body_roll_inertia_kg_m2: float = field(default=500.0, metadata=P.bounds(
        gt=0.0, le=1e6, plausible=(50.0, 5000.0)))
    wheelbase_m: float = field(default=2.70, metadata=P.bounds(
        gt=0.0, le=100.0, plausible=(1.5, 5.0)))
    track_front_m: float = field(default=1.58, metadata=P.bounds(
        gt=0.0, le=100.0, plausible=(0.8, 2.5)))
    track_rear_m: float = field(default=1.56, metadata=P.bounds(
        gt=0.0, le=100.0, plausible=(0.8, 2.5)))
    cg_to_front_axle_m: float = field(default=1.08, metadata=P.bounds(
        gt=0.0, le=100.0, plausible=(0.5, 4.0)))
    # The driver's seat point (H-point) from the centre of mass; y > 0 left.
    driver_x_m: float = field(default=-0.25, metadata=P.bounds(ge=-10.0, le=10.0))
    driver_y_m: float = field(default=0.37, metadata=P.bounds(ge=-5.0, le=5.0))
    front: CornerParams = field(default_factory=CornerParams)
    rear: CornerParams = field(default_factory=_rear_corner)

    def problems(self):
        if self.cg_to_front_axle_m >= self.wheelbase_m:
            yield 'cg_to_front_axle_m', (f'{self.cg_to_front_axle_m!r} must be less than '
                                         f'wheelbase_m = {self.wheelbase_m!r}')

    def corner(self, name: str) -> CornerParams:
        return getattr(self, AXLE_OF[name])

    def position(self, name: str) -> tuple[float, float]:
        """(x, y) of a corner's wheel centre from the centre of mass, m."""
        front = AXLE_OF[name] == 'front'
        x = self.cg_to_front_axle_m if front else self.cg_to_front_axle_m - self.wheelbase_m
        half = 0.5 * (self.track_front_m if front else self.track_rear_m)
        return x, half if SIDE_OF[name] == 'left' else -half

    def sprung_share_kg(self, name: str) -> float:
        """The body mass a corner carries at rest: the moment balance about the
        other axle, halved between left and right."""
        a, L = self.cg_to_front_axle_m, self.wheelbase_m
        axle = (L - a) / L if AXLE_OF[name] == 'front' else a / L
        return 0.5 * self.body_mass_kg * axle

    def quarter(self, name: str) -> VehicleParams:
        """The corner's quarter car (its share of the body)."""
        return self.corner(name).quarter(self.sprung_share_kg(name))

    @property
    def total_mass_kg(self) -> float:
        parts = sum(c.wheel_mass_kg + c.tube_mass_kg + c.piston_mass_kg
                    for c in (self.corner(n) for n in CORNERS))
        return self.body_mass_kg + parts

    def anti_roll_k_N_per_m(self, axle: str) -> float:
        """The bar as a spring on the left minus right suspension deflection:
        moment = k d t with d = t roll, so ``k = K_roll / t^2``."""
        t = self.track_front_m if axle == 'front' else self.track_rear_m
        return getattr(self, axle).anti_roll_k_Nm_per_rad / t ** 2


AXLE_KEYS = ('front', 'rear')


def load_dampers(table: dict | None, source: str) -> tuple[DamperParams, dict]:
    """The ``[damper]`` table of a full car: (all corners, {axle: DamperParams});
    ``[damper.front]`` / ``[damper.rear]`` override any key for one axle
    (``damper_params.load_groups``)."""
    return load_groups(table, AXLE_KEYS, source)


def valid_keys() -> list[str]:
    """Every dotted key of a full car's ``[vehicle]`` and per-axle ``[damper]`` tables."""
    keys = P.valid_keys(FullCarParams, 'vehicle')
    for axle in AXLE_KEYS:
        keys += P.valid_keys(DamperParams, f'damper.{axle}')
    return keys


__all__ = ['CORNERS', 'AXLE_OF', 'SIDE_OF', 'CornerParams', 'FullCarParams', 'load_dampers',
           'valid_keys']
