"""The studies' commands of hgb-model: report, calibrate, optimize, schedule."""
from __future__ import annotations

import sys
import time
from pathlib import Path

import yaml

from hgb_core.cli_common import (
    UsageError,
    add_measured_mode,
    end_progress,
    finite_type,
    json_text,
    progress_line,
    writable_dir,
)
from hgb_core.provenance import path_record, provenance
from hgb_model.film import MAX_RPM, add_bearing_args, bearing_from_args, inputs, parse_grid, speed_range
from hgb_model.rotor import THRESHOLD_MODES, THRESHOLD_SPEEDS

from . import calibration as cal
from .cli_posterior import add_posterior_command, cmd_posterior
from .consistency import Sigma
from .optimize import Objective, optimize, schedule
from .report import write_report


def add_commands(sub) -> None:
    """Add the studies' subcommands to hgb-model's parser."""
    r = sub.add_parser('report', help="the paper's dynamic results on the rig model, default and calibrated")
    r.add_argument('--out', required=True, metavar='DIR')
    r.add_argument('--rotor', metavar='FILE')
    add_bearing_args(r)
    r.add_argument('--speeds', default='4000:20000:1000', help='speed grid of Figs. 16-19 (rpm)')
    r.add_argument('--threshold-speeds', default=THRESHOLD_SPEEDS,
                   help='the threshold\'s search range (rpm; default %(default)s, hgb-model stability\'s)')
    r.add_argument('--pattern', default='vertical', choices=('vertical', 'horizontal', 'all'),
                   help='orifices fed in the Tables 3-4 experiments (default: the two mounted actuators, '
                        'vertical)')
    add_measured_mode(r)
    r.add_argument('--calibrate', action='store_true',
                   help='refit the open parameters to Tables 3-4 first and report the refit too (slow)')
    r.add_argument('--uncertainty', metavar='DIR', help='a folder of hgb-model uncertainty: Table 5 with its '
                                                       'intervals and the conclusions\' probabilities')
    r.add_argument('--posterior', metavar='PATH', help='the summary.json of hgb-model posterior (or its --out DIR) '
                                                     'for Table 5\'s intervals; default: the shipped posterior of '
                                                     'the shipped files (shown only when the report uses them)')
    k = sub.add_parser('calibrate', help='least-squares fit of uncertain parameters to measured modes')
    k.add_argument('--rotor', metavar='FILE')
    add_bearing_args(k)
    k.add_argument('--table', metavar='FILE.csv',
                   help='measured points: columns pressure_pa,speed_rpm,frequency_hz[,damping_factor] '
                        "(default: the paper's Tables 3-4, experimental columns)")
    k.add_argument('--params', default=','.join(cal.DEFAULT_NAMES),
                   help='parameters to fit, from: ' + ', '.join(sorted(cal.PARAMETERS)))
    k.add_argument('--pattern', default='vertical', choices=('vertical', 'horizontal', 'all'),
                   help='orifices fed at each measured pressure (default vertical)')
    k.add_argument('--damping-weight', type=finite_type('--damping-weight', 0.0), default=1.0,
                   help='weight of the damping-factor residuals against the relative frequency ones')
    add_measured_mode(k)
    k.add_argument('--reference', choices=('experiment', 'paper-mre'), default='experiment',
                   help="the columns fitted to: the measured frequencies and damping factors, or the paper's own "
                        'MRE model\'s (mre_frequency_hz, mre_damping_factor; default %(default)s)')
    k.add_argument('--chi-square', action='store_true',
                   help='weigh each residual by its measurement\'s standard deviation (the consistency '
                        'chi-square of hgb_model.studies.consistency) instead of relative frequency and damping '
                        'errors')
    k.add_argument('--out', '--write', dest='write', metavar='DIR', help='write the calibrated bearing.yaml and rotor.yaml into DIR')
    k.add_argument('--json', action='store_true')

    _add_optimize_commands(sub)
    add_posterior_command(sub)
    st = sub.add_parser('study', help='a design study of the model on Dask (a study file: docs in '
                                      'hgb_model.studies.study)')
    st.add_argument('study_file', metavar='STUDY.yaml')
    st.add_argument('--out', required=True, metavar='DIR', help='results.parquet, parts/, plots/ (resumable)')
    g = st.add_mutually_exclusive_group()
    g.add_argument('--workers', type=int, metavar='N', help='a LocalCluster of N single-threaded worker processes '
                                                            '(default: the machine\'s cores)')
    g.add_argument('--scheduler', metavar='ADDRESS', help='a running Dask cluster (tcp://host:8786)')
    st.add_argument('--json', action='store_true')
    v = sub.add_parser('verdicts', help='the paper\'s conclusions over a study\'s region consistent with Tables '
                                        '3-4, and what future measurements would decide (docs/fidelity.md)')
    v.add_argument('study_file', metavar='STUDY.yaml')
    v.add_argument('results', metavar='RESULTS.parquet', help='the study\'s results (hgb-model study --out DIR: '
                                                              'DIR/results.parquet)')
    v.add_argument('--plot', '--plots', dest='plots', metavar='DIR', help='also write the threshold maps over the two most influential '
                                                  'parameters (PNG) into DIR')
    v.add_argument('--json', action='store_true')
    u = sub.add_parser('uncertainty', help='the calibration\'s uncertainty carried into thresholds a-e and the '
                                           'paper\'s conclusions (on Dask)')
    u.add_argument('--samples', type=int, default=200, metavar='N', help='draws of the parameters (default 200)')
    u.add_argument('--seed', type=int, default=1, metavar='S')
    u.add_argument('--calibration', metavar='DIR', help='a folder of hgb-model calibrate --out (bearing.yaml, '
                                                        'rotor.yaml, fit.json); default: the shipped fit')
    u.add_argument('--grid', default='48x16', metavar='NTHETAxNZ', help='Reynolds grid (default %(default)s, '
                                                                        'the calibration\'s)')
    u.add_argument('--speeds', default=THRESHOLD_SPEEDS, metavar='START:STOP:STEP',
                   help='the thresholds\' search range (default %(default)s)')
    g = u.add_mutually_exclusive_group()
    g.add_argument('--workers', type=int, metavar='N')
    g.add_argument('--scheduler', metavar='ADDRESS')
    u.add_argument('--out', required=True, metavar='DIR', help='uncertainty.json, results.parquet (resumable)')
    u.add_argument('--json', action='store_true')


