"""Every tool command the README shows is one its tool accepts: each ``hgb-*`` line of its
code blocks given to its tool with ``HGB_PARSE_ONLY`` set (the tool checks its command line
and exits 0 without running; 2 with its message on a bad one), once as written without the
optional ``[...]`` parts and once with all of them, their placeholders filled.  Every line
goes to the console script's own function in this process (the installed entry point:
about 40 ms a line where a fresh interpreter takes 1-2 s); one line of each tool, and the
refusals, also go to the installed executable.  What the commands compute is each tool's
own tests' business."""
import contextlib
import importlib.metadata
import inspect
import io
import os
import re
import shlex
import subprocess
import sys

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


def accepted_here(argv: list[str], monkeypatch) -> tuple[int, str]:
    """(exit code, standard error) of the console script ``argv[0]``'s function called in
    this process with ``argv`` (a script that takes no arguments, e.g. one that leaves by
    ``os._exit``, is replaced by its module's ``main``)."""
    ep = next(e for e in importlib.metadata.entry_points(group='console_scripts') if e.name == argv[0])
    fn = ep.load()
    if not inspect.signature(fn).parameters:
        fn = sys.modules[ep.module].main
    monkeypatch.setenv(PARSE_ONLY, '1')
    monkeypatch.setattr(sys, 'argv', list(argv))
    monkeypatch.chdir(ROOT)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = fn(argv[1:])
        except SystemExit as exc:
            code = exc.code
    return (0 if code is None else code), err.getvalue()


def accepted(argv: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / argv[0]), *argv[1:]], env=dict(os.environ, **{PARSE_ONLY: '1'}),
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_the_readme_shows_the_tools():
    tools = {argv_of(line, False)[0] for line in readme_commands()}
    assert {'hgb-model', 'hgb-identify', 'hgb-graph', 'hgb-campaign', 'hgb-twin', 'hgb-dashboard'} <= tools, tools
    assert len(readme_commands()) >= 30


@pytest.mark.parametrize('optional', [False, True], ids=['as written', 'with every option'])
def test_every_readme_command_is_accepted_by_its_tool(optional, monkeypatch):
    bad = []
    for line in readme_commands():
        argv = argv_of(line, optional)
        code, err = accepted_here(argv, monkeypatch)
        if code != 0 or 'command line accepted' not in err:
            bad.append((argv, code, err.strip().splitlines()[-1:]))
    assert not bad, bad


def test_each_tools_installed_executable_accepts_its_first_readme_command():
    first: dict[str, list[str]] = {}
    for line in readme_commands():
        argv = argv_of(line, True)
        first.setdefault(argv[0], argv)
    bad = [(argv, r.returncode, r.stderr.strip().splitlines()[-1:]) for argv in first.values()
           if (r := accepted(argv)).returncode != 0 or 'command line accepted' not in r.stderr]
    assert len(first) >= 10 and not bad, bad


def test_a_wrong_command_is_refused_with_exit_2():
    """The check can fail: a misspelt option and a missing value are refused."""
    for argv in (['hgb-model', 'stability', '--strategi', 'c'], ['hgb-twin', '--speed'],
                 ['hgb-campaign', 'export', 'camp/', '--format', 'xls']):
        r = accepted(argv)
        assert r.returncode == 2 and 'accepted' not in r.stderr, (argv, r.returncode, r.stderr)
        with pytest.MonkeyPatch.context() as mp:
            code, err = accepted_here(argv, mp)
        assert code == 2 and 'accepted' not in err, (argv, code, err)
    assert argv_of('hgb-runup camp/bag --step 3 | rec.npz --out runup/ [--plot]  # x', False) == [
        'hgb-runup', 'camp/bag', '--step', '3', '--out', 'runup/']
    assert argv_of('hgb-identify camp/bag --step 2 | --window 30:60 [--workers N | --scheduler ADDRESS]', True) == [
        'hgb-identify', 'camp/bag', '--step', '2', '--workers', '2']
