"""Benchmark of ``hgb-cfd run --processes``: one case decomposed over MPI against one
process, by case size, on a quiet machine and beside one other busy process, and what
the tool's own choice (hgb_model.cfd.cores) runs on in each.

Each case is the 8-bar Table 2 case (``hgb-cfd case --pressure 800.5e3 --speed 5000
--cells N``) run for ``--iterations`` iterations (default 1500: the laminar start; past
it the RAS model starts from it, reconstructed and decomposed again), timed as a user
runs it (a new process, the wall time; the mesh and its checks included).  Prints the
table, the crossover in cells on the quiet machine, and the figures as JSON with --json.

    python benchmarks/bench_cfd_mpi.py [--cells 1000,2000,4000,20000] [--iterations 1500] [--json]
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from commands import executable, timed


def wall(argv: list[str]) -> tuple[float, dict]:
    """(wall time, JSON) of one run; exit 1 is a run not converged within its iterations."""
    r = timed(argv, repeat=1, codes=(0, 1))
    return r['wall_s'], r['result']


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cells', default='1000,2000,4000,20000')
    ap.add_argument('--iterations', type=int, default=1500)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    cfd = executable('hgb-cfd')
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cells in [int(c) for c in a.cells.split(',')]:
            case = Path(tmp) / f'c{cells}'
            subprocess.run([cfd, 'case', '--pressure', '800.5e3', '--speed', '5000', '--cells', str(cells),
                            '--out', str(case), '--json'], check=True, capture_output=True)
            run = [cfd, 'run', str(case), '--max-iterations', str(a.iterations), '--json']
            row = {'cells': cells}
            for load in ('quiet', 'one busy process'):
                hog = (subprocess.Popen([sys.executable, '-c', 'while True: pass']) if load != 'quiet' else None)
                try:
                    one, _ = wall(run + ['--processes', '1'])
                    two, _ = wall(run + ['--processes', '2', '--exact-processes'])
                    auto, res = wall(run + ['--processes', '2'])
                finally:
                    if hog:
                        hog.kill()
                        hog.wait()
                row[load] = {'one_s': one, 'two_s': two, 'auto_s': auto, 'auto_processes': res['processes'],
                             'auto_note': res['processes_note']}
                if not a.json:
                    print(f'{cells:6d} cells, {load:16s}: 1 process {one:6.1f} s, 2 processes {two:6.1f} s '
                          f'({one / two:4.2f}x); the choice: {res["processes"]} in {auto:6.1f} s', flush=True)
            rows.append(row)
    faster = [r['cells'] for r in rows if r['quiet']['two_s'] < 0.95 * r['quiet']['one_s']]
    out = {'iterations': a.iterations, 'rows': rows,
           'crossover_cells': min(faster) if faster else None}
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f'quiet: 2 processes at least 5 % faster from {out["crossover_cells"]} cells of those measured')
    return 0


if __name__ == '__main__':
    sys.exit(main())