def cmd_report(a) -> int:
    if a.uncertainty and not (Path(a.uncertainty) / 'uncertainty.json').exists():
        raise UsageError(f'--uncertainty {a.uncertainty}: no uncertainty.json (run hgb-model uncertainty --out '
                         f'{a.uncertainty})')
    if a.posterior:
        from .report import read_posterior
        read_posterior(a.posterior, inputs(a))          # a file that is none refused before the minutes of work
    files = write_report(a)
    print('wrote ' + ', '.join(files))
    return 0


def cmd_calibrate(a) -> int:
    names = [n.strip() for n in a.params.split(',') if n.strip()]
    unknown = [n for n in names if n not in cal.PARAMETERS]
    if unknown or not names:
        raise UsageError(f'unknown parameter(s) {", ".join(unknown) or "(none given)"} '
                         f'(known: {", ".join(sorted(cal.PARAMETERS))})')
    points = cal.read_points(a.table)
    t = time.perf_counter()
    fit = cal.calibrate(points, names, rotor_file=a.rotor, bearing_file=a.bearing, grid=parse_grid(a.grid),
                        injection_model=a.injection_model, pattern=a.pattern, damping_weight=a.damping_weight,
                        bearing=bearing_from_args(a), measured_mode=a.measured_mode,
                        reference='frequency_hz' if a.reference == 'experiment' else 'mre_frequency_hz',
                        sigma=Sigma() if a.chi_square else None,
                        progress=None if a.json else lambda k: progress_line(f'  model evaluations {k}'))
    end_progress()
    fit['seconds'] = time.perf_counter() - t
    if a.write:
        fixed = {} if a.pocket_volume is None else {'pocket_volume': a.pocket_volume}
        fit['files'] = cal.write_calibrated(fit, a.write, a.bearing, a.rotor, fixed, a.table)
    if a.json:
        fit['inputs'] = inputs(a)
        print(json_text(fit, indent=2))
    else:
        print(cal.format_fit(fit))
        if a.write:
            print('  wrote ' + ', '.join(fit['files']))
    return 0


def _orifices(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(','))
    except ValueError:
        raise UsageError(f'malformed --orifices {text!r} (comma-separated orifice numbers, e.g. 2,4)') from None


