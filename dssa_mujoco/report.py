"""The comparison report: one self-contained HTML page (images embedded)."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from . import outputs
from .metrics import versions
from .params import dumps_toml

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


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(Path(path).stem)}">'


def _fmt(v, scale=1) -> str:
    if v is None:
        return '–'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    x = v * scale
    return f'{x:.3g}' if abs(x) < 1000 else f'{x:.0f}'


def _table(modes, metrics, table) -> str:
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
    comfort = ''.join(f'<td>{html.escape(str(metrics[m].get("comfort_iso2631", "")))}</td>'
                      for m in modes)
    rows.append(f'<tr><td>ISO 2631-1 comfort band</td>{comfort}</tr>')
    return f'<table><tr><th>metric</th>{head}</tr>{"".join(rows)}</table>'


def _claims(psd_ratios, metrics, modes) -> str:
    """The seed's claims, checked on this run."""
    if 'dssa' not in psd_ratios:
        return ''
    r = psd_ratios['dssa']
    base = r['base']
    wk = metrics['dssa']['body_acc_wk_rms_mps2'] / metrics[base]['body_acc_wk_rms_mps2']

    def verdict(ok):
        return '<b>reproduced</b>' if ok else '<b>not reproduced</b>'
    items = [
        (f'"Similar to the passive damper around the sprung-mass resonance": suspension '
         f'deflection PSD 0.8-1.8 Hz is {r["sprung"]:.2f} x {base}', abs(r['sprung'] - 1) <= 0.25),
        (f'"Soft around the unsprung-mass resonance": suspension deflection PSD 8-15 Hz is '
         f'{r["unsprung"]:.2f} x {base} (the seed shows it lower)', r['unsprung'] < 1),
        (f'"Ride comfort improves": weighted body acceleration is {wk:.3f} x {base}', wk < 1),
    ]
    lis = ''.join(f'<li>{html.escape(t)}: {verdict(ok)}</li>' for t, ok in items)
    return (f'<h2>The seed paper\'s claims on this road</h2><ul>{lis}</ul>'
            '<p class="note">Within 25 % counts as similar. The verdicts are computed from '
            'this run, not taken from the paper: a claim that this model, with these '
            'parameters, does not reproduce is marked so.</p>')


def write(path: Path, *, scn, modes, metrics, summary, images, table, psd_ratios) -> Path:
    v = versions()
    figs = ''.join(f'<h2>{html.escape(name.capitalize())}</h2>{_img(p)}'
                   for name, p in images.items())
    resolved = dumps_toml(scn.to_table())
    incomplete = [m for m in modes if not metrics[m].get('complete', True)]
    warn = (f'<p class="summary" style="border-color:#b42318">Incomplete runs: '
            f'{", ".join(incomplete)}</p>' if incomplete else '')
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{html.escape(scn.scenario.name)}: {html.escape(' vs '.join(modes))}</title>
<style>{CSS}</style></head><body>
<h1>{html.escape(scn.scenario.name)}: {html.escape(' vs '.join(modes))}</h1>
<p class="note">{html.escape(scn.scenario.description)} — {metrics[modes[0]]['sim_duration_s']:.0f} s
simulated at a {1000 * scn.scenario.timestep_s:g} ms step, seed {scn.scenario.seed}.</p>
<p class="summary">{html.escape(summary)}</p>{warn}
<h2>Results</h2>{_table(modes, metrics, table)}
<p class="note">Percentages against the {'passive' if 'passive' in modes else modes[0]} damper;
green is better, red worse. Dynamic tire load is the rms about the static load.</p>
{_claims(psd_ratios, metrics, modes)}
{figs}
<h2>Scenario</h2><pre>{html.escape(resolved)}</pre>
<p class="note">dssa_mujoco {v['package']}, MuJoCo {v['mujoco']}, NumPy {v['numpy']},
SciPy {v['scipy']}, Python {v['python']}. Each damper's run folder holds its
timeseries.csv, metrics.json and plots.</p>
</body></html>
"""
    outputs.write_text(path, page)
    return path
