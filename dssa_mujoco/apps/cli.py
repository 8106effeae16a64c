"""The ``dssa`` command line (see the interface document)."""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError, Interrupted, SimulationError
from ..vehicles.kinds import VEHICLE_KINDS, is_vehicle, kind_of


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as for every input error
        raise InputError(f'{self.prog}: {message}')


def _executor_args(p: argparse.ArgumentParser) -> None:
    p.add_argument('--workers', type=int, default=0,
                   help='local processes (default: one per core)')
    p.add_argument('--threads', action='store_true',
                   help='run the workers as threads of this process: no process start or '
                        'import per worker (MuJoCo steps without the GIL)')
    p.add_argument('--scheduler', metavar='ADDRESS',
                   help='Dask scheduler to run on instead, e.g. tcp://host:8786')


def _common(p: argparse.ArgumentParser, *, out: bool = True, scenario: bool = True) -> None:
    if scenario:
        p.add_argument('--params', action='append', default=[], metavar='FILE',
                       help='TOML fragment merged over the scenario, before any --set '
                            '(repeatable; e.g. the fitted.toml of `dssa fit`)')
        p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                       dest='overrides',
                       help='override one dotted key, value as TOML, e.g. '
                            'road.speed_mps=15 (repeatable; all are applied, then checked)')
    if out:
        p.add_argument('--out', metavar='DIR', help='output folder (default: a new one '
                                                    'under runs/)')
        p.add_argument('--force', action='store_true',
                       help='write into a non-empty --out folder')
    p.add_argument('--quiet', action='store_true',
                   help='no progress bars or chatter (errors and notes still go to stderr)')


# What `dssa run` runs: scenario.kind -> the vehicle, in words.
RUN_KINDS = {'road': 'a quarter car on a road', 'rig': 'the absorber rig',
             'full_car': 'a full car', 'mjcf': 'a MuJoCo vehicle model of your own'}
RUN_WHAT = ', '.join(f'{what} (kind = "{kind}")' for kind, what in RUN_KINDS.items())


