"""The rotordynamic commands of hgb-model beside modes and campbell: unbalance,
static, ucs (their numbers in :mod:`hgb_model.rotor.analysis`, their figures in
:mod:`hgb_model.rotor.figures`)."""
from __future__ import annotations

import argparse
import time

import numpy as np

from hgb_core.cli_common import UsageError, json_text
from hgb_core.criticals import judge
from hgb_model.film import feed_pressures, inputs, model_from_args, numbers, speed_range

from . import analysis as an
from .system import rig_system

GMM = an.GMM


def unbalance_spec(text: str) -> an.Unbalance:
    """``G_MM@NODE[:PHASE_DEG]``: an unbalance of G_MM g mm at NODE, at PHASE degrees."""
    try:
        amount, where = text.split('@')
        node, _, phase = where.partition(':')
        u = an.Unbalance(int(node), float(amount) * GMM, np.radians(float(phase)) if phase else 0.0)
    except ValueError:
        raise argparse.ArgumentTypeError(f'malformed unbalance {text!r} (G_MM@NODE[:PHASE_DEG], '
                                         'e.g. 2@2 or 1.5@10:90)') from None
    if not (np.isfinite(u.kgm) and u.kgm > 0 and np.isfinite(u.phase)):
        raise argparse.ArgumentTypeError(f'unbalance {text!r}: need G_MM > 0 and a finite phase')
    return u


def add_commands(sub, add_system_args) -> None:
    u = sub.add_parser('unbalance', help='1x unbalance response over speed: Bode, polar, AF, separation margin')
    add_system_args(u, False)
    u.add_argument('--speeds', required=True, metavar='A:B:S', help='rpm')
    u.add_argument('--unbalance', type=unbalance_spec, nargs='+', metavar='G_MM@NODE[:PHASE]',
                   help='unbalances (g mm at a node, phase in degrees; default 2@<disc node>, the twin\'s)')
    u.add_argument('--probe', type=int, metavar='NODE', help='the probes\' node (default: the disc\'s)')
    u.add_argument('--operating', metavar='MIN:MAX', help='operating speed range (rpm) for the separation margins')
    u.add_argument('--json', action='store_true')
    u.add_argument('--plot', metavar='DIR')
    s = sub.add_parser('static', help='the shaft\'s deflection under gravity and the journal\'s eccentricity')
    add_system_args(s, False)
    s.add_argument('--speed', type=float, required=True, metavar='RPM')
    s.add_argument('--json', action='store_true')
    s.add_argument('--plot', metavar='DIR')
    c = sub.add_parser('ucs', help='undamped critical speed map, the gas bearing\'s K(speed) laid over it')
    add_system_args(c, False)
    c.add_argument('--stiffness', default='1e5:1e9:41', metavar='LO:HI:N',
                   help='bearing stiffnesses (N/m, log spaced; default %(default)s)')
    c.add_argument('--speeds', default='1000:37000:3000', metavar='A:B:S',
                   help='speeds of the gas bearing\'s K curves (rpm; default %(default)s)')
    c.add_argument('--json', action='store_true')
    c.add_argument('--plot', metavar='DIR')


def _model(a, reduction=True):
    if a.count < 1:
        raise UsageError('--count must be >= 1')
    bm = model_from_args(a)
    pressures = None if a.pressures is None else numbers(a.pressures, len(bm.bearing.orifices), '--pressures')
    feed_pressures(bm.bearing, a.strategy, pressures)
    red = (a.reduction or None) if reduction else None
    model, gas = rig_system(a.rotor, strategy=a.strategy, pressures=pressures, bearing_model=bm, reduction=red)
    return model, gas, bm


def _json(a, out: dict) -> bool:
    """With --json: the result and its inputs printed as JSON (True: nothing else to print)."""
    if a.json:
        out['inputs'] = inputs(a)
        print(json_text(out, indent=2))
    return bool(a.json)


def _check_node(rotor, node, what):
    if not (1 <= node <= rotor.n_nodes):
        raise UsageError(f'{what} at node {node}: the shaft has nodes 1..{rotor.n_nodes}')


def _journal(rotor):
    gas = [b for b in rotor.bearings if b.kind == 'gas']
    return (gas or rotor.bearings)[0].node


def _amp_phase(X):
    return {'amplitude_m': np.abs(X).tolist(), 'phase_deg': np.degrees(np.angle(X)).tolist()}


