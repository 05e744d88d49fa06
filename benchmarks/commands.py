"""A command timed as a user runs it, for the benchmarks: a new process each run (the
interpreter's start and every import included), its own ``seconds`` from its ``--json``
and the wall time from the launch to its exit, median of ``repeat`` runs."""
from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def executable(name: str) -> str:
    """The installed console script beside this interpreter (.venv/bin/NAME)."""
    here = Path(sys.executable).parent / name
    return str(here) if here.exists() else (shutil.which(name) or name)


def timed(argv: list[str], repeat: int = 5, env: dict | None = None, codes=(0,)) -> dict:
    """``{own_s, wall_s, own_all, wall_all, result}``: the medians of the command's own
    ``seconds`` and of its wall time over ``repeat`` runs, every run's figures, and the
    last run's JSON; an exit code outside ``codes`` is an error."""
    own, wall, result = [], [], None
    for _ in range(repeat):
        t = time.perf_counter()
        p = subprocess.run(argv, capture_output=True, text=True, env={**os.environ, **(env or {})})
        wall.append(time.perf_counter() - t)
        if p.returncode not in codes:
            raise RuntimeError(f'{" ".join(argv)} exited {p.returncode}: {p.stderr[-500:]}')
        result = json.loads(p.stdout)
        own.append(float(result['seconds']))
    return {'own_s': statistics.median(own), 'wall_s': statistics.median(wall), 'own_all': own, 'wall_all': wall,
            'result': result}


#: A fixed piece of work in a new process (the interpreter's start, numpy's and scipy's
#: imports, 20 sparse LUs of a 2-D Laplacian of 160 x 160 points): what this machine's
#: speed is now, so that figures of different hours (this VM's speed changes by up to
#: 2.4x from hour to hour) can be compared.  Not the project's code: it does not change.
REFERENCE = '''
import numpy as np, scipy.sparse as sp, scipy.sparse.linalg as sl
n = 160
t = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
A = (sp.kron(sp.eye(n), t) + sp.kron(t, sp.eye(n))).tocsc()
for k in range(20):
    sl.splu(A + k * 1e-3 * sp.eye(n * n, format='csc')).solve(np.ones(n * n))
'''


def reference_seconds(repeat: int = 5) -> float:
    """The median wall time of :data:`REFERENCE` in a new process (s)."""
    wall = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, '-c', REFERENCE], check=True)
        wall.append(time.perf_counter() - t)
    return statistics.median(wall)
