"""The film commands of hgb-model: bearing, bearing-plot, table2."""
from __future__ import annotations

import argparse
import time
from typing import Any, Sequence

import numpy as np

from hgb_core.cli_common import UsageError, end_progress, finite_type, json_text, progress_line
from hgb_core.paper import PAPER_LEVELS, TABLE2

from .args import MAX_RPM, add_bearing_args, inputs, model_from_args, numbers, speed_range
from .bearing import BearingModel
from .geometry import PAPER_LOAD, Bearing, Vector, feed_pressures


def add_commands(sub: Any) -> None:
    """Add the film's subcommands to hgb-model's parser."""
    b = sub.add_parser('bearing', help='one operating point of the gas bearing',
                       description='Equilibrium (or a fixed journal position), film force, mass flows and '
                                   'the bearing coefficients K (N/m), D (N s/m) at whirl frequencies.')
    add_bearing_args(b)
    b.add_argument('--speed', type=finite_type('--speed', 0.0, MAX_RPM), default=10000.0, metavar='RPM', help='rotor speed (default 10000)')
    g = b.add_mutually_exclusive_group()
    g.add_argument('--strategy', metavar='NAME',
                   help='none, all@P, vertical@P, horizontal@P, custom@P1,..,P4 or the paper\'s a-e')
    g.add_argument('--pressures', metavar='P1,P2,P3,P4', help='per-orifice feed pressures (Pa, absolute)')
    g2 = b.add_mutually_exclusive_group()
    g2.add_argument('--load', metavar='FX,FY',
                    help='static load on the journal (N; default: the rig rotor\'s static reaction at the gas '
                         'bearing, 0,-35.67)')
    g2.add_argument('--eccentricity', metavar='EX,EY', help='fixed journal centre (m, bearing frame)')
    b.add_argument('--whirl-frequency', type=finite_type('--whirl-frequency', 0.0, 1e6), action='extend', nargs='+', metavar='HZ',
                   help='whirl frequencies of K, D (Hz; may repeat; default 0)')
    b.add_argument('--json', action='store_true', help='print one JSON object')
    b.add_argument('--plot', metavar='DIR', help='also write the pressure field as DIR/pressure_field.png')
    bp = sub.add_parser('bearing-plot', help='PNG figures of the bearing over speed for strategies a-e')
    add_bearing_args(bp)
    bp.add_argument('--out', default='bearing-plots', metavar='DIR', help='output folder (default %(default)s)')
    bp.add_argument('--speeds', default='4000:20000:2000', help='START:STOP:STEP rpm (default %(default)s)')
    bp.add_argument('--speed', type=finite_type('--speed', 0.0, MAX_RPM), default=10000.0, help='speed of the pressure-field figure (rpm)')
    bp.add_argument('--strategy', default='b', help='strategy of the pressure-field figure (default b)')
    bp.add_argument('--whirl-frequency', type=finite_type('--whirl-frequency', 0.0, 1e6), default=100.0, metavar='HZ',
                    help='whirl frequency of the K, D figure (default 100 Hz)')
    t2 = sub.add_parser('table2', help='quarter-bearing force around one orifice vs the paper\'s Table 2')
    add_bearing_args(t2)
    t2.add_argument('--json', action='store_true')


def cmd_bearing(a: argparse.Namespace) -> int:
    model = model_from_args(a)
    b = model.bearing
    if a.pressures is not None:
        feed = feed_pressures(b, pressures=numbers(a.pressures, len(b.orifices), '--pressures'))
        label = 'custom'
    else:
        feed = feed_pressures(b, a.strategy or 'none')
        label = a.strategy or 'none'
    load = rig_load(a) if a.load is None else tuple(numbers(a.load, 2, '--load'))
    ecc = None if a.eccentricity is None else numbers(a.eccentricity, 2, '--eccentricity')
    whirl = a.whirl_frequency or [0.0]
    if any(w < 0 for w in whirl):
        raise UsageError('--whirl-frequency must be >= 0 Hz')
    if a.speed < 0:
        raise UsageError('--speed must be >= 0 rpm (the spin direction is +z)')
    t = time.perf_counter()
    op = model.operating_point(a.speed, feed, whirl, load=load, eccentricity=ecc)
    seconds = time.perf_counter() - t
    out = op.to_dict()
    out['strategy'] = label
    out['iterations'] = int(op.iterations)
    out['seconds'] = seconds
    if a.plot:
        from hgb_model.plots import pressure_field
        out['plot'] = pressure_field(model, op, a.plot)
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
    else:
        print(format_bearing(out, b))
    return 0 if op.converged else 1


