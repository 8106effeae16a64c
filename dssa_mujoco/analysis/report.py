"""The comparison report: one self-contained HTML page (images embedded)."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from .. import files
from ..params import dumps_toml
from .metrics import versions

CSS = """
body { font: 15px/1.5 system-ui, -apple-system, 'Segoe UI', sans-serif; color: #222;
       max-width: 1100px; margin: 2em auto; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
.summary { font-size: 1.2em; background: #f4f7fb; border-left: 4px solid #4c72b0;
           padding: 0.8em 1em; margin: 1em 0; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.92em; }
th, td { padding: 0.3em 0.8em; border-bottom: 1px solid #ddd; text-align: right; }
th:first-child, td:first-child { text-align: left; }
td.better { color: #1a7f37; font-weight: 600; } td.worse { color: #b42318; }
img { max-width: 100%; border: 1px solid #eee; margin: 0.5em 0; }
pre { background: #f6f6f6; padding: 1em; overflow-x: auto; font-size: 0.82em; }
.note { color: #555; font-size: 0.92em; }
"""


def img_tag(path: Path) -> str:
    """An ``<img>`` tag holding the PNG at ``path`` inline (base64): the page
    needs no other file."""
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(Path(path).stem)}">'


def _fmt(v, scale=1) -> str:
    if v is None:
        return '–'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    x = v * scale
    return f'{x:.3g}' if abs(x) < 1000 else f'{x:.0f}'


def _table(modes, metrics, table, comfort=('comfort_iso2631', '')) -> str:
    base = 'passive' if 'passive' in modes else modes[0]
    head = ''.join(f'<th>{html.escape(m)}</th>' for m in modes)
    rows = []
    for key, label, unit, scale, lower_better in table:
        cells = []
        b = metrics[base].get(key)
        for m in modes:
            v = metrics[m].get(key)
            cls, extra = '', ''
            if m != base and v is not None and b not in (None, 0) and isinstance(v, float):
                d = 100 * (v - b) / abs(b)
                extra = f' <small>({d:+.1f}%)</small>'
                if lower_better is not None and abs(d) >= 0.5:
                    cls = 'better' if (d < 0) == lower_better else 'worse'
            cells.append(f'<td class="{cls}">{_fmt(v, scale)}{extra}</td>')
        rows.append(f'<tr><td>{html.escape(label)} ({html.escape(unit)})</td>{"".join(cells)}</tr>')
    key, where = comfort
    cells = ''.join(f'<td>{html.escape(str(metrics[m].get(key) or ""))}</td>' for m in modes)
    label = 'ISO 2631-1 comfort band' + (f' at {where}' if where else '')
    rows.append(f'<tr><td>{html.escape(label)}</td>{cells}</tr>')
    return f'<table><tr><th>metric</th>{head}</tr>{"".join(rows)}</table>'


# Titles of the figures that go with their own sections (the rest follow them).
CLAIMS_FIGURE = 'suspension deflection, four damping modes'
TRADEOFF_FIGURE = 'comfort against road holding'
SENSITIVITY_FIGURE = 'displacement sensitivity'

# The seed's words for each claim, and what is measured.
CLAIM_TEXT = {
    'sprung_similar_to_passive': (
        'Around the sprung-mass resonance the DSSA behaves like the passive damper',
        'DSSA closer (in log ratio of suspension-deflection PSD band sums) to passive than '
        'to soft'),
    'unsprung_soft': (
        'Around the unsprung-mass resonance the DSSA shows soft damping characteristics',
        'DSSA closer (in log ratio of suspension-deflection PSD band sums) to soft than to '
        'hard'),
    'comfort_improves': (
        'The DSSA improves ride comfort',
        'Wk-weighted body acceleration rms of the DSSA below passive'),
}
SOURCE = {'measured': 'measured on the passive run (peaks of the road-to-body and '
                      'road-to-wheel response)',
          'linear model': 'taken from the linear quarter car\'s natural frequencies (the run '
                          'does not show them)'}


def passive_text(damper) -> str:
    """Which damper the passive mode is, in words."""
    from ..damper.damper_params import describe_passive
    return describe_passive(damper)


def _claim_numbers(c) -> str:
    from .claims import log_distances
    if c.claim == 'comfort_improves':
        n = c.numbers
        return (f'DSSA {n["dssa_wk_rms_mps2"]:.4f} m/s², passive '
                f'{n["passive_wk_rms_mps2"]:.4f} m/s² ({100 * (n["dssa/passive"] - 1):+.1f} %)')
    rel = ', '.join(f'{k.split("/")[0]} {v:.2f}' for k, v in c.numbers.items())
    near, far = {'sprung_similar_to_passive': ('passive', 'soft'),
                 'unsprung_soft': ('soft', 'hard')}[c.claim]
    d_near, d_far = log_distances(c)
    return (f'band sum over passive: {rel}; DSSA {d_near:.3f} from {near}, {d_far:.3f} '
            f'from {far} (|ln ratio|)')


def _claims(claims, bands, image, random_road) -> str:
    """The seed's claims, judged on this run."""
    if claims is None:
        return ('<h2>The seed paper\'s claims</h2><p class="note">Judged only when passive, '
                'soft, hard and dssa are all compared (the default) on a road that moves, '
                'with the quarter car (a rig has no unsprung mass).</p>')
    rows = []
    for c in claims:
        said, measured = CLAIM_TEXT[c.claim]
        band = f'{c.band_text} Hz' if c.band_hz else '–'
        cls = 'better' if c.reproduced else 'worse'
        rows.append(f'<tr><td>{html.escape(said)}<br><small>{html.escape(measured)}'
                    f'</small></td><td>{band}</td><td>{html.escape(_claim_numbers(c))}</td>'
                    f'<td class="{cls}">{c.verdict}</td></tr>')
    def said(c):
        text = CLAIM_TEXT[c.claim][0]
        return text[0].lower() + text[1:]
    yes = [said(c) for c in claims if c.reproduced]
    no = [said(c) for c in claims if not c.reproduced]
    plain = ' '.join(p for p in (
        f'Reproduced: {"; ".join(yes)}.' if yes else 'None of the claims is reproduced.',
        f'Not reproduced: {"; ".join(no)}.' if no else 'Every claim is reproduced.'))
    sources = {bands['sprung_source'], bands['unsprung_source']}
    where = (f'both resonances {SOURCE[sources.pop()]}' if len(sources) == 1 else
             '; '.join(f'{n}-mass resonance {SOURCE[bands[n + "_source"]]}'
                       for n in ('sprung', 'unsprung')))
    same = claims[0].numbers.get('hard/passive') == 1.0
    caveat = (' Here passive and hard are the same damper, so the first claim asks whether '
              'the DSSA is nearer hard than soft around the body resonance.' if same else '')
    caveat += ('' if random_road else ' The seed makes these claims for a random road; on this '
              'road the band sums are those of a deterministic input and say less.')
    return f"""<h2>The seed paper's claims on this road</h2>
<p class="summary">{html.escape(plain)}</p>
<table class="claims"><tr><th>claim (seed) and what is measured</th><th>band</th>
<th>numbers</th><th>verdict</th></tr>{''.join(rows)}</table>
<p class="note">Each band spans one octave centred on the resonance ({html.escape(where)}).
The verdicts are computed from this run, with these parameters, not taken from the paper;
the same numbers are in <code>claims.csv</code>.{caveat}</p>
{img_tag(image) if image else ''}"""


def _tradeoff(tr, image) -> str:
    """Comfort against road holding: where the DSSA lies against fixed dampers."""
    if tr is None:
        return ''
    from .tradeoff import blend_label
    ref = tr.points[tr.reference]
    rows = []
    fraction = {'hard': '0', 'soft': '1'}
    entries = [(m, fraction.get(m, '–'), *p) for m, p in tr.points.items()]
    entries += [(blend_label(s), f'{s:g}', x, y) for s, x, y in tr.line[1:-1]]
    for label, s, x, y in entries:
        rows.append(f'<tr><td>{html.escape(label)}</td><td>{s}</td><td>{x:.1f} '
                    f'<small>({100 * (x / ref[0] - 1):+.2f}%)</small></td><td>{y:.4f} '
                    f'<small>({100 * (y / ref[1] - 1):+.2f}%)</small></td></tr>')
    return f"""<h2>Comfort against road holding</h2>
<p class="summary">{html.escape(tr.sentence())}</p>
{img_tag(image) if image else ''}
<table><tr><th>damper</th><th>orifice open (fraction of its area)</th>
<th>dynamic tire load, rms (N)</th><th>Wk body acceleration, rms (m/s²)</th></tr>
{''.join(rows)}</table>
<p class="note">A fixed damper is the same twin-tube damper with its bypass orifice held
open at a fraction of its area, whatever the stroke: 0 is hard, 1 is soft. Percentages
against {html.escape(tr.reference)}; distances to the line are measured with both axes in
% of {html.escape(tr.reference)}'s values. The numbers are in <code>tradeoff.csv</code>.</p>"""


def _sensitivity(image, orifice) -> str:
    if image is None:
        return ''
    z1, z2 = 1000 * orifice.soft_half_length_m, 1000 * orifice.taper_length_m
    return f"""<h2>Displacement sensitivity on the road</h2>
<p>Damper force against stroke for the samples of the run whose stroke velocity lies in a
narrow band, in rebound and in compression. At a fixed velocity the passive damper's force
does not depend on where the piston is; the DSSA's bypass orifice is open within
±{z1:g} mm of {1000 * orifice.center_m:g} mm (soft zone), closes over the next {z2:g} mm
(transient zone) and is shut beyond (hard zone), where the two dampers coincide. The
orifice bypasses the piston valve; in compression most of the force comes from the body
valve, which the rod's displaced oil passes either way, so the DSSA's soft zone shows
mainly in rebound.</p>
{img_tag(image)}"""


def write(path: Path, *, scn, modes, metrics, summary, images, table, claims=None, bands=None,
          tradeoff=None, random_road=True, comfort=('comfort_iso2631', '')) -> Path:
    """The report.  ``images`` maps a title to a PNG; the ``*_FIGURE`` ones go
    with their sections, the rest follow.  ``comfort``: the metric of the
    ISO 2631 comfort band and where it is judged (e.g. the driver's seat)."""
    v = versions()
    images = dict(images)
    lead = {k: images.pop(k, None) for k in (CLAIMS_FIGURE, TRADEOFF_FIGURE,
                                             SENSITIVITY_FIGURE)}
    figs = ''.join(f'<h2>{html.escape(name.capitalize())}</h2>{img_tag(p)}'
                   for name, p in images.items())
    shown = ([m for m in ('passive', 'dssa') if m in modes]
             + [m for m in modes if m not in ('passive', 'dssa')])
    base = 'passive' if 'passive' in modes else modes[0]
    resolved = dumps_toml(scn.to_table())
    incomplete = [m for m in modes if not metrics[m].get('complete', True)]
    warn = (f'<p class="summary" style="border-color:#b42318">Incomplete runs: '
            f'{", ".join(incomplete)}</p>' if incomplete else '')
    passive = (f'<p class="note">The passive damper is {html.escape(passive_text(scn.damper))}.'
               '</p>' if 'passive' in modes else '')
    heading = html.escape(' vs '.join(shown))
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{html.escape(scn.scenario.name)}: {heading}</title>
<style>{CSS}</style></head><body>
<h1>{html.escape(scn.scenario.name)}: {heading}</h1>
<p class="note">{html.escape(scn.scenario.description)} — {metrics[modes[0]]['sim_duration_s']:.0f} s
simulated at a {1000 * scn.scenario.timestep_s:g} ms step, seed {scn.scenario.seed}.</p>
<p class="summary">{html.escape(summary)}</p>{warn}{passive}
<h2>Results</h2>{_table(shown, metrics, table, comfort)}
<p class="note">Percentages against the {html.escape(base)} damper;
green is better, red worse. Dynamic tire load is the rms about the static load.</p>
{_claims(claims, bands, lead[CLAIMS_FIGURE], random_road)
 if 'passive' in modes and 'dssa' in modes else ''}
{_tradeoff(tradeoff, lead[TRADEOFF_FIGURE])}
{_sensitivity(lead[SENSITIVITY_FIGURE], scn.damper.hydraulic.orifice)}
{figs}
<h2>Scenario</h2><pre>{html.escape(resolved)}</pre>
<p class="note">dssa_mujoco {v['package']}, MuJoCo {v['mujoco']}, NumPy {v['numpy']},
SciPy {v['scipy']}, Python {v['python']}. Each damper's run folder holds its
timeseries.csv, metrics.json and plots.</p>
</body></html>
"""
    files.write_text(path, page)
    return path
