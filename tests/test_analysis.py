"""Ride analysis: the ISO 2631 weighting, linear theory, the seed's claims, the report."""

import json

import numpy as np
import pytest

from dssa_mujoco.analysis import iso2631, linear, spectra
from dssa_mujoco.analysis import transmissibility as T
from dssa_mujoco.apps.compare import compare, summary
from dssa_mujoco.vehicles.kinds import simulate
from dssa_mujoco.scenario import load_scenario

# ISO 2631-1:1997 Table 3, Wk x 1000, at the nominal one-third-octave frequencies.
WK_TABLE = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352,
            0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531,
            2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988,
            12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246,
            63.0: 186, 80.0: 132}


@pytest.mark.parametrize('f, w', WK_TABLE.items())
def test_wk_filter_against_the_standards_table(f, w):
    # three significant figures in the table: half a unit in the last place
    assert 1000 * abs(iso2631.wk_response(f)) == pytest.approx(w, abs=0.51 + 0.0015 * w)


@pytest.mark.parametrize('f', [0.8, 5.0, 16.0])
def test_weighting_a_sine_scales_its_rms_by_the_weight(f):
    fs, t_end = 1000.0, 40.0
    t = np.arange(0, t_end, 1 / fs)
    a = 2.0 * np.sin(2 * np.pi * f * t)
    aw = iso2631.weight(a, fs)
    m = (t > 5) & (t < t_end - 5)
    assert np.sqrt(np.mean(aw[m] ** 2)) == pytest.approx(
        abs(iso2631.wk_response(f)) * np.sqrt(2), rel=2e-3)


def test_vdv_is_the_fourth_root_of_the_integral():
    fs, T_s, A = 1000.0, 20.0, 1.5
    t = np.arange(0, T_s, 1 / fs)
    assert iso2631.vdv(A * np.sin(2 * np.pi * 4 * t), fs) == pytest.approx(
        A * (3 * T_s / 8) ** 0.25, rel=1e-6)


def test_comfort_bands():
    assert iso2631.comfort(0.2) == 'not uncomfortable'
    assert iso2631.comfort(0.9) == 'fairly uncomfortable / uncomfortable'
    assert iso2631.comfort(3.0) == 'extremely uncomfortable'


@pytest.fixture(scope='module')
def linear_car():
    scn, _ = load_scenario('chirp_0.5-25Hz', overrides=[
        'damper.mode="linear"', 'damper.linear.c_compression_Ns_per_m=1700',
        'output.sample_hz=1000'])
    M, C, K, bk, bc = linear.quarter_car_matrices(scn.vehicle, 1700.0)
    return scn, (M, C, K, bk, bc)


def test_stepped_sine_transmissibility_matches_linear_theory(linear_car):
    scn, mats = linear_car
    freqs = np.array([0.5, 0.8, 1.2, 1.6, 2.5, 4.0, 6.3, 9.0, 11.5, 14.0, 17.0, 20.0])
    st = T.stepped_sine(scn, freqs)
    X = spectra.linear_response(*mats, freqs)
    # at the default step, within 0.5 % of exact linear theory (the step is
    # second-order accurate: 0.1 % here)
    np.testing.assert_allclose(np.abs(st.body), np.abs(X[:, 3]), rtol=0.005)
    wheel, body = X[:, 0], X[:, 3]
    k_t, c_t = scn.vehicle.tire_k_N_per_m, scn.vehicle.tire_c_Ns_per_m
    s = 2j * np.pi * freqs
    force = scn.vehicle.body_mass_kg * s ** 2 * body / ((k_t + c_t * s) * (1 - wheel))
    np.testing.assert_allclose(np.abs(st.force), np.abs(force), rtol=0.005)


