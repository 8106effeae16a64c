"""The validated scenario: the ``[scenario]`` and ``[output]`` tables and the
``Scenario`` record that every kind of run reads (``vehicles.kinds`` builds
it; ``scenario`` reads the files)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from . import params as P
from .damper.damper_params import DamperParams
from .damper.dyno import DynoParams
from .vehicles.roads import Profile, profile

SEED_MAX = 2 ** 63 - 1


@dataclass(frozen=True)
class ScenarioInfo:
    name: str = 'scenario'
    description: str = ''
    # A kind of ``vehicles.kinds.KINDS``: checked where the kind is looked up.
    kind: str = 'road'
    # Up to a year of simulated time; what fits on disk is the outputs' concern.
    duration_s: float = field(default=10.0, metadata=P.bounds(gt=0.0, le=3.2e7))
    # 1 ms: every metric of every bundled scenario within 1 % of a 10x finer
    # step (`dssa validate`, docs/quarter_car.md).
    timestep_s: float = field(default=0.001, metadata=P.bounds(ge=1e-6, le=0.005))
    # NumPy's generators take seeds >= 0.
    seed: int = field(default=1, metadata=P.bounds(ge=0, le=SEED_MAX))

    def problems(self):
        if self.duration_s < 2 * self.timestep_s:
            yield 'duration_s', (f'{self.duration_s!r} must be at least two steps '
                                 f'(timestep_s = {self.timestep_s!r})')


@dataclass(frozen=True)
class OutputParams:
    # Samples per second in timeseries.csv: every physics step up to this rate.
    sample_hz: float = field(default=2000.0, metadata=P.bounds(ge=1.0, le=1e6))
    # timeseries.csv, or timeseries.parquet (needs the parquet extra: pyarrow).
    format: str = field(default='csv', metadata={'choices': ('csv', 'parquet')})
    video: bool = False
    fps: int = field(default=30, metadata=P.bounds(gt=0, le=240))
    size: str = '960x540'

    def problems(self):
        try:
            w, h = (int(v) for v in self.size.lower().split('x'))
            assert 16 <= w <= 7680 and 16 <= h <= 4320
        except (ValueError, AssertionError):
            yield 'size', (f'{self.size!r} must be WIDTHxHEIGHT, from 16x16 to 7680x4320, '
                           'e.g. "960x540"')


@dataclass(frozen=True)
class Scenario:
    scenario: ScenarioInfo
    road: object
    vehicle: object            # the kind's [vehicle] parameters
    damper: DamperParams
    output: OutputParams
    dyno: DynoParams = field(default_factory=DynoParams)
    base_dir: Path | None = None   # for relative paths inside the file
    # Per-group dampers, each the [damper] table with its [damper.GROUP]
    # overrides: a full car's axles ('front', 'rear'), a post rig's corners.
    axle_dampers: dict = field(default_factory=dict)
    # The sections this kind of scenario has besides [scenario], [damper] and
    # [output]: ('road', 'vehicle'), or ('dyno',) for the bench.
    sections: tuple[str, ...] = ('road', 'vehicle')
    # The tire's contact patch the road is enveloped over (0: a point).
    tire_contact_length_m: float = 0.0

    def to_table(self) -> dict:
        t = {'scenario': P.to_table(self.scenario)}
        for name in self.sections:
            t[name] = P.to_table(getattr(self, name))
        t['damper'] = P.to_table(self.damper)
        for axle, d in self.axle_dampers.items():
            t['damper'][axle] = P.to_table(d)
        t['output'] = P.to_table(self.output)
        return t

    def road_profile(self, duration_s: float | None = None) -> Profile:
        """The height under the tire (for the rig: the base motion), enveloped
        over the tire's contact patch when it has one."""
        return profile(self.road, seed=self.scenario.seed, base_dir=self.base_dir,
                       duration_s=self.scenario.duration_s if duration_s is None else duration_s,
                       contact_length_m=self.tire_contact_length_m)

    def with_damper_mode(self, mode: str) -> 'Scenario':
        import dataclasses
        return dataclasses.replace(self, damper=dataclasses.replace(self.damper, mode=mode),
                                   axle_dampers={a: dataclasses.replace(d, mode=mode)
                                                 for a, d in self.axle_dampers.items()})