def _add_optimize_commands(sub) -> None:
    o = sub.add_parser('optimize', help='injection pressures for the best stability')
    o.add_argument('--rotor', metavar='FILE', help='rotor file (default: the rig)')
    add_bearing_args(o)
    g = o.add_mutually_exclusive_group(required=True)
    g.add_argument('--speed', type=finite_type('--speed', 0.0, MAX_RPM), metavar='RPM',
                   help='objective damping: the least damping factor of the modes at this speed')
    g.add_argument('--speeds', metavar='A:B:S', help='objective threshold: the highest threshold speed in A..B')
    o.add_argument('--objective', choices=('damping', 'threshold'), help='default: damping with --speed, '
                                                                         'threshold with --speeds')
    o.add_argument('--orifices', default='2,4', help='orifices with actuators (default %(default)s: the vertical '
                                                     'pair; the others stay at ambient)')
    o.add_argument('--count', type=int, default=THRESHOLD_MODES,
                   help='the lowest modes considered (default %(default)s, the threshold\'s count)')
    o.add_argument('--max-evaluations', type=int, default=40, help='model evaluations of the search (default 40)')
    o.add_argument('--json', action='store_true')
    s = sub.add_parser('schedule', help='the best pressures against speed, with hysteresis')
    s.add_argument('--rotor', metavar='FILE', help='rotor file (default: the rig)')
    add_bearing_args(s)
    s.add_argument('--speeds', required=True, metavar='A:B:S', help='rpm')
    s.add_argument('--objective', choices=('damping',), default='damping')
    s.add_argument('--orifices', default='2,4')
    s.add_argument('--count', type=int, default=THRESHOLD_MODES, help='modes considered (default %(default)s)')
    s.add_argument('--hysteresis', type=finite_type('--hysteresis', 0.0, 1e4), default=250.0, metavar='RPM',
                   help='the supervisor switches back this far below a band\'s start (default %(default)s)')
    s.add_argument('--out', required=True, metavar='FILE', help='schedule YAML')
    s.add_argument('--confidence', type=finite_type('--confidence', 0.5, 0.999), metavar='C',
                   help='end each band at the thresholds\' (1 - C) quantile under the calibration\'s uncertainty, '
                        'not at their point value (e.g. 0.95)')
    g = s.add_mutually_exclusive_group()
    g.add_argument('--uncertainty', metavar='DIR', help='the hgb-model uncertainty folder --confidence reads '
                                                        '(default: the shipped fit\'s)')
    g.add_argument('--posterior', metavar='DIR', nargs='?', const='shipped',
                   help='the margin from a posterior\'s predictive thresholds over the shipped default\'s: an '
                        'hgb-model posterior folder (its draws.parquet, or its summary.json), or with no DIR the '
                        'shipped posterior (its thresholds\' quantiles at levels 0.01-0.50)')
    s.add_argument('--json', action='store_true')


def _objective(a):
    if not 1 <= a.count <= 20:
        raise UsageError('--count must be 1..20')
    return Objective(a.rotor, a.bearing, parse_grid(a.grid), a.injection_model, a.count)


def _progress(k):
    progress_line(f'  model evaluations {k}')


def cmd_optimize(a) -> int:
    objective = a.objective or ('damping' if a.speed is not None else 'threshold')
    if objective == 'damping' and a.speed is None:
        raise UsageError('objective damping needs --speed')
    if objective == 'threshold' and a.speeds is None:
        raise UsageError('objective threshold needs --speeds A:B:S')
    speeds = None
    if a.speeds is not None:
        grid = speed_range(a.speeds)
        if grid.size < 2:
            raise UsageError(f'--speeds {a.speeds}: need a range (A < B)')
        speeds = (float(grid[0]), float(grid[-1]))
    if not 4 <= a.max_evaluations <= 1000:
        raise UsageError('--max-evaluations must be 4..1000')
    obj = _objective(a)
    res = optimize(obj, objective, speed=a.speed, speeds=speeds, orifices=_orifices(a.orifices),
                   max_evaluations=a.max_evaluations, progress=None if a.json else _progress)
    out = res.to_dict()
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
        return 0
    print(file=sys.stderr)
    unit = '(least damping factor)' if objective == 'damping' else '(threshold, rpm)'
    where = f'at {a.speed:.0f} rpm' if objective == 'damping' else f'over {speeds[0]:.0f}-{speeds[1]:.0f} rpm'
    print(f'optimum {where} {unit}: {_v(out["value"])} with feed (kPa abs) '
          + ', '.join(f'{p / 1e3:.1f}' for p in out['pressures']))
    print('  the paper\'s strategies: ' + ', '.join(f'{k} {_v(v)}' for k, v in out['strategies'].items()))
    print(f'  {out["evaluations"]} model evaluations, {out["seconds"]:.1f} s')
    return 0


