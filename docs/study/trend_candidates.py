"""The frequency's rise with speed (docs/fidelity.md, "candidates measured"): how the
matched mode of Tables 3-4 answers the ball bearing's stiffness and the film's
viscosity, and what either would have to do to give the rig's rise.

    python docs/study/trend_candidates.py [--grid 48x16] [--json]

Each parameter is raised by 10 % at every point of Tables 3-4 (the vertical pair fed,
as the tables were); d ln f / d ln x at 2000, 4000 and 6000 rpm per supply pressure.
The heating row: the film's Couette dissipation mu (Omega R)^2 2 pi R L / C (W), and
the gas's temperature rise were all of it carried away by the feed's flow.
"""
from __future__ import annotations

import argparse
import json
import math

from hgb_model.studies import base_inputs, predict, read_points

PRESSURES = (400000, 600000, 800500)
SPEEDS = (2000, 4000, 6000)
STEP = 0.10
CP_AIR = 1005.0          # J/(kg K)
SUTHERLAND_S = 110.4     # K
FEED_FLOW = 0.1e-3       # kg/s of gas through the fed pair, the lower end (docs/cfd.md)


def frequencies(points, values, bearing, data, source, grid) -> dict:
    pred = predict(points, values, bearing, data, source, grid, None, 'vertical')
    return {(p['pressure_pa'], p['speed_rpm']): r[0] for p, r in zip(points, pred)}


def rise(f, P) -> float:
    return 100.0 * (f[(P, 6000)] / f[(P, 2000)] - 1.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--grid', default='48x16')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    grid = tuple(int(v) for v in a.grid.split('x'))
    points = read_points()
    bearing, data, source = base_inputs(None, None)
    k0 = float(next(b for b in data['bearings'] if b.get('type') != 'gas')['kxx'])
    base = frequencies(points, {}, bearing, data, source, grid)
    ball = frequencies(points, {'ball_stiffness': (1 + STEP) * k0}, bearing, data, source, grid)
    visc = frequencies(points, {}, bearing.with_(viscosity=(1 + STEP) * bearing.viscosity), data, source, grid)
    rig = {(p['pressure_pa'], p['speed_rpm']): p['frequency_hz'] for p in points}
    out = {'grid': a.grid, 'pressures_pa': list(PRESSURES), 'rise_percent': {}, 'sensitivity': {}}
    for P in PRESSURES:
        out['rise_percent'][P] = {'rig': rise(rig, P), 'model': rise(base, P)}
        out['sensitivity'][P] = {
            name: [math.log(g[(P, v)] / base[(P, v)]) / math.log(1 + STEP) for v in SPEEDS]
            for name, g in (('ball_stiffness', ball), ('viscosity', visc))}
    # what the ball bearing would have to do at 4 bar, and what that gives at 8 bar
    need = math.log((1 + out['rise_percent'][400000]['rig'] / 100) / (1 + out['rise_percent'][400000]['model'] / 100))
    s4 = out['sensitivity'][400000]['ball_stiffness'][1]
    s8 = out['sensitivity'][800500]['ball_stiffness'][1]
    out['ball_stiffening_needed'] = math.exp(need / s4)
    out['ball_stiffening_adds_at_8bar_points'] = 100 * (math.exp(s8 * need / s4) - 1)
    heat = {}
    for v in (2000, 6000):
        u = v * math.pi / 30 * bearing.radius
        power = bearing.viscosity * u ** 2 * 2 * math.pi * bearing.radius * bearing.length / bearing.clearance
        dT = power / (FEED_FLOW * CP_AIR)
        T = 293.0
        dlnmu_dlnT = 1.5 - T / (T + SUTHERLAND_S)
        heat[v] = {'dissipation_w': power, 'gas_warming_k': dT, 'viscosity_rise': dlnmu_dlnT * dT / T}
    out['heating'] = heat
    out['heating_frequency_percent_4bar'] = 100 * out['sensitivity'][400000]['viscosity'][2] * heat[6000]['viscosity_rise']
    if a.json:
        print(json.dumps(out, indent=2, default=str))
        return 0
    print(f'f(6000)/f(2000) - 1 (%), grid {a.grid}:')
    for P in PRESSURES:
        r = out['rise_percent'][P]
        sb = ', '.join(f'{x:.3f}' for x in out['sensitivity'][P]['ball_stiffness'])
        sv = ', '.join(f'{x:.3f}' for x in out['sensitivity'][P]['viscosity'])
        print(f'  {P / 1e3:.0f} kPa: rig {r["rig"]:+.2f}, model {r["model"]:+.2f};  d ln f / d ln k_ball {sb};  '
              f'd ln f / d ln mu {sv}  (2000, 4000, 6000 rpm)')
    print(f'the rig\'s rise at 4 bar needs k_ball x{out["ball_stiffening_needed"]:.2f} from 2000 to 6000 rpm, '
          f'which adds {out["ball_stiffening_adds_at_8bar_points"]:+.1f} points at 8 bar')
    for v, h in heat.items():
        print(f'  {v} rpm: Couette dissipation {h["dissipation_w"]:.2f} W, gas warms by at most '
              f'{h["gas_warming_k"]:.1f} K, viscosity +{100 * h["viscosity_rise"]:.2f} %')
    print(f'heating at 6000 rpm moves the 4-bar frequency by {out["heating_frequency_percent_4bar"]:+.3f} %')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
