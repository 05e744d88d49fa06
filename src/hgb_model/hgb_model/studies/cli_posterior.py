"""hgb-model posterior: the Bayesian calibration of a study's full evaluations
(:mod:`.posterior_run`; docs/fidelity.md)."""
from __future__ import annotations

from hgb_core.cli_common import UsageError, end_progress, json_text, progress_line, writable_dir

from .posterior_run import BURN, CHECK, REFINE, STEPS


def add_posterior_command(sub) -> None:
    p = sub.add_parser('posterior', help='Bayesian calibration to Tables 3-4 on a surrogate of a study\'s full '
                                         'evaluations: thresholds and conclusions with their probabilities')
    p.add_argument('study_dir', metavar='STUDY_DIR', help='a study of docs/study/posterior_training.yaml\'s form '
                                                          '(hgb-model study --out STUDY_DIR)')
    p.add_argument('--out', required=True, metavar='DIR', help='draws.parquet and summary.json')
    g = p.add_mutually_exclusive_group()
    g.add_argument('--workers', type=int, metavar='N', help='Dask workers of the full-model check')
    g.add_argument('--scheduler', metavar='ADDRESS')
    p.add_argument('--seed', type=int, default=1, metavar='S')
    p.add_argument('--steps', type=int, default=STEPS, metavar='N', help='sampler steps kept (default %(default)s)')
    p.add_argument('--burn', type=int, default=BURN, metavar='N', help='sampler steps dropped (default %(default)s)')
    p.add_argument('--check', type=int, default=CHECK, metavar='N',
                   help='posterior draws evaluated with the full model against the surrogate (default %(default)s)')
    p.add_argument('--refine', type=int, default=REFINE, metavar='N',
                   help='full-model points added at a first posterior\'s draws before the surrogate is retrained '
                        'on their region (0: none; default %(default)s)')
    p.add_argument('--table', metavar='FILE.csv', help='measured points (pressure_pa,speed_rpm,frequency_hz,'
                                                     'damping_factor; default: the paper\'s Tables 3-4)')
    p.add_argument('--gp-restarts', type=int, default=1, metavar='N',
                   help='random restarts of each GP\'s hyperparameter search (default %(default)s)')
    p.add_argument('--json', action='store_true')


def cmd_posterior(a) -> int:
    from .calibration import read_points
    from .posterior_run import run_posterior
    writable_dir(a.out, '--out')
    for name in ('steps', 'burn'):
        if not 10 <= getattr(a, name) <= 10 ** 6:
            raise UsageError(f'--{name} must be 10..1000000')
    if not 0 <= a.check <= 1000 or not 0 <= a.refine <= 10000 or not 0 <= a.gp_restarts <= 20:
        raise UsageError('--check must be 0..1000, --refine 0..10000 and --gp-restarts 0..20')
    s = run_posterior(a.study_dir, a.out, a.workers, a.scheduler, a.seed, a.burn, a.steps, a.check,
                      progress=None if a.json else progress_line, points=read_points(a.table),
                      restarts=a.gp_restarts, refine=a.refine)
    end_progress()
    d = s['diagnostics']
    if a.json:
        print(json_text({k: s[k] for k in ('thresholds', 'conclusions', 'diagnostics', 'inputs')}, indent=2,
                         default=str))
    else:
        print(f'posterior of {a.study_dir}: {s["sampler"]["draws"]} draws, {s["seconds"]["all"]:.0f} s')
        print(f'  {"strategy":>8} {"p05":>8} {"p50":>8} {"p95":>8} {"P(stable to top)":>17}  (rpm; "-": stable)')
        for st, q in s['thresholds'].items():
            cells = ['-' if q[k] is None else f'{q[k]:.0f}' for k in ('p05', 'p50', 'p95')]
            print(f'  {st:>8} ' + ' '.join(f'{c:>8}' for c in cells) + f' {q["p_stable"]:>17.2f}')
        for c, v in s['conclusions'].items():
            lo, hi = v['interval']
            print(f'  P(conclusion {c}) = {v["p"]:.3f} +- {v["mc_se"]:.3f} (Monte Carlo; 95 % {lo:.3f}-{hi:.3f} on '
                  f'{v["ess"]:.0f} effective draws)')
        print(f'  R-hat max {d["rhat_max"]:.4f}, bulk ESS min {d["ess_min"]:.0f}; surrogate trained on '
              f'{d["surrogate_trained_on"]} points ({d["study_points"]} of the study, {d["added_points"]} added)')
        for f in d['failed']:
            print(f'  FAILED: {f}')
    return 0 if d['passed'] else 1