def parser() -> argparse.ArgumentParser:
    from ..damper.damper_params import MODES
    modes = ', '.join(MODES)
    top = _Parser(prog='dssa', description='Displacement-sensitive shock absorber in a '
                                          'MuJoCo vehicle: a quarter car, the absorber rig, '
                                          'a full car or a MuJoCo model of your own.',
                  epilog=f'Damper modes: {modes}. `dssa COMMAND --help` for the options of '
                         'a command.')
    sub = top.add_subparsers(dest='command', required=True, parser_class=_Parser,
                             metavar='COMMAND')

    p = sub.add_parser('run', help='run one scenario with one damper',
                       description=f'Run one scenario with one damper: {RUN_WHAT}.')
    p.add_argument('scenario', help='bundled scenario name or TOML file (`dssa scenarios` '
                                    'lists them)')
    p.add_argument('--damper', metavar='MODE',
                   help=f'damper mode, overrides damper.mode ({modes})')
    p.add_argument('--video', action='store_true', help='render video.mp4 after the run')
    _common(p)

    p = sub.add_parser('compare', help='run a scenario with several dampers and report',
                       description='Run a quarter-car, rig or full-car scenario once per '
                                   'damper mode and write comparison.csv and report.html.')
    p.add_argument('scenario', help='bundled scenario name or TOML file')
    p.add_argument('--dampers', default='passive,soft,hard,dssa', metavar='MODE,MODE,...',
                   help=f'damper modes to compare, comma-separated (default: '
                        f'passive,soft,hard,dssa; modes: {modes})')
    p.add_argument('--video', action='store_true', help='render a side-by-side video')
    p.add_argument('--workers', type=int, default=0,
                   help='parallel runs (default: one per core)')
    _common(p)

    p = sub.add_parser('render', help='render video.mp4 of a run or comparison folder',
                       description='Render video.mp4 of a run folder or, side by side, of '
                                   'a comparison folder.')
    from .render import OPTIONS as render_options
    for flag, kw in render_options:
        p.add_argument(flag, **kw)
    p.add_argument('--force', action='store_true', help='overwrite an existing video.mp4')

    p = sub.add_parser('dyno', help='run the damper test bench',
                       description='Run a dyno scenario on the damper test bench.')
    p.add_argument('scenario', nargs='?', default='dyno_sine_series',
                   help='bundled dyno scenario or TOML file (default: dyno_sine_series)')
    p.add_argument('--damper', metavar='MODE[,MODE...]',
                   help=f'damper mode; several (comma-separated) overlay their results '
                        f'({modes})')
    _common(p)

    p = sub.add_parser('sweep', help='run a parameter sweep on all cores or a Dask cluster',
                       description='Run a sweep file: a base scenario and a grid, list or '
                                   'Latin hypercube of overrides (see the README).')
    p.add_argument('sweep', metavar='SWEEP.toml', help='the sweep file')
    _executor_args(p)
    _common(p, scenario=False)

    p = sub.add_parser('optimize', help='design the damper: a Pareto front from a study file',
                       description='Run (or continue) a design study: variables, objectives '
                                   'and constraints of a study file, chosen by Optuna, run '
                                   'on all cores or a Dask cluster (see the README).')
    p.add_argument('study', metavar='STUDY.toml', help='the study file')
    _executor_args(p)
    _common(p, scenario=False)

    p = sub.add_parser('fit', help='fit a damper model to measured dyno data',
                       description='Fit a damper model to a measured time series or '
                                   'characteristic; writes fitted.toml for --params.')
    p.add_argument('data', metavar='DATA.csv',
                   help='a time series (t_s, stroke_m, force_N), a characteristic '
                        '(vel_mps, force_N) or the dyno\'s characteristic.csv')
    p.add_argument('--model', default='piecewise',
                   help='linear, piecewise or hydraulic (default: piecewise)')
    p.add_argument('--static-force', type=float, default=None, metavar='N',
                   help='the force at rest, N (tension positive), kept by the fit '
                        '(default: a zero-velocity point\'s; without one 0 for a '
                        'characteristic, which cannot tell it; fitted for a time series)')
    _common(p, scenario=False)

    p = sub.add_parser('validate', help='verification checks on your own parameters',
                       description='Verification checks of the model on a scenario and '
                                   'parameters; exit 1 if one fails.')
    p.add_argument('scenario', nargs='?', default='iso8608_C_60kmh',
                   help='bundled scenario name or TOML file (default: iso8608_C_60kmh)')
    _common(p)

    p = sub.add_parser('scenarios', help='list the bundled scenarios',
                       description='List the bundled scenarios: name, kind, description.')
    p.add_argument('--quiet', action='store_true', help='no chatter (the list is the output)')
    return top


def _load(args, **kw):
    """``load_scenario`` with the command's --params and --set; its notes go
    to stderr, one line each.  A relative path given on the command line is
    taken from the working directory."""
    from pathlib import Path

    from ..scenario import load_scenario
    notes: list[str] = []
    scn, table = load_scenario(args.scenario, params_files=args.params,
                               overrides=args.overrides, notes=notes, paths_from=Path.cwd(),
                               **kw)
    for note in notes:
        print(f'note: {note}', file=sys.stderr)
    return scn, table


class _ReaderGone(Exception):
    """Whoever read our standard output went away (``dssa scenarios | head``)."""


