"""Damper parameters: the ``[damper]`` table of a scenario.

Defaults describe a passenger-car strut-type twin-tube damper (32 mm piston,
20 mm rod) with a displacement-sensitive bypass orifice in the cylinder wall.
Lee & Moon do not publish their valve data, so the valve values are chosen to
give a conventional characteristic: about 250 N at 0.1 m/s and 1.3-1.5 kN at
1 m/s in rebound, 40-50 % of that in compression, gas force about 130 N.
``docs/damper_model.md`` lists the resulting characteristic.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field

import numpy as np

from ..params import bounds, load, merge, non_negative, numeric_leaves, positive, to_table
from . import _core

# Physically meaningful lower bounds of the hydraulic geometry: below them the
# model degenerates (a port coefficient rho / (2 Cd^2 A^2) that overflows, a
# chamber or a gas volume of nothing), so smaller values are input errors.
AREA_MIN_M2 = 1e-12        # 1 um^2: a port or bleed area
LENGTH_MIN_M = 1e-6        # 1 um: a diameter, chamber length, orifice width or taper
VOLUME_MIN_M3 = 1e-9       # 1 mm^3: the gas volume
FLOW_MIN_M3PS = 1e-9       # 1 mm^3/s: a valve's flow at full opening
area = bounds(ge=AREA_MIN_M2)
length = bounds(ge=LENGTH_MIN_M)

MODES = ('dssa', 'passive', 'soft', 'hard', 'linear', 'piecewise', 'table')
HYDRAULIC_MODES = ('dssa', 'passive', 'soft', 'hard')


@dataclass(frozen=True)
class ValveParams:
    """A spring-loaded valve disc with its port restriction (seed eq. 7)."""

    crack_Pa: float = field(default=5e5, metadata=non_negative)
    full_open_Pa: float = field(default=25e5, metadata=positive)
    max_flow_m3ps: float = field(default=4e-4, metadata=bounds(ge=FLOW_MIN_M3PS))
    port_area_m2: float = field(default=2.5e-5, metadata=area)

    def problems(self):
        if self.full_open_Pa <= self.crack_Pa:
            yield 'full_open_Pa', (f'{self.full_open_Pa!r} must exceed crack_Pa = '
                                   f'{self.crack_Pa!r}')

    def port_coefficient(self, rho: float, cd: float) -> float:
        """rho / (2 Cd^2 A_port^2) of the port, Pa s^2/m^6."""
        return rho / (2.0 * cd * cd * self.port_area_m2 ** 2)

    def law(self, rho: float, cd: float, with_port: bool = True) -> tuple[float, ...]:
        """The constants of ``valves.valve_flow`` (fields ``P_CR ... R_FULL``).

        ``with_port=False``: the valve alone, for a valve whose port is shared
        with a bleed (``valves.shared_port_flow``).
        """
        a = self.port_coefficient(rho, cd) if with_port else 0.0
        b = (self.full_open_Pa - self.crack_Pa) / self.max_flow_m3ps
        return (self.crack_Pa, b, a, self.full_open_Pa + a * self.max_flow_m3ps ** 2,
                a + self.full_open_Pa / self.max_flow_m3ps ** 2)


@dataclass(frozen=True)
class PistonValveParams:
    """Piston valve (1): bleed (4), rebound blow-off (5), intake (6), port (3).

    The rebound ports (``rebound.port_area_m2``, the seed's A_d1) feed the
    bleed and the blow-off disc together (seed eqs. 13-15); the bleed's
    ``bleed_port_area_m2`` is its own passage in series with the bleed
    orifice.  In compression the bleed flows back through the rebound ports
    (eq. 6); the intake valve has its own ports (A_d2, eq. 7).
    """

    # 1.2 mm^2 bleed: ~250 N at 0.1 m/s rebound before the blow-off opens.
    bleed_area_m2: float = field(default=1.2e-6, metadata=area)
    bleed_port_area_m2: float = field(default=2.5e-5, metadata=area)
    # Blow-off: cracks at 6 bar, full open at 30 bar passing 5.5e-4 m^3/s
    # (1.1 m/s of stroke over the 4.9 cm^2 annulus).
    rebound: ValveParams = field(default_factory=lambda: ValveParams(
        6e5, 30e5, 5.5e-4, 3e-5))
    # Intake: a soft check valve, so compression force comes from the body valve.
    compression: ValveParams = field(default_factory=lambda: ValveParams(
        0.3e5, 2.5e5, 6e-4, 4e-5))


@dataclass(frozen=True)
class BodyValveParams:
    """Body valve (2): bleed, compression blow-off, rebound suction (7), port (8).

    As the piston: the compression ports (``compression.port_area_m2``, the
    seed's A_a3) feed the bleed and the blow-off together (eqs. 10-12); in
    rebound the bleed flows back through them (eq. 18) and the suction valve
    has its own port (A_d4, eq. 19).
    """

    bleed_area_m2: float = field(default=0.8e-6, metadata=area)
    bleed_port_area_m2: float = field(default=2e-5, metadata=area)
    # Suction: opens at 0.2 bar so the compression chamber refills without
    # cavitating in rebound.
    rebound: ValveParams = field(default_factory=lambda: ValveParams(
        0.2e5, 1.0e5, 5e-4, 5e-5))
    # Blow-off: carries the compression force; 3.1 cm^2 rod at 1 m/s = 3.1e-4 m^3/s.
    compression: ValveParams = field(default_factory=lambda: ValveParams(
        4e5, 18e5, 4e-4, 2e-5))


@dataclass(frozen=True)
class OrificeParams:
    """Displacement-sensitive orifice (9) in the cylinder wall (seed eq. 9).

    Soft zone ``|x - center_m| <= soft_half_length_m`` at full area
    ``width_m * height_m``; transient (tapered) zone of ``taper_length_m``;
    hard beyond.  Centred on the static ride position by default.  The soft
    zone of +-8 mm covers the damper strokes of smooth roads; large strokes
    (sprung-mass motion, bumps) run into the hard zone.
    """

    width_m: float = field(default=1.5e-3, metadata=length)
    height_m: float = field(default=1.0e-3, metadata=length)
    soft_half_length_m: float = field(default=8e-3, metadata=non_negative)
    taper_length_m: float = field(default=6e-3, metadata=length)
    center_m: float = field(default=0.0, metadata=bounds(ge=-1.0, le=1.0))


@dataclass(frozen=True)
class HydraulicParams:
    """The twin-tube damper's geometry, fluid, valves, orifice and gas."""

    piston_diameter_m: float = field(default=0.032, metadata=bounds(
        ge=LENGTH_MIN_M, plausible=(0.01, 0.1)))
    rod_diameter_m: float = field(default=0.020, metadata=bounds(
        ge=LENGTH_MIN_M, plausible=(0.005, 0.05)))
    # Chamber lengths at the static ride position: +-0.1 m of usable stroke.
    compression_chamber_length_m: float = field(default=0.15, metadata=bounds(
        ge=LENGTH_MIN_M, plausible=(0.01, 1.0)))
    rebound_chamber_length_m: float = field(default=0.12, metadata=bounds(
        ge=LENGTH_MIN_M, plausible=(0.01, 1.0)))
    # Mineral damper oil: 850 kg/m^3; sharp-edged orifices Cd ~ 0.7.
    oil_density_kg_per_m3: float = field(default=850.0, metadata=bounds(
        gt=0.0, plausible=(600.0, 1100.0)))
    discharge_coefficient: float = field(default=0.7, metadata={'gt': 0.0, 'le': 1.0})
    # Oil alone is ~1.5 GPa; entrained air and tube wall compliance lower the
    # effective value a damper shows (hysteresis above ~5 Hz, seed G.c).
    bulk_modulus_Pa: float = field(default=1.0e9, metadata=positive)
    # Below ~0.1 bar the flow through small orifices is laminar; the law
    # becomes linear there (affects forces below ~0.01 m/s only).
    laminar_transition_Pa: float = field(default=1e4, metadata=positive)
    vapour_pressure_Pa: float = field(default=2e3, metadata=non_negative)
    atmospheric_pressure_Pa: float = field(default=101325.0, metadata=positive)
    # Low-pressure twin tube: 5 bar absolute precharge, 0.1 l of gas.
    gas_precharge_Pa: float = field(default=5e5, metadata=bounds(gt=0.0, plausible=(1e5, 1e7)))
    gas_volume_m3: float = field(default=1.0e-4, metadata=bounds(ge=VOLUME_MIN_M3))
    # 1 = isothermal (seed eq. 21); 1.4 = adiabatic air.
    gas_polytropic_index: float = field(default=1.0, metadata={'ge': 1.0, 'le': 1.67})
    # The seed neglects friction; seals give ~20-50 N of Coulomb friction.
    friction_coulomb_N: float = field(default=0.0, metadata=non_negative)
    friction_viscous_Ns_per_m: float = field(default=0.0, metadata=non_negative)
    friction_smoothing_mps: float = field(default=0.005, metadata=positive)
    piston_valve: PistonValveParams = field(default_factory=PistonValveParams)
    body_valve: BodyValveParams = field(default_factory=BodyValveParams)
    orifice: OrificeParams = field(default_factory=OrificeParams)

    def problems(self):
        if self.rod_diameter_m >= self.piston_diameter_m:
            yield 'rod_diameter_m', (f'{self.rod_diameter_m!r} must be smaller than '
                                     f'piston_diameter_m = {self.piston_diameter_m!r}')
        if self.gas_precharge_Pa <= self.atmospheric_pressure_Pa:
            yield 'gas_precharge_Pa', (f'{self.gas_precharge_Pa!r} must exceed the '
                                       'atmospheric pressure (absolute pressures)')
        rod_volume = math.pi / 4 * self.rod_diameter_m ** 2 * self.compression_chamber_length_m
        if self.gas_volume_m3 <= rod_volume:
            yield 'gas_volume_m3', (f'{self.gas_volume_m3!r} is smaller than the rod '
                                    f'volume of a full compression stroke, {rod_volume:.3g}')

    def constants(self, mode: str = 'dssa') -> np.ndarray:
        """The hydraulic kernels' constants for a damper mode (the C core derives
        them: areas, orifice and port coefficients, valve laws, the drops at
        which the blow-off valves crack; ``_native/dssa_params.c``).

        Returns a one-element array of dtype ``hydraulics.CONSTANTS``.
        """
        if mode not in HYDRAULIC_MODES:
            raise ValueError(f'mode must be one of {HYDRAULIC_MODES}, got {mode!r}')
        values = np.array([v for _, vs, _ in numeric_leaves(self) for v in vs])
        carr = np.zeros(1, dtype=_core.CONSTANTS)
        error = ctypes.create_string_buffer(512)
        if _core.lib.dssa_hydraulic_constants(MODES.index(mode), _core.ptr(values),
                                              carr.ctypes.data, error, len(error)):
            raise ValueError(f'damper.{error.value.decode()}')
        return carr


@dataclass(frozen=True)
class LinearParams:
    """F = c v, with separate rebound (v > 0) and compression coefficients.

    Defaults: the mean slope of the hydraulic passive damper between 0 and
    0.5 m/s in each direction.
    """

    c_rebound_Ns_per_m: float = field(default=1700.0, metadata=non_negative)
    c_compression_Ns_per_m: float = field(default=800.0, metadata=non_negative)
    # Static rod force (a gas force is negative: it pushes the rod out).
    static_force_N: float = field(default=0.0, metadata=bounds(ge=-1e5, le=1e5))


@dataclass(frozen=True)
class PiecewiseParams:
    """Three lines per direction with two knees (seed Fig. 9A).

    Velocities are magnitudes, m/s; slopes N s/m from low to high speed.
    """

    rebound_knees_mps: tuple[float, ...] = field(default=(0.05, 0.3), metadata=positive)
    rebound_slopes_Ns_per_m: tuple[float, ...] = field(default=(4000.0, 1500.0, 900.0),
                                                       metadata=non_negative)
    compression_knees_mps: tuple[float, ...] = field(default=(0.05, 0.3), metadata=positive)
    compression_slopes_Ns_per_m: tuple[float, ...] = field(default=(2000.0, 700.0, 450.0),
                                                           metadata=non_negative)
    static_force_N: float = field(default=0.0, metadata=bounds(ge=-1e5, le=1e5))

    def problems(self):
        for side in ('rebound', 'compression'):
            knees = getattr(self, f'{side}_knees_mps')
            slopes = getattr(self, f'{side}_slopes_Ns_per_m')
            if len(knees) != 2 or list(knees) != sorted(knees) or knees[0] == knees[1]:
                yield f'{side}_knees_mps', f'{list(knees)!r} must be two increasing velocities'
            if len(slopes) != 3:
                yield f'{side}_slopes_Ns_per_m', f'{list(slopes)!r} must be three slopes'


@dataclass(frozen=True)
class TableParams:
    """Force-velocity curve from a CSV with columns ``vel_mps, force_N``.

    Interpolated linearly, extrapolated with the end slopes.  A relative
    ``path`` is taken from the scenario file's folder.
    """

    path: str = ''


@dataclass(frozen=True)
class DamperParams:
    mode: str = field(default='dssa', metadata={'choices': MODES})
    hydraulic: HydraulicParams = field(default_factory=HydraulicParams)
    # [damper.passive]: optional overrides of [damper.hydraulic] for the
    # passive mode only (a nested table of its keys); empty: the DSSA's own
    # twin tube with the orifice closed.
    passive: dict = field(default_factory=dict, hash=False,
                          metadata={'overrides': 'hydraulic'})
    linear: LinearParams = field(default_factory=LinearParams)
    piecewise: PiecewiseParams = field(default_factory=PiecewiseParams)
    table: TableParams = field(default_factory=TableParams)
    # The stroke velocities (most negative, most positive; m/s) of the data a
    # fitted damper was made from (``dssa fit`` writes them); a run beyond
    # them says that it extrapolates.  (0, 0): not known.
    data_velocity_range_mps: tuple[float, float] = field(
        default=(0.0, 0.0), metadata=bounds(ge=-1e3, le=1e3))

    def problems(self):
        if self.mode == 'table' and not self.table.path:
            yield 'table.path', 'is required when mode = "table"'
        lo, hi = self.data_velocity_range_mps
        if not lo <= 0.0 <= hi:
            yield 'data_velocity_range_mps', (f'{list(self.data_velocity_range_mps)!r} must be '
                                              '[most negative, most positive] m/s, around 0')

    def passive_hydraulic(self) -> HydraulicParams:
        """The passive mode's twin tube: ``hydraulic`` with the ``passive`` overrides."""
        if not self.passive:
            return self.hydraulic
        return load(HydraulicParams, merge(to_table(self.hydraulic), self.passive),
                    where='damper.passive', source='damper parameters')


def _leaves(table: dict, prefix: str = ''):
    for k, v in table.items():
        if isinstance(v, dict):
            yield from _leaves(v, f'{prefix}{k}.')
        else:
            yield f'{prefix}{k}', v


def describe_passive(p: DamperParams) -> str:
    """Which passive damper a run used, in words (for reports)."""
    if not p.passive:
        return "the DSSA's own twin-tube damper with the displacement-sensitive orifice closed"
    items = ', '.join(f'{k} = {v!r}' for k, v in _leaves(p.passive))
    return f"the DSSA's twin-tube damper with the orifice closed and the overrides {items}"


def load_groups(table: dict | None, groups, source) -> tuple[DamperParams, dict]:
    """A ``[damper]`` table for several dampers: (the table itself, {group:
    DamperParams}).  Each ``[damper.GROUP]`` table (a full car's axle, a post
    rig's corner) is merged over the rest of the table for that group, and
    the result validated as a whole damper table.

    Raises:
      InputError: naming the table and its key.
    """
    from ..errors import InputError
    if table is not None and not isinstance(table, dict):
        raise InputError(f'{source}: damper must be a table, got {table!r}')
    table = dict(table or {})
    overrides = {g: table.pop(g, {}) for g in groups}
    base = load(DamperParams, table, where='damper', source=source)
    out = {}
    for group, over in overrides.items():
        if not isinstance(over, dict):
            raise InputError(f'{source}: damper.{group} must be a table, got {over!r}')
        out[group] = load(DamperParams, merge(to_table(base), over), where=f'damper.{group}',
                          source=source)
    return base, out