def _v(v):
    return 'stable' if v is None else (f'{v:.4f}' if abs(v) < 10 else f'{v:.0f}')


def cmd_schedule(a) -> int:
    speeds = speed_range(a.speeds)
    if speeds.size > 200:
        raise UsageError(f'--speeds {a.speeds} gives {speeds.size} speeds; a schedule takes at most 200')
    factor, conf = 1.0, None
    if a.confidence is not None and a.posterior:
        from .margin import posterior_factor
        factor, conf = posterior_factor(a.confidence, a.posterior, made_from=inputs(a))
    elif a.confidence is not None:
        from .uncertainty import threshold_factor
        factor, conf = threshold_factor(a.confidence, a.uncertainty)
    elif a.uncertainty or a.posterior:
        raise UsageError('--uncertainty and --posterior are read with --confidence')
    obj = _objective(a)
    sch = schedule(obj, speeds, _orifices(a.orifices), a.hysteresis,
                   progress=None if a.json else lambda i, n: progress_line(f'  speeds {i}/{n}'), threshold_factor=factor)
    if conf is not None:
        from .verdicts import tail_warning
        n = int(conf['samples'])
        warning = tail_warning(f'the margin factor {factor:.3f}', a.confidence, n)
        sch['confidence'] = {**conf, 'warnings': [warning] if warning else []}
        if not a.json:
            print(f'margin: thresholds x {factor:.3f} (the {1 - a.confidence:.0%} quantile of {n} draws)'
                  + (f'\n  warning: {warning}' if warning else ''), file=sys.stderr)
    try:
        with open(a.out, 'w') as f:
            yaml.safe_dump({'schedule': sch}, f, sort_keys=False)
    except OSError as exc:
        raise UsageError(f'cannot write {a.out}: {exc.strerror}') from None
    if a.json:
        print(json_text({**sch, 'inputs': inputs(a)}, indent=2))
        return 0
    print(file=sys.stderr)
    for b in sch['bands']:
        print(f'  {b["from_rpm"]:7.0f}-{b["to_rpm"]:7.0f} rpm: feed (kPa abs) '
              + ', '.join(f'{p / 1e3:.1f}' for p in b['pressures']) + f'  least damping {b["least_damping"]:.4f}')
    print(f'wrote {a.out} ({sch["evaluations"]} model evaluations, {sch["seconds"]:.1f} s)')
    return 0




def cmd_study(a) -> int:
    from .engine import read_results, run_study
    from .study import load_study
    from .study_plots import write_plots
    study = load_study(a.study_file)
    if a.workers is not None and not 1 <= a.workers <= 256:
        raise UsageError('--workers must be 1..256')
    writable_dir(a.out, '--out')
    summary = run_study(study, a.out, a.workers, a.scheduler, progress=None if a.json else progress_line)
    end_progress()
    summary['plots'] = write_plots(read_results(summary['results']), study.parameters, study.strategies,
                                   Path(a.out) / 'plots')
    if a.json:
        print(json_text({**{k: summary[k] for k in ('points', 'done', 'failed', 'skipped', 'seconds', 'workers',
                                                     'results')},
                          'inputs': provenance('hgb-model', 'hgb_model', command='study', study=path_record(a.study_file),
                                               workers=a.workers, scheduler=a.scheduler)}, indent=2))
    else:
        print(f'{summary["points"]} points: {summary["done"]} computed, {summary["skipped"]} already in {a.out}, '
              f'{summary["failed"]} failed, {summary["seconds"]:.1f} s on {summary["workers"] or "no"} workers')
        print(f'  results {summary["results"]}; plots in {Path(a.out) / "plots"}')
    return 0


def cmd_verdicts(a) -> int:
    from .calibration import read_points
    from .study import load_study
    from .verdicts import format_summary, summarize
    study = load_study(a.study_file)
    if not Path(a.results).is_file():
        raise UsageError(f'{a.results}: no such results file (hgb-model study {a.study_file} --out DIR writes '
                         'DIR/results.parquet)')
    rows = _verdict_rows(a, study)
    s = summarize(rows, study.parameters, read_points(), len(study.refit), study.speeds[1])
    if not s['consistent']:
        raise UsageError(f'{a.results}: no point of the study is consistent with Tables 3-4 ({s["ok"]} of '
                         f'{s["points"]} computed{"; it refits nothing" if not study.refit else ""}): the verdicts '
                         'are drawn on the consistent points, and there are none')
    if a.plots:
        from .study_plots import verdict_maps
        writable_dir(a.plots, '--plot')
        s['plots'] = verdict_maps(rows, s, a.plots)
    if a.json:
        s['inputs'] = provenance('hgb-model', 'hgb_model', command='verdicts', study=path_record(a.study_file),
                                 results=path_record(a.results))
    print(json_text(s, indent=1, default=float) if a.json else format_summary(s))
    return 0


