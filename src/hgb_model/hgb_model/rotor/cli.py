"""The rotor commands of hgb-model: modes, campbell, stability (and, from
:mod:`.cli_analysis`, unbalance, static, ucs)."""
from __future__ import annotations

import time

import numpy as np

from hgb_core.cli_common import UsageError, end_progress, finite_type, json_text, progress_line
from hgb_model.film import MAX_RPM, add_bearing_args, feed_pressures, inputs, model_from_args, numbers, speed_range

from ..divergence import REAL_S, real_roots
from . import analysis as an
from . import cli_analysis
from .stability import THRESHOLD_MODES, THRESHOLD_SPEEDS, threshold, threshold_fast
from .system import COEFFICIENTS, rig_system


def _progress(label):
    def show(i, n):
        progress_line(f'  {label} {i}/{n}')
        if i >= n:
            end_progress()
    return show


def add_system_args(p, rotor_positional: bool, coefficients: bool = False):
    p.add_argument('--rotor', metavar='FILE', help='rotor file (contract in docs/rotor.md; default: the rig)')
    if rotor_positional:                     # the older form, kept as an alias of --rotor
        p.add_argument('rotor_file', metavar='ROTOR.yaml', nargs='?', default=None,
                       help='the rotor file, as --rotor (an alias kept for older scripts)')
    add_bearing_args(p)
    if coefficients:
        p.add_argument('--coefficients', default='whirl', choices=COEFFICIENTS,
                       help='gas bearing K, D at each mode\'s own whirl frequency (whirl, exact; default) or at '
                            'the spin frequency for every mode (synchronous: one reading of the paper\'s Eq. 11)')
    g = p.add_mutually_exclusive_group()
    g.add_argument('--strategy', metavar='NAME', help='injection strategy of a gas bearing (default none)')
    g.add_argument('--pressures', metavar='P1,P2,P3,P4', help='per-orifice feed pressures (Pa, absolute)')
    p.add_argument('--count', type=int, default=6, help='modes to report (default %(default)s)')
    p.add_argument('--reduction', type=int, default=None if rotor_positional else 12, metavar='N',
                   help='solve on N undamped modes plus static and gyroscopic shapes (eigenvalues within '
                        '~1e-8 of the full model); 0: the full model (default: %(default)s)')


def add_commands(sub) -> None:
    """Add the rotor's subcommands to hgb-model's parser."""
    m = sub.add_parser('modes', help='modes of a rotor at a speed')
    add_system_args(m, True, coefficients=True)
    m.add_argument('--speed', type=finite_type('--speed', 0.0, MAX_RPM), required=True, metavar='RPM',
                   help='rotor speed (rpm, >= 0)')
    m.add_argument('--json', action='store_true')
    m.add_argument('--plot', metavar='DIR', help='a PNG of each mode\'s shape and orbits')
    c = sub.add_parser('campbell', help='modes over speed, tracked by MAC, with the critical speeds')
    add_system_args(c, True)
    c.add_argument('--speeds', required=True, metavar='START:STOP:STEP', help='rpm')
    c.set_defaults(reduction=12)
    c.add_argument('--json', action='store_true')
    c.add_argument('--plot', metavar='FILE.png')
    s = sub.add_parser('stability', help='stability threshold speed for a strategy')
    add_system_args(s, False, coefficients=True)
    s.add_argument('--speeds', default=THRESHOLD_SPEEDS, metavar='START:STOP:STEP',
                   help='speed range (rpm; default %(default)s, the one range of stability, report, the study '
                        'and the campaign report); with --exhaustive every STEP is evaluated, else a scan and '
                        'Brent\'s method find the same threshold in ~10-20 evaluations')
    s.add_argument('--exhaustive', action='store_true', help='evaluate every speed of the grid')
    s.add_argument('--scan', type=int, default=9, metavar='N',
                   help='speeds of the coarse scan (default %(default)s; more looks closer for a narrow unstable '
                        'window; the scan halves its step by itself where the largest real part nears zero)')
    s.add_argument('--real-roots', action='store_true',
                   help='also look for real roots (a static divergence, a growth without oscillation) at the '
                        'searched speeds up to the threshold: the eigenvalues of M s^2 + C s + K + Z(s) at '
                        'real s = 0-3e4 1/s (about 0.5 s a speed); the search itself examines the oscillating '
                        'modes only')
    s.set_defaults(count=THRESHOLD_MODES)
    s.add_argument('--json', action='store_true')
    cli_analysis.add_commands(sub, add_system_args)


