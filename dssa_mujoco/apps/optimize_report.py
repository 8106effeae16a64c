"""The study's figure and report: the front, and the chosen design against the
starting design and the passive damper."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..analysis import plots_study
from ..analysis.report import CSS, img_tag
from ..damper.dampers import make_damper
from ..scenario import load_scenario
from .. import files
from .optimize import Trial, metric_names, combine, design_name
from .study import Goal, Study
from .sweep import run_metrics

CURVE_V = np.linspace(-1.0, 1.0, 81)      # m/s
STROKE_X = np.linspace(-0.04, 0.04, 81)   # m
SHOWN = ('body_acc_wk_rms_mps2', 'tire_force_dyn_rms_N', 'susp_defl_max_m',
         'damper_stroke_max_m', 'damper_stroke_min_m', 'damper_force_max_N')


def _fixed_line(study: Study, start: dict, out: Path) -> np.ndarray | None:
    """The two objectives of the fixed dampers between soft and hard on the
    first scenario (also written to ``fixed_dampers.csv``), or None where
    they cannot be run (not a quarter car)."""
    from ..analysis.tradeoff import run_blends
    if len(study.objectives) < 2:
        return None
    try:
        scn, _ = load_scenario(study.scenarios[0][0], overrides=study.overrides(start))
        blends = run_blends(scn)
    except Exception:  # noqa: BLE001 - a reference line, not a result
        return None
    names = [o.metric for o in study.objectives[:2]]
    rows = [[s, *(m.get(n) for n in names)] for s, m in sorted(blends.items())]
    rows = [r for r in rows if all(isinstance(v, (int, float)) for v in r)]
    if not rows:
        return None
    files.write_text(out / 'fixed_dampers.csv', '\n'.join(
        [','.join(['orifice_fraction', *names])] + [','.join(repr(float(v)) for v in r)
                                                    for r in rows]) + '\n')
    return np.array(rows)[:, 1:]


def figure(study: Study, trials: list[Trial], on_front: list[Trial], chosen: Trial | None,
           out: Path) -> Path:
    ok = [t for t in trials if t.metrics is not None]
    points = np.array([t.objective_vector(study) for t in ok]) if ok else np.zeros((0, len(
        study.objectives)))
    feasible = np.array([t.feasible(study) for t in ok], dtype=bool)
    front_ids = {t.number for t in on_front}
    mask = np.array([t.number in front_ids for t in ok], dtype=bool)
    start = next((t for t in ok if t.number == 0), None)
    return plots_study.pareto_plot(
        out / 'pareto.png', names=tuple(o.metric for o in study.objectives),
        goals=tuple(o.goal.value for o in study.objectives), points=points,
        feasible=feasible, on_front=mask,
        start=None if start is None else np.array(start.objective_vector(study)),
        chosen=None if chosen is None else np.array(chosen.objective_vector(study)),
        fixed_line=_fixed_line(study, trials[0].values, out) if trials else None,
        title=f'{study.name}: {len(trials)} trials, {len(on_front)} on the front')


def _scenario_of(study: Study, values: dict, extra=()):
    scn, _ = load_scenario(study.scenarios[0][0], overrides=study.overrides(values) + list(extra))
    return scn


def _characteristic(study: Study, designs: dict, out: Path) -> Path | None:
    """Force-velocity and force-stroke diagrams of the designs' dampers."""
    curves, strokes = {}, {}
    for label, (values, extra) in designs.items():
        scn = _scenario_of(study, values, extra)
        # a vehicle with dampers per axle (the full car) shows each axle's
        tables = ({f'{label} {a}': d for a, d in scn.axle_dampers.items()}
                  if scn.axle_dampers else {label: scn.damper})
        for name, table in tables.items():
            try:
                damper = make_damper(table, base_dir=scn.base_dir)
            except Exception:  # noqa: BLE001 - a diagram, not a result
                return None
            curves[name] = (CURVE_V, np.array([damper.steady_force(v) for v in CURVE_V]))
            strokes[name] = (STROKE_X,
                             np.array([damper.steady_force(0.1, x) for x in STROKE_X]),
                             np.array([damper.steady_force(-0.1, x) for x in STROKE_X]))
    return plots_study.characteristic(out / 'characteristic.png', curves, strokes,
                                      f'{study.name}: the chosen damper')