def cmd_unbalance(a) -> int:
    model, gas, bm = _model(a)
    r = model.rotor
    speeds = speed_range(a.speeds)
    if speeds.size < 3:
        raise UsageError(f'--speeds {a.speeds}: a response curve needs at least 3 speeds')
    if speeds[0] <= 0:
        speeds = speeds[speeds > 0]
    disc = r.discs[0].node if r.discs else 1
    ubs = a.unbalance or [an.Unbalance(disc, 2.0 * GMM)]
    for ub in ubs:
        _check_node(r, ub.node, 'an unbalance')
    probe = a.probe or disc
    _check_node(r, probe, '--probe')
    operating = None
    if a.operating:
        try:
            lo, hi = (float(v) for v in a.operating.split(':'))
        except ValueError:
            raise UsageError(f'malformed --operating {a.operating!r} (MIN:MAX, rpm)') from None
        if not (0 < lo <= hi and np.isfinite(hi)):
            raise UsageError(f'--operating {a.operating}: need 0 < MIN <= MAX (rpm)')
        operating = (lo, hi)
    t = time.perf_counter()
    X = an.unbalance_sweep(model, speeds, ubs)
    seconds = time.perf_counter() - t
    jn = _journal(r)
    Xp, Xj = X[:, 4 * (probe - 1):4 * (probe - 1) + 2], X[:, 4 * (jn - 1):4 * (jn - 1) + 2]
    major_p, _ = an.orbit_axes(Xp)
    major_j, _ = an.orbit_axes(Xj)
    C = bm.bearing.clearance
    pk = [judge(p, operating) for p in an.peaks(speeds, major_p)]
    out = {'speeds_rpm': speeds.tolist(),
           'unbalances': [{'node': u.node, 'g_mm': u.kgm / GMM, 'phase_deg': float(np.degrees(u.phase))} for u in ubs],
           'probe': {'node': probe, 'x': _amp_phase(Xp[:, 0]), 'y': _amp_phase(Xp[:, 1]), 'major_m': major_p.tolist()},
           'journal': {'node': jn, 'x': _amp_phase(Xj[:, 0]), 'y': _amp_phase(Xj[:, 1]), 'major_m': major_j.tolist(),
                       'over_clearance': (major_j / C).tolist(), 'clearance_m': C},
           'peaks': pk, 'operating_rpm': operating, 'seconds': seconds}
    if a.plot:
        from .figures import unbalance
        out['plots'] = unbalance(speeds, {'node': probe, 'X': Xp}, {'node': jn, 'X': Xj, 'major_m': major_j}, pk, C,
                                 a.plot, f'1x response to {", ".join(f"{u.kgm / GMM:g} g mm at node {u.node}" for u in ubs)}'
                                 f' ({a.strategy or a.pressures or "none"})')
    if _json(a, out):
        return 0
    print(f'1x response at node {probe} (probes) and {jn} (journal), {speeds[0]:.0f}-{speeds[-1]:.0f} rpm, '
          f'{len(speeds)} speeds, {seconds:.2f} s')
    for p in pk:
        af = p['amplification_factor']
        sm = p['separation_margin']
        print(f'  peak at {p["speed_rpm"]:.0f} rpm: {p["amplitude_m"] * 1e6:.2f} µm, AF '
              f'{"-" if af is None else f"{af:.2f}"}' + ('' if sm is None else f', separation margin {100 * sm:.1f} % '
                                                         f'(API 684 asks {100 * p["required_margin"]:.1f} %)'))
    if not pk:
        print('  no peak in the range')
    print(f'  largest journal orbit {major_j.max() * 1e6:.2f} µm = {major_j.max() / C:.2f} of the clearance')
    if a.plot:
        print('  plots: ' + ', '.join(out['plots']))
    return 0


