"""How many MPI processes one case runs on: those asked for, unless the case is too small
to gain from them or the machine has fewer cores free than processes.

A decomposed rhoSimpleFoam exchanges its halo and reduces its residuals several times an
iteration, so each rank waits for the others at every step: on a core that another
process also wants, a rank runs only in its share of the time slices and the other rank
waits for it.  Measured (``python benchmarks/bench_cfd_mpi.py``: the 8-bar case, 1500
iterations, 2 cores, wall times as a user runs it), one process against two: 4000 cells
20.1 s against 14.4 s on a quiet machine, 18.3 against 22.9 s beside one busy process;
20000 cells 61.2 against 61.0 s quiet, 59.2 against 89.6 s beside a busy process;
2000 cells 9.0 against 10.1 s quiet.  With Open MPI's yielding wait
(``mpi_yield_when_idle``, which it turns on by itself when it counts fewer cores than
ranks) 4000 cells beside a busy process took 271 s: the ranks poll here.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

#: Cells per process below which a decomposition gains nothing (bench_cfd_mpi.py: two
#: processes 0.89x at 2000 cells, 1.40x at 4000).
MIN_CELLS_PER_PROCESS = 1500
#: How long the machine's idle time is measured before the choice (s).
SAMPLE_S = 0.5
#: Open MPI's settings for the solver's ranks: wait by polling, never by yielding the core.
MPI_ENV = {'OMPI_MCA_mpi_yield_when_idle': '0', 'OMPI_MCA_btl_vader_single_copy_mechanism': 'none'}


def _cpu_times(stat: Path) -> tuple[float, float]:
    """(idle, total) jiffies of all cores from /proc/stat's first line (idle and iowait are idle)."""
    fields = stat.read_text().split('\n', 1)[0].split()
    values = [float(v) for v in fields[1:]]
    return values[3] + (values[4] if len(values) > 4 else 0.0), sum(values[:8])


def free_cores(interval: float = SAMPLE_S, stat: Path = Path('/proc/stat')) -> float | None:
    """Cores idle over the next ``interval`` s (the machine's idle share times its cores:
    /proc/stat's first line sums them all; this process sleeps meanwhile); None where
    /proc/stat cannot be read."""
    try:
        idle0, total0 = _cpu_times(stat)
        time.sleep(interval)
        idle1, total1 = _cpu_times(stat)
    except (OSError, ValueError, IndexError):
        return None
    if total1 <= total0:
        return None
    share = min(max((idle1 - idle0) / (total1 - total0), 0.0), 1.0)
    return share * (os.cpu_count() or 1)


def choose_processes(asked: int, cells: int, free=free_cores) -> tuple[int, str]:
    """(processes to run on, why it is fewer than ``asked``, or '') for a case of ``cells``
    cells; ``free()``: the cores idle (None: unknown, taken as enough), measured only when
    the case's size leaves more than one process."""
    if asked <= 1:
        return asked, ''
    n, why = asked, ''
    by_size = max(1, cells // MIN_CELLS_PER_PROCESS)
    if by_size < n:
        n, why = by_size, f'{cells} cells: fewer than {MIN_CELLS_PER_PROCESS} a process gain nothing from MPI'
    if n > 1 and (free := free()) is not None:
        by_load = max(1, int(free + 0.5))
        if by_load < n:
            n, why = by_load, (f'{free:.1f} of {os.cpu_count() or 1} cores free: a rank on a busy core makes '
                               f'the others wait for it at every iteration')
    return n, (f'{asked} processes asked, running on {n} ({why}; --exact-processes to run as asked)'
               if n < asked else '')
