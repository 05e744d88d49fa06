"""A dashboard page's memory over a long session, headless (no browser, no ROS): one
page's Bokeh document fed by the node's state at a simulated clock, ``--identified``
identified and ``--predicted`` predicted modes a second and two 1X points a second, the
page updated once a simulated second (its histories change at most that often).
Printed every tenth of the run: the simulated time, the process's RSS and what
tracemalloc sees (the page's sources and the state's rings beyond their start), and the
wall time of the updates so far.  With the histories streamed and bounded (20000
points per kind) the memory levels once they are full; an update's work does not grow
with them.

    python benchmarks/bench_dashboard_memory.py [--hours 3.3] [--identified 4] [--predicted 6] [--json]
"""
import argparse
import gc
import json
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from procstat import rss_mb  # noqa: E402  (benchmarks/procstat.py)

from hgb_dashboard.page import Page, Shared  # noqa: E402
from hgb_dashboard.state import DashboardState  # noqa: E402


def table(n: int) -> dict:
    """``n`` modes of 100-300 Hz, forward and backward in turn."""
    return {'frequency_hz': np.linspace(100.0, 300.0, n), 'damping_factor': np.full(n, 0.05),
            'frequency_std_hz': np.full(n, 0.1), 'damping_std': np.full(n, 0.01),
            'whirl': np.resize([1.0, -1.0], n)}


def main(argv=None) -> int:
    from bokeh.document import Document
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--hours', type=float, default=3.3, help='simulated session (h; the 1X history fills in 2.8 h)')
    ap.add_argument('--identified', type=int, default=4, help='identified modes a second')
    ap.add_argument('--predicted', type=int, default=6, help='predicted modes a second')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    clock = [0.0]
    st = DashboardState(fs_max=10000.0)
    page = Page(Document(), st, Shared(st, lambda: clock[0]), 1e-5, clock=lambda: clock[0])
    ident, pred = table(a.identified), table(a.predicted)
    order = np.zeros((1, st.orders.data.shape[1]))
    steps = int(a.hours * 3600)
    rows, t0 = [], time.perf_counter()
    tracemalloc.start()
    for k in range(steps):
        clock[0] = float(k)
        st.set_speed(4000.0, now=clock[0])
        st.set_modes('identified', ident, clock[0], now=clock[0])
        st.set_modes('predicted', pred, clock[0], now=clock[0])
        order[0, :2] = clock[0], 4000.0
        order[0, 2:] = 1e-6
        with st.lock:
            st.orders.append(order)
            st.orders.append(order)
        page.update()
        if (k + 1) % max(steps // 10, 1) == 0:
            gc.collect()
            rows.append({'simulated_s': k + 1, 'rss_mb': round(rss_mb(os.getpid()), 1),
                         'traced_mb': round(tracemalloc.get_traced_memory()[0] / 1e6, 2),
                         'wall_s': round(time.perf_counter() - t0, 1),
                         'points': {'identified': st.campbell_identified.total, 'predicted': st.campbell_predicted.total,
                                    'orders': st.orders.total}})
            if not a.json:
                r = rows[-1]
                print(f'{r["simulated_s"]:6d} s simulated: RSS {r["rss_mb"]:.1f} MB, traced {r["traced_mb"]:.2f} MB, '
                      f'{r["wall_s"]:.1f} s of updates', flush=True)
    if a.json:
        print(json.dumps({'capacity': st.campbell_identified.capacity, 'rows': rows}, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
