"""The recorder at 20 kHz x 2 channels: recorder_node records sensor_node (table
simulator, 20 kHz in blocks of 200: 100 probe messages a second, plus joint state,
pressures and diagnostics) for ``--seconds``; then the bag is read back with the
project's reader and its probe stream checked for lost and repeated samples.
Prints the recorder's CPU share, the rates and the loss.

    python benchmarks/bench_recorder.py [--seconds 60] [--json]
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
from hgb_core.bags import probe_continuity
from hgb_core.domains import claim as claim_domain


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    root = repo_root()
    install = root / 'ros2_ws' / 'install'
    tmp = Path(tempfile.mkdtemp())
    params = tmp / 'bench.yaml'
    params.write_text('sensor_node:\n  ros__parameters:\n    backend: table\n    sample_rate: 20000.0\n'
                      '    block_size: 200\n')
    domain = claim_domain().domain              # a free domain under a lock (hgb_core.domains), held by the nodes
    env = ros_env(install, domain)
    mon = Monitor(domain)
    sensor = start_node(install, 'hgb_sensors', 'sensor_node', env, [params])
    mon.spin(2.0)
    rec = start_node(install, 'hgb_sensors', 'recorder_node', env, [], extra_args=['-p', f'out:={tmp / "bag"}'])
    try:
        mon.spin(3.0)
        c0, t0, b0 = cpu_seconds(rec.pid), time.monotonic(), mon.probe_blocks
        mon.spin(a.seconds)
        c1, t1, b1 = cpu_seconds(rec.pid), time.monotonic(), mon.probe_blocks
    finally:
        code, stop_s = stop_node(rec, timeout=10.0)
        stop_node(sensor)
        mon.close()
    cont, n, damage = probe_continuity(tmp / 'bag')
    wall = t1 - t0
    out = {'seconds': wall, 'sample_rate_hz': mon.fs, 'probe_messages_per_s': (b1 - b0) / wall,
           'recorder_cpu_share': (c1 - c0) / wall, 'recorder_exit_code': code, 'recorder_stop_seconds': stop_s,
           'probe_blocks_in_bag': n, 'lost_probe_samples': cont.lost_samples,
           'repeated_probe_samples': cont.repeated_samples, 'bag_intact': damage.intact,
           'bag_mb': sum(f.stat().st_size for f in (tmp / 'bag').glob('*.mcap')) / 1e6}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(f'recorder_node on 20 kHz x 2 channels ({out["probe_messages_per_s"]:.0f} probe messages/s) for '
          f'{wall:.0f} s: CPU share {out["recorder_cpu_share"]:.3f} of one core')
    print(f'  bag: {n} probe blocks, {out["lost_probe_samples"]} lost and {out["repeated_probe_samples"]} repeated '
          f'samples, {out["bag_mb"]:.1f} MB, intact {out["bag_intact"]}; closed in {stop_s:.2f} s (exit {code})')


if __name__ == '__main__':
    sys.exit(main())
