"""``dssa validate``: the verification checks, run on the user's own parameters.

Each check returns a ``Check``: its value against its tolerance in one unit
(``relative`` values are fractions, printed as percentages), whether it
passed, what it means and what to do if it fails; a check that does not
apply to the scenario is skipped with the reason (``skipped``) and counts as
passed.  Where it helps a check carries data for a plot:

convergence   the road run at the scenario's step against a 10x finer step:
              body acceleration, dynamic tire load and damper force rms;
conservation  the hydraulic damper driven through the run's stroke history:
              oil content drift relative to the rod volume of the largest
              stroke, and the time at the cavitation floor;
energy        the vehicle's energy balance: work in through the tire (or the
              rig's bush) = change of kinetic, elastic and gravitational
              energy + dissipation in mounts + work taken by the damper;
dissipation   the damper's steady characteristic opposes the motion at every
              velocity, and the damper took energy out over the run;
linear limit  the damper replaced by a linear one of the same mean
              coefficient: stepped sines of the MuJoCo model against the
              exact linear solution (``linear.time_response``) of the same
              M, C, K driven by the same road and read by the same
              least-squares fit, at a fine step (so that the check tests the
              model, not the step; the convergence check covers the step);
bench         steady force-velocity of the hydraulic model at constant
              velocity against the closed-form valve equations;
weighting     the ISO 2631 Wk filter against the standard's table;
road          the generated road's PSD against its ISO 8608 class.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..params import plain
from ..vehicles import roads
from ..vehicles.kinds import kind_of, simulate
from . import linear, spectra

from .checks import (Check, check_bench, check_conservation, check_convergence,
                     check_dissipation, check_energy, check_road, check_weighting,
                     equivalent_linear, skipped, with_scenario)


LINEAR_LIMIT_TOL = 1e-3
LINEAR_LIMIT_HZ = (0.7, 1.2, 3.0, 8.0, 11.0, 15.0, 18.0)


def linear_matrices(scn, c_damper: float):
    """(M, C, K, b_k, b_c) of the scenario's vehicle and the dof of its body."""
    if kind_of(scn).layout(scn).corners[0].tire:
        return linear.quarter_car_matrices(scn.vehicle, c_damper), 3
    return linear.rig_matrices(scn.vehicle, c_damper), 0


def check_linear_limit(scn, tol=LINEAR_LIMIT_TOL):
    from .transmissibility import stepped_sine
    c_r, c_c = equivalent_linear(scn)
    c = 0.5 * (c_r + c_c)
    if not c > 0:
        return skipped('linear limit', f'the damper\'s mean slope is {c:.0f} N s/m: a damper '
                       'that does not dissipate has no stable linear limit to compare with')
    lin = dataclasses.replace(scn, damper=dataclasses.replace(
        scn.damper, mode='linear', linear=dataclasses.replace(
            scn.damper.linear, c_rebound_Ns_per_m=c, c_compression_Ns_per_m=c,
            static_force_N=0.0)))
    lin = with_scenario(lin, timestep_s=min(scn.scenario.timestep_s / 4, 1e-4))
    freqs = np.array(LINEAR_LIMIT_HZ)
    mats, body = linear_matrices(scn, c)

    def theory(t, z, v):
        return linear.time_response(*mats, t, z, v)[:, body]
    tr = stepped_sine(lin, freqs, settle_cycles=4, cycles=4, min_settle_s=1.5,
                      reference=theory)
    err = np.abs(tr.body - tr.reference_body) / np.abs(tr.reference_body)
    dense = np.geomspace(0.5, 25.0, 200)
    return Check('linear limit', float(err.max()), tol, bool(err.max() <= tol), 'relative',
                 f'with a linear damper of {c:.0f} N s/m (the damper\'s mean slope), '
                 'stepped-sine body response of the MuJoCo model against the exact solution '
                 'of the linear equations of the same elements driven by the same road and '
                 'read by the same fit: largest relative difference of the complex '
                 f'amplitude, {freqs[0]:g}-{freqs[-1]:g} Hz',
                 'the MuJoCo model and the linear matrices disagree: report it',
                 {'f_hz': freqs.tolist(), 'simulated': np.abs(tr.body).tolist(),
                  'reference': np.abs(tr.reference_body).tolist(),
                  'relative_difference': err.tolist(),
                  'dense_f_hz': dense.tolist(),
                  'theory': np.abs(spectra.linear_response(*mats, dense)[:, body]).tolist()})


