"""The dashboard under load: the graph on the twin with dashboard_node and one
headless Chromium on the page.

1. At 10 kHz (``--seconds``, default 60): dashboard_node's CPU share of one core
   (target <= 15 %), how often the page's trace plot changes in the browser (target
   >= 5 Hz), and the end-to-end latency from a probe sample's stamp to its point in
   the page's data, measured in the browser against its own clock (target <= 0.5 s).
2. At 20 kHz (``--minutes``, default 10): dashboard_node's resident memory every
   30 s (target: flat once the buffers are full).

A screenshot of the page goes to docs/dashboard.png (``--screenshot``).

    python benchmarks/bench_dashboard.py [--seconds 60] [--minutes 10] [--screenshot PATH] [--json]
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'tests'))

from paths import INSTALL, LAUNCH, ROOT  # noqa: E402
from procstat import cpu_seconds, rss_mb  # noqa: E402
from test_dashboard import browser, free_port, model, state, wait  # noqa: E402

from hgb_bringup.graph import read_nodes, ros_env, start_node, stop_node  # noqa: E402

TWIN = ROOT / 'src' / 'hgb_bringup' / 'config' / 'twin.yaml'
SAMPLER = '''
const done = arguments[arguments.length - 1], secs = arguments[0];
const src = Bokeh.documents[0].get_model_by_name('trace');
let last = null, changes = 0, lat = [];
const t0 = performance.now();
const tick = () => {
  const d = src.data, t = d instanceof Map ? d.get('t_ms') : d.t_ms; const n = t.length; const newest = n ? t[n - 1] : null;
  if (newest !== null && newest !== last) { changes += 1; lat.push(Date.now() - newest); last = newest; }
  if (performance.now() - t0 < secs * 1000) { setTimeout(tick, 10); }
  else { done({changes: changes, seconds: (performance.now() - t0) / 1000, latency_ms: lat}); }
};
tick();
'''


def _serving(port: int) -> bool:
    try:
        return bool(state(port))
    except OSError:
        return False


def run(fs: float, seconds: float, minutes: float, screenshot: Path | None, progress: bool) -> dict:
    domain = 90 + os.getpid() % 10          # below 101: Fast DDS ports stay under the ephemeral range
    env = ros_env(INSTALL, domain)
    port = free_port()
    tmp = Path(tempfile.mkdtemp())
    fast = tmp / 'fs.yaml'
    out: dict = {}
    procs = {}
    driver = None
    try:
        for rate, phase in ((fs, 'load'), (2 * fs, 'memory')):
            if phase == 'memory' and minutes <= 0:
                break
            fast.write_text(f'sensor_node:\n  ros__parameters:\n    sample_rate: {rate}\n    block_size: '
                            f'{int(rate // 50)}\n')
            for p in procs.values():
                stop_node(p)
            procs = {exe: start_node(INSTALL, pkg, exe, env, [TWIN, fast], open(tmp / f'{exe}.log', 'wb'))
                     for pkg, exe, _ in read_nodes(LAUNCH)}
            procs['dashboard_node'] = start_node(INSTALL, 'hgb_dashboard', 'dashboard_node', env, [TWIN],
                                                 open(tmp / 'dash.log', 'wb'), ['-p', f'port:={port}'])
            pid = procs['dashboard_node'].pid
            if driver is None:
                driver = browser()
            wait(lambda: _serving(port), 60.0, 'the dashboard serving')
            driver.get(f'http://127.0.0.1:{port}/')
            wait(lambda: len((model(driver, 'trace') or {}).get('t_ms', [])) > 100, 60.0, 'probe data on the page')  # noqa: B023 - called at once, in the loop
            if phase == 'load':
                time.sleep(12.0)                                   # identification and prediction in
                c0, t0 = cpu_seconds(pid), time.monotonic()
                driver.set_script_timeout(seconds + 30)
                res = driver.execute_async_script(SAMPLER, seconds)
                cpu = (cpu_seconds(pid) - c0) / (time.monotonic() - t0)
                lat = sorted(res['latency_ms'])
                out['load'] = {'sample_rate_hz': rate, 'seconds': res['seconds'], 'cpu_share': cpu,
                               'plot_updates_hz': res['changes'] / res['seconds'],
                               'latency_median_s': statistics.median(lat) / 1e3,
                               'latency_p95_s': lat[int(0.95 * (len(lat) - 1))] / 1e3,
                               'latency_max_s': lat[-1] / 1e3}
                if screenshot:
                    driver.save_screenshot(str(screenshot))
                out['state'] = state(port)
                out['page_health'] = model(driver, 'health')
                if progress:
                    L = out['load']
                    print(f'{rate / 1e3:.0f} kHz, {L["seconds"]:.0f} s: dashboard_node {100 * cpu:.1f} % of a core '
                          f'(target <= 15 %); trace updates {L["plot_updates_hz"]:.1f} Hz (target >= 5); '
                          f'latency stamp -> page median {L["latency_median_s"]:.3f} s, p95 '
                          f'{L["latency_p95_s"]:.3f} s, max {L["latency_max_s"]:.3f} s (target <= 0.5 s)', flush=True)
            else:
                samples = []
                end = time.monotonic() + 60 * minutes
                while True:
                    samples.append((round(60 * minutes - (end - time.monotonic())), rss_mb(pid)))
                    if progress:
                        print(f'  {rate / 1e3:.0f} kHz, {samples[-1][0]:4d} s: RSS {samples[-1][1]:.1f} MB', flush=True)
                    if time.monotonic() >= end:
                        break
                    time.sleep(min(30.0, max(end - time.monotonic(), 0.0)))
                half = [m for t, m in samples if t >= 60 * minutes / 2]
                out['memory'] = {'sample_rate_hz': rate, 'minutes': minutes, 'rss_mb': samples,
                                 'growth_second_half_mb': max(half) - min(half)}
                if progress:
                    print(f'{rate / 1e3:.0f} kHz over {minutes:g} min: RSS {samples[0][1]:.1f} -> {samples[-1][1]:.1f} MB,'
                          f' range over the second half {out["memory"]["growth_second_half_mb"]:.1f} MB', flush=True)
    finally:
        if driver is not None:
            driver.quit()
        for p in procs.values():
            stop_node(p)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--minutes', type=float, default=10.0)
    ap.add_argument('--fs', type=float, default=10000.0, help='probe rate of the load phase (Hz); memory: twice it')
    ap.add_argument('--screenshot', default=str(ROOT / 'docs' / 'dashboard.png'))
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    res = run(a.fs, a.seconds, a.minutes, Path(a.screenshot) if a.screenshot else None, not a.json)
    if a.json:
        print(json.dumps(res, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
