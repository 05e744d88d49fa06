"""CPU share of identification_node on a 20 kHz, 2-channel probe stream.

Starts sensor_node (simulated rig, 20 kHz, blocks of 200 samples: 100 messages a
second) and identification_node (8 s window, an identification a second) from
the colcon install tree, lets them run, and reads each process's CPU time from
/proc.  Prints the CPU share (CPU seconds per wall second; 1.0 = one core).

    python benchmarks/bench_identification_node.py [--seconds 30] [--json]
"""
import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from procstat import cpu_seconds  # noqa: E402  (benchmarks/procstat.py)

from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node
from hgb_bringup.paths import repo_root
from hgb_core.domains import claim as claim_domain


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=30.0)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    root = repo_root()
    install = root / 'ros2_ws' / 'install'
    params = Path(tempfile.mkdtemp()) / 'bench.yaml'
    params.write_text('sensor_node:\n  ros__parameters:\n    backend: table\n    sample_rate: 20000.0\n'
                      '    block_size: 200\n    sim.impact_period: 0.0\n'
                      'identification_node:\n  ros__parameters:\n    window: 8.0\n    update_rate: 1.0\n')
    domain = claim_domain().domain              # a free domain under a lock (hgb_core.domains), held by the nodes
    env = ros_env(install, domain)
    mon = Monitor(domain)
    procs = {exe: start_node(install, pkg, exe, env, [params])
             for pkg, exe in (('hgb_sensors', 'sensor_node'), ('hgb_identification', 'identification_node'))}
    try:
        mon.spin(8.0)                                   # start-up and window fill
        c0 = {k: cpu_seconds(p.pid) for k, p in procs.items()}
        b0, t0 = mon.probe_blocks, time.monotonic()
        mon.spin(a.seconds)
        c1 = {k: cpu_seconds(p.pid) for k, p in procs.items()}
        b1, t1 = mon.probe_blocks, time.monotonic()
    finally:
        for p in procs.values():
            stop_node(p)
        status = dict(mon.status)
        mon.close()
    wall = t1 - t0
    ident = next((v for k, v in status.items() if k.endswith('identification_node')), None)
    out = {'seconds': wall, 'probe_messages_per_s': (b1 - b0) / wall, 'sample_rate_hz': mon.fs,
           'cpu_share': {k: (c1[k] - c0[k]) / wall for k in procs},
           'identification_update_seconds': None if ident is None else float(ident[2].get('update_seconds', 'nan')),
           'lost_samples': mon.continuity.lost_samples}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(f'20 kHz x 2 channels, {out["probe_messages_per_s"]:.0f} probe messages/s, {wall:.0f} s measured')
    for k, v in out['cpu_share'].items():
        print(f'  {k:22s} CPU share {v:.3f} of one core')
    print(f'  one identification update (8 s window): {out["identification_update_seconds"]:.3f} s; '
          f'lost samples seen by a subscriber: {out["lost_samples"]}')


if __name__ == '__main__':
    sys.exit(main())
