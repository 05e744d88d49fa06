"""The optimisation commands of hgb-model: optimize, schedule."""
from __future__ import annotations

import json
import sys

import yaml
from hgb_sensors.cli_common import UsageError, finite_type


def _orifices(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(','))
    except ValueError:
        raise UsageError(f'malformed --orifices {text!r} (comma-separated orifice numbers, e.g. 2,4)') from None


def add_commands(sub, add_bearing_args) -> None:
    from .cli_args import MAX_RPM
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
    o.add_argument('--count', type=int, default=6, help='modes considered (default %(default)s, as hgb-model modes)')
    o.add_argument('--max-evaluations', type=int, default=40, help='model evaluations of the search (default 40)')
    o.add_argument('--json', action='store_true')
    s = sub.add_parser('schedule', help='the best pressures against speed, with hysteresis')
    s.add_argument('--rotor', metavar='FILE', help='rotor file (default: the rig)')
    add_bearing_args(s)
    s.add_argument('--speeds', required=True, metavar='A:B:S', help='rpm')
    s.add_argument('--objective', choices=('damping',), default='damping')
    s.add_argument('--orifices', default='2,4')
    s.add_argument('--count', type=int, default=6)
    s.add_argument('--hysteresis', type=finite_type('--hysteresis', 0.0, 1e4), default=250.0, metavar='RPM',
                   help='the supervisor switches back this far below a band\'s start (default %(default)s)')
    s.add_argument('--out', required=True, metavar='FILE', help='schedule YAML')
    s.add_argument('--json', action='store_true')
    COMMANDS.update({'optimize': cmd_optimize, 'schedule': cmd_schedule})


def _objective(a):
    from .bearing import parse_grid
    from .optimize import Objective
    if not 1 <= a.count <= 20:
        raise UsageError('--count must be 1..20')
    return Objective(a.rotor, a.bearing, parse_grid(a.grid), a.injection_model, a.count)


def _progress(k):
    print(f'\r  model evaluations {k}', end='', file=sys.stderr, flush=True)


def cmd_optimize(a) -> int:
    from .cli_args import speed_range
    from .optimize import optimize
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
        print(json.dumps(out, indent=2))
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
    from .cli_args import speed_range
    from .optimize import schedule
    speeds = speed_range(a.speeds)
    if speeds.size > 200:
        raise UsageError(f'--speeds {a.speeds} gives {speeds.size} speeds; a schedule takes at most 200')
    obj = _objective(a)
    sch = schedule(obj, speeds, _orifices(a.orifices), a.hysteresis,
                   progress=None if a.json else lambda i, n: print(f'\r  speeds {i}/{n}', end='', file=sys.stderr))
    try:
        with open(a.out, 'w') as f:
            yaml.safe_dump({'schedule': sch}, f, sort_keys=False)
    except OSError as exc:
        raise UsageError(f'cannot write {a.out}: {exc.strerror}') from None
    if a.json:
        print(json.dumps(sch, indent=2))
        return 0
    print(file=sys.stderr)
    for b in sch['bands']:
        print(f'  {b["from_rpm"]:7.0f}-{b["to_rpm"]:7.0f} rpm: feed (kPa abs) '
              + ', '.join(f'{p / 1e3:.1f}' for p in b['pressures']) + f'  least damping {b["least_damping"]:.4f}')
    print(f'wrote {a.out} ({sch["evaluations"]} model evaluations, {sch["seconds"]:.1f} s)')
    return 0


COMMANDS: dict = {}
