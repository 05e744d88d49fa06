"""Stability threshold of the rig per strategy: the scan + Brent search of
``hgb-model stability`` against the exhaustive sweep (every 250 rpm of 2000-40000 rpm,
153 speeds, each with its equilibrium and every mode's exact fixed point, refined by
Brent: no pruning), from a new model each (nothing cached), one core.  The scan +
Brent runs ``--repeat`` times, each on a new model; its median time is the figure
(this VM's timings scatter by up to 50 % run to run).  As a user runs it:
``hgb-model stability --strategy S --json`` (and with ``--speeds 2000:40000:250``) in a new
process each time, median of ``--repeat`` runs of its own ``seconds`` and of the wall time
(the interpreter's start and the imports included).

    python benchmarks/bench_stability.py [--strategies a,b,c,d,e] [--repeat 3] [--json]
"""
import argparse
import json
import os
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from commands import executable, reference_seconds, timed  # noqa: E402  (benchmarks/commands.py)

from hgb_model.rotor import THRESHOLD_MODES, rig_system, threshold, threshold_fast  # noqa: E402

#: the command's own seconds asked for, each strategy, with and without --speeds
COMMAND_TARGET_S = 1.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--strategies', default='a,b,c,d,e')
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    grid = np.arange(2000.0, 40000.0 + 1e-9, 250.0)
    out = {}
    reference = reference_seconds()
    for s in a.strategies.split(','):
        times = []
        for _ in range(max(a.repeat, 1)):
            model, _ = rig_system(None, strategy=s, reduction=12)
            t = time.perf_counter()
            fast, _, _, _, n = threshold_fast(model, grid[0], grid[-1], THRESHOLD_MODES)   # as the command
            times.append(time.perf_counter() - t)
        t_fast = float(np.median(times))
        model, _ = rig_system(None, strategy=s, reduction=12)
        t = time.perf_counter()
        ref, _, _ = threshold(model, grid, THRESHOLD_MODES, prune=False)   # every mode refined exactly: the reference
        t_ref = time.perf_counter() - t
        diff = None if (fast is None or ref is None) else abs(fast / ref - 1)
        cmd = {}
        for label, extra in (('default', []), ('speeds', ['--speeds', '2000:40000:250'])):
            r = timed([executable('hgb-model'), 'stability', '--strategy', s, *extra, '--json'], max(a.repeat, 1))
            cmd[label] = {'own_s': r['own_s'], 'wall_s': r['wall_s'], 'own_all': r['own_all'],
                          'wall_all': r['wall_all'], 'threshold_rpm': r['result']['threshold_speed_rpm']}
        out[s] = {'command': cmd, 'fast_rpm': fast, 'fast_seconds': t_fast, 'fast_seconds_all': times, 'fast_evaluations': n, 'exhaustive_rpm': ref,
                  'exhaustive_seconds': t_ref, 'exhaustive_evaluations': int(grid.size), 'relative_difference': diff,
                  'same_verdict': (fast is None) == (ref is None)}
        if not a.json:
            f = 'stable' if fast is None else f'{fast:.0f}'
            r = 'stable' if ref is None else f'{ref:.0f}'
            d = '' if diff is None else f', difference {diff:.2e}'
            print(f'strategy {s}: scan+Brent {f} rpm in {t_fast:.2f} s (median of {len(times)}: '
                  f'{min(times):.2f}-{max(times):.2f} s; {n} evaluations); exhaustive {r} rpm in '
                  f'{t_ref:.1f} s ({grid.size} speeds){d}', flush=True)
            for label, c in cmd.items():
                print(f'  hgb-model stability --strategy {s}{" --speeds 2000:40000:250" if label == "speeds" else ""}: '
                      f'{c["own_s"]:.2f} s own, {c["wall_s"]:.2f} s wall (median of {len(c["own_all"])}: own '
                      f'{min(c["own_all"]):.2f}-{max(c["own_all"]):.2f} s)', flush=True)
    reference = (reference, reference_seconds())
    if a.json:
        print(json.dumps({**out, 'reference_s': reference}, indent=2))
    else:
        print(f'this machine\'s reference (benchmarks/commands.py REFERENCE, median of 5): {reference[0]:.2f} s before, '
              f'{reference[1]:.2f} s after')
        worst = max(v['fast_seconds'] for v in out.values())
        worst_cmd = max(c['own_s'] for v in out.values() for c in v['command'].values())
        print(f'slowest command (median of its own seconds): {worst_cmd:.2f} s (target <= {COMMAND_TARGET_S:g} s)')
        print(f'slowest scan+Brent (median): {worst:.2f} s (target <= 1 s); largest difference '
              f'{max((v["relative_difference"] or 0) for v in out.values()):.2e} (target <= 1e-4)')


if __name__ == '__main__':
    sys.exit(main())