def check_static_load(scn, rec, tol=1e-3) -> Check:
    """A post-rig vehicle's posts carry its weight in the ride pose."""
    loads = rec.static['tire_N']
    weight = rec.static['weight_N']
    value = abs(sum(loads.values()) - weight) / weight
    return Check('static load', value, tol, bool(value <= tol), 'relative',
                 'the posts\' loads at rest against the weight of every moving body: the '
                 'static solve of the ride pose', 'the model has a load path the posts do not '
                 'see (a contact or tendon to the world, an equality constraint)',
                 {f'{c}_N': round(v, 3) for c, v in loads.items()} | {'weight_N': weight})


def check_at_rest(scn, tol=0.01) -> Check:
    """On a flat road a post-rig vehicle stays in its ride pose: each post's
    load stays at its static value."""
    flat = dataclasses.replace(with_scenario(scn, duration_s=min(scn.scenario.duration_s, 2.0)),
                               road=roads.FlatRoad(speed_mps=scn.road.speed_mps))
    rec = simulate(flat)
    worst, details = 0.0, {}
    for c, static in rec.static['tire_N'].items():
        drift = float(np.max(np.abs(rec[f'{c}_tire_force_N'] - static))) / abs(static)
        details[c] = round(drift, 9)
        worst = max(worst, drift)
    return Check('at rest', worst, tol, bool(worst <= tol), 'relative',
                 'largest change of a post\'s load from its static value over 2 s on a flat '
                 'road', 'the ride pose is not an equilibrium: check the model\'s joints '
                 'and contacts', details)


def validate_post_rig(scn) -> list[Check]:
    """The checks of a MuJoCo vehicle of the user's own (``kind = "mjcf"``)."""
    from ..vehicles.kinds import kind_of
    layout = kind_of(scn).layout(scn)
    scn = dataclasses.replace(scn, output=dataclasses.replace(
        scn.output, sample_hz=1.0 / scn.scenario.timestep_s))
    signals = ((f'{layout.sites[0].name} acceleration', layout.sites[0].acc,
                'body acceleration'),)
    signals += tuple((f'{c.name} tire load', c.column('tire_force_N'), 'dynamic tire load')
                     for c in layout.corners)
    signals += tuple((f'{c.name} damper force', c.column('damper_force_N'), 'damper force')
                     for c in layout.corners)
    rec, conv = check_convergence(scn, signals=signals)
    checks = [conv, check_static_load(scn, rec), check_at_rest(scn)]
    checks += [check_dissipation(scn), check_bench(scn), check_weighting(), check_road(scn)]
    return checks


def validate_corner(scn) -> list[Check]:
    """The checks of the quarter car and the rig."""
    scn = dataclasses.replace(scn, output=dataclasses.replace(
        scn.output, sample_hz=1.0 / scn.scenario.timestep_s))
    rec, conv = check_convergence(scn)
    checks = [conv]
    if rec.complete:
        checks += [check_conservation(scn, rec), check_energy(scn, rec)]
    else:
        checks += [skipped(n, "the run at the scenario's step did not complete")
                   for n in ('fluid conservation', 'energy balance')]
    checks += [check_dissipation(scn, rec), check_linear_limit(scn), check_bench(scn),
               check_weighting(), check_road(scn)]
    return checks


def validate_bench(scn) -> list[Check]:
    """The checks of a damper on the bench: the damper's own; no vehicle, no road."""
    why = f'a {scn.scenario.kind} scenario has no vehicle'
    checks = [skipped(n, why) for n in ('timestep convergence', 'fluid conservation',
                                        'energy balance')]
    return checks + [check_dissipation(scn), skipped('linear limit', why), check_bench(scn),
                     check_weighting(), skipped('road PSD', 'a dyno scenario has no road')]


def validate_full_car(scn) -> list[Check]:
    from .full_car_validate import validate as full_car_checks
    return full_car_checks(scn)