def rotor_file(a) -> str | None:
    """The rotor file of a command: ``--rotor``, or the positional alias where the
    command has one; both, naming different files, is a usage error."""
    alias = getattr(a, 'rotor_file', None)
    if alias is not None and a.rotor is not None and alias != a.rotor:
        raise UsageError(f'two rotor files: {alias} and --rotor {a.rotor} (give one)')
    return a.rotor or alias


def _system(a):
    if a.count < 1:
        raise UsageError('--count must be >= 1')
    bm = model_from_args(a)
    pressures = None if a.pressures is None else numbers(a.pressures, len(bm.bearing.orifices), '--pressures')
    feed_pressures(bm.bearing, a.strategy, pressures)        # validate early, with a clear message
    reduction = a.reduction or None
    model, gas = rig_system(rotor_file(a), strategy=a.strategy, pressures=pressures, bearing_model=bm,
                            reduction=reduction, coefficients=getattr(a, 'coefficients', 'whirl'))
    return model


def mode_record(model, speed_rpm, m) -> dict:
    """A mode for --json: its modal parameters, log decrement, lateral shape at the FE
    nodes (normalised to a unit largest orbit) and its energy split."""
    x, y = an.lateral_shape(m.shape)
    d = m.to_dict()
    d['log_decrement'] = an.log_decrement(m)
    d['shape'] = {'z': model.rotor.node_positions.tolist(), 'x': [[float(v.real), float(v.imag)] for v in x],
                  'y': [[float(v.real), float(v.imag)] for v in y]}
    d['kinetic_energy_share'] = an.energy_shares(model, speed_rpm, m)
    return d


def cmd_modes(a) -> int:
    model = _system(a)
    t = time.perf_counter()
    ms = model.modes(a.speed, a.count)
    out = {'speed_rpm': a.speed, 'coefficients': a.coefficients, 'modes': [mode_record(model, a.speed, m) for m in ms],
           'seconds': time.perf_counter() - t}
    if a.plot:
        from .figures import mode_shapes
        out['plots'] = mode_shapes(model.rotor, ms, a.speed, a.plot)
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
    else:
        print(f'modes at {a.speed:.0f} rpm')
        print(f'{"":3s}{"f_n (Hz)":>10s}{"f_d (Hz)":>10s}{"damping":>9s}{"log dec":>9s}{"bearings":>9s}  whirl')
        for k, m in enumerate(out['modes'], 1):
            share = m['kinetic_energy_share']['bearings']
            print(f'{k:3d}{m["frequency_hz"]:10.2f}{m["damped_frequency_hz"]:10.2f}{m["damping_factor"]:9.4f}'
                  f'{m["log_decrement"]:9.4f}{"-" if share is None else f"{share:9.2f}":>9s}  {m["whirl"]}')
        print(f'{out["seconds"]:.3f} s (bearings: the share of the mode\'s energy in the bearings\' springs)'
              + (f'; plots in {a.plot}' if a.plot else ''))
    return 0


def cmd_campbell(a) -> int:
    model = _system(a)
    speeds = speed_range(a.speeds)
    t = time.perf_counter()
    failed: list = []
    res = model.campbell(speeds, a.count, progress=None if a.json else _progress('speeds'), failures=failed)
    seconds = time.perf_counter() - t
    if len(failed) == len(speeds):
        raise UsageError(f'no speed of --speeds {a.speeds} can be computed: {failed[0]["reason"]}')
    tracks = an.track_modes(res)
    crit = an.critical_speeds(speeds, tracks, (1, 2))
    out = {'speeds_rpm': speeds.tolist(), 'modes': [[m.to_dict() for m in ms] for ms in res],
           'tracks': [[None if m is None else {'frequency_hz': m.frequency_hz, 'damped_frequency_hz':
                                               m.damped_frequency_hz, 'damping_factor': m.damping_factor,
                                               'log_decrement': an.log_decrement(m), 'whirl': m.whirl}
                       for m in tr.modes] for tr in tracks],
           'critical_speeds': crit, 'not_computed': failed, 'seconds': seconds}
    if a.plot:
        from .figures import campbell_tracked
        out['plot'] = campbell_tracked(speeds, tracks, crit, a.plot)
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
    else:
        print(f'{len(speeds)} speeds x {a.count} modes in {seconds:.2f} s, {len(tracks)} modes tracked'
              + (f'; plot {out["plot"]}' if a.plot else ''))
        why = {f['speed_rpm']: f['reason'] for f in failed}
        for v, ms in zip(speeds, res):
            print(f'{v:8.0f} rpm  ' + ('  '.join(f'{m.frequency_hz:7.2f} Hz {m.whirl[0]}' for m in ms) if ms else
                                       f'not computed: {why.get(float(v), "")}'))
        print('critical speeds (1x, 2x crossings of the damped frequencies): ' +
              (', '.join(f'{c["speed_rpm"]:.0f} rpm ({c["order"]}x, {c["whirl"]}, track {c["mode"]})' for c in crit)
               or f'none in {speeds[0]:.0f}-{speeds[-1]:.0f} rpm'))
    return 0


