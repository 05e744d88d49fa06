"""Every tool command the README shows is one its tool accepts: each ``hgb-*`` line of its
code blocks given to its tool with ``HGB_PARSE_ONLY`` set (the tool checks its command line
and exits 0 without running; 2 with its message on a bad one), once as written without the
optional ``[...]`` parts and once with all of them, their placeholders filled.  Every line
goes to the console script's own function in this process (the installed entry point:
about 40 ms a line where a fresh interpreter takes 1-2 s); one line of each tool, and the
refusals, also go to the installed executable.  The README's offline lines also run as
written, to exit 0; what the commands compute is each tool's own tests' business."""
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


def run_here(argv: list[str], monkeypatch, cwd=ROOT) -> tuple[int, str]:
    """(exit code, standard error) of the console script ``argv[0]``'s function called in
    this process with ``argv``, in ``cwd`` (a script that takes no arguments, e.g. one that
    leaves by ``os._exit``, is replaced by its module's ``main``)."""
    ep = next(e for e in importlib.metadata.entry_points(group='console_scripts') if e.name == argv[0])
    fn = ep.load()
    if not inspect.signature(fn).parameters:
        fn = sys.modules[ep.module].main
    monkeypatch.setattr(sys, 'argv', list(argv))
    monkeypatch.chdir(cwd)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = fn(argv[1:])
        except SystemExit as exc:
            code = exc.code
    return (0 if code is None else code), err.getvalue()


def accepted_here(argv: list[str], monkeypatch) -> tuple[int, str]:
    """:func:`run_here` with ``HGB_PARSE_ONLY`` set."""
    monkeypatch.setenv(PARSE_ONLY, '1')
    return run_here(argv, monkeypatch)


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


#: The README's lines that run here as written, in this order (the record the twin's line
#: writes is the one the identification's line reads): the offline model and twin lines.
#: The others need the graph, hardware, OpenFOAM for minutes, a campaign's bag or an hour,
#: and run in their tools' tests: hgb-graph's line as written in tests/test_graph.py.
RUN_AS_WRITTEN = (('hgb-twin', '--speed'), ('hgb-twin', '--ramp'), ('hgb-identify', 'record.csv'),
                  *(('hgb-model', c) for c in ('bearing', 'bearing-plot', 'table2', 'modes', 'campbell', 'unbalance',
                                                'static', 'ucs', 'stability')))


def test_the_readmes_offline_lines_run_as_written_and_exit_0(tmp_path, monkeypatch):
    """Each line of RUN_AS_WRITTEN's kinds, as written without its optional parts, in a
    fresh folder (a file the line names from the repository: its path there; ROTOR.yaml:
    the shipped rotor; the identification reads the twin's record)."""
    lines = [argv_of(line, False) for line in readme_commands()]
    picked = [argv for kind in RUN_AS_WRITTEN for argv in lines if tuple(argv[:2]) == kind]
    assert {tuple(a[:2]) for a in picked} == set(RUN_AS_WRITTEN) and len(picked) >= 14, picked
    rotor = ROOT / 'src' / 'hgb_model' / 'hgb_model' / 'data' / 'rig_rotor.yaml'
    bad = []
    for argv in picked:
        argv = [str(rotor) if a == 'ROTOR.yaml' else 'rec.npz' if a == 'record.csv'
                else str(ROOT / a) if '/' in a and (ROOT / a).is_file() else a for a in argv]
        code, err = run_here(argv, monkeypatch, tmp_path)
        if code != 0:
            bad.append((argv, code, err.strip().splitlines()[-1:]))
    assert not bad, bad
    assert (tmp_path / 'rec.npz').is_file() and any((tmp_path / 'out').glob('*.png'))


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