def cmd_static(a) -> int:
    if not (np.isfinite(a.speed) and a.speed >= 0):
        raise UsageError(f'--speed {a.speed}: need a finite speed >= 0')
    model, gas, bm = _model(a, reduction=False)
    res = an.static_deflection(model, a.speed)
    jn = _journal(model.rotor)
    journal = None
    if gas is not None:
        # the film carries the rotor's static reaction (gas_bearing_load, rig_system's load:
        # statics alone on two bearings, so the deflection's own reaction is the same)
        load = list(gas.load)
        op = bm.operating_point(a.speed, gas.feed, (0.0,), tuple(load))
        e = np.asarray(op.eccentricity, float)
        journal = {'node': jn, 'load_n': load, 'eccentricity_m': e.tolist(),
                   'eccentricity_ratio': float(np.hypot(*e) / bm.bearing.clearance),
                   'attitude_deg': float(np.degrees(np.arctan2(e[0], -e[1])))}
    z = model.rotor.node_positions
    out = {'speed_rpm': a.speed, 'strategy': a.strategy or a.pressures or 'none', 'z_m': z.tolist(),
           'x_m': res['x'].tolist(), 'y_m': res['y'].tolist(), 'weight_n': res['weight_n'],
           'max_deflection_m': float(np.hypot(res['x'], res['y']).max()), 'reactions': res['reactions'],
           'journal': journal}
    if a.plot:
        from .figures import static
        out['plot'] = static(model.rotor, res, a.plot, f'static deflection under gravity at {a.speed:.0f} rpm '
                                                        f'({out["strategy"]})')
    if _json(a, out):
        return 0
    print(f'static deflection at {a.speed:.0f} rpm ({out["strategy"]}): weight {res["weight_n"]:.2f} N, largest '
          f'{out["max_deflection_m"] * 1e6:.2f} µm')
    for r in res['reactions']:
        print(f'  {r["kind"]} bearing at node {r["node"]}: reaction {r["force_n"][0]:.2f}, {r["force_n"][1]:.2f} N')
    if journal:
        print(f'  journal (node {jn}): eccentricity ratio {journal["eccentricity_ratio"]:.3f}, attitude '
              f'{journal["attitude_deg"]:.1f} deg from the load')
    if a.plot:
        print(f'  plot: {out["plot"]}')
    return 0


def cmd_ucs(a) -> int:
    try:
        lo, hi, n = (float(v) for v in a.stiffness.split(':'))
    except ValueError:
        raise UsageError(f'malformed --stiffness {a.stiffness!r} (LO:HI:N, N/m)') from None
    if not (0 < lo < hi and 2 <= n <= 1000 and np.isfinite(hi)):
        raise UsageError(f'--stiffness {a.stiffness}: need 0 < LO < HI and 2 <= N <= 1000')
    model, gas, bm = _model(a, reduction=False)
    k = np.logspace(np.log10(lo), np.log10(hi), int(n))
    t = time.perf_counter()
    crit = an.ucs(model.rotor, k, 4) * 60
    speeds = speed_range(a.speeds)
    speeds = speeds[speeds > 0]
    from hgb_core.strategy import PAPER_STRATEGIES
    names = [a.strategy or a.pressures] if (a.strategy or a.pressures) else list(PAPER_STRATEGIES)
    curves = {}
    if gas is not None:
        for name in names:
            pressures = numbers(name, len(bm.bearing.orifices), '--pressures') if name == a.pressures else None
            feed = feed_pressures(bm.bearing, None if pressures is not None else name, pressures)
            kk = [bm.operating_point(float(s), feed, (float(s) / 60,), gas.load).coefficients[0].K for s in speeds]
            curves[str(name)] = {'speeds_rpm': speeds.tolist(), 'kxx': [float(v[0, 0]) for v in kk],
                                 'kyy': [float(v[1, 1]) for v in kk],
                                 'k': [float((v[0, 0] + v[1, 1]) / 2) for v in kk]}
    ball = [b for b in model.rotor.bearings if b.kind != 'gas']
    kb = float(np.mean(np.diag(ball[0].coefficients(0.0, 0.0)[0]))) if ball else None
    seconds = time.perf_counter() - t
    out = {'stiffness_n_per_m': k.tolist(), 'critical_speeds_rpm': crit.tolist(), 'gas_bearing': curves,
           'other_bearing_stiffness_n_per_m': kb, 'seconds': seconds,
           'assumptions': 'non-rotating rotor, no damping, every bearing an isotropic spring k; the gas bearing '
                          'curves: the mean of its direct K at synchronous whirl'}
    if a.plot:
        from .figures import ucs
        out['plot'] = ucs(k, crit, curves, kb, a.plot)
    if _json(a, out):
        return 0
    print(f'undamped critical speeds (rpm) against bearing stiffness, {len(k)} stiffnesses, {seconds:.2f} s')
    for i in np.linspace(0, len(k) - 1, min(len(k), 9)).astype(int):
        print(f'  k {k[i]:9.3g} N/m: ' + '  '.join(f'{v:8.0f}' for v in crit[i]))
    for name, c in curves.items():
        print(f'  gas bearing K at {c["speeds_rpm"][0]:.0f}-{c["speeds_rpm"][-1]:.0f} rpm, {name}: '
              f'{min(c["k"]):.3g}-{max(c["k"]):.3g} N/m')
    if a.plot:
        print(f'  plot: {out["plot"]}')
    return 0


COMMANDS = {'unbalance': cmd_unbalance, 'static': cmd_static, 'ucs': cmd_ucs}