def cmd_stability(a) -> int:
    speeds = speed_range(a.speeds)
    if speeds.size < 2:
        raise UsageError(f'--speeds {a.speeds} gives {speeds.size} speed; a threshold needs at least 2 to bracket it')
    if a.scan < 2:
        raise UsageError(f'--scan {a.scan}: the scan needs at least 2 speeds')
    t = time.perf_counter()                 # the command's own time: the model's build and the search
    model = _system(a)
    progress = None if a.json else _progress('speeds')
    if a.exhaustive:
        thr, mode, reals = threshold(model, speeds, a.count, progress=progress)
        evaluations = len(speeds)
    else:
        thr, mode, speeds, reals, evaluations = threshold_fast(model, speeds[0], speeds[-1], a.count, a.scan,
                                                               progress=progress)
    out = {'threshold_speed_rpm': thr, 'unstable_mode': None if mode is None else mode.to_dict(),
           'speeds': np.asarray(speeds).tolist(), 'max_real_part': np.asarray(reals).tolist(),
           'strategy': a.strategy or a.pressures or 'none', 'coefficients': a.coefficients,
           'method': 'exhaustive' if a.exhaustive else 'scan+brent',
           'evaluations': evaluations, 'seconds': time.perf_counter() - t}
    if a.real_roots:
        out['real_roots'] = _real_roots(model, speeds, thr, None if a.json else _progress('real roots'))
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
        return 0
    if thr is None:
        print(f'stable from {speeds[0]:.0f} to {speeds[-1]:.0f} rpm (largest real part '
              f'{reals.max():.3f} 1/s)')
    else:
        print(f'threshold speed {thr:.0f} rpm: the {mode.whirl} mode at {mode.frequency_hz:.1f} Hz goes unstable')
    if a.real_roots:
        r = out['real_roots']
        first = r['first_speed_rpm']
        print(f'real roots (s = 0-{REAL_S[-1]:.0f} 1/s) at the {len(r["speeds_rpm"])} speeds searched up to '
              + ('the end: ' if thr is None else 'the threshold: ')
              + ('none' if first is None else
                 f'from {first:.0f} rpm ({r["count"][r["speeds_rpm"].index(first)]} eigenvalues of A(s) below 0): '
                 'a static divergence or a growth without oscillation, which the threshold does not include'))
    return 0


def _real_roots(model, speeds, thr: float | None, progress) -> dict:
    """The real-root check (:func:`~hgb_model.divergence.real_roots`) at the searched
    ``speeds`` up to the threshold ``thr`` (rpm; None: all) and at ``thr`` itself."""
    at = sorted({float(v) for v in np.asarray(speeds) if thr is None or v <= thr} | ({float(thr)} if thr else set()))
    found = []
    for i, v in enumerate(at, 1):
        found.append(real_roots(model, v))
        if progress:
            progress(i, len(at))
    first = next((v for v, r in zip(at, found) if r.count), None)
    return {'speeds_rpm': at, 'count': [r.count for r in found], 'largest_s': [r.largest_s for r in found],
            's_range': [0.0, float(REAL_S[-1])], 'first_speed_rpm': first}


COMMANDS = {'modes': cmd_modes, 'campbell': cmd_campbell, 'stability': cmd_stability, **cli_analysis.COMMANDS}