def _emit(text) -> None:
    """One line of a command's output (paths, lists) on stdout."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        raise _ReaderGone from None


def _say(args, text: str) -> None:
    if not args.quiet:
        print(text, file=sys.stderr)


def cmd_run(args) -> int:
    from . import outputs
    from .runner import write_run
    scn, _ = _load(args, damper_mode=args.damper)
    _vehicle_only(args, scn, 'run')
    label = kind_of(scn).mode_label(scn)
    out = outputs.prepare_dir(args.out, force=args.force,
                              default_name=f'{scn.scenario.name}_{label}')
    scn = _with_video(scn, args.video)
    video = scn.output.video
    _, m = write_run(scn, out, progress=not args.quiet, should_stop=args.should_stop)
    tire, travel = m['tire_force_dyn_rms_N'], m['susp_defl_max_m']
    if travel is None:
        travel = max(abs(m['damper_stroke_max_m']), abs(m['damper_stroke_min_m']))
    _say(args, f'{scn.scenario.name} ({label}): weighted body acceleration '
               f'{m["body_acc_wk_rms_mps2"]:.3f} m/s²'
               + (f', dynamic tire load {tire:.0f} N rms' if tire is not None else '')
               + f', suspension travel {1000 * travel:.1f} mm max; '
               f'{m["sim_duration_s"]:.0f} s simulated in {m["wall_s"]:.2f} s '
               f'({m["realtime_factor"]:.0f}x real time)')
    if m.get('extrapolation_note'):
        print(f'note: {m["extrapolation_note"]}', file=sys.stderr)
    if video:
        _video(out, args.quiet, fps=scn.output.fps, size=scn.output.size)
    _emit(out)
    return 0


def _vehicle_only(args, scn, command: str) -> None:
    """``dssa run`` and ``compare`` take a vehicle on a road, not a bench."""
    if not is_vehicle(scn):
        raise InputError(f'{args.scenario}: scenario.kind = {scn.scenario.kind!r}: '
                         f'`dssa {command}` takes a vehicle ({", ".join(VEHICLE_KINDS)}); '
                         '`dssa dyno` runs the bench')


def _with_video(scn, video: bool):
    """The scenario as it is run: ``--video`` sets ``output.video``, so that
    the resolved scenario says a video was made."""
    import dataclasses
    if not video or scn.output.video:
        return scn
    return dataclasses.replace(scn, output=dataclasses.replace(scn.output, video=True))


def _video(out, quiet, **kw) -> None:
    from .render import NoBackend, render_dir
    try:
        render_dir(out, quiet=quiet, **kw)
    except NoBackend as e:
        raise SimulationError(None, f'{e}; the results in {out} are complete, only the '
                              'video is missing') from None


def cmd_compare(args) -> int:
    from .compare import compare
    modes = _modes(args.dampers, '--dampers')
    scn, _ = _load(args)
    _vehicle_only(args, scn, 'compare')
    scn = _with_video(scn, args.video)
    out = compare(scn, modes, out=args.out, force=args.force, quiet=args.quiet,
                  workers=args.workers)
    if scn.output.video:
        _video(out, args.quiet, fps=scn.output.fps, size=scn.output.size)
    _emit(out / 'report.html')
    return 0


def cmd_render(args) -> int:
    from .render import NoBackend, render_dir
    if args.size:
        try:
            w, h = (int(v) for v in args.size.lower().split('x'))
            assert w > 0 and h > 0
        except (ValueError, AssertionError):
            raise InputError(f'--size {args.size}: expected WIDTHxHEIGHT, e.g. 1280x720') from None
    if args.fps is not None and not 0 < args.fps <= 240:
        raise InputError(f'--fps {args.fps}: must be 1 to 240')
    from pathlib import Path
    target = Path(args.run_dir) / 'video.mp4'
    if target.exists() and not args.force:
        raise InputError(f'{target}: exists (use --force to overwrite it)')
    try:
        path = render_dir(args.run_dir, fps=args.fps, size=args.size, start=args.start,
                          end=args.end, strip=not args.no_strip, quiet=args.quiet)
    except NoBackend as e:
        raise SimulationError(None, str(e)) from None
    _emit(path)
    return 0


def _modes(text: str, option: str) -> list[str]:
    from ..damper.damper_params import MODES
    modes = [m.strip() for m in text.split(',') if m.strip()]
    for mode in modes:
        if mode not in MODES:
            raise InputError(f'{option} {text}: {mode!r} is not a damper mode '
                             f'({", ".join(MODES)})')
    if not modes or len(set(modes)) != len(modes):
        raise InputError(f'{option} {text}: give each mode once')
    return modes


def cmd_dyno(args) -> int:
    from . import outputs
    from .dyno_run import dyno
    scn, _ = _load(args)
    if is_vehicle(scn):
        raise InputError(f'{args.scenario}: scenario.kind = {scn.scenario.kind!r}: '
                         '`dssa dyno` runs dyno scenarios (e.g. dyno_sine_series)')
    modes = _modes(args.damper, '--damper') if args.damper else [scn.damper.mode]
    out = outputs.prepare_dir(args.out, force=args.force,
                              default_name=f'{scn.scenario.name}_{"-".join(modes)}')
    dyno(scn, modes, out, quiet=args.quiet)
    _emit(out)
    return 0


def cmd_sweep(args) -> int:
    from pathlib import Path

    from . import outputs, sweep as SW
    sw = SW.load_sweep(args.sweep)
    out = Path(args.out) if args.out else None
    resume = out is not None and (out / 'results.csv').is_file()
    out = outputs.prepare_dir(out, force=args.force and not resume, reuse=resume,
                              default_name=f'sweep_{sw.path.stem}')
    if args.workers < 0:
        raise InputError(f'--workers {args.workers}: must be positive')
    rows = SW.run_sweep(sw, out, workers=args.workers, scheduler=args.scheduler,
                        threads=args.threads, quiet=args.quiet, should_stop=args.should_stop)
    SW.plot(sw, rows, out)
    failed = sum(1 for r in rows.values() if r['status'] != 'ok')
    _say(args, f'{len(rows)} variants in {out / "results.csv"}'
               + (f', {failed} failed (re-run to retry them)' if failed else ''))
    _emit(out / 'results.csv')
    return 1 if failed else 0


def cmd_optimize(args) -> int:
    from pathlib import Path

    from . import optimize as OP, outputs
    from .optimize_report import report, summary_line
    from .study import load_study
    study = load_study(args.study)
    if args.workers < 0:
        raise InputError(f'--workers {args.workers}: must be positive')
    out = Path(args.out) if args.out else None
    resume = out is not None and (out / 'trials.csv').is_file() and not args.force
    out = outputs.prepare_dir(out, force=args.force and not resume, reuse=resume,
                              default_name=f'study_{study.name}')
    OP.read_trials(out / 'trials.csv', study)     # another study's folder: refused now
    try:
        trials = OP.run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                              threads=args.threads, quiet=args.quiet,
                              should_stop=args.should_stop)
    except OP.StudyInterrupted:
        OP.write_results(study, OP.read_trials(out / 'trials.csv', study), out)
        raise
    chosen, on_front = OP.write_results(study, trials, out)
    _, how = OP.best(study, on_front)
    line = summary_line(study, trials, on_front, chosen)
    report(study, trials, on_front, chosen, how, out, line)
    _say(args, line)
    _emit(out / 'report.html')
    return 0 if chosen is not None else 1


def cmd_fit(args) -> int:
    from ..damper import fit
    from . import fit_run, outputs
    from pathlib import Path
    if args.model not in fit.MODELS:
        raise InputError(f'--model {args.model}: must be one of {", ".join(fit.MODELS)}')
    data = fit_run.read_data(args.data)
    out = outputs.prepare_dir(args.out, force=args.force,
                              default_name=f'fit_{Path(args.data).stem}_{args.model}')
    result = fit.fit(data, args.model, args.static_force)
    fit_run.write(result, data, out)
    _say(args, f'{args.model} fit to {len(data.force_N)} points: rms residual '
               f'{result.rms_residual_N:.1f} N ({100 * result.rel_rms_residual:.1f} % of the '
               f'rms force)')
    _emit(out / 'fitted.toml')
    return 0


def cmd_validate(args) -> int:
    from ..analysis import validate as V
    from ..analysis.checks import summary
    from . import outputs
    scn, _ = _load(args)
    out = outputs.prepare_dir(args.out, force=args.force,
                              default_name=f'validate_{scn.scenario.name}')
    checks = V.validate(scn)
    V.write(checks, scn, out)
    for c in checks:
        _say(args, f'  {c.line()}')
    _emit(out / 'validation.html')
    failed = summary(checks)
    if failed:
        print(f'error: {failed}', file=sys.stderr)
        return 1
    return 0


def scenario_table(rows) -> list[str]:
    """(name, kind, description) rows as lines whose columns line up: each
    column as wide as its widest cell, two spaces between columns."""
    rows = [tuple(map(str, r)) for r in rows]
    if not rows:
        return []
    widths = [max(len(r[i]) for r in rows) for i in range(2)]
    return [f'{name:{widths[0]}s}  {kind:{widths[1]}s}  {desc}'.rstrip()
            for name, kind, desc in rows]


def cmd_scenarios(args) -> int:
    from ..scenario import bundled, read_toml
    rows = []
    for name, path in bundled().items():
        info = read_toml(path).get('scenario', {})
        rows.append((name, info.get('kind', 'road'), info.get('description', '')))
    for line in scenario_table(rows):
        _emit(line)
    return 0


COMMANDS = {'run': cmd_run, 'compare': cmd_compare, 'render': cmd_render, 'dyno': cmd_dyno,
            'fit': cmd_fit, 'sweep': cmd_sweep, 'optimize': cmd_optimize,
            'validate': cmd_validate,
            'scenarios': cmd_scenarios}


# Commands whose long loops poll a stop request (SIGINT / SIGTERM, interrupts.py).
STOPPABLE = ('run', 'sweep', 'optimize')


def execute(command, args) -> int:
    """Run one command; map its failures to exit statuses and one stderr line.

    2: bad input (a run too big for memory included); 1: a run that could
    not go on; 130: interrupted; 141: the reader of our output went away
    (``dssa scenarios | head``), quietly.  The folders it writes are locked
    while it runs and removed after an input error (``outputs.command_folders``).
    """
    from contextlib import nullcontext

    from . import outputs
    from .interrupts import StopRequest
    stop = StopRequest()
    if args is not None:
        args.should_stop = stop
    stoppable = getattr(args, 'command', None) in STOPPABLE
    try:
        with (stop.installed() if stoppable else nullcontext()), outputs.command_folders():
            return command(args)
    except InputError as e:
        _print_input_error(e)
        return 2
    except Interrupted as e:     # stopped on request; what it did is written
        print(f'error: {e}', file=sys.stderr)
        return 130
    except SimulationError as e:
        print(f'error: {e}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('error: interrupted', file=sys.stderr)
        return 130
    except MemoryError as e:    # asked for more than the machine has: the input's size
        print(f'error: the run does not fit in memory ({e or "MemoryError"}); shorten '
              'scenario.duration_s or lower output.sample_hz', file=sys.stderr)
        return 2
    except _ReaderGone:
        _silence_stdout()
        return 141


def _print_input_error(e: InputError) -> None:
    """One ``error:`` line per error the input has (``InputErrors``)."""
    for line in str(e).splitlines() or ['']:
        print(f'error: {line}', file=sys.stderr)


def _silence_stdout() -> None:
    """Point stdout at the null device so that the interpreter's final flush
    of what is still buffered does not fail again."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):   # no file descriptor (stdout replaced)
        pass


def main(argv=None) -> int:
    try:
        args = parser().parse_args(argv)
    except InputError as e:
        _print_input_error(e)
        return 2
    except BrokenPipeError:     # `dssa --help | head`
        _silence_stdout()
        return 141
    return execute(COMMANDS[args.command], args)


if __name__ == '__main__':
    raise SystemExit(main())