def format_bearing(o: dict, b: Bearing) -> str:
    feed = ' '.join(f'{p / 1e3:.1f}' for p in o['feed_pressures']) or '-'
    e = o['eccentricity']
    lines = [
        f'hybrid gas bearing at {o["speed_rpm"]:.0f} rpm, strategy {o["strategy"]} '
        f'(feed kPa abs: {feed}), {o["injection_model"]} feed model, grid {o["grid"]}',
        f'  bearing number      {o["bearing_number"]:.4g}',
        f'  journal centre      ({e[0] * 1e6:+.3f}, {e[1] * 1e6:+.3f}) um   eccentricity ratio '
        f'{o["eccentricity_ratio"]:.4f}   attitude angle {o["attitude_angle_deg"]:.2f} deg',
        f'  film force          ({o["force"][0]:+.4f}, {o["force"][1]:+.4f}) N on the journal',
        f'  mass flow           injected {o["mass_flow"]["injected"]:.4e} kg/s, out of the ends '
        f'{o["mass_flow"]["outflow"]:.4e} kg/s',
    ]
    for f in o['feed']:
        if f['mass_flow'] or f['feed_pressure'] > b.ambient_pressure:
            lines.append(f'  orifice {f["orifice"]}           feed {f["feed_pressure"] / 1e3:7.1f} kPa, pocket '
                         f'{f["pocket_pressure"] / 1e3:7.1f} kPa, {f["mass_flow"]:.4e} kg/s')
    lines += [f'  warning: {w}' for w in o['warnings']]
    for c in o['coefficients']:
        K, D = np.array(c['K']), np.array(c['D'])
        lines.append(f'  whirl {c["whirl_frequency_hz"]:g} Hz:')
        lines.append(f'    K (MN/m)   xx {K[0, 0] / 1e6:+9.4f}  xy {K[0, 1] / 1e6:+9.4f}  '
                     f'yx {K[1, 0] / 1e6:+9.4f}  yy {K[1, 1] / 1e6:+9.4f}')
        lines.append(f'    D (N s/m)  xx {D[0, 0]:+9.2f}  xy {D[0, 1]:+9.2f}  yx {D[1, 0]:+9.2f}  yy {D[1, 1]:+9.2f}')
    state = 'converged' if o['converged'] else 'NOT CONVERGED'
    lines.append(f'  {state} in {o["iterations"]} Newton iterations, {o["seconds"]:.3f} s')
    if 'plot' in o:
        lines.append(f'  pressure field: {o["plot"]}')
    return '\n'.join(lines)


def cmd_bearing_plot(a: argparse.Namespace) -> int:
    from hgb_model.plots import coefficients_over_speed, equilibrium_locus, pressure_field
    model = model_from_args(a)
    speeds = speed_range(a.speeds)
    feed = feed_pressures(model.bearing, a.strategy)
    t = time.perf_counter()
    load = rig_load(a)
    files = [pressure_field(model, model.operating_point(a.speed, feed, (0.0,), load), a.out)]
    sweep = sweep_strategies(model, speeds, ('a', 'b', 'c', 'd', 'e'), a.whirl_frequency, load, progress=True)
    files.append(equilibrium_locus(model, sweep, a.out))
    files.append(coefficients_over_speed(sweep, a.whirl_frequency, a.out))
    print(f'wrote {", ".join(files)} in {time.perf_counter() - t:.1f} s')
    return 0


def rig_load(a: argparse.Namespace) -> Vector:
    """The film's load for a command without a rotor (N, x and y): the rig rotor's static
    reaction at the gas bearing, which hgb-model's parser supplies as ``a.rig_load()``
    (the rotor layer computes it); the paper's 4 kg for a caller that does not."""
    supply = getattr(a, 'rig_load', None)
    return supply() if callable(supply) else PAPER_LOAD


def sweep_strategies(model: BearingModel, speeds: Vector, strategies: Sequence[str], whirl_hz: float,
                     load: Vector = PAPER_LOAD, progress: bool = False) -> dict:
    """Operating points over speed for each strategy under ``load`` (N): {name: [OperatingPoint, ...]}."""
    out: dict = {}
    total, done = len(speeds) * len(strategies), 0
    for s in strategies:
        feed = feed_pressures(model.bearing, s)
        out[s] = []
        for v in speeds:
            out[s].append(model.operating_point(float(v), feed, (whirl_hz,), load))
            done += 1
            if progress:
                progress_line(f'  {done}/{total} operating points')
    end_progress()
    return out


def table2(model: BearingModel) -> list[dict]:
    """Force on the quarter bearing (+-45 deg, full length) around orifice 1, all four
    orifices fed at the level, centred journal (as the CFD's constant gap)."""
    rows = []
    b = model.bearing
    for rpm, paper in TABLE2.items():
        for bar, level in PAPER_LEVELS.items():
            rey = model.reynolds(rpm, [level] * len(b.orifices))
            sol = rey.solve(np.zeros(2))
            f = rey.sector_force(sol.P, b.orifices[0].angle_deg)
            ang = np.deg2rad(b.orifices[0].angle_deg)
            radial = -(f[0] * np.cos(ang) + f[1] * np.sin(ang))
            rows.append({'speed_rpm': rpm, 'pressure_bar': bar, 'pressure_pa': level, 'force_n': float(radial),
                         'paper_mre_n': paper[bar][1], 'ratio': float(radial / paper[bar][1])})
    return rows


def cmd_table2(a: argparse.Namespace) -> int:
    model = model_from_args(a)
    t = time.perf_counter()
    rows = table2(model)
    if a.json:
        print(json_text({'rows': rows, 'seconds': time.perf_counter() - t, 'inputs': inputs(a)}, indent=2))
        return 0
    print('Quarter-bearing film force around one orifice (N), centred journal, all four orifices fed')
    print(f'{"speed":>8} {"feed":>10} {"this model":>11} {"paper MRE":>10} {"ratio":>7}')
    for r in rows:
        print(f'{r["speed_rpm"]:>6} rpm {r["pressure_pa"] / 1e3:>6.1f} kPa {r["force_n"]:>11.2f} '
              f'{r["paper_mre_n"]:>10.2f} {r["ratio"]:>7.3f}')
    return 0


COMMANDS = {'bearing': cmd_bearing, 'bearing-plot': cmd_bearing_plot, 'table2': cmd_table2}
