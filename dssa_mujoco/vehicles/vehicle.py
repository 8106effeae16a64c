"""Vehicle parameters (the ``[vehicle]`` table) and the static equilibrium.

Defaults: one front corner of a mid-size passenger car (about 1600 kg).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..damper.end_stops import EndStopParams
from ..params import bounds

GRAVITY_MPS2 = 9.81


# Valid ranges (outside: an input error); a mass must be one MuJoCo can
# integrate (1 g up).  The plausible ranges given per field (outside: a note)
# span a small car's corner to a truck's.
def _mass(*plausible):
    return bounds(ge=1e-3, le=1e6, plausible=plausible)


def _stiffness(*plausible):
    return bounds(gt=0.0, le=1e10, plausible=plausible)


def _damping(*plausible):
    return bounds(ge=0.0, le=1e8, plausible=plausible)


@dataclass(frozen=True)
class VehicleParams(EndStopParams):
    """A quarter car's corner: masses, springs, mounts, tire, and its bump and
    rebound stops (``EndStopParams``: their keys come first)."""

    # A quarter of a 1600 kg car.
    body_mass_kg: float = field(default=400.0, metadata=_mass(30.0, 5000.0))
    # Wheel, tire, hub, knuckle, brake and half the link masses.
    wheel_mass_kg: float = field(default=40.0, metadata=_mass(5.0, 500.0))
    # Damper tube with spring seat and half the coil spring (seed's m2).
    tube_mass_kg: float = field(default=2.5, metadata=_mass(0.1, 50.0))
    # Piston, rod and top-mount sleeve (seed's m3).
    piston_mass_kg: float = field(default=1.0, metadata=_mass(0.05, 20.0))
    # Ride rate with the tire ~22 kN/m: sprung-mass resonance ~1.2 Hz.
    spring_k_N_per_m: float = field(default=25000.0, metadata=_stiffness(2e3, 1e6))
    # Radial stiffness of a 205/55 R16 tire at 2.3 bar; light tire damping.
    tire_k_N_per_m: float = field(default=220000.0, metadata=_stiffness(2e4, 5e6))
    tire_c_Ns_per_m: float = field(default=100.0, metadata=_damping(0.0, 1e4))
    # Lower rubber bush: ~1.5 MN/m, loss factor ~0.15 at 20 Hz.
    bush_k_N_per_m: float = field(default=1.5e6, metadata=_stiffness(1e4, 1e8))
    bush_c_Ns_per_m: float = field(default=1000.0, metadata=_damping(0.0, 1e5))
    # Top-mount washers: ~0.6 MN/m each (1.2 MN/m together).
    washer_upper_k_N_per_m: float = field(default=6e5, metadata=_stiffness(1e4, 1e8))
    washer_upper_c_Ns_per_m: float = field(default=300.0, metadata=_damping(0.0, 1e5))
    washer_lower_k_N_per_m: float = field(default=6e5, metadata=_stiffness(1e4, 1e8))
    washer_lower_c_Ns_per_m: float = field(default=300.0, metadata=_damping(0.0, 1e5))
    # Contact patch length over which the tire averages the road (enveloping);
    # 0: a point follower.  Passenger-car tires: typically 0.1-0.15 m.
    tire_contact_length_m: float = field(default=0.0, metadata=bounds(
        ge=0.0, le=2.0, plausible=(0.0, 0.5)))


@dataclass(frozen=True)
class StaticLoads:
    """Forces in each element at static equilibrium, N (compression positive
    for the spring, bush and tire; upward on the piston for the washers)."""

    washers_N: float
    spring_N: float
    bush_N: float
    tire_N: float


def static_loads(v: VehicleParams, damper_tension_N: float,
                 g: float = GRAVITY_MPS2) -> StaticLoads:
    """Static element forces with the damper carrying ``damper_tension_N``.

    Piston: washers hold its weight and the damper's pull,
    ``F_w = m3 g + F_d``.  Body: ``F_s = m1 g + F_w``.  Tube:
    ``F_b = F_s - F_d + m2 g``.  Wheel: ``F_t = F_b + m_w g``.  A gas force
    (``F_d < 0``) moves load from the coil spring to the damper rod.
    """
    washers = v.piston_mass_kg * g + damper_tension_N
    spring = v.body_mass_kg * g + washers
    bush = spring - damper_tension_N + v.tube_mass_kg * g
    tire = bush + v.wheel_mass_kg * g
    return StaticLoads(washers, spring, bush, tire)
