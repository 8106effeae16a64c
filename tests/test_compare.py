"""The comparison's four modes, the seed's claims and the comfort / road-holding trade-off."""

import csv
import inspect
import json
import math

import numpy as np
import pytest

from dssa_mujoco.analysis import claims as C, spectra, tradeoff as T
from dssa_mujoco.apps.compare import DEFAULT_MODES, compare
from dssa_mujoco.files import read_csv
from dssa_mujoco.scenario import load_scenario


# --- claims, on spectra whose band sums are known -------------------------------------

def _flat_psds(levels: dict):
    """PSDs on 0..50 Hz, constant ``levels[mode] = (sprung, unsprung)`` in the two bands."""
    f = np.linspace(0.0, 50.0, 401)
    bands = {'sprung': (0.8, 1.7), 'unsprung': (8.0, 16.0)}
    psd = {}
    for mode, (lo, hi) in levels.items():
        p = np.ones_like(f)
        p[(f >= 0.8) & (f <= 1.7)] = lo
        p[(f >= 8.0) & (f <= 16.0)] = hi
        psd[mode] = p
    return f, psd, bands


WK = {'passive': 1.0, 'soft': 0.9, 'hard': 1.0, 'dssa': 0.95}


def test_claims_follow_the_log_distances():
    # sprung: dssa 1.05 x passive, soft 1.3 x: nearer passive.  unsprung: dssa 1.2,
    # soft 1.25, hard 1.0: nearer soft.
    f, psd, bands = _flat_psds({'passive': (1, 1), 'soft': (1.3, 1.25), 'hard': (1, 1),
                                'dssa': (1.05, 1.2)})
    judged = {c.claim: c for c in C.judge(f, psd, WK, bands)}
    assert [c for c in judged] == list(C.CLAIMS)
    assert all(c.reproduced for c in judged.values())
    assert judged['sprung_similar_to_passive'].numbers['dssa/passive'] == pytest.approx(1.05)
    assert judged['unsprung_soft'].numbers['soft/passive'] == pytest.approx(1.25)
    assert C.log_distances(judged['unsprung_soft']) == pytest.approx(
        (abs(math.log(1.2 / 1.25)), math.log(1.2)))
    # the other way: dssa sprung 1.25 (nearer soft), unsprung 1.05 (nearer hard), worse comfort
    f, psd, bands = _flat_psds({'passive': (1, 1), 'soft': (1.3, 1.25), 'hard': (1, 1),
                                'dssa': (1.25, 1.05)})
    worse = dict(WK, dssa=1.01)
    assert not any(c.reproduced for c in C.judge(f, psd, worse, bands))


def test_claims_need_the_four_modes():
    f, psd, bands = _flat_psds({'passive': (1, 1), 'dssa': (1, 1)})
    with pytest.raises(ValueError, match='soft'):
        C.judge(f, psd, WK, bands)


def test_claims_csv_columns_and_bands():
    f, psd, bands = _flat_psds({'passive': (1, 1), 'soft': (1.3, 1.25), 'hard': (1, 1),
                                'dssa': (1.05, 1.2)})
    rows = list(csv.DictReader(C.csv_text(C.judge(f, psd, WK, bands)).splitlines()))
    assert list(rows[0]) == ['claim', 'band_hz', 'value', 'verdict']
    assert [r['claim'] for r in rows] == list(C.CLAIMS)
    assert rows[0]['band_hz'] == '0.80-1.70' and rows[2]['band_hz'] == ''
    assert {r['verdict'] for r in rows} <= {'reproduced', 'not reproduced'}
    assert 'dssa/passive=1.05' in rows[0]['value']


def test_bands_are_octaves_about_the_measured_resonance_or_the_linear_model():
    scn, _ = load_scenario('iso8608_C_60kmh')
    b = C.resonance_bands({'sprung_resonance_hz': 1.2, 'unsprung_resonance_hz': 11.0},
                          scn.vehicle)
    assert b['sprung'] == pytest.approx((1.2 / math.sqrt(2), 1.2 * math.sqrt(2)))
    assert b['unsprung'][1] / b['unsprung'][0] == pytest.approx(2.0)
    assert b['sprung_source'] == 'measured'
    fallback = C.resonance_bands({'sprung_resonance_hz': None}, scn.vehicle)
    f1, f2 = C.modal_frequencies_hz(scn.vehicle)
    assert fallback['unsprung_source'] == 'linear model'
    assert math.sqrt(fallback['unsprung'][0] * fallback['unsprung'][1]) == pytest.approx(f2)
    # the two lowest modes of the linear car are the classic quarter car's: body on
    # the spring, wheel on spring plus tire (mounts stiff), within a few per cent
    v = scn.vehicle
    ms, mu = v.body_mass_kg + v.piston_mass_kg, v.wheel_mass_kg + v.tube_mass_kg
    ks = v.spring_k_N_per_m
    kt = v.tire_k_N_per_m
    assert f1 == pytest.approx(math.sqrt(ks * kt / (ks + kt) / ms) / (2 * math.pi), rel=0.05)
    assert f2 == pytest.approx(math.sqrt((ks + kt) / mu) / (2 * math.pi), rel=0.05)