def test_h1_transmissibility_and_resonances_from_a_random_road(linear_car):
    scn, mats = linear_car
    road, _ = load_scenario('iso8608_C_60kmh', overrides=[
        'damper.mode="linear"', 'damper.linear.c_compression_Ns_per_m=1700',
        'output.sample_hz=1000', 'road.class="A"'])
    rec = simulate(road)
    tr = T.from_record(rec.columns, 1000.0, scn.vehicle.body_mass_kg, rec.static['tire_N'])
    X = spectra.linear_response(*mats, tr.f_hz)
    band = (tr.f_hz >= 0.5) & (tr.f_hz <= 20) & (tr.coherence > 0.99)
    assert band.sum() > 100
    # the H1 estimate itself carries up to 3 % of spectral-leakage bias (Welch at
    # 0.125 Hz); the stepped sines above hold the 2 %
    np.testing.assert_allclose(np.abs(tr.body[band]), np.abs(X[band, 3]), rtol=0.03)
    f = np.linspace(0.3, 30, 30000)
    Xf = spectra.linear_response(*mats, f)
    sprung = spectra.peak_frequency(f, np.abs(Xf[:, 3]), (0.5, 3))
    unsprung = spectra.peak_frequency(f, np.abs(Xf[:, 0]), (5, 25))
    from dssa_mujoco.analysis.metrics import resonances
    found = resonances(rec)
    assert found['sprung_resonance_hz'] == pytest.approx(sprung, rel=0.05)
    assert found['unsprung_resonance_hz'] == pytest.approx(unsprung, rel=0.05)


@pytest.fixture(scope='module')
def iso_comparison(tmp_path_factory):
    scn, _ = load_scenario('iso8608_C_60kmh')
    out = tmp_path_factory.mktemp('cmp') / 'c'
    compare(scn, ['passive', 'dssa'], out=out, quiet=True, workers=2)
    return out


@pytest.mark.slow
def test_compare_writes_folders_table_and_report(iso_comparison):
    out = iso_comparison
    for mode in ('passive', 'dssa'):
        assert json.loads((out / mode / 'metrics.json').read_text())['damper_mode'] == mode
    lines = (out / 'comparison.csv').read_text().splitlines()
    assert lines[0].startswith('damper_mode,') and len(lines) == 3
    assert lines[1].startswith('passive,') and lines[2].startswith('dssa,')
    html = (out / 'report.html').read_text()
    assert 'data:image/png;base64,' in html and 'src="http' not in html
    assert 'DSSA' in html and 'weighted body acceleration' in html
    for p in ('time_histories', 'psd', 'transmissibility', 'force_velocity', 'zones'):
        assert (out / 'plots' / f'{p}.png').exists()


@pytest.mark.slow
def test_seed_claims_on_a_random_road(iso_comparison):
    """What the seed claims, and what this model finds (docs and report say which)."""
    from dssa_mujoco.files import read_csv
    cols = {m: read_csv(iso_comparison / m / 'timeseries.csv') for m in ('passive', 'dssa')}
    fs = 1.0 / (cols['passive']['t_s'][1] - cols['passive']['t_s'][0])
    f, pp, _ = spectra.psd(cols['passive']['susp_defl_m'], fs)
    _, pd, _ = spectra.psd(cols['dssa']['susp_defl_m'], fs)

    def ratio(lo, hi):
        b = (f >= lo) & (f <= hi)
        return np.sum(pd[b]) / np.sum(pp[b])
    # Reproduced: near the sprung-mass resonance DSSA stays within 25 % of passive ...
    assert abs(ratio(0.8, 1.8) - 1) < 0.25
    # ... and ride comfort improves.
    m = {k: json.loads((iso_comparison / k / 'metrics.json').read_text()) for k in cols}
    assert m['dssa']['body_acc_wk_rms_mps2'] < m['passive']['body_acc_wk_rms_mps2']
    # Not reproduced: the seed shows less suspension deflection at wheel hop; a
    # softer damper lets the wheel move more, so here it is more (1.12 x).
    assert ratio(8.0, 15.0) > 1.0