# The checks of each kind of ``vehicles.kinds.KINDS``.
CHECKS = {'road': validate_corner, 'rig': validate_corner, 'full_car': validate_full_car,
          'mjcf': validate_post_rig, 'dyno': validate_bench}


def validate(scn) -> list[Check]:
    """Every check of the scenario's kind (``CHECKS``), in order; those that
    do not apply are skipped with the reason."""
    return CHECKS[kind_of(scn).name](scn)


def write(checks: list[Check], scn, out: Path) -> None:
    """``validation.json`` (each check with its status, value, tolerance and unit,
    and ``result``, the two as a person reads them) and ``validation.html``."""
    import html

    from .. import files
    from . import plots as P
    from .report import CSS, img_tag
    data = {'scenario': scn.scenario.name, 'passed': all(c.passed for c in checks),
            'checks': [{**dataclasses.asdict(c), 'status': c.status, 'result': c.result()}
                       for c in checks]}
    files.write_json(out / 'validation.json', plain(data, nonfinite_as_none=True))
    imgs = []
    lin = next((c for c in checks if c.name == 'linear limit' and c.details), None)
    if lin is not None:
        plt = P.pyplot()
        fig, ax = plt.subplots(figsize=(6.5, 3.8), layout='constrained')
        d = lin.details
        ax.loglog(d['dense_f_hz'], d['theory'], 'k-', lw=1,
                  label='exact linear theory, steady state')
        ax.loglog(d['f_hz'], d['reference'], 's', mfc='none', color='k', ms=8,
                  label='exact linear solution, same road and fit')
        ax.loglog(d['f_hz'], d['simulated'], 'o', color='#dd5f32', ms=4,
                  label='MuJoCo, stepped sines')
        ax.set_xlabel('frequency (Hz)')
        ax.set_ylabel('|body z / road z|')
        ax.legend(fontsize='small')
        ax.set_title(f'linear limit: largest difference {lin.quantity(lin.value)}')
        imgs.append(P.save_figure(fig, out / 'plots' / 'linear_limit.png'))
    bench = next((c for c in checks if c.name == 'bench steady state' and c.details), None)
    if bench is not None:
        plt = P.pyplot()
        fig, ax = plt.subplots(figsize=(6.5, 3.8), layout='constrained')
        v, f, ref = np.array(bench.details['points']).T
        ax.plot(v, ref, 'k-', label='closed-form valve equations')
        ax.plot(v, f, 'o', color='#4c72b0', label='hydraulic model at constant velocity')
        ax.set_xlabel('stroke velocity (m/s)')
        ax.set_ylabel('force (N)')
        ax.legend()
        ax.set_title('bench steady state')
        imgs.append(P.save_figure(fig, out / 'plots' / 'bench.png'))
    css = {'pass': 'better', 'FAIL': 'worse', 'skipped': ''}

    def row(c):
        value = '' if c.skipped else c.quantity(c.value)
        tol = '' if c.skipped else c.quantity(c.tolerance)
        text = (f'skipped: {html.escape(c.skipped)}' if c.skipped else html.escape(c.meaning)
                + ('' if c.passed else f'<br><b>If it fails:</b> {html.escape(c.if_failed)}'))
        return (f'<tr><td>{html.escape(c.name)}</td><td>{value}</td><td>{tol}</td>'
                f'<td class="{css[c.status]}">{c.status}</td>'
                f'<td style="text-align:left">{text}</td></tr>')
    ran = [c for c in checks if not c.skipped]
    page = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>validation: '
            f'{html.escape(scn.scenario.name)}</title><style>{CSS}</style></head><body>'
            f'<h1>Validation of {html.escape(scn.scenario.name)}</h1>'
            f'<p class="summary">{sum(c.passed for c in ran)} of {len(ran)} checks pass'
            f'{f"; {len(checks) - len(ran)} do not apply" if len(ran) < len(checks) else ""}.'
            ' Relative values are percentages of the reference quantity each check names.'
            f'</p><table><tr><th>check</th><th>value</th><th>tolerance</th><th>result</th>'
            f'<th style="text-align:left">what it means</th></tr>'
            + ''.join(row(c) for c in checks) + '</table>'
            + ''.join(img_tag(p) for p in imgs) + '</body></html>')
    files.write_text(out / 'validation.html', page)