# --- the trade-off geometry ----------------------------------------------------------

def test_signed_distance_sides():
    line = np.array([[100.0, 100.0], [110.0, 90.0]])      # worse comfort -> worse holding
    assert T.signed_distance(np.array([104.0, 94.0]), line) == pytest.approx(
        math.sqrt(2), rel=1e-9)                            # below-left: better
    assert T.signed_distance(np.array([106.0, 96.0]), line) == pytest.approx(
        -math.sqrt(2), rel=1e-9)
    assert T.signed_distance(np.array([105.0, 95.0]), line) == pytest.approx(0.0, abs=1e-12)


def _m(x, y):
    return {T.X_KEY: x, T.Y_KEY: y}


def test_tradeoff_sentence_agrees_with_the_geometry():
    base = {'passive': _m(800, 0.9), 'hard': _m(800, 0.9), 'soft': _m(900, 0.8)}
    blends = {0.5: _m(850, 0.85)}
    better = T.analyse({**base, 'dssa': _m(850, 0.84)}, blends)
    assert better.side == 'better' and better.distance_pct > 0
    assert better.wk_line_mps2 == pytest.approx(0.85)
    assert better.wk_change_pct == pytest.approx(100 * (0.84 / 0.85 - 1))
    assert better.tire_line_N == pytest.approx(860.0)
    assert 'better side' in better.sentence() and '-1.18 %' in better.sentence()
    worse = T.analyse({**base, 'dssa': _m(850, 0.86)}, blends)
    assert worse.side == 'worse' and 'worse side' in worse.sentence()
    on = T.analyse({**base, 'dssa': _m(850, 0.85)}, blends)
    assert on.side == 'on'
    # without blends the line is the straight soft-hard segment
    seg = T.analyse({**base, 'dssa': _m(850, 0.84)})
    assert len(seg.line) == 2 and not seg.blends_run and 'segment' in seg.sentence()
    assert T.analyse({'passive': _m(800, 0.9), 'dssa': _m(850, 0.84)}) is None


def test_blend_scales_the_orifice_of_a_fixed_damper():
    scn, _ = load_scenario('iso8608_C_60kmh')
    b = T.blend(scn, 0.25)
    o, o0 = b.damper.hydraulic.orifice, scn.damper.hydraulic.orifice
    assert b.damper.mode == 'soft'
    assert o.width_m * o.height_m == pytest.approx(0.25 * o0.width_m * o0.height_m)
    assert b.damper.hydraulic.piston_valve == scn.damper.hydraulic.piston_valve
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError):
            T.blend(scn, bad)


# --- the main job ---------------------------------------------------------------------

def test_compare_defaults_to_the_four_modes():
    assert inspect.signature(compare).parameters['modes'].default == DEFAULT_MODES
    assert DEFAULT_MODES == ('passive', 'soft', 'hard', 'dssa')


@pytest.fixture(scope='module')
def main_job(tmp_path_factory):
    scn, _ = load_scenario('iso8608_C_60kmh')
    out = tmp_path_factory.mktemp('cmp') / 'c'
    compare(scn, out=out, quiet=True, workers=2)
    return out


def _metrics(out, mode):
    return json.loads((out / mode / 'metrics.json').read_text())


@pytest.mark.slow
def test_main_job_claims_recomputed_from_the_written_runs(main_job):
    rows = {r['claim']: r for r in csv.DictReader((main_job / 'claims.csv').open())}
    assert list(rows) == list(C.CLAIMS)
    cols = {m: read_csv(main_job / m / 'timeseries.csv') for m in DEFAULT_MODES}
    fs = 1.0 / (cols['passive']['t_s'][1] - cols['passive']['t_s'][0])
    psd = {}
    for m in DEFAULT_MODES:
        f, psd[m], _ = spectra.psd(cols[m]['susp_defl_m'], fs)
    passive = _metrics(main_job, 'passive')
    for name, key, near, far in (('sprung_similar_to_passive', 'sprung', 'passive', 'soft'),
                                 ('unsprung_soft', 'unsprung', 'soft', 'hard')):
        lo, hi = map(float, rows[name]['band_hz'].split('-'))
        f0 = passive[f'{key}_resonance_hz']
        assert lo < f0 < hi and hi / lo == pytest.approx(2.0, rel=0.01)
        s = {m: np.sum(psd[m][(f >= lo) & (f <= hi)]) for m in DEFAULT_MODES}
        value = dict(kv.split('=') for kv in rows[name]['value'].split('; '))
        assert float(value['dssa/passive']) == pytest.approx(s['dssa'] / s['passive'], rel=2e-3)
        ok = abs(np.log(s['dssa'] / s[near])) < abs(np.log(s['dssa'] / s[far]))
        assert rows[name]['verdict'] == ('reproduced' if ok else 'not reproduced')
    wk = {m: _metrics(main_job, m)['body_acc_wk_rms_mps2'] for m in ('passive', 'dssa')}
    assert rows['comfort_improves']['verdict'] == (
        'reproduced' if wk['dssa'] < wk['passive'] else 'not reproduced')
    # softer damping lets the wheel move more at wheel hop: soft above hard there
    assert float(dict(kv.split('=') for kv in rows['unsprung_soft']['value'].split('; '))[
        'soft/passive']) > 1.0