def test_summary_sentence():
    a = {'body_acc_wk_rms_mps2': 1.0, 'tire_force_dyn_rms_N': 100.0, 'susp_defl_rms_m': 0.01}
    b = {'body_acc_wk_rms_mps2': 0.82, 'tire_force_dyn_rms_N': 94.0, 'susp_defl_rms_m': 0.0104}
    text = summary({'passive': a, 'dssa': b}, ['passive', 'dssa'], 'a test road')
    assert text == ('On a test road, DSSA lowers weighted body acceleration by 18.0% and lowers '
                    'dynamic tire load by 6.0%, at 4.0% more suspension travel (rms) than the '
                    'passive damper.')


def test_cross_spectrum_equals_scipy():
    from scipy import signal
    rng = np.random.default_rng(1)
    x = rng.normal(size=5000)
    y = np.convolve(x, [0.5, 0.3, 0.2], mode='same') + 0.1 * rng.normal(size=5000)
    for nper in (256, 255):
        f, sxy = spectra.cross_spectrum(x, y, 200.0, nper, nper // 2)
        f2, ref = signal.csd(x, y, 200.0, window='hann', nperseg=nper, noverlap=nper // 2,
                             detrend='constant')
        np.testing.assert_allclose(f, f2)
        np.testing.assert_allclose(sxy, ref, rtol=1e-10, atol=1e-14)


# Resonances: only where the data can show one.

def _spectra_of(x, y, fs, resolution_hz=spectra.DEFAULT_RESOLUTION_HZ):
    w = spectra.welch_settings(len(x), fs, resolution_hz)
    f, p_in = spectra.cross_spectrum(x, x, fs, w.nperseg, w.noverlap)
    _, p_out = spectra.cross_spectrum(y, y, fs, w.nperseg, w.noverlap)
    _, p_cross = spectra.cross_spectrum(x, y, fs, w.nperseg, w.noverlap)
    return f, p_in.real, p_out.real, p_cross, w.segments


def _oscillator(x, fs, f_n, zeta):
    """Base-excited single-dof oscillator (exact discrete response)."""
    from scipy import signal
    w = 2 * np.pi * f_n
    num, den = [2 * zeta * w, w * w], [1, 2 * zeta * w, w * w]
    t = np.arange(len(x)) / fs
    return signal.lsim((num, den), x, t)[1]


def test_welch_segments_reach_the_end_of_the_record():
    for n in (60_000, 60_001, 123_457):
        w = spectra.welch_settings(n, 1000.0)
        step = w.nperseg - w.noverlap
        last_end = (w.segments - 1) * step + w.nperseg
        assert n - w.segments < last_end <= n
        assert w.noverlap <= w.nperseg // 2
        assert w.segments == 1 + (n - w.nperseg) // (w.nperseg // 2)


def test_resonance_peak_finds_a_known_mode_and_says_why_not_otherwise():
    fs = 200.0
    rng = np.random.default_rng(3)
    x = rng.normal(size=int(120 * fs))
    y = _oscillator(x, fs, 6.3, 0.15)
    f = np.linspace(0.5, 20, 20000)
    w = 2 * np.pi * 6.3
    s = 2j * np.pi * f
    exact = f[np.argmax(np.abs((0.3 * w * s + w * w) / (s * s + 0.3 * w * s + w * w)))]
    args = _spectra_of(x, y, fs)
    found, why = spectra.resonance_peak(*args, (2.0, 15.0))
    assert why == '' and found == pytest.approx(exact, abs=0.4 * 0.125)   # of a bin
    # one segment: coherence is identically 1
    one = _spectra_of(x[:1600], y[:1600], fs)
    assert one[-1] == 1
    assert spectra.resonance_peak(*one, (2.0, 15.0)) == (
        None, 'only 1 Welch segment: coherence is meaningless (needs 6; a longer run)')
    # the peak outside the band: the maximum sits at an edge
    value, why = spectra.resonance_peak(*args, (8.0, 15.0))
    assert value is None and why.endswith('maximum at the band edge')
    # output unrelated to the input: low coherence
    noise = rng.normal(size=len(x))
    value, why = spectra.resonance_peak(*_spectra_of(x, y + 30 * noise, fs), (2.0, 15.0))
    assert value is None and why.startswith('coherence')
    # a sine is not a broadband input
    t = np.arange(len(x)) / fs
    sine = np.sin(2 * np.pi * 4.0 * t)
    value, why = spectra.resonance_peak(*_spectra_of(sine, _oscillator(sine, fs, 6.3, 0.15),
                                                     fs), (2.0, 15.0))
    assert value is None and why == 'input not broadband in 2-15 Hz'
    # a flat transfer has no peak
    value, why = spectra.resonance_peak(*_spectra_of(x, 2 * x + 0.01 * noise, fs), (2.0, 15.0))
    assert value is None and 'no interior peak' in why


def test_rig_sine_reports_no_resonance_and_says_why():
    scn, _ = load_scenario('rig_sine')
    from dssa_mujoco.analysis.metrics import resonances
    r = resonances(simulate(scn))
    for key in ('sprung', 'unsprung', 'tube'):
        assert r[f'{key}_resonance_hz'] is None
    assert r['sprung_resonance_note'].startswith('only 1 Welch segment: coherence is meaningless')
    assert 'a rig has no wheel' in r['unsprung_resonance_note']


def test_rig_chirp_finds_the_body_mode_and_invents_no_mode_in_5_25_hz():
    scn, _ = load_scenario('chirp_0.5-25Hz', overrides=[
        'scenario.kind="rig"', 'damper.mode="linear"', 'damper.linear.static_force_N=0',
        'damper.linear.c_rebound_Ns_per_m=1200', 'damper.linear.c_compression_Ns_per_m=1200'])
    rec = simulate(scn)
    from dssa_mujoco.analysis.metrics import resonances
    r = resonances(rec)
    assert r['unsprung_resonance_hz'] is None
    fs = 1.0 / rec.sample_dt_s
    for part in ('tube_z_m', 'piston_z_m', 'body_z_m'):
        value, why = spectra.resonance_peak(*_spectra_of(rec['road_m'], rec[part], fs), (5, 25))
        assert value is None and 'no interior peak' in why, (part, value)
    # the body on its spring over the base: the exact linear |H| peak of the
    # rig, to the bias of an H1 estimate from a chirp that crosses the mode in
    # about one Welch segment (coherence ~0.9 there; 7 % low here)
    M, C, K, bk, bc = linear.rig_matrices(scn.vehicle, 1200.0)
    f = np.linspace(0.5, 3, 5000)
    exact = spectra.peak_frequency(f, np.abs(spectra.linear_response(M, C, K, bk, bc, f)[:, 0]),
                                   (0.5, 3))
    assert r['sprung_resonance_hz'] == pytest.approx(exact, rel=0.1)
    assert 'base -> body' in r['sprung_resonance_note']


@pytest.fixture(scope='module')
def light_damper_runs():
    """The quarter car with a light linear damper on an ISO road, at three sampling rates."""
    sets = ['damper.mode="linear"', 'damper.linear.static_force_N=0',
            'damper.linear.c_rebound_Ns_per_m=800', 'damper.linear.c_compression_Ns_per_m=800']
    out = {}
    for hz in (500, 800, 2000):
        scn, _ = load_scenario('iso8608_C_60kmh', overrides=sets + [f'output.sample_hz={hz}'])
        from dssa_mujoco.analysis.metrics import resonances
        out[hz] = resonances(simulate(scn))
    return scn, out


def test_iso_road_resonances_match_the_linear_models_modes(light_damper_runs):
    scn, runs = light_damper_runs
    M, C, K, bk, bc = linear.quarter_car_matrices(scn.vehicle, 800.0)
    f_modes, zeta = linear.modes(M, C, K)
    assert zeta[0] < 0.15 and zeta[1] < 0.15
    r = runs[2000]
    assert r['sprung_resonance_hz'] == pytest.approx(f_modes[0], rel=0.03)
    assert r['unsprung_resonance_hz'] == pytest.approx(f_modes[1], rel=0.05)
    # and the peaks of the exact transfer functions, closer still
    f = np.linspace(0.3, 30, 30000)
    X = np.abs(spectra.linear_response(M, C, K, bk, bc, f))
    assert r['sprung_resonance_hz'] == pytest.approx(
        spectra.peak_frequency(f, X[:, 3], (0.5, 3)), rel=0.02)
    assert r['unsprung_resonance_hz'] == pytest.approx(
        spectra.peak_frequency(f, X[:, 0], (5, 25)), rel=0.02)
    assert 'Welch segments' in r['sprung_resonance_note']


def test_resonances_do_not_move_with_the_sampling_rate(light_damper_runs):
    _, runs = light_damper_runs
    resolution = 0.125
    for key in ('sprung_resonance_hz', 'unsprung_resonance_hz'):
        values = [r[key] for r in runs.values()]
        assert max(values) - min(values) < 0.25 * resolution, (key, values)


def test_modes_of_a_single_oscillator():
    m, c, k = 2.0, 3.0, 800.0
    f, zeta = linear.modes(np.array([[m]]), np.array([[c]]), np.array([[k]]))
    assert f[0] == pytest.approx(np.sqrt(k / m) / (2 * np.pi))
    assert zeta[0] == pytest.approx(c / (2 * np.sqrt(k * m)))


@pytest.fixture(scope='module')
def linear_rig():
    sets = ['scenario.kind="rig"', 'damper.mode="linear"', 'damper.linear.static_force_N=0',
            'damper.linear.c_rebound_Ns_per_m=1500', 'damper.linear.c_compression_Ns_per_m=1500',
            'output.sample_hz=1000']
    scn, _ = load_scenario('chirp_0.5-25Hz', overrides=sets)
    return scn, linear.rig_matrices(scn.vehicle, 1500.0)


def _rig_force_theory(v, mats, f):
    X = spectra.linear_response(*mats, f)
    s = 2j * np.pi * f
    return v.body_mass_kg * s ** 2 * X[:, 0] / ((v.bush_k_N_per_m + v.bush_c_Ns_per_m * s)
                                                 * (1 - X[:, 1]))


def test_rig_force_transmissibility_stepped_sine_matches_linear_theory(linear_rig):
    scn, mats = linear_rig
    freqs = np.array([0.8, 1.3, 2.5, 6.0, 15.0])
    st = T.stepped_sine(scn, freqs)
    assert np.isfinite(st.force).all()
    np.testing.assert_allclose(np.abs(st.force), np.abs(_rig_force_theory(scn.vehicle, mats,
                                                                          freqs)), rtol=0.01)


def test_rig_force_transmissibility_from_a_chirp_matches_linear_theory(linear_rig):
    scn, mats = linear_rig
    rec = simulate(scn)
    tr = T.from_record(rec.columns, 1000.0, scn.vehicle.body_mass_kg, 0.0, vehicle=scn.vehicle)
    band = (tr.f_hz >= 0.7) & (tr.f_hz <= 15) & (tr.coherence > 0.99)
    assert band.sum() > 80
    theory = np.abs(_rig_force_theory(scn.vehicle, mats, tr.f_hz[band]))
    # H1 leakage bias as for the road car's body transmissibility above
    np.testing.assert_allclose(np.abs(tr.force[band]), theory, rtol=0.03)
    # without the vehicle's bush the force transmissibility is unknown, not invented
    assert np.isnan(T.from_record(rec.columns, 1000.0, scn.vehicle.body_mass_kg, 0.0).force).all()


def test_resonances_of_a_run_that_stopped_at_once_are_null_with_a_reason():
    from types import SimpleNamespace

    from dssa_mujoco.analysis.metrics import resonances
    empty = {k: np.array([]) for k in ('road_m', 'body_z_m', 'wheel_z_m', 'tube_z_m')}
    r = resonances(SimpleNamespace(columns=empty, sample_dt_s=1e-3))
    assert r['sprung_resonance_hz'] is None and r['sprung_resonance_note'] == 'no samples'
    flat = {k: np.zeros(40_000) for k in empty}
    r = resonances(SimpleNamespace(columns=flat, sample_dt_s=1e-3))
    assert r['unsprung_resonance_hz'] is None
    assert r['unsprung_resonance_note'] == 'the road does not move'
