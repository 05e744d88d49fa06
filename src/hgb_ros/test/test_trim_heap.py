"""trim_heap: the free memory scattered in the C library's heap goes back to the system,
measured by the kernel (VmRSS) in a fresh interpreter: 60 MB of 100 kB blocks (below
glibc's mmap threshold, so on the heap), all freed but every 50th, which pins the heap's
top so that free() alone cannot shrink it."""
import json
import subprocess
import sys

CODE = '''
import json
import numpy as np
from hgb_ros.common import trim_heap

def rss_mb():
    for line in open('/proc/self/status'):
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024

blocks = [np.ones(100_000 // 8) for _ in range(600)]
held = blocks[::50]
full = rss_mb()
del blocks
freed = rss_mb()
ok = trim_heap()
print(json.dumps({'full': full, 'freed': freed, 'trimmed': rss_mb(), 'ok': ok, 'held': len(held)}))
'''


def test_trim_gives_the_freed_heap_back_to_the_system():
    out = json.loads(subprocess.run([sys.executable, '-c', CODE], capture_output=True, text=True,
                                    check=True).stdout)
    assert out['ok'] is True
    assert out['freed'] > out['full'] - 10.0, out        # free() alone: the heap's top is pinned, it stays
    assert out['trimmed'] < out['freed'] - 40.0, out     # trimmed: most of the 59 MB freed goes back
