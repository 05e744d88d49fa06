"""The peers' own virtual environments, for the benchmarks: each peer (ROSS, pyOMA2,
koma, cryptography) installs into ``benchmarks/.venv-NAME`` on first use, never into
the project's ``.venv``."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path


def python312() -> str:
    """An interpreter of Python >= 3.12 (pyenv's, or python3.12/3.13 on PATH): pyOMA2 and
    koma need it."""
    cands = sorted(Path.home().glob('.pyenv/versions/3.1[2-9]*/bin/python3')) + \
        [Path(p) for p in (shutil.which('python3.12'), shutil.which('python3.13')) if p]
    for p in cands:
        # a pyenv shim exists even where that version is not selected: run it to be sure
        if subprocess.run([str(p), '-c', 'import sys; assert sys.version_info >= (3, 12)'],
                          capture_output=True).returncode == 0:
            return str(p)
    raise SystemExit('this peer needs Python >= 3.12: none found (python3.12 on PATH or in pyenv)')


def peer_venv(venv: Path, packages: list[str], python: str | None = None) -> Path:
    """The python of ``venv``, made with ``python`` (default: this interpreter) and
    ``packages`` pip-installed where it does not exist yet."""
    py = venv / 'bin' / 'python'
    if not py.exists():
        print(f'making {venv.name} ({" ".join(packages)}) ...', file=sys.stderr, flush=True)
        subprocess.run([python or sys.executable, '-m', 'venv', str(venv)], check=True)
        subprocess.run([str(py), '-m', 'pip', 'install', '--quiet', '--disable-pip-version-check', *packages],
                       check=True)
    return py
