"""An hour of the graph on the twin: ``hgb-graph`` with the twin at 20 kHz, a strategy
switch every 5 minutes (e and b in turn), the dashboard open in a headless Chromium;
each node's resident memory every 30 s; then SIGTERM to the launcher, as systemd or a
CI timeout sends it, and a look 5 s later for any node left.

Printed: the probe stream's lost and repeated samples (a monitor of its own on the graph's
domain; hgb-graph prints no report when it is stopped by a signal), each
node's RSS at the start and end and its range over the second half (target: within
2 % of its level), the page still updating, the launcher's exit code and the nodes
left after the SIGTERM (target: none).

    python benchmarks/bench_soak.py [--minutes 60] [--fs 20000] [--switch-s 300] [--json]
"""
import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'tests'))

from commands import executable  # noqa: E402  (benchmarks/commands.py)
from procstat import rss_mb  # noqa: E402  (benchmarks/procstat.py)
from test_dashboard import browser, model, state, wait  # noqa: E402

from hgb_bringup.graph import Monitor  # noqa: E402
from hgb_bringup.launching import free_port  # noqa: E402
from hgb_core.domains import claim  # noqa: E402

TWIN = HERE.parent / 'src' / 'hgb_bringup' / 'config' / 'twin.yaml'


def children(pid: int) -> list[int]:
    """The direct children of ``pid`` (its nodes)."""
    out = []
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            out += [int(c) for c in (task / 'children').read_text().split()]
        except OSError:
            pass
    return out


def node_name(pid: int) -> str:
    try:
        argv = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
    except OSError:
        return '?'
    exe = next((a.decode() for a in argv if a.endswith((b'_node', b'hgb-dashboard'))), argv[1].decode() if
               len(argv) > 1 else '?')
    return Path(exe).name


def alive(pid: int) -> bool:
    try:
        return Path(f'/proc/{pid}/status').read_text().split('State:')[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


def _serving(port: int) -> bool:
    try:
        return bool(state(port))
    except OSError:
        return False


def main():  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--minutes', type=float, default=60.0)
    ap.add_argument('--fs', type=float, default=20000.0)
    ap.add_argument('--switch-s', type=float, default=300.0)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    params = yaml.safe_load(TWIN.read_text())
    params['sensor_node']['ros__parameters'].update(sample_rate=a.fs, block_size=int(a.fs // 50))
    (tmp / 'soak.yaml').write_text(yaml.safe_dump(params))
    seconds = 60 * a.minutes
    switches = [f'{t:g}:{"eb"[k % 2]}' for k, t in enumerate(range(int(a.switch_s), int(seconds), int(a.switch_s)))]
    port = free_port()
    lease = claim()
    argv = [executable('hgb-graph'), '--params', str(tmp / 'soak.yaml'), '--duration', str(seconds + 3600),
            '--dashboard', str(port), '--json', '--out', str(tmp / 'logs'), '--domain-id', str(lease.domain)]
    for c in switches:
        argv += ['--command', c]
    err = tmp / 'graph.err'
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=open(err, 'w'), text=True)
    while 'dashboard at' not in err.read_text():          # with --json, hgb-graph says it on stderr
        if proc.poll() is not None:
            raise SystemExit(f'hgb-graph exited {proc.returncode}: {err.read_text()[-2000:]}')
        time.sleep(0.5)
    samples: dict[str, list] = {}
    pids: dict[int, str] = {}
    page = []
    driver = None
    mon = Monitor(lease.domain)                 # the probe stream's continuity, seen from outside the graph

    def stop(signum, frame):                    # this script stopped early: the graph with it (below)
        raise SystemExit(128 + signum)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    try:
        wait(lambda: _serving(port), 120.0, 'the dashboard serving')
        driver = browser()
        driver.get(f'http://127.0.0.1:{port}/')
        t0 = time.monotonic()
        while (t := time.monotonic() - t0) < seconds:
            for pid in children(proc.pid):
                pids.setdefault(pid, node_name(pid))
            for pid, name in pids.items():
                samples.setdefault(name, []).append((round(t), rss_mb(pid)))
            trace = model(driver, 'trace') or {}
            page.append((round(t), (trace.get('t_ms') or [None])[-1]))
            if not a.json:
                print(f'{t / 60:5.1f} min: ' + ', '.join(f'{n} {v[-1][1]:.0f} MB' for n, v in samples.items()),
                      flush=True)
            mon.spin(min(30.0, max(seconds - (time.monotonic() - t0), 0.0)))
    except BaseException:
        proc.send_signal(signal.SIGTERM)
        raise
    finally:
        if driver is not None:
            driver.quit()
    probe = {'blocks': mon.probe_blocks, 'lost_samples': mon.continuity.lost_samples,
             'repeated_samples': mon.continuity.repeated_samples}
    mon.close()
    proc.send_signal(signal.SIGTERM)
    t_term = time.monotonic()
    try:
        proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
    time.sleep(max(0.0, 5.0 - (time.monotonic() - t_term)))
    left = sorted(name for pid, name in pids.items() if alive(pid))
    lease.release()
    memory = {}
    for name, s in samples.items():
        half = [m for t, m in s if t >= seconds / 2 and m == m]
        level = sorted(half)[len(half) // 2] if half else float('nan')
        memory[name] = {'first_mb': s[0][1], 'last_mb': s[-1][1], 'second_half_range_mb': max(half) - min(half)
                        if half else None, 'second_half_range_fraction': (max(half) - min(half)) / level if half
                        else None}
    updates = [v for _, v in page if v is not None]
    out = {'minutes': a.minutes, 'fs': a.fs, 'switches': switches, 'probe': probe, 'memory': memory, 'launcher_exit': proc.returncode, 'nodes_left': left,
           'page_newest_sample_advanced': len(set(updates[len(updates) // 2:])) > 1, 'page': page,
           'logs': str(tmp / 'logs')}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    p = out['probe']
    print(f'{a.minutes:g} min at {a.fs / 1e3:g} kHz, {len(switches)} strategy switches: {p["blocks"]} probe blocks, '
          f'{p["lost_samples"]} lost, {p["repeated_samples"]} repeated samples (target 0)')
    for name, m in memory.items():
        print(f'  {name}: RSS {m["first_mb"]:.1f} -> {m["last_mb"]:.1f} MB, second half within '
              f'{m["second_half_range_mb"]:.1f} MB ({100 * m["second_half_range_fraction"]:.2f} %; target 2 %)')
    print(f'the page still updating in the second half: {out["page_newest_sample_advanced"]}; SIGTERM: launcher exit '
          f'{proc.returncode}, nodes left after 5 s: {left or "none"} (target none)')


if __name__ == '__main__':
    sys.exit(main())
