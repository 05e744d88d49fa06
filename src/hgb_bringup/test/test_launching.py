"""Stopping a graph's nodes (ROS-free: plain processes stand for them)."""
import subprocess
import sys
import time

from hgb_bringup.launching import stop_nodes

#: A stand-in node: on each SIGINT it notes the time, then takes 1 + argv[1] s to shut down
#: (a loaded machine may take seconds; one after the other, the fourth would get its SIGINT
#: 6 s after the first, and a second SIGINT lands in a shutdown still under way).
NODE = '''
import signal, sys, time
def stop(*_):
    print(time.time(), flush=True)
    time.sleep(1.0 + float(sys.argv[1]))
    raise SystemExit(0)
signal.signal(signal.SIGINT, stop)
print('up', flush=True)
while True:
    time.sleep(0.05)
'''


def test_stop_nodes_signals_every_node_before_waiting_for_any():
    """Each node gets one SIGINT, before the first has finished shutting down (one after the
    other, the last would get it only after the others' seconds), and every one exits."""
    procs = {f'n{k}': subprocess.Popen([sys.executable, '-c', NODE, str(k)], stdout=subprocess.PIPE, text=True)
             for k in range(4)}
    for p in procs.values():
        assert p.stdout.readline().strip() == 'up'
    t0 = time.time()
    out = stop_nodes(procs, timeout=30.0)
    got = {name: [float(v) for v in p.stdout.read().split()] for name, p in procs.items()}
    assert all(len(v) == 1 for v in got.values()), got                 # one SIGINT each, never a second
    got = {name: v[0] for name, v in got.items()}
    first_done = t0 + min(seconds for _, seconds in out.values())
    assert all(code == 0 for code, _ in out.values()), out
    assert max(got.values()) < first_done, (got, first_done)