def report(study: Study, trials: list[Trial], on_front: list[Trial], chosen: Trial | None,
           how: str, out: Path, summary: str) -> Path:
    figure_path = figure(study, trials, on_front, chosen, out)
    start = next((t for t in trials if t.number == 0), None)
    runs, designs = {}, {}
    if chosen is not None:
        designs['chosen'] = (chosen.values, ())
    if start is not None:
        designs['start'] = (start.values, ())
        designs['passive'] = (start.values, ('damper.mode="passive"',))
    names = tuple(dict.fromkeys(SHOWN + metric_names(study)))
    for label, (values, extra) in designs.items():
        try:
            per = {n: [] for n in names}
            for ref, _ in study.scenarios:
                m = run_metrics(ref, study.overrides(values) + list(extra))
                for n in names:
                    per[n].append(m.get(n))
            runs[label] = {n: (combine(study, per).get(n) if n in metric_names(study)
                               else per[n][0]) for n in names}
        except Exception:  # noqa: BLE001 - the table shows what could be run
            continue
    char = _characteristic(study, designs, out)
    head = ''.join(f'<th>{html.escape(k)}</th>' for k in runs)
    rows = ''.join(
        f'<tr><td>{html.escape(n)}</td>'
        + ''.join(f'<td>{_fmt(r.get(n))}</td>' for r in runs.values()) + '</tr>' for n in names)
    var_names = [v.name for v in study.variables]
    shown_metrics = list(metric_names(study))
    front_rows = ''.join(
        f'<tr><td>{t.number}</td><td>{design_name(t)}</td>'
        + ''.join(f'<td>{_fmt(t.values[v])}</td>' for v in var_names)
        + ''.join(f'<td>{_fmt(t.metrics[m])}</td>' for m in shown_metrics) + '</tr>'
        for t in on_front)
    goals = '; '.join(f'{o.goal.value} {o.metric}' for o in study.objectives)
    cons = '; '.join(f'{c.metric}' + (f' <= {c.max:g}' if c.max is not None else '')
                     + (f' >= {c.min:g}' if c.min is not None else '')
                     for c in study.constraints) or 'none'
    variables = '; '.join(
        f'{" = ".join(v.keys)} in ' + (f'{list(v.choices)}' if v.choices else
                                       f'[{v.low:g}, {v.high:g}]{" (log)" if v.log else ""}')
        for v in study.variables)
    failed = sum(t.status != 'ok' for t in trials)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(study.name)}</title>
<style>{CSS}</style></head><body>
<h1>Design study {html.escape(study.name)}</h1>
<p class="summary">{html.escape(summary)}</p>
<p class="note">Scenarios: {html.escape(', '.join(f'{r} (weight {w:g})' for r, w in study.scenarios))}.
Variables: {html.escape(variables)}. Objectives: {html.escape(goals)}. Constraints:
{html.escape(cons)}. {len(trials)} of {study.budget} trials ({failed} failed),
algorithm {study.algorithm.value}, seed {study.seed}. The chosen design is
{html.escape(how)}.</p>
<h2>The front</h2>{img_tag(figure_path)}
<table><tr><th>trial</th><th>design</th>{''.join(f'<th>{html.escape(v)}</th>' for v in var_names)}
{''.join(f'<th>{html.escape(m)}</th>' for m in shown_metrics)}</tr>{front_rows}</table>
<h2>The chosen design against the start and the passive damper</h2>
<table><tr><th>metric</th>{head}</tr>{rows}</table>
<p class="note">Values on the first scenario, the study's metrics combined over its
scenarios as the study combines them.</p>
{'<h2>The dampers</h2>' + img_tag(char) if char else ''}
</body></html>
"""
    path = out / 'report.html'
    files.write_text(path, page)
    return path


def _fmt(v) -> str:
    if v is None:
        return '–'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    if isinstance(v, float):
        return f'{v:.4g}'
    return html.escape(str(v))


def summary_line(study: Study, trials: list[Trial], on_front: list[Trial],
                 chosen: Trial | None) -> str:
    failed = sum(t.status != 'ok' for t in trials)
    head = f'{study.name}: {len(trials)} trials ({failed} failed), {len(on_front)} on the front'
    if chosen is None:
        return head + '; no trial meets the constraints'
    start = next((t for t in trials if t.number == 0 and t.metrics), None)
    parts = []
    for o in study.objectives:
        v = chosen.metrics[o.metric]
        text = f'{o.metric} {v:.4g}'
        if start is not None and start.metrics[o.metric]:
            d = 100 * (v - start.metrics[o.metric]) / abs(start.metrics[o.metric])
            text += f' ({d:+.1f} % against the start)'
        parts.append(text)
    values = ', '.join(f'{k} = {v:.4g}' if isinstance(v, float) else f'{k} = {v}'
                       for k, v in chosen.values.items())
    goal = 'best' if len(study.objectives) == 1 else 'knee'
    return f'{head}; {goal}: trial {chosen.number} ({values}): ' + '; '.join(parts)


__all__ = ['report', 'figure', 'summary_line', 'Goal']
