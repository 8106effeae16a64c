"""The damper test bench (seed section G): test programmes and their results.

A hydraulic actuator moves the tube through a prescribed stroke; the rod is
held by a load cell.  This module is the bench's programme and its results
(no MuJoCo): ``cases`` gives each test's stroke, ``measured`` makes a
``Test`` of a stroke's damper forces and load-cell reading, and the tables
are the files the bench writes.  ``mj.dyno_bench.run_dyno`` drives the damper
model through each test with ``dampers.run_stroke`` and reads the load cell of
the MuJoCo bench (``models/damper_dyno.xml``), which with the rod's weight
tared is the damper force, tension positive.

Programmes (``[dyno]``):
  ``sine``      each amplitude at each frequency, ``frequencies_hz``, or at the
                frequency giving each peak velocity, ``peak_velocities_mps``
                (give one of the two; with neither, the peak velocities
                ``DEFAULT_PEAK_VELOCITIES``): concentric curves in the phase
                plane, as in the seed;
  ``triangle``  constant-velocity strokes of each amplitude at each velocity
                (or at ``4 a f`` for each frequency);
  ``random``    band-limited random stroke (2-30 Hz in the seed).
``settle_cycles`` are driven first (faded in) and discarded; ``cycles`` are
recorded.

Step: each test runs at the scenario's ``timestep_s`` or finer, at least
``SAMPLES_PER_CYCLE`` steps per cycle of its frequency (for the random test,
of its band's upper edge), because the backward-Euler pressures converge at
first order in the step: the work per cycle of a 30 Hz loop is then within
1 % of a ten times finer step (``bench_step``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import params as P


DEFAULT_PEAK_VELOCITIES = (0.05, 0.13, 0.26, 0.52, 1.04)   # m/s
SAMPLES_PER_CYCLE = 1000


@dataclass(frozen=True)
class DynoParams:
    test: str = field(default='sine', metadata={'choices': ('sine', 'triangle', 'random')})
    amplitudes_m: tuple[float, ...] = field(default=(0.005, 0.012, 0.025, 0.05),
                                            metadata=P.bounds(gt=0.0, le=1.0,
                                                              plausible=(0.0, 0.15)))
    # One of the two; with neither, DEFAULT_PEAK_VELOCITIES.
    frequencies_hz: tuple[float, ...] = field(default=(), metadata=P.bounds(gt=0.0, le=1e3))
    peak_velocities_mps: tuple[float, ...] = field(default=(),
                                                   metadata=P.bounds(gt=0.0, le=100.0,
                                                                     plausible=(0.0, 10.0)))
    cycles: int = field(default=2, metadata={'ge': 1, 'le': 1000})
    settle_cycles: int = field(default=1, metadata={'ge': 0, 'le': 100})
    random_band_hz: tuple[float, ...] = field(default=(2.0, 30.0), metadata=P.positive)
    random_rms_m: float = field(default=0.004, metadata=P.positive)
    random_duration_s: float = field(default=20.0, metadata=P.bounds(gt=0.0, le=1e5))

    def problems(self):
        if self.frequencies_hz and self.peak_velocities_mps:
            yield 'frequencies_hz', (
                f'{list(self.frequencies_hz)!r} and peak_velocities_mps = '
                f'{list(self.peak_velocities_mps)!r} are both given: give one of the two '
                '(set the other to [])')
        if len(self.random_band_hz) != 2 or self.random_band_hz[0] >= self.random_band_hz[1]:
            yield 'random_band_hz', f'{list(self.random_band_hz)!r} must be [low, high] in Hz'


@dataclass
class Test:
    """One test of a programme and what was measured in it."""

    amplitude_m: float
    frequency_hz: float           # NaN for the random test
    peak_vel_mps: float
    t_s: np.ndarray
    stroke_m: np.ndarray
    vel_mps: np.ndarray
    force_N: np.ndarray
    pressures: np.ndarray         # (n, 3) p_comp, p_reb, p_res; NaN without hydraulics
    cycles: int
    static_force_N: float = math.nan   # the damper's force at rest at mid-stroke (gas force)

    @property
    def energy_per_cycle_J(self) -> float:
        dt = self.t_s[1] - self.t_s[0]
        return float(np.sum(self.force_N * self.vel_mps) * dt / self.cycles)


def programme(p: DynoParams):
    """(amplitude, frequency or velocity) pairs of a sine or triangle programme."""
    velocities = p.peak_velocities_mps or (() if p.frequencies_hz else DEFAULT_PEAK_VELOCITIES)
    for a in p.amplitudes_m:
        for v in velocities:
            yield a, (v / (2 * math.pi * a) if p.test == 'sine' else v)
        for f in p.frequencies_hz:
            yield a, (f if p.test == 'sine' else 4 * a * f)


def bench_step(frequency_hz: float, timestep_s: float) -> float:
    """The step of a test at ``frequency_hz``: ``timestep_s`` or finer, at least
    ``SAMPLES_PER_CYCLE`` per cycle."""
    return min(timestep_s, 1.0 / (SAMPLES_PER_CYCLE * frequency_hz))



def sine_stroke(a: float, f: float, settle: int, cycles: int, dt: float):
    """Stroke of a sine test, faded in over the settle cycles; (t, x, record mask)."""
    n_total = settle + cycles
    t = np.arange(int(round(n_total / f / dt)) + 1) * dt
    fade = np.clip(t * f / max(settle, 1e-9), 0, 1) if settle else np.ones_like(t)
    fade = 0.5 - 0.5 * np.cos(np.pi * fade)
    x = a * fade * np.sin(2 * np.pi * f * t)
    return t, x, t >= settle / f - 1e-12


def triangle_stroke(a: float, v: float, settle: int, cycles: int, dt: float):
    """Constant-velocity strokes between -a and +a; (t, x, record mask)."""
    period = 4 * a / v
    t = np.arange(int(round((settle + cycles) * period / dt)) + 1) * dt
    phase = (t / period) % 1.0
    x = a * np.where(phase < 0.25, 4 * phase, np.where(phase < 0.75, 2 - 4 * phase,
                                                      4 * phase - 4))
    return t, x, t >= settle * period - 1e-12


def random_stroke(p: DynoParams, dt: float, seed: int):
    """Band-limited Gaussian stroke of rms ``random_rms_m``, faded in and out."""
    n = int(round(p.random_duration_s / dt)) + 1
    rng = np.random.default_rng(seed)
    f = np.fft.rfftfreq(n, dt)
    band = (f >= p.random_band_hz[0]) & (f <= p.random_band_hz[1])
    spec = np.where(band, np.exp(2j * np.pi * rng.uniform(size=f.shape)), 0)
    x = np.fft.irfft(spec, n)
    t = np.arange(n) * dt
    ramp = np.clip(np.minimum(t, t[-1] - t) / 0.5, 0, 1)
    x *= 0.5 - 0.5 * np.cos(np.pi * ramp)
    x *= p.random_rms_m / np.sqrt(np.mean(x ** 2))
    return t, x, t >= 0.5


def cases(p: DynoParams, timestep_s: float, seed: int):
    """The strokes of the programme: (amplitude, frequency or velocity, step,
    (t, x, record mask)) per test (``q`` is NaN for the random test)."""
    if p.test == 'random':
        dt = bench_step(p.random_band_hz[1], timestep_s)
        return [(p.random_rms_m, math.nan, dt, random_stroke(p, dt, seed))]
    make = sine_stroke if p.test == 'sine' else triangle_stroke
    out = []
    for a, q in programme(p):
        dt = bench_step(q if p.test == 'sine' else q / (4 * a), timestep_s)
        out.append((a, q, dt, make(a, q, p.settle_cycles, p.cycles, dt)))
    return out


def measured(p: DynoParams, a: float, q: float, t: np.ndarray, x: np.ndarray,
             rec: np.ndarray, r: dict, force_N: np.ndarray,
             static_force_N: float = math.nan) -> Test:
    """The ``Test`` of one case: ``r`` is ``dampers.run_stroke``'s result on the
    whole stroke ``x``, ``force_N`` the load cell's reading on the recorded
    samples ``rec``, ``static_force_N`` the damper's force at rest at
    mid-stroke (N; for a gas-charged damper its gas force)."""
    pressures = np.column_stack([r['p_comp_Pa'][rec], r['p_reb_Pa'][rec],
                                 r['p_res_Pa'][rec]])
    if p.test == 'sine':
        f, v_peak, cycles = q, 2 * math.pi * q * a, p.cycles
    elif p.test == 'triangle':
        f, v_peak, cycles = q / (4 * a), q, p.cycles
    else:
        f, v_peak, cycles = math.nan, float(np.abs(r['vel_mps'][rec]).max()), 1
    return Test(a, f, v_peak, t[rec] - t[rec][0], x[rec], r['vel_mps'][rec], force_N,
                pressures, cycles, float(static_force_N))


def loops_table(tests: list[Test]) -> dict[str, np.ndarray]:
    """The columns of loops.csv."""
    cat = np.concatenate
    return {'amplitude_m': cat([np.full(len(t.t_s), t.amplitude_m) for t in tests]),
            'frequency_hz': cat([np.full(len(t.t_s), t.frequency_hz) for t in tests]),
            't_s': cat([t.t_s for t in tests]), 'stroke_m': cat([t.stroke_m for t in tests]),
            'vel_mps': cat([t.vel_mps for t in tests]), 'force_N': cat([t.force_N for t in tests])}


def characteristic_table(tests: list[Test]) -> dict[str, np.ndarray]:
    """The columns of characteristic.csv: one row per test.

    ``force_rebound_N`` / ``force_compression_N`` are the largest and the
    smallest force of the recorded cycles (tension positive, N); the
    ``*_gas_compensated_N`` columns are the same less the static force
    ``F_s`` (the force at rest at mid-stroke, for a gas-charged damper
    ``-(p_g0 - p_atm) A_rod``), as a dyno reports the damping alone:
    ``F_gc = F - F_s``.
    """
    static = np.array([t.static_force_N for t in tests])
    reb = np.array([t.force_N.max() for t in tests])
    com = np.array([t.force_N.min() for t in tests])
    return {'amplitude_m': np.array([t.amplitude_m for t in tests]),
            'frequency_hz': np.array([t.frequency_hz for t in tests]),
            'peak_vel_mps': np.array([t.peak_vel_mps for t in tests]),
            'force_rebound_N': reb,
            'force_compression_N': com,
            'energy_per_cycle_J': np.array([t.energy_per_cycle_J for t in tests]),
            'static_force_N': static,
            'force_rebound_gas_compensated_N': reb - static,
            'force_compression_gas_compensated_N': com - static}


def loop_area(test: Test) -> float:
    """Area of the force-velocity loop over the recorded cycles, N m/s."""
    v, f = test.vel_mps, test.force_N
    return float(abs(0.5 * np.sum(v * np.roll(f, -1) - np.roll(v, -1) * f)) / test.cycles)
