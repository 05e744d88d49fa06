"""Every tool command the README shows is one its tool accepts: each ``hgb-*`` line of its
code blocks run as the installed console script with ``HGB_PARSE_ONLY`` set (the tool
checks its command line and exits 0 without running; 2 with its message on a bad one),
once as written without the optional ``[...]`` parts and once with all of them, their
placeholders filled.  What the commands compute is each tool's own tests' business."""
import os
import re
import shlex
import subprocess

import pytest
from paths import ROOT

from hgb_core.cli_common import PARSE_ONLY

BIN = ROOT / '.venv' / 'bin'
#: The README's placeholders for a value, and a value of that kind.
PLACEHOLDERS = {'N': '2', 'PORT': '5006', 'ADDRESS': '127.0.0.1', 'DIR': 'out', 'M3': '2e-9', 'MODEL': 'laminar',
                'FILE': 'plan.yaml', 'RPM': '1000', 'LO:HI': '1000:2000', 'MIN:MAX': '1000:2000'}


def readme_commands() -> list[str]:
    """The README's tool lines: those of its code blocks that start with ``hgb-``."""
    text = (ROOT / 'README.md').read_text()
    blocks = re.findall(r'^```\n(.*?)^```', text, re.S | re.M)
    return [line for b in blocks for line in b.splitlines() if line.startswith('hgb-')]


def argv_of(line: str, optional: bool) -> list[str]:
    """A README line as an argument vector: its comment dropped; its ``[...]`` parts dropped
    (``optional`` False) or kept, placeholders filled (True); of ``a|b`` alternatives the
    first (a lone ``|`` between alternatives drops the one after it: a token, or an option
    and its value)."""
    line = re.split(r'\s{2,}#', line)[0].replace('[--ros-args ...]', '')
    if optional:
        line = re.sub(r'[\[\]]', ' ', line)
    else:
        while (shorter := re.sub(r'\s*\[[^\[\]]*\]', '', line)) != line:
            line = shorter
    toks, out, i = shlex.split(line), [], 0
    while i < len(toks):
        if toks[i] == '|':
            nxt = toks[i + 1]
            i += 3 if nxt.startswith('--') and i + 2 < len(toks) and not toks[i + 2].startswith('-') else 2
            continue
        t = toks[i].split('|')[0]
        out.append(PLACEHOLDERS.get(t, t) if optional else t)
        i += 1
    return out


def accepted(argv: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / argv[0]), *argv[1:]], env=dict(os.environ, **{PARSE_ONLY: '1'}),
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_the_readme_shows_the_tools():
    tools = {argv_of(line, False)[0] for line in readme_commands()}
    assert {'hgb-model', 'hgb-identify', 'hgb-graph', 'hgb-campaign', 'hgb-twin', 'hgb-dashboard'} <= tools, tools
    assert len(readme_commands()) >= 30


@pytest.mark.parametrize('optional', [False, True], ids=['as written', 'with every option'])
def test_every_readme_command_is_accepted_by_its_tool(optional):
    bad = []
    for line in readme_commands():
        argv = argv_of(line, optional)
        r = accepted(argv)
        if r.returncode != 0 or 'command line accepted' not in r.stderr:
            bad.append((argv, r.returncode, r.stderr.strip().splitlines()[-1:]))
    assert not bad, bad


def test_a_wrong_command_is_refused_with_exit_2():
    """The check can fail: a misspelt option and a missing value are refused."""
    for argv in (['hgb-model', 'stability', '--strategi', 'c'], ['hgb-twin', '--speed'],
                 ['hgb-campaign', 'export', 'camp/', '--format', 'xls']):
        r = accepted(argv)
        assert r.returncode == 2 and 'accepted' not in r.stderr, (argv, r.returncode, r.stderr)
    assert argv_of('hgb-runup camp/bag --step 3 | rec.npz --out runup/ [--plot]  # x', False) == [
        'hgb-runup', 'camp/bag', '--step', '3', '--out', 'runup/']
    assert argv_of('hgb-identify camp/bag --step 2 | --window 30:60 [--workers N | --scheduler ADDRESS]', True) == [
        'hgb-identify', 'camp/bag', '--step', '2', '--workers', '2']
