"""hgb-cfd run's choice of MPI processes: fewer than asked where the case is small or the
machine busy, said; the idle cores read from /proc/stat as the kernel counts them; the
decomposed run (and its RAS restart, reconstructed and decomposed again) as asked with
--exact-processes."""
import json
import os
import subprocess
import sys
import time

import pytest

from hgb_model.cfd import INSTALL_HINT, available, choose_processes, cli, free_cores


def test_the_choice_keeps_what_was_asked_unless_size_or_load_say_otherwise():
    def unmeasured():
        raise AssertionError('the idle cores measured where the size had decided')
    assert choose_processes(1, 500, unmeasured) == (1, '')
    assert choose_processes(2, 20000, lambda: 1.9) == (2, '')     # 1.9 free rounds to 2
    assert choose_processes(2, 20000, lambda: None) == (2, '')    # unknown load: as asked
    n, why = choose_processes(2, 1500, unmeasured)
    assert n == 1 and '1500 cells' in why and '--exact-processes' in why
    n, why = choose_processes(4, 20000, lambda: 1.2)
    assert n == 1 and 'cores free' in why and '4 processes asked' in why
    assert choose_processes(4, 3500, lambda: 4.0)[0] == 2         # 1500 cells a process at least


def test_free_cores_is_the_idle_share_of_the_interval(tmp_path, monkeypatch):
    """Two readings of a stat file: idle + iowait grew by 100 of 200 jiffies, so half of
    every core was idle; a file that did not move gives no figure."""
    stat = tmp_path / 'stat'
    stat.write_text('cpu  100 0 100 800 0 0 0 0 0 0\ncpu0 1 2 3 4\n')
    monkeypatch.setattr(time, 'sleep', lambda s: stat.write_text('cpu  150 0 150 880 20 0 0 0 0 0\n'))
    assert free_cores(0.5, stat) == pytest.approx(0.5 * os.cpu_count())
    monkeypatch.setattr(time, 'sleep', lambda s: None)
    assert free_cores(0.5, stat) is None
    assert free_cores(0.5, tmp_path / 'missing') is None


def test_a_busy_process_takes_a_core_off_the_free_ones():
    """With a process spinning beside it, at most ncpu - 0.6 cores measure idle (more load
    elsewhere only lowers it)."""
    spin = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    try:
        free = free_cores(1.0)
    finally:
        spin.kill()
        spin.wait()
    assert free is not None and free <= os.cpu_count() - 0.6, free


def test_a_small_case_runs_on_one_process_and_says_why_and_exact_runs_as_asked(tmp_path, capsys):
    assert available(), INSTALL_HINT
    case = tmp_path / 'small'
    assert cli.main(['case', '--pressure', '6e5', '--cells', '600', '--out', str(case)]) == 0
    capsys.readouterr()
    cli.main(['run', str(case), '--processes', '2', '--max-iterations', '30', '--json'])
    out = capsys.readouterr()
    res = json.loads(out.out)
    assert res['processes'] == 1 and res['processes_asked'] == 2 and 'cells' in res['processes_note']
    assert res['processes_note'] in out.err and res['iterations'] == 30
    # as asked: two ranks through the laminar start, reconstructed, decomposed again, RAS
    cli.main(['run', str(case), '--processes', '2', '--exact-processes', '--max-iterations', '1520', '--json'])
    res = json.loads(capsys.readouterr().out)
    assert res['processes'] == 2 and res['processes_note'] == '' and res['iterations'] == 1520, res
    assert res['turbulence'] == 'kEpsilon' and not res['failed'], res
    assert (case / 'log.decomposePar2').exists() and (case / 'log.reconstructPar').exists()
