"""Scalar results of a road or rig run (the ``metrics.json`` of a run)."""

from __future__ import annotations

import math
import platform

import numpy as np

from ..damper.damper_params import HYDRAULIC_MODES
from . import iso2631, spectra

SPRUNG_BAND_HZ = (0.5, 3.0)
UNSPRUNG_BAND_HZ = (5.0, 25.0)


def rms(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float('nan')


def versions() -> dict:
    import mujoco
    import scipy

    from .. import __version__
    return {'package': __version__, 'mujoco': mujoco.__version__, 'numpy': np.__version__,
            'scipy': scipy.__version__, 'python': platform.python_version()}


def orifice_zones(stroke: np.ndarray, orifice) -> np.ndarray:
    """0 soft, 1 transient, 2 hard for each stroke sample (orifice geometry)."""
    d = np.abs(np.asarray(stroke) - orifice.center_m)
    return np.where(d <= orifice.soft_half_length_m, 0,
                    np.where(d < orifice.soft_half_length_m + orifice.taper_length_m, 1, 2))


def finite_or_none(x):
    """``x``, or None where it is a non-finite float (JSON has no NaN)."""
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


# Columns whose count, sums and extremes the metrics need.
MOMENTS = ('road_m', 'body_acc_mps2', 'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps',
           'damper_force_N', 'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'end_stop_force_N')


class RunMetrics:
    """The metrics of one corner and the body above it, accumulated chunk by chunk.

    ``add(columns)`` takes consecutive chunks of the corner's columns, the
    quarter car's names (``quarter_car.COLUMNS``, or a whole record at once;
    a column the vehicle does not record may be NaN); ``finalize(rec)``
    gives ``metrics.json``.  Memory does not grow with the run: sums,
    extremes, the Wk filter's state (``accumulators.WkFilter``) and the
    Welch spectra of the resonance estimates
    (``accumulators.WelchSpectra``).

    ``corner``: which corner (``kinds.CornerLayout``: its damper, whether it
    has a tire, which parts it records); None: the scenario's one corner.
    """

    def __init__(self, scn, sample_dt_s: float, corner=None):
        from ..vehicles.kinds import kind_of
        from .accumulators import Moments, WelchSpectra, WkFilter
        self.scn = scn
        self.corner = corner if corner is not None else kind_of(scn).layout(scn).corners[0]
        self.dt = sample_dt_s
        self.fs = 1.0 / sample_dt_s
        self.moments = {k: Moments() for k in MOMENTS}
        self.wk = WkFilter(self.fs)
        self.a_w = Moments()
        self.a_w4 = 0.0                 # sum of a_w^4
        self.zones = np.zeros(3, dtype=np.int64)
        self.liftoff = 0
        self.cavitating = 0
        self.parts = tuple(p for p in self.corner.parts if p != 'wheel_z_m' or self.corner.tire)
        self.spectra = WelchSpectra([('road_m', 'road_m')] + [
            p for y in self.parts for p in ((y, y), ('road_m', y))], self.fs)

    @property
    def n(self) -> int:
        return self.moments['road_m'].n

    def add(self, c: dict) -> None:
        for k, acc in self.moments.items():
            acc.add(c[k])
        a_w = self.wk(c['body_acc_mps2'])
        self.a_w.add(a_w)
        self.a_w4 += float(np.sum(a_w ** 4))
        zones = orifice_zones(c['damper_stroke_m'], self.corner.damper.hydraulic.orifice)
        self.zones += np.bincount(zones.ravel(), minlength=3)[:3]
        self.liftoff += int(np.count_nonzero(np.asarray(c['tire_force_N']) <= 0.0))
        self.cavitating += int(np.count_nonzero(c['cavitating']))
        self.spectra.add(c)

    def finalize(self, rec) -> dict:
        """Every scalar of the interface; null where the run has no samples."""
        scn, dt, mo = self.scn, self.dt, self.moments
        n = self.n
        wk_rms = self.a_w.rms()
        acc, stroke, force = mo['body_acc_mps2'], mo['damper_stroke_m'], mo['damper_force_N']
        m = {
            'scenario': scn.scenario.name,
            'kind': scn.scenario.kind,
            'damper_mode': self.corner.damper.mode,
            'road': scn.road.type,
            'speed_mps': scn.road.speed_mps,
            'body_acc_rms_mps2': acc.rms(),
            'body_acc_wk_rms_mps2': wk_rms,
            'body_acc_vdv_mps1_75': (self.a_w4 / self.fs) ** 0.25 if n else None,
            'body_acc_crest_factor': self.a_w.abs_max / wk_rms if wk_rms > 0 else None,
            'body_acc_max_mps2': acc.abs_max,
            'comfort_iso2631': iso2631.comfort(wk_rms) if n else None,
            'susp_defl_rms_m': mo['susp_defl_m'].rms(),
            'susp_defl_max_m': mo['susp_defl_m'].abs_max,
            'damper_stroke_max_m': stroke.hi,      # the largest extension
            'damper_stroke_min_m': stroke.lo,      # the deepest compression (negative)
            'damper_stroke_rms_m': stroke.rms(),
            'damper_vel_rms_mps': mo['damper_vel_mps'].rms(),
            'damper_vel_max_mps': mo['damper_vel_mps'].abs_max,
            'orifice_zone_crossed': bool(self.zones[2] > 0) if n else None,
            'time_soft_s': float(self.zones[0] * dt) if n else None,
            'time_transient_s': float(self.zones[1] * dt) if n else None,
            'time_hard_s': float(self.zones[2] * dt) if n else None,
            'damper_force_max_N': force.abs_max,
            'damper_force_rms_N': force.rms(about=rec.static['damper_N']),
            'damper_energy_J': rec.damper_energy_J,
            'damper_static_force_N': rec.static['damper_N'],
            'end_stop_force_max_N': mo['end_stop_force_N'].abs_max,
        }
        if self.corner.tire:
            tire = mo['tire_force_N']
            static = rec.static['tire_N']
            dyn = tire.rms(about=static)
            m.update({
                'tire_force_static_N': static,
                'tire_force_dyn_rms_N': dyn,
                'tire_force_dyn_ratio': dyn / static,
                'tire_force_min_N': tire.lo,
                'tire_liftoff_s': float(self.liftoff * dt) if n else None,
            })
        else:
            for key in ('tire_force_static_N', 'tire_force_dyn_rms_N', 'tire_force_dyn_ratio',
                        'tire_force_min_N', 'tire_liftoff_s'):
                m[key] = None
        if self.corner.damper.mode in HYDRAULIC_MODES and n:
            m.update({
                'p_comp_max_Pa': mo['p_comp_Pa'].hi,
                'p_comp_min_Pa': mo['p_comp_Pa'].lo,
                'p_reb_max_Pa': mo['p_reb_Pa'].hi,
                'p_reb_min_Pa': mo['p_reb_Pa'].lo,
                'cavitation_s': float(self.cavitating * dt),
            })
        else:
            for key in ('p_comp_max_Pa', 'p_comp_min_Pa', 'p_reb_max_Pa', 'p_reb_min_Pa',
                        'cavitation_s'):
                m[key] = None
        m.update(self._resonances(rec))
        m.update({
            'complete': rec.complete,
            'error': rec.error,
            'sim_duration_s': rec.steps * rec.timestep_s,
            'timestep_s': rec.timestep_s,
            'sample_hz': self.fs,
            'steps': rec.steps,
            'wall_s': rec.wall_s,
            'realtime_factor': (rec.steps * rec.timestep_s / rec.wall_s
                                if rec.wall_s > 0 and rec.steps else None),
            'seed': scn.scenario.seed,
            'versions': versions(),
        })
        return {k: finite_or_none(v) for k, v in m.items()}

    def _resonances(self, rec) -> dict:
        """``resonances`` of the run: of the record where it holds the whole
        run, else the same targets and tests (``spectra.resonance_peak``) on
        the accumulated spectra (Welch segments at half overlap; a run's last
        part shorter than half a segment is left out)."""
        whole = len(rec.columns.get('road_m', ())) == self.n
        if whole and {'body_z_m', 'tube_z_m'} <= set(self.parts):
            return resonances(rec)                        # the whole run at hand
        rig = not self.corner.tire
        source = 'base' if rig else 'road'
        targets = {'sprung': ('body_z_m', SPRUNG_BAND_HZ, 'body'),
                   'unsprung': (None if rig else 'wheel_z_m', UNSPRUNG_BAND_HZ, 'wheel'),
                   'tube': ('tube_z_m', (30.0, 0.4 * self.fs), 'tube')}
        road = self.moments['road_m']
        result = self.spectra.result() if self.spectra.segments else None
        moving = self.n and road.rms(about=road.mean) > 0
        out = {}
        for name, (col, band, part) in targets.items():
            value, note = None, ''
            if col is None:
                note = 'a rig has no wheel: no unsprung-mass mode (see tube_resonance_hz)'
            elif col not in self.parts:
                note = f'the vehicle records no {part} height (no {name} mode estimated)'
            elif result is None or not moving:
                note = _no_spectrum(source, self.n, bool(moving), self.n / self.fs)
            else:
                f, sp, segments = result
                value, why = spectra.resonance_peak(
                    f, sp['road_m', 'road_m'].real, sp[col, col].real, sp['road_m', col],
                    segments, band)
                nperseg = self.spectra.nperseg
                note = why or (f'peak of |H1| {source} -> {part} displacement in '
                               f'{band[0]:g}-{band[1]:.3g} Hz ({segments} Welch segments of '
                               f'{nperseg / self.fs:.3g} s, resolution '
                               f'{self.fs / nperseg:.3g} Hz)')
            out[f'{name}_resonance_hz'] = value
            out[f'{name}_resonance_note'] = note
        return out


def _no_spectrum(source: str, n: int, moving: bool, duration_s: float) -> str:
    """Why a run shows no resonance: no samples, an input that does not move,
    or one too short for a spectrum (a transient, not a broadband input)."""
    if not n:
        return 'no samples'
    if not moving:
        return f'the {source} does not move'
    return (f'the {source} input is not broadband: {duration_s:.3g} s is too short for a '
            'spectrum (a transient such as a bump; a random road or a chirp shows the modes)')


def road_metrics(rec, scn) -> dict:
    """Every scalar of the interface for a finished (or stopped) run held in
    memory: ``RunMetrics`` fed the whole record at once."""
    acc = RunMetrics(scn, rec.sample_dt_s)
    acc.add(rec.columns)
    return acc.finalize(rec)


def resonances(rec) -> dict:
    """The vehicle's resonances from its response, where the run can show them.

    Each is the interior peak of |H1| from the road (rig: the base) to a
    part's displacement (``spectra.resonance_peak``), with a one-line note:
    what was measured, or why there is no value (null).  Road runs: the
    sprung-mass mode (body) in ``SPRUNG_BAND_HZ``, the wheel hop (wheel) in
    ``UNSPRUNG_BAND_HZ``, and the tube on its bush (tube) from 30 Hz to 0.4 x
    the sampling rate.  Rig runs have no wheel: the body on the spring, the
    tube on the bush, and no unsprung mode.
    """
    c = rec.columns
    fs = 1.0 / rec.sample_dt_s
    road = np.asarray(c['road_m'], dtype=float)
    rig = not np.isfinite(c['wheel_z_m']).all()
    targets = {'sprung': ('body_z_m', SPRUNG_BAND_HZ, 'body'),
               'unsprung': (None, UNSPRUNG_BAND_HZ, 'wheel') if rig else
               ('wheel_z_m', UNSPRUNG_BAND_HZ, 'wheel'),
               'tube': ('tube_z_m', (30.0, 0.4 * fs), 'tube')}
    source = 'base' if rig else 'road'
    out = {}
    w = spectra.welch_settings(len(road), fs)
    have = len(road) >= w.nperseg and np.std(road) > 0
    if have:
        f, p_in = spectra.cross_spectrum(road, road, fs, w.nperseg, w.noverlap)
    for name, (col, band, part) in targets.items():
        value, note = None, ''
        if col is None:
            note = 'a rig has no wheel: no unsprung-mass mode (see tube_resonance_hz)'
        elif not have:
            note = _no_spectrum(source, len(road), bool(len(road) and np.std(road) > 0),
                                len(road) / fs)
        else:
            y = np.asarray(c[col], dtype=float)
            _, p_out = spectra.cross_spectrum(y, y, fs, w.nperseg, w.noverlap)
            _, p_cross = spectra.cross_spectrum(road, y, fs, w.nperseg, w.noverlap)
            value, why = spectra.resonance_peak(f, p_in.real, p_out.real, p_cross,
                                                w.segments, band)
            note = why or (f'peak of |H1| {source} -> {part} displacement in '
                           f'{band[0]:g}-{band[1]:.3g} Hz ({w.segments} Welch segments of '
                           f'{w.nperseg / fs:.3g} s, resolution {w.resolution_hz:.3g} Hz)')
        out[f'{name}_resonance_hz'] = value
        out[f'{name}_resonance_note'] = note
    return out


# -- A vehicle of several corners ----------------------------------------------

# The per-corner columns of the quarter car, as a corner's view names them.
CORNER_FIELDS = ('road_m', 'road_vel_mps', 'wheel_z_m', 'wheel_vel_mps', 'tube_z_m',
                 'tube_vel_mps', 'piston_z_m', 'piston_vel_mps', 'body_z_m', 'body_vel_mps',
                 'susp_defl_m', 'damper_stroke_m', 'damper_vel_mps', 'damper_force_N',
                 'tire_force_N', 'p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2',
                 'top_mount_force_N', 'cavitating', 'end_stop_force_N')
CORNER_KEYS = ('tire_force_static_N', 'tire_force_dyn_rms_N', 'tire_force_dyn_ratio',
               'tire_force_min_N', 'tire_liftoff_s', 'susp_defl_rms_m', 'susp_defl_max_m',
               'damper_stroke_max_m', 'damper_stroke_min_m', 'damper_stroke_rms_m',
               'damper_vel_rms_mps', 'damper_vel_max_mps', 'orifice_zone_crossed', 'time_soft_s',
               'time_transient_s',
               'time_hard_s', 'damper_force_max_N', 'damper_force_rms_N', 'damper_energy_J',
               'damper_static_force_N', 'p_comp_max_Pa', 'p_comp_min_Pa', 'p_reb_max_Pa',
               'p_reb_min_Pa', 'cavitation_s', 'sprung_resonance_hz', 'unsprung_resonance_hz',
               'end_stop_force_max_N')
# The worst corner at the top level: how to combine the corners.
WORST = {'tire_force_dyn_rms_N': max, 'tire_force_min_N': min, 'tire_liftoff_s': max,
         'susp_defl_rms_m': max, 'susp_defl_max_m': max, 'damper_stroke_max_m': max,
         'damper_stroke_min_m': min, 'damper_stroke_rms_m': max, 'damper_vel_rms_mps': max,
         'damper_vel_max_mps': max,
         'damper_force_max_N': max, 'damper_force_rms_N': max, 'damper_energy_J': sum,
         'orifice_zone_crossed': any, 'p_comp_max_Pa': max, 'p_comp_min_Pa': min,
         'p_reb_max_Pa': max, 'p_reb_min_Pa': min, 'cavitation_s': max,
         'end_stop_force_max_N': max}
# The time in each orifice zone at the top level: the mean of the corners.
ZONE_KEYS = ('time_soft_s', 'time_transient_s', 'time_hard_s')
SITE_KEYS = ('acc_rms_mps2', 'acc_wk_rms_mps2', 'acc_vdv_mps1_75')


def corner_columns(columns: dict, corner, site) -> dict:
    """One corner's columns of a record or chunk as the quarter car's names
    (NaN for what the vehicle does not record), with the comfort ``site``'s
    acceleration as ``body_acc_mps2``."""
    n = len(columns['t_s'])
    cols = {k: columns.get(corner.prefix + k, np.full(n, np.nan)) for k in CORNER_FIELDS}
    cols['body_acc_mps2'] = columns[site.acc]
    return cols


def site_columns(columns: dict, corner, site) -> dict:
    """A comfort site as a quarter car's body (over the first corner's
    columns): its comfort metrics are read from these."""
    cols = corner_columns(columns, corner, site)
    cols['body_z_m'] = columns[site.z]
    return cols


def _view(rec, corner, columns: dict):
    import dataclasses
    return dataclasses.replace(
        rec, columns=columns, damper_energy_J=rec.static['damper_energy_J'][corner.name],
        static={'tire_N': rec.static['tire_N'][corner.name],
                'damper_N': rec.static['damper_N'][corner.name]})


class VehicleMetrics:
    """The metrics of a vehicle of several corners, accumulated chunk by chunk.

    ``RunMetrics`` on views of each chunk (``layout``: ``kinds.Layout``): each
    comfort site as a body (``site_columns``) and each corner
    (``corner_columns``); the body angles by ``accumulators.Moments``.  The
    keys: the first site's comfort metrics at the top level (``body_acc_*``)
    and every site's as ``<site>_acc_*``; each corner's with its prefix
    (``fl_tire_force_dyn_rms_N``, ...) and at the top level the worst corner
    (``WORST``: largest rms and maxima, smallest minimum, total dissipated
    energy; the zones' times the corners' mean), so that tables comparing
    runs read the same for every vehicle.  Memory does not grow with the run.
    """

    def __init__(self, scn, sample_dt_s: float, layout):
        from .accumulators import Moments
        self.scn, self.layout = scn, layout
        first = layout.corners[0]
        self.sites = {s.name: RunMetrics(scn, sample_dt_s, first) for s in layout.sites}
        self.corners = {c.name: RunMetrics(scn, sample_dt_s, c) for c in layout.corners}
        self.angles = {a: Moments() for a in layout.angles}

    @property
    def n(self) -> int:
        return next(iter(self.sites.values())).n

    def add(self, columns: dict) -> None:
        first = self.layout.corners[0]
        for site in self.layout.sites:
            self.sites[site.name].add(site_columns(columns, first, site))
        for c in self.layout.corners:
            self.corners[c.name].add(corner_columns(columns, c, self.layout.sites[0]))
        for a, acc in self.angles.items():
            acc.add(columns[a])

    def finalize(self, rec) -> dict:
        """Every scalar of the run; null where the run has no samples."""
        from ..vehicles.kinds import kind_of
        scn, layout = self.scn, self.layout
        first = layout.corners[0]
        sites = {s.name: self.sites[s.name].finalize(
                     _view(rec, first, site_columns(rec.columns, first, s)))
                 for s in layout.sites}
        corners = {c.name: self.corners[c.name].finalize(
                       _view(rec, c, corner_columns(rec.columns, c, layout.sites[0])))
                   for c in layout.corners}
        body = sites[layout.sites[0].name]
        out = {k: v for k, v in body.items() if k not in CORNER_KEYS}
        out['kind'] = scn.scenario.kind
        # one mode, or each group's where they differ ("front-dssa+rear-hard")
        out['damper_mode'] = kind_of(scn).mode_label(scn)
        out['damper_modes'] = {a: d.mode for a, d in scn.axle_dampers.items()}
        mass = layout.total_mass_kg if layout.total_mass_kg is not None else \
            rec.static.get('total_mass_kg')
        out['vehicle_mass_kg'] = mass
        for a, acc in self.angles.items():
            stem = a[:-len('_rad')]
            out[f'{stem}_rms_rad'] = acc.rms()
            out[f'{stem}_max_rad'] = acc.abs_max
        for s in layout.sites:
            if s.name == 'body':
                continue
            for key in SITE_KEYS:
                out[f'{s.name}_{key}'] = sites[s.name][f'body_{key}']
            out[f'{s.name}_comfort_iso2631'] = sites[s.name]['comfort_iso2631']
        for key in CORNER_KEYS:
            values = [corners[c.name][key] for c in layout.corners]
            if key in WORST:
                out[key] = (None if any(v is None for v in values) else WORST[key](values))
            elif key in ZONE_KEYS:
                out[key] = (None if any(v is None for v in values)
                            else float(np.mean(values)))
            else:
                out[key] = None
            for c in layout.corners:
                out[f'{c.name}_{key}'] = corners[c.name][key]
        return {k: finite_or_none(v) if not isinstance(v, dict) else v
                for k, v in out.items()}


def extrapolation_notes(scn, m: dict) -> str | None:
    """Where a table damper, or a fitted one (``data_velocity_range_mps``), ran
    faster than its data reach, in words (``dampers.extrapolation_note``), per
    corner; None where none did."""
    from ..damper.dampers import extrapolation_note, make_damper
    from ..vehicles.kinds import kind_of
    notes = []
    for c in kind_of(scn).layout(scn).corners:
        speed = m.get(f'{c.name}_damper_vel_max_mps' if c.prefix else 'damper_vel_max_mps')
        known = c.damper.data_velocity_range_mps
        if speed is None or (c.damper.mode != 'table' and known == (0.0, 0.0)):
            continue
        note = extrapolation_note(make_damper(c.damper, base_dir=scn.base_dir), speed,
                                  known if known != (0.0, 0.0) else None)
        if note:
            notes.append(f'{c.name}: {note}' if c.prefix else note)
    return '; '.join(notes) or None


def accumulator(scn, sample_dt_s: float):
    """The metrics' accumulator of a run of ``scn``: ``RunMetrics`` for a
    vehicle of one corner, ``VehicleMetrics`` for several."""
    from ..vehicles.kinds import kind_of
    layout = kind_of(scn).layout(scn)
    if layout.single:
        return RunMetrics(scn, sample_dt_s, layout.corners[0])
    return VehicleMetrics(scn, sample_dt_s, layout)


def run_metrics(rec, scn) -> dict:
    """Every scalar of a finished (or stopped) run held in memory: the
    accumulator (``accumulator``) fed the whole record at once."""
    acc = accumulator(scn, rec.sample_dt_s)
    acc.add(rec.columns)
    return acc.finalize(rec)