def _verdict_rows(a, study) -> list[dict]:
    """The rows verdicts may be drawn from: those of this study (its digest stamped in the
    file), all its points, and a study that has every strategy the conclusions compare;
    UsageError naming what is wrong otherwise."""
    from .engine import read_results, results_identity
    from .study import STRATEGIES as strategies
    try:
        digest, _ = results_identity(a.results)
    except (OSError, ValueError) as exc:                # pyarrow's ArrowInvalid is a ValueError
        raise UsageError(f'{a.results}: not a results file of hgb-model study ({str(exc)[:120]})') from None
    if digest is None:
        raise UsageError(f'{a.results}: carries no study identity (not written by hgb-model study, or before it '
                         f'stamped its results): run hgb-model study {a.study_file} --out DIR (it resumes from '
                         'DIR/parts and stamps DIR/results.parquet)')
    if digest != study.digest:
        raise UsageError(f'{a.results}: the results of another study (digest {digest}; {a.study_file} is '
                         f'{study.digest}): verdicts are drawn only from the study that made them')
    rows = read_results(a.results)
    if len(rows) != len(study.points):
        raise UsageError(f'{a.results}: {len(rows)} rows for the study\'s {len(study.points)} points: an unfinished '
                         f'study (hgb-model study {a.study_file} --out DIR resumes it)')
    lacking = [s for s in strategies if s not in study.strategies]
    if lacking:
        raise UsageError(f'{a.study_file}: the conclusions compare strategies {", ".join(strategies)}; the study '
                         f'lacks {", ".join(lacking)}')
    return rows


def cmd_uncertainty(a) -> int:
    from .uncertainty import run_uncertainty
    grid = parse_grid(a.grid)
    sp = speed_range(a.speeds)
    if sp.size < 2:
        raise UsageError(f'--speeds {a.speeds}: need a range')
    writable_dir(a.out, '--out')
    res = run_uncertainty(a.samples, a.seed, a.calibration, a.out, a.workers, a.scheduler, grid,
                          (float(sp[0]), float(sp[-1])), progress=None if a.json else progress_line)
    end_progress()
    from .verdicts import draw_probabilities
    probs, warns = draw_probabilities(res['conclusions'], res['samples'] - res['failed'])
    if a.json:
        print(json_text({**{k: res[k] for k in ('samples', 'thresholds', 'sensitivity')}, 'conclusions': probs,
                          'warnings': warns,
                          'inputs': provenance('hgb-model', 'hgb_model', command='uncertainty', samples=a.samples,
                                               seed=a.seed, calibration=path_record(a.calibration) if a.calibration
                                               else None, grid=a.grid, speeds=a.speeds)}, indent=2))
        return 0
    print(f'{res["samples"]} samples of {res["calibration"]} ({res["failed"]} failed), grid {res["grid"]}, '
          f'{res["seconds"]:.0f} s')
    print(f'  {"strategy":>8} {"point":>8} {"p05":>8} {"p50":>8} {"p95":>8}  (rpm; "-": stable to '
          f'{sp[-1]:.0f} rpm)')
    for s, q in res['thresholds'].items():
        cells = [('-' if v is None else f'{v:.0f}') for v in (q['point'], q['p05'], q['p50'], q['p95'])]
        print(f'  {s:>8} ' + ' '.join(f'{c:>8}' for c in cells))
    print('  P(conclusion holds): ' + ', '.join(
        f'{c} n/a' if v['p'] is None else f'{c} {v["p"]:.2f} (95 % {v["interval_95"][0]:.2f}-{v["interval_95"][1]:.2f})'
        for c, v in probs.items()))
    for w in warns:
        print(f'  warning: {w}')
    return 0


COMMANDS = {'report': cmd_report, 'calibrate': cmd_calibrate, 'optimize': cmd_optimize, 'schedule': cmd_schedule, 'study': cmd_study,
            'uncertainty': cmd_uncertainty, 'verdicts': cmd_verdicts, 'posterior': cmd_posterior}
