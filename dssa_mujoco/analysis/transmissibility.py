"""Transmissibility of the quarter car and the rig.

Vibration transmissibility T_v(f) = body displacement / road displacement;
force transmissibility T_f(f) = force into the body / dynamic force at the
road, with the force into the body taken as m_body * body acceleration (the
sum of everything the suspension passes to the body) and the road force as
the dynamic tire force; on the rig, which has no tire, the dynamic force of
the bush between base and tube, ``k_bush (z_base - z_tube) + c_bush (v_base -
v_tube)`` (what the base puts in; the base feels its reaction).  In linear
theory, per unit road height::

    T_f = m_body s^2 X_body / ((k_tire + c_tire s) (1 - X_wheel))    quarter car
    T_f = m_body s^2 X_body / ((k_bush + c_bush s) (1 - X_tube))     rig

Two estimates, both available:
  ``from_record``: H1 estimate with coherence from a broadband run (random
  road or chirp);
  ``stepped_sine``: one sine run per frequency, amplitude ratio by least
  squares over whole cycles after settling.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import spectra


@dataclass
class Transmissibility:
    f_hz: np.ndarray
    body: np.ndarray            # complex body_z / road
    force: np.ndarray           # complex body force / road force
    coherence: np.ndarray | None = None
    method: str = 'H1'
    # stepped sine with a reference: the same estimator applied to the
    # reference model's body response to the same road, complex body_z / road
    reference_body: np.ndarray | None = None


def body_force(columns, body_mass_kg: float) -> np.ndarray:
    return body_mass_kg * np.asarray(columns['body_acc_mps2'])


def road_force(columns, static_N: float, vehicle=None) -> np.ndarray:
    """The dynamic force the road puts in: the tire force less its static
    value; on a rig (no tire force recorded) the bush force of ``vehicle``
    (its static part left out, the mean removed by the spectra anyway)."""
    tire = np.asarray(columns['tire_force_N'], dtype=float)
    if np.isfinite(tire).all() and tire.size:
        return tire - static_N
    if vehicle is None:
        return np.full_like(tire, np.nan)
    return bush_force(columns, vehicle)


def bush_force(columns, vehicle) -> np.ndarray:
    """Dynamic bush force on the tube from the base (rig), N:
    ``k_bush (z_base - z_tube) + c_bush (v_base - v_tube)``, less its first value."""
    rel = np.asarray(columns['road_m']) - np.asarray(columns['tube_z_m'])
    rel_v = np.asarray(columns['road_vel_mps']) - np.asarray(columns['tube_vel_mps'])
    return vehicle.bush_k_N_per_m * (rel - rel[0]) + vehicle.bush_c_Ns_per_m * rel_v


def from_record(columns, fs: float, body_mass_kg: float, static_tire_N: float,
                resolution_hz: float = spectra.DEFAULT_RESOLUTION_HZ, *,
                vehicle=None) -> Transmissibility:
    """H1 estimates from a broadband run.

    ``vehicle`` (its bush) is needed for the force transmissibility of a rig
    run; without it that is NaN."""
    f, hb, coh, _ = spectra.h1(columns['road_m'], columns['body_z_m'], fs, resolution_hz)
    fr = road_force(columns, static_tire_N, vehicle)
    if np.isfinite(fr).all():
        _, hf, _, _ = spectra.h1(fr, body_force(columns, body_mass_kg), fs, resolution_hz)
    else:
        hf = np.full_like(hb, np.nan)
    return Transmissibility(f, hb, hf, coh, 'H1')


def stepped_sine(scn, frequencies_hz, *, amplitude_m: float = 0.003, settle_cycles: int = 6,
                 cycles: int = 6, min_settle_s: float = 2.0,
                 reference=None) -> Transmissibility:
    """One sine run per frequency; amplitude ratios by least squares.

    The ratio is fitted over the last ``cycles`` whole cycles; what is left of
    the free transient the fade-in started leaks into that fit (most where
    the forced response is small, above the body resonance).  ``reference``,
    a function ``(t_s, road_m, road_vel_mps) -> body_z_m`` on the run's
    step grid (for example the exact linear theory, ``linear.time_response``),
    is driven by the same road and read by the same fit, so that comparing
    ``body`` with ``reference_body`` compares like with like, transient
    included.
    """
    from ..vehicles.kinds import simulate
    from ..vehicles.roads import SineRoad
    body, force, ref = [], [], []
    for f in frequencies_hz:
        settle = max(settle_cycles / f, min_settle_s)
        duration = settle + cycles / f
        s = dataclasses.replace(
            scn, road=SineRoad(amplitude_m=amplitude_m, frequency_hz=float(f), fade_in_s=0.5),
            scenario=dataclasses.replace(scn.scenario, duration_s=duration))
        rec = simulate(s)
        c = rec.columns
        t = c['t_s']
        m = t >= t[-1] - cycles / f + 0.5 * rec.sample_dt_s
        zr = spectra.sine_amplitude(t[m], c['road_m'][m], f)
        body.append(spectra.sine_amplitude(t[m], c['body_z_m'][m], f) / zr)
        if reference is not None:
            dt = s.scenario.timestep_s
            grid = np.arange(int(round(duration / dt)) + 1) * dt
            z_ref = np.interp(t, grid, reference(grid, *s.road_profile(duration).evaluate(grid)))
            ref.append(spectra.sine_amplitude(t[m], z_ref[m], f) / zr)
        fr = road_force(c, rec.static.get('tire_N', 0.0), scn.vehicle)
        fb = body_force(c, scn.vehicle.body_mass_kg)
        force.append(spectra.sine_amplitude(t[m], fb[m], f)
                     / spectra.sine_amplitude(t[m], fr[m], f))
    return Transmissibility(np.asarray(frequencies_hz, dtype=float), np.array(body),
                            np.array(force), None, 'stepped sine',
                            np.array(ref) if reference is not None else None)
