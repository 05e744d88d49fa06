"""one_blas_thread: BLAS limited to one thread in a node's process, unless the environment
sets its threads; each case in a fresh interpreter, the threads read back with threadpoolctl
(numpy's and scipy's OpenBLAS)."""
import json
import os
import subprocess
import sys

CODE = '''
import json
import numpy, scipy.linalg
from threadpoolctl import threadpool_info
from hgb_ros.common import one_blas_thread
limited = one_blas_thread()
print(json.dumps({'limited': limited, 'threads': [i['num_threads'] for i in threadpool_info()
                                                   if i['user_api'] == 'blas']}))
'''


def run(**env) -> dict:
    base = {k: v for k, v in os.environ.items() if k not in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS',
                                                               'MKL_NUM_THREADS')}
    out = subprocess.run([sys.executable, '-c', CODE], capture_output=True, text=True, check=True,
                         env={**base, **env}).stdout
    return json.loads(out)


def test_a_node_runs_blas_on_one_thread_unless_told_otherwise():
    free = run()
    assert free['limited'] is True and free['threads'] and set(free['threads']) == {1}, free
    told = run(OPENBLAS_NUM_THREADS='2')
    assert told['limited'] is False and set(told['threads']) == {2}, told
