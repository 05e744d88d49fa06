"""Campbell diagram, mode shapes and unbalance response: hgb_model.rotor against ROSS
(ross-rotordynamics), same rotor, in one run (Campbell: 50 speeds; shapes: the first
four modes at 0 and 10000 rpm, MAC; unbalance: 2 g mm at the disc, 51 speeds around
the first criticals, amplitude and phase at the disc).

The rotor is the rig's (18 nodes, Timoshenko elements, the disc, the ball
bearing) with the gas bearing replaced by its K, D at 10000 rpm, strategy b,
100 Hz whirl (constant coefficients, so both tools solve the same linear
problem).  ROSS runs in its own virtual environment (benchmarks/.venv-ross,
made on first use: ``pip install ross-rotordynamics 'plotly<6'``), never in the
project's.  Prints both times (best of 3), the ratio and the largest relative
difference of the damped natural frequencies.

    python benchmarks/bench_campbell_ross.py [--json]
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from peers import peer_venv  # noqa: E402  (benchmarks/peers.py)

from hgb_model.film import BearingModel  # noqa: E402
from hgb_model.rotor import (  # noqa: E402
    BearingSupport,
    Rotor,
    RotorModel,
    constant_bearing,
)

HERE = Path(__file__).resolve().parent
ROSS_VENV = HERE / '.venv-ross'
SPEEDS_RPM = np.linspace(0.0, 20000.0, 50)
N_FREQ = 6
#: mode shapes at rest and at one speed: the first four modes, MAC against ROSS's
SHAPE_SPEEDS_RPM, N_SHAPES = (0.0, 10000.0), 4
#: unbalance response: 2 g mm at the disc, around the first critical speeds
UNBALANCE_KGM, UNBALANCE_RPM = 2e-6, np.linspace(5000.0, 10000.0, 51)

ROSS_SCRIPT = r'''
import json, sys, time, warnings, io, contextlib
warnings.filterwarnings('ignore')
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    import numpy as np
    import ross as rs
spec = json.load(sys.stdin)
m = spec['material']
disks = [rs.DiskElement(n=d['node'] - 1, m=d['m'], Id=d['Id'], Ip=d['Ip']) for d in spec['discs']]
bearings = [rs.BearingElement(n=b['node'] - 1, kxx=b['k'][0][0], kxy=b['k'][0][1], kyx=b['k'][1][0],
                              kyy=b['k'][1][1], cxx=b['c'][0][0], cxy=b['c'][0][1], cyx=b['c'][1][0],
                              cyy=b['c'][1][1]) for b in spec['bearings']]
speeds = np.array(spec['speeds_rad_s'])
times = []
for k in range(spec['repeat']):
    # a new rotor each time (its material differs in the last digit): ROSS caches modal
    # results of a rotor it has seen, and a repeat would time the cache
    steel = rs.Material(name=f'rig_steel_{k}', rho=m['rho'] * (1 + 1e-15 * k), E=m['E'], G_s=m['G'])
    shaft = [rs.ShaftElement(L=e['L'], idl=e['id'], odl=e['od'], material=steel, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True) for e in spec['shaft']]
    rotor = rs.Rotor(shaft, disks, bearings)
    t = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        camp = rotor.run_campbell(speeds, frequencies=spec['n_freq'])
    times.append(time.perf_counter() - t)
wd = np.asarray(camp.wd)
# mode shapes at rest and at one speed: the displacement DOFs (x, y per node) of the first modes
shapes, t_modal = {}, []
for w in spec['shape_speeds_rad_s']:
    best = []
    for k in range(spec['repeat']):
        steel = rs.Material(name=f'rig_steel_m{k}_{w}', rho=m['rho'] * (1 + 1e-15 * (k + 10)), E=m['E'], G_s=m['G'])
        shaft = [rs.ShaftElement(L=e['L'], idl=e['id'], odl=e['od'], material=steel, shear_effects=True,
                                 rotary_inertia=True, gyroscopic=True) for e in spec['shaft']]
        r2 = rs.Rotor(shaft, disks, bearings)
        t = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            modal = r2.run_modal(w, num_modes=2 * spec['n_shapes'] + 4)
        best.append(time.perf_counter() - t)
    t_modal.append(min(best))
    nd = r2.ndof
    per = nd // len(r2.nodes)                    # DOFs per node: x, y first (ROSS 2: 6, ROSS 1: 4)
    ev = np.asarray(modal.evectors)[:nd]
    order = np.argsort(np.asarray(modal.wn))
    keep = [j for j in order if np.asarray(modal.wd)[j] > 0][:spec['n_shapes']]
    shapes[str(w)] = {'wd': [float(np.asarray(modal.wd)[j]) for j in keep],
                      'x': [[[float(v.real), float(v.imag)] for v in ev[0::per, j]] for j in keep],
                      'y': [[[float(v.real), float(v.imag)] for v in ev[1::per, j]] for j in keep]}
# unbalance response over the speeds of the sweep
ub = spec['unbalance']
freqs = np.array(ub['speeds_rad_s'])
t = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):
    resp = rotor.run_unbalance_response(ub['node'] - 1, ub['kgm'], 0.0, freqs)
t_unb = time.perf_counter() - t
fr = np.asarray(resp.forced_resp)
i = (rotor.ndof // len(rotor.nodes)) * (ub['node'] - 1)
print(json.dumps({'seconds': min(times), 'all_seconds': times, 'wd': wd.tolist(), 'version': rs.__version__,
                  'shapes': shapes, 'modal_seconds': t_modal, 'unbalance_seconds': t_unb,
                  'unbalance_x': [[float(v.real), float(v.imag)] for v in fr[i]],
                  'unbalance_y': [[float(v.real), float(v.imag)] for v in fr[i + 1]]}))
'''


def ensure_ross() -> Path:
    return peer_venv(ROSS_VENV, ['ross-rotordynamics', 'plotly<6'])


def rig_rotor_fixed_bearings() -> Rotor:
    op = BearingModel.from_file().operating_point(10000.0, strategy='b', whirl_hz=(100.0,))
    K, D = op.coefficients[0].K, op.coefficients[0].D
    rotor = Rotor.from_file(gas_bearing=lambda s, f: (K, D))
    rotor.bearings = [BearingSupport(b.node, constant_bearing(*b.coefficients(0, 0)[0].ravel(),
                                                              *b.coefficients(0, 0)[1].ravel()))
                      for b in rotor.bearings]
    return rotor


def spec_of(rotor: Rotor, repeat: int) -> dict:
    return {
        'material': {'E': rotor.E, 'G': rotor.G_s, 'rho': rotor.rho},
        'shaft': [{'L': e.length, 'id': e.inner_diameter, 'od': e.outer_diameter} for e in rotor.elements],
        'discs': [{'node': d.node, 'm': d.mass, 'Id': d.Id, 'Ip': d.Ip} for d in rotor.discs],
        'bearings': [{'node': b.node, 'k': b.coefficients(0, 0)[0].tolist(), 'c': b.coefficients(0, 0)[1].tolist()}
                     for b in rotor.bearings],
        'speeds_rad_s': (SPEEDS_RPM * np.pi / 30).tolist(), 'n_freq': N_FREQ, 'repeat': repeat,
        'shape_speeds_rad_s': [v * np.pi / 30 for v in SHAPE_SPEEDS_RPM], 'n_shapes': N_SHAPES,
        'unbalance': {'node': rotor.discs[0].node, 'kgm': UNBALANCE_KGM,
                      'speeds_rad_s': (UNBALANCE_RPM * np.pi / 30).tolist()},
    }


def ours_full(rotor: Rotor):
    t = time.perf_counter()
    res = RotorModel(rotor).campbell(SPEEDS_RPM, N_FREQ)
    return time.perf_counter() - t, np.array([[m.eigenvalue.imag for m in ms] for ms in res])


def ours(rotor: Rotor, repeat: int):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        model = RotorModel(rotor, reduction=12)
        res = model.campbell(SPEEDS_RPM, N_FREQ)
        times.append(time.perf_counter() - t)
    wd = np.array([[m.eigenvalue.imag for m in ms] for ms in res])
    return min(times), wd


def shapes_and_unbalance(rotor: Rotor, ross: dict, repeat: int) -> dict:
    """Our mode shapes (MAC against ROSS's, displacement DOFs) and unbalance response
    (against ROSS's run_unbalance_response) on the same rotor, with both times."""
    from hgb_model.rotor import analysis
    Unbalance, lateral_shape, mac, unbalance_sweep = (analysis.Unbalance, analysis.lateral_shape, analysis.mac,
                                                      analysis.unbalance_sweep)
    out = {'shapes': {}}
    for v in SHAPE_SPEEDS_RPM:
        best = []
        for _ in range(repeat):
            t = time.perf_counter()
            ms = RotorModel(rotor, reduction=12).modes(v, N_SHAPES)
            shapes = [np.concatenate(lateral_shape(m.shape)) for m in ms]
            best.append(time.perf_counter() - t)
        theirs = ross['shapes'][str(v * np.pi / 30)]
        their = [np.concatenate([np.array(x) @ [1, 1j], np.array(y) @ [1, 1j]]) for x, y in zip(theirs['x'], theirs['y'])]
        out['shapes'][str(v)] = {'mac': [mac(a, b) for a, b in zip(shapes, their)], 'hgb_seconds': min(best),
                                 'ross_seconds': ross['modal_seconds'][SHAPE_SPEEDS_RPM.index(v)]}
    node = rotor.discs[0].node
    t = time.perf_counter()
    X = unbalance_sweep(RotorModel(rotor, reduction=12), UNBALANCE_RPM, [Unbalance(node, UNBALANCE_KGM)])
    t_unb = time.perf_counter() - t
    ours_x = X[:, 4 * (node - 1)]
    theirs_x = np.array(ross['unbalance_x']) @ [1, 1j]
    da = np.abs(np.abs(ours_x) / np.abs(theirs_x) - 1)
    dp = np.abs(np.degrees(np.angle(ours_x / theirs_x)))
    k = int(np.argmax(np.abs(theirs_x)))
    out['unbalance'] = {'max_amplitude_difference': float(da.max()), 'max_phase_difference_deg': float(dp.max()),
                        'peak_rpm': float(UNBALANCE_RPM[k]), 'peak_amplitude_difference': float(da[k]),
                        'peak_phase_difference_deg': float(dp[k]), 'hgb_seconds': t_unb,
                        'ross_seconds': ross['unbalance_seconds']}
    return out


def main():
    repeat = 3
    rotor = rig_rotor_fixed_bearings()
    py = ensure_ross()
    proc = subprocess.run([str(py), '-c', ROSS_SCRIPT], input=json.dumps(spec_of(rotor, repeat)),
                          capture_output=True, text=True)
    if proc.returncode != 0:
        print(proc.stderr[-2000:], file=sys.stderr)
        raise SystemExit('ROSS run failed')
    ross = json.loads(proc.stdout.strip().splitlines()[-1])
    t_ours, wd_ours = ours(rotor, repeat)
    t_full, wd_full = ours_full(rotor)
    rel_full = np.abs(np.sort(wd_full, axis=1) - np.sort(np.array(ross['wd']), axis=1)) / np.abs(np.array(ross['wd']))
    wd_ross = np.sort(np.array(ross['wd']), axis=1)
    wd_ours = np.sort(wd_ours, axis=1)
    rel = np.abs(wd_ours - wd_ross) / np.abs(wd_ross)
    result = {'speeds': len(SPEEDS_RPM), 'modes_per_speed': N_FREQ, 'ross_version': ross['version'],
              'ross_seconds': ross['seconds'], 'hgb_seconds': t_ours, 'time_ratio_hgb_over_ross': t_ours / ross['seconds'],
              'max_relative_difference_wd': float(rel.max()), 'hgb_full_model_seconds': t_full,
              'full_model_max_relative_difference_wd': float(rel_full.max()),
              'ross_all_repeats_seconds': ross['all_seconds'], 'note': 'best of 3, one core, rig rotor with fixed bearings'}
    result.update(shapes_and_unbalance(rotor, ross, repeat))
    if '--json' in sys.argv:
        print(json.dumps(result, indent=2))
        return
    print(f'Campbell diagram, rig rotor (fixed bearing coefficients), {len(SPEEDS_RPM)} speeds 0-20000 rpm, '
          f'{N_FREQ} modes; best of {repeat}, one core')
    print(f'  ROSS {ross["version"]:8s} {ross["seconds"] * 1e3:9.1f} ms')
    print(f'  hgb_model      {t_ours * 1e3:9.1f} ms  (reduced: 12 modes + static and gyroscopic shapes)')
    print(f'  hgb_model full {t_full * 1e3:9.1f} ms  (all {4 * rotor.n_nodes} DOF, one run; '
          f'largest difference to ROSS {rel_full.max():.2e})')
    print('  ROSS repeats (new rotor each): ' + ', '.join(f'{v:.2f} s' for v in ross['all_seconds']))
    print(f'  ratio hgb / ROSS {t_ours / ross["seconds"]:.3f} (target <= 0.1)')
    print(f'  largest relative difference of the damped frequencies: {rel.max():.2e}')
    for v, r in result['shapes'].items():
        print(f'  mode shapes at {float(v):.0f} rpm: MAC against ROSS ' + ', '.join(f'{x:.8f}' for x in r['mac'])
              + f' (first {N_SHAPES}; target >= 0.99); {r["hgb_seconds"] * 1e3:.1f} ms vs ROSS run_modal '
              f'{r["ross_seconds"] * 1e3:.1f} ms, ratio {r["hgb_seconds"] / r["ross_seconds"]:.3f}')
    u = result['unbalance']
    print(f'  unbalance response, {len(UNBALANCE_RPM)} speeds {UNBALANCE_RPM[0]:.0f}-{UNBALANCE_RPM[-1]:.0f} rpm, '
          f'disc x: largest amplitude difference {u["max_amplitude_difference"]:.1e} (relative), phase '
          f'{u["max_phase_difference_deg"]:.1e} deg (at the peak, {u["peak_rpm"]:.0f} rpm: '
          f'{u["peak_amplitude_difference"]:.1e}, {u["peak_phase_difference_deg"]:.1e} deg; targets 2 %, 2 deg); '
          f'{u["hgb_seconds"] * 1e3:.1f} ms vs ROSS {u["ross_seconds"] * 1e3:.1f} ms, ratio '
          f'{u["hgb_seconds"] / u["ross_seconds"]:.3f}')


if __name__ == '__main__':
    main()