@pytest.mark.slow
def test_main_job_tradeoff_blends_lie_between_soft_and_hard(main_job):
    rows = list(csv.DictReader((main_job / 'tradeoff.csv').open()))
    pts = {r['label']: (float(r['tire_force_dyn_rms_N']), float(r['body_acc_wk_rms_mps2']))
           for r in rows}
    for mode in DEFAULT_MODES:
        m = _metrics(main_job, mode)
        assert pts[mode] == pytest.approx((m[T.X_KEY], m[T.Y_KEY]), rel=1e-9)
    line = sorted((float(r['orifice_fraction']), pts[r['label']]) for r in rows
                  if r['orifice_fraction'])
    assert [s for s, _ in line] == [0.0, *T.BLEND_FRACTIONS, 1.0]
    xs = np.array([p[0] for _, p in line])
    ys = np.array([p[1] for _, p in line])
    # a wider-open orifice: more tire load, less body acceleration, step by step
    assert np.all(np.diff(xs) > 0) and np.all(np.diff(ys) < 0)
    # the DSSA's side, recomputed from the table, is the one the report states
    x, y = pts['dssa']
    wk_line = np.interp(x, xs, ys)
    html = (main_job / 'report.html').read_text()
    side = 'better side' if y < wk_line else 'worse side'
    assert side in html
    assert f'{100 * (y / wk_line - 1):+.2f} %' in html


@pytest.mark.slow
def test_main_job_report_leads_with_passive_against_dssa(main_job):
    html = (main_job / 'report.html').read_text()
    assert '<h1>iso8608_C_60kmh: passive vs dssa vs soft vs hard</h1>' in html
    assert 'The passive damper is ' in html
    assert html.index('The seed paper') < html.index('Comfort against road holding') < \
        html.index('Displacement sensitivity on the road') < html.index('Time histories')
    assert ('Reproduced:' in html) or ('None of the claims is reproduced' in html)
    for p in ('deflection_psd', 'tradeoff', 'force_stroke_at_velocity'):
        assert (main_job / 'plots' / f'{p}.png').stat().st_size > 10_000


@pytest.mark.slow
def test_dssa_is_softer_in_the_soft_zone_at_a_fixed_velocity(main_job):
    """What the displacement-sensitivity plot shows, as numbers: in rebound at
    0.1 +- 0.02 m/s the DSSA's force in the soft zone is below passive's, and in
    the hard zone the two agree."""
    scn, _ = load_scenario('iso8608_C_60kmh')
    o = scn.damper.hydraulic.orifice
    force = {}
    for m in ('passive', 'dssa'):
        c = read_csv(main_job / m / 'timeseries.csv')
        sel = (c['damper_vel_mps'] > 0.08) & (c['damper_vel_mps'] < 0.12)
        d = np.abs(c['damper_stroke_m'] - o.center_m)
        soft = sel & (d < o.soft_half_length_m)
        hard = sel & (d > o.soft_half_length_m + o.taper_length_m)
        force[m] = np.median(c['damper_force_N'][soft]), np.median(c['damper_force_N'][hard])
    assert force['dssa'][0] < 0.5 * force['passive'][0]
    assert force['dssa'][1] == pytest.approx(force['passive'][1], rel=0.1)


@pytest.mark.slow
def test_two_modes_write_no_claims_and_clear_stale_ones(tmp_path):
    scn, _ = load_scenario('bump_30kmh')
    out = tmp_path / 'c'
    out.mkdir()
    (out / 'claims.csv').write_text('stale\n')
    (out / 'tradeoff.csv').write_text('stale\n')
    compare(scn, ['passive', 'dssa'], out=out, force=True, quiet=True, workers=1)
    assert not (out / 'claims.csv').exists() and not (out / 'tradeoff.csv').exists()
    html = (out / 'report.html').read_text()
    assert 'Judged only when passive, soft, hard and dssa are all compared' in html
    assert 'Comfort against road holding' not in html


@pytest.mark.slow
def test_a_rig_has_no_unsprung_mass_to_judge_claims_on(tmp_path):
    scn, _ = load_scenario('rig_sine')
    out = compare(scn, out=tmp_path / 'c', quiet=True, workers=1)
    assert not (out / 'claims.csv').exists()
    assert 'a rig has no unsprung mass' in (out / 'report.html').read_text()


def test_the_report_names_the_passive_damper():
    from dssa_mujoco.analysis import report
    from dssa_mujoco.damper.damper_params import describe_passive
    scn, _ = load_scenario('iso8608_C_60kmh')
    assert 'orifice closed' in report.passive_text(scn.damper)
    assert report.passive_text(scn.damper) == describe_passive(scn.damper)
