"""Benchmark of the MRE gas bearing model (the performance of hgb_model.film.bearing).

Times, on one core, at the default grid and at 4x the unknowns (2x each way):
the static solve at a fixed journal position, the equilibrium search under the
rig's load, and K, D at one whirl frequency; each a cold start (new model), best
of several repeats.  Prints the figures and the cost growth with grid size.

    python benchmarks/bench_bearing.py [--json]
"""
import json
import os
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')


from commands import executable, timed  # noqa: E402  (benchmarks/commands.py)

from hgb_model.film import DEFAULT_GRID, PAPER_LOAD, BearingModel, feed_pressures  # noqa: E402


def best(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def measure(grid, strategy='b', speed=10000.0):
    model = BearingModel.from_file(grid=grid)
    feed = feed_pressures(model.bearing, strategy)
    rey = model.reynolds(speed, feed)
    sol = rey.equilibrium(PAPER_LOAD)
    eps = sol.eps
    out = {
        'grid': f'{grid[0]}x{grid[1]}', 'unknowns': grid[0] * grid[1],
        'static_solve_s': best(lambda: rey.solve(eps)),
        'equilibrium_s': best(lambda: model.reynolds(speed, feed).equilibrium(PAPER_LOAD)),
        'coefficients_one_frequency_s': best(lambda: rey.coefficients(sol, [100.0])),
    }
    out['equilibrium_plus_coefficients_s'] = best(
        lambda: BearingModel(model.bearing, grid).operating_point(speed, feed, (100.0,)))
    return out


def main():
    small = measure(DEFAULT_GRID)
    large = measure((2 * DEFAULT_GRID[0], 2 * DEFAULT_GRID[1]))
    growth = {k: large[k] / small[k] for k in small if k.endswith('_s')}
    # as a user runs it (the rig's load from the rotor's statics, the default grid): a new process each run
    user = timed([executable('hgb-model'), 'bearing', '--speed', '10000', '--strategy', 'b', '--whirl-frequency',
                  '100', '--json'], 5)
    result = {'default': small, 'four_times_unknowns': large, 'time_ratio_for_4x_unknowns': growth,
              'as_a_user': {k: user[k] for k in ('own_s', 'wall_s', 'own_all', 'wall_all')},
              'note': 'one core; cold starts; best of 7; strategy b at 10000 rpm, 4 kg load; as_a_user: '
                      'hgb-model bearing --speed 10000 --strategy b --whirl-frequency 100 --json, median of 5'}
    if '--json' in sys.argv:
        print(json.dumps(result, indent=2))
        return
    print('MRE gas bearing, strategy b, 10000 rpm, rig load; one core, best of 7 cold starts')
    print(f'{"":34s}{small["grid"]:>12s}{large["grid"]:>12s}{"ratio":>8s}')
    for k, label in (('static_solve_s', 'static solve (fixed position)'), ('equilibrium_s', 'equilibrium search'),
                     ('coefficients_one_frequency_s', 'K, D at one frequency'),
                     ('equilibrium_plus_coefficients_s', 'equilibrium + K, D (new model)')):
        print(f'{label:34s}{small[k] * 1e3:>10.1f}ms{large[k] * 1e3:>10.1f}ms{growth[k]:>8.2f}')
    print(f'unknowns: {small["unknowns"]} -> {large["unknowns"]} (4x); target: ratio < 8, '
          f'equilibrium + K, D well under 100 ms at the default grid')
    print(f'hgb-model bearing --speed 10000 --strategy b --whirl-frequency 100 --json as a user (median of 5): '
          f'{user["own_s"] * 1e3:.0f} ms own, {user["wall_s"]:.2f} s wall (kernel: equilibrium + K, D '
          f'{small["equilibrium_plus_coefficients_s"] * 1e3:.0f} ms)')


if __name__ == '__main__':
    main()
