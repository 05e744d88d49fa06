"""hold_working_set: a block freed stays resident for the next one (the heap keeps it),
where without it the C library unmaps it at once; each in a fresh interpreter, its private
resident memory (RssAnon) read from /proc."""
import json
import subprocess
import sys

CODE = '''
import json, sys
import numpy as np
from hgb_ros.common import hold_working_set

def anon_mb():
    for line in open('/proc/self/status'):
        if line.startswith('RssAnon:'):
            return int(line.split()[1]) / 1024

held = sys.argv[1] == 'held' and hold_working_set()
base = anon_mb()
a = np.ones(20 << 17)       # 20 MiB, touched
del a
first = anon_mb()
b = np.ones(20 << 17)       # the same again: the held memory is reused
del b
print(json.dumps({'held': held, 'base': base, 'first': first, 'second': anon_mb()}))
'''


def run(mode: str) -> dict:
    out = subprocess.run([sys.executable, '-c', CODE, mode], capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def test_a_held_working_set_stays_resident_and_is_reused():
    held, free = run('held'), run('default')
    assert held['held'] is True
    assert held['first'] - held['base'] >= 18.0, held           # kept after the free
    assert held['second'] - held['first'] <= 1.0, held          # and the next block reuses it
    assert free['first'] - free['base'] <= 2.0, free            # without: unmapped at once
