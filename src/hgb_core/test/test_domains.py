"""Domain claims (hgb_core.domains): concurrent runs never share a domain, the rig's and
the reserved ones are never taken, and a claim lives as long as the processes it was
passed to, the claimer killed or not."""
import os
import subprocess
import sys
import time

from hgb_core.domains import FIRST, LAST, claim, is_claimed

HOLD = ('import sys\nfrom hgb_core.domains import claim\nc = claim(start={start})\n'
        'print(c.domain, flush=True)\nsys.stdin.read()\n')


def test_concurrent_runs_never_share_a_domain():
    # eight runs that all try the same domain first, each holding its claim until told
    procs = [subprocess.Popen([sys.executable, '-c', HOLD.format(start=FIRST)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for _ in range(8)]
    try:
        got = [int(p.stdout.readline()) for p in procs]
    finally:
        for p in procs:
            p.stdin.close()
            p.wait(30)
    assert len(set(got)) == 8 and all(FIRST <= d <= LAST for d in got), got
    assert not any(is_claimed(d) for d in got)                 # all released with their holders


def test_the_rig_and_reserved_domains_are_never_claimed(monkeypatch):
    monkeypatch.setenv('HGB_RESERVED_DOMAINS', f'{FIRST},{FIRST + 1}')
    with claim(start=FIRST) as c:
        # the first free one past the reserved: FIRST + 2 unless a graph test of the suite, on
        # another worker, holds it at this moment (seen once: 104)
        assert c.domain >= FIRST + 2 and is_claimed(c.domain)
        mine = c.domain
    assert not is_claimed(mine)
    with claim(first=0, last=2, start=0) as c:
        assert c.domain in (1, 2)                                  # never 0, the rig's default domain


def test_a_claim_outlives_its_claimer_in_the_processes_it_was_passed_to():
    """A launcher killed with SIGKILL: the nodes it started hold the domain until they exit."""
    launcher = subprocess.Popen([sys.executable, '-c', (
        'import subprocess, sys\nfrom hgb_core.domains import claim\nc = claim()\n'
        'node = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE, '
        'pass_fds=(c.fd,))\nprint(c.domain, node.pid, flush=True)\nsys.stdin.read()\n')],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    domain, node = (int(v) for v in launcher.stdout.readline().split())
    launcher.kill()
    launcher.wait(30)
    try:
        assert is_claimed(domain)                                  # the orphaned node still holds it
    finally:
        os.kill(node, 9)
    for _ in range(1000):                          # until the node has exited (its files closed), <= 10 s
        if not is_claimed(domain):
            break
        time.sleep(0.01)
    assert not is_claimed(domain)
