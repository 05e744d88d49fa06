"""The shipped derived files: what each is computed from, whether it is stale, and
how it is rebuilt (``hgb-model derived check | rebuild``, ``make derived``).

A derived file records what it came from (``derived_from``: inside a JSON file, else
in ``FILE.derived.json`` beside it): the SHA-256 of each input file, a fingerprint of
the code that computes it, the hash of its own content, and the command that rebuilds
it.  It is stale when any of those no longer match: an input edited, the model's code
changed, the file edited by hand, or no record at all.

The code's fingerprint is the SHA-256 of the modules' syntax trees with docstrings
dropped (comments and layout are not in a tree): a change to what the code computes
makes the files stale, a reworded docstring does not.  The command-line and plotting
modules of a package are not in it.
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import shutil
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from hgb_core.cli_common import json_text
from hgb_core.errors import ModelError
from hgb_core.provenance import path_record

DATA = 'src/hgb_model/hgb_model/data'
BEARING, ROTOR, TABLES = f'{DATA}/rig_bearing.yaml', f'{DATA}/rig_rotor.yaml', f'{DATA}/paper_tables34.csv'
#: The model's code: the film, the rotor and the calibration every derived file passes through.
MODEL_CODE = ('hgb_model.film', 'hgb_model.rotor', 'hgb_model.studies.calibration', 'hgb_model.studies.consistency',
              'hgb_model.studies.jacobian', 'hgb_core.modal')
#: ... and the studies' engine, design and draws.
STUDY_CODE = MODEL_CODE + ('hgb_model.studies.engine', 'hgb_model.studies.study', 'hgb_model.studies.design',
                           'hgb_model.studies.uncertainty')
#: Modules of a package that compute nothing a derived file holds.
NOT_MODEL = ('cli', 'figures', 'plots', 'study_plots')


class DerivedError(ModelError):
    """A derived file that cannot be checked or rebuilt; the message names it."""


@dataclass(frozen=True)
class Derived:
    """One shipped derived file (paths relative to the repository's root)."""

    name: str
    file: str
    inputs: tuple[str, ...]
    code: tuple[str, ...]
    rebuild: Callable[[Path, int | None], None]
    minutes: float                   # about how long a rebuild takes on 2 cores

    @property
    def command(self) -> str:
        return f'make derived (hgb-model derived rebuild {self.name})'


def module_files(modules) -> dict[str, Path]:
    """{dotted name: source file} of modules and packages (a package: every module in it,
    recursively, but its :data:`NOT_MODEL` ones and its tests)."""
    files = {}
    for name in modules:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise DerivedError(f'module {name} not found')
        if not spec.submodule_search_locations:
            files[name] = Path(spec.origin)
            continue
        for loc in spec.submodule_search_locations:
            for p in sorted(Path(loc).rglob('*.py')):
                rel = p.relative_to(loc).with_suffix('').parts
                if 'test' in rel or any(rel[-1] == x or rel[-1].startswith(x + '_') for x in NOT_MODEL):
                    continue
                files['.'.join((name, *rel))] = p
    return files


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        body = getattr(node, 'body', None)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body \
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return tree


def code_fingerprint(files: dict[str, Path]) -> str:
    """SHA-256 over the modules' syntax trees without docstrings ({dotted name: file}),
    in the order of their names: the same wherever the package is installed."""
    h = hashlib.sha256()
    for name in sorted(files):
        path = Path(files[name])
        tree = _strip_docstrings(ast.parse(path.read_text(), str(path)))
        h.update(name.encode() + b'\0' + ast.dump(tree).encode() + b'\0')
    return h.hexdigest()


def _content_sha256(path: Path) -> str:
    """A JSON file's hash without its record (canonical), any other file's bytes'."""
    if path.suffix == '.json':
        data = json.loads(path.read_text())
        data.pop('derived_from', None)
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    return path_record(path)['sha256']


def _record_path(path: Path) -> Path | None:
    return None if path.suffix == '.json' else path.with_name(path.name + '.derived.json')


def read_record(path: Path) -> dict | None:
    side = _record_path(path)
    try:
        data = json.loads((side or path).read_text())
    except (OSError, ValueError):
        return None
    return data if side else data.get('derived_from')


def make_record(entry: Derived, root: Path, fingerprint: str | None = None) -> dict:
    """The record of ``entry``'s inputs and code as they are now (taken before a rebuild)."""
    return {'inputs': {p: path_record(root / p)['sha256'] for p in entry.inputs},
            'code': fingerprint or code_fingerprint(module_files(entry.code)), 'code_modules': list(entry.code),
            'command': entry.command, 'made': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}


def write_record(entry: Derived, root: Path, record: dict) -> None:
    """Put ``record`` (with the file's content hash) into the derived file or beside it."""
    path = root / entry.file
    record = {**record, 'content_sha256': _content_sha256(path)}
    side = _record_path(path)
    if side:
        side.write_text(json.dumps(record, indent=1) + '\n')
    else:
        data = json.loads(path.read_text())
        data['derived_from'] = record
        path.write_text(json.dumps(data, indent=1, default=str) + '\n')


def stale_reasons(entry: Derived, root: Path, fingerprints: dict | None = None) -> list[str]:
    """Why ``entry`` is stale (empty: it is current)."""
    path = root / entry.file
    if not path.exists():
        return ['missing']
    rec = read_record(path)
    if not rec:
        return ['records no inputs (made before derived files recorded them)']
    out = []
    for p in entry.inputs:
        now = path_record(root / p)['sha256'] if (root / p).exists() else None
        if rec.get('inputs', {}).get(p) != now:
            out.append(f'{p} changed since' if now else f'{p} is missing')
    key = tuple(entry.code)
    fp = (fingerprints or {}).get(key) or code_fingerprint(module_files(entry.code))
    if fingerprints is not None:
        fingerprints[key] = fp
    if rec.get('code') != fp or rec.get('code_modules') != list(entry.code):
        out.append(f'the code of {", ".join(entry.code)} changed since')
    if rec.get('content_sha256') != _content_sha256(path):
        out.append('edited since it was made')
    return out


def check(root: Path, entries=None) -> dict[str, list[str]]:
    """{name: reasons} of every stale entry."""
    cache: dict = {}
    out = {}
    for e in entries or DERIVED:
        reasons = stale_reasons(e, root, cache)
        if reasons:
            out[e.name] = reasons
    return out


# -- the rebuilds ---------------------------------------------------------------------------

def _rig_fit(root: Path, workers: int | None) -> None:
    """The shipped files' fit: hgb-model calibrate's default parameters at 48x16 on the
    shipped files; "fitted" are the shipped values, std and correlation the fit's,
    refit_value the refit's own optimum."""
    from hgb_core.provenance import path_record

    from .studies import DEFAULT_NAMES, calibrate, read_points
    fit = calibrate(read_points(root / TABLES), DEFAULT_NAMES, rotor_file=root / ROTOR, bearing_file=root / BEARING,
                    grid=(48, 16))
    params = {k: {'initial': v['initial'], 'fitted': v['initial'], 'std': v['std'], 'unit': v['unit'],
                  'description': v['description'], 'refit_value': v['fitted']} for k, v in fit['parameters'].items()}
    out = {'parameters': params, 'correlation': fit['correlation'], 'degrees_of_freedom': fit['degrees_of_freedom'],
           'grid': fit['grid'], 'pattern': fit['pattern'], 'table': {**path_record(root / TABLES), 'path': TABLES},
           'note': "The shipped files' fit (hgb-model derived rebuild rig_fit: hgb-model calibrate's default "
                   'parameters at 48x16 on the shipped files); "fitted" are the shipped files\' values, std and '
                   "correlation the fit's, refit_value the refit's own optimum."}
    (root / RIG_FIT).write_text(json.dumps(out, indent=1, default=str) + '\n')


def _ratios(root: Path, workers: int | None) -> None:
    """The thresholds' ratios of 200 draws of the shipped fit (hgb-model uncertainty
    --samples 200 --seed 1 at 48x16): schedule --confidence's factor."""
    from .studies import run_uncertainty, write_ratios
    with tempfile.TemporaryDirectory(prefix='hgb-derived-') as tmp:
        cal = Path(tmp, 'calibration')
        cal.mkdir()
        shutil.copy(root / RIG_FIT, cal / 'fit.json')
        shutil.copy(root / BEARING, cal / 'bearing.yaml')
        shutil.copy(root / ROTOR, cal / 'rotor.yaml')
        run_uncertainty(200, 1, str(cal), Path(tmp, 'out'), workers, None, (48, 16), (2000.0, 40000.0))
        shutil.copy(write_ratios(Path(tmp, 'out')), root / RATIOS)


def work_dir(name: str, fingerprint: str) -> Path:
    """A study's resumable folder for a rebuild: ``$HGB_CACHE_DIR/derived/NAME`` (or
    ``~/.cache/hgb/derived/NAME``), emptied when the code it was computed with is not
    ``fingerprint`` (the study engine resumes on its spec's digest alone)."""
    import os
    base = os.environ.get('HGB_CACHE_DIR') or os.path.join(os.environ.get('XDG_CACHE_HOME') or
                                                           os.path.expanduser('~/.cache'), 'hgb')
    d = Path(base, 'derived', name)
    stamp = d / 'code.sha256'
    if d.exists() and (not stamp.exists() or stamp.read_text().strip() != fingerprint):
        shutil.rmtree(d)
    d.mkdir(parents=True, exist_ok=True)
    stamp.write_text(fingerprint + '\n')
    return d


#: A rebuild's study workers are restarted this often: over a few hundred refitted points a
#: worker's memory grows to ~10 GB (the conclusions study, 2 workers: Dask paused both at 80 %
#: of their limit and the study stalled); a restarted worker starts small, and each point is
#: computed alone, so the results do not change.
WORKER_LIFETIME = '15 minutes'


@contextmanager
def restarting_cluster(workers: int | None):
    """A local Dask cluster whose workers restart every :data:`WORKER_LIFETIME` (staggered),
    one BLAS thread each as the study engine's own; yields its scheduler's address."""
    import logging
    import os

    from distributed import LocalCluster

    from .studies import ONE_THREAD
    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR, env=dict(ONE_THREAD),
                      lifetime=WORKER_LIFETIME, lifetime_stagger='2 minutes', lifetime_restart=True) as cluster:
        yield cluster.scheduler_address


def _run_study(study_file: str, name: str, result: str, code: tuple[str, ...], study_json: str | None = None):
    """A rebuild that runs a study file on Dask in its resumable folder (:func:`work_dir`,
    keyed by the fingerprint of ``code``) and copies its results (and study.json) into
    the repository."""
    def rebuild(root: Path, workers: int | None) -> None:
        from .studies import load_study, run_study
        work = work_dir(name, code_fingerprint(module_files(code)))
        with restarting_cluster(workers) as address:
            summary = run_study(load_study(root / study_file), work, workers, address)
        (root / result).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(summary['results'], root / result)
        if study_json:
            shutil.copy(work / 'study.json', root / study_json)
    return rebuild


def _posterior(root: Path, workers: int | None) -> None:
    """hgb-model posterior on the training study (its sequential design and full-model
    check on Dask): its summary.json shipped; the draws and the added points, not shipped,
    kept in the cache folder (:func:`work_dir`)."""
    from .studies import run_posterior
    out = work_dir('posterior', code_fingerprint(module_files(POSTERIOR_CODE)))
    run_posterior(root / TRAINING_DIR, out, workers, None)
    shutil.copy(out / 'summary.json', root / POSTERIOR)


RIG_FIT, RATIOS = f'{DATA}/rig_fit.json', f'{DATA}/rig_threshold_ratios.json'
TRAINING_FILE, TRAINING_DIR = 'docs/study/posterior_training.yaml', 'docs/study/posterior_training'
TRAINING = f'{TRAINING_DIR}/results.parquet'
POSTERIOR = f'{DATA}/posterior_summary.json'
POSTERIOR_CODE = ('hgb_model.studies.posterior', 'hgb_model.studies.posterior_run', 'hgb_model.studies.surrogate',
                  'hgb_model.studies.consistency', 'hgb_model.studies.report', 'hgb_model.studies.verdicts')
CONCLUSIONS_FILE, CONCLUSIONS = 'docs/study/conclusions.yaml', 'docs/study/conclusions.parquet'
#: The registry, in rebuild order (an input before what it feeds).
DERIVED = (
    Derived('rig_fit', RIG_FIT, (BEARING, ROTOR, TABLES), MODEL_CODE, _rig_fit, 3),
    Derived('rig_threshold_ratios', RATIOS, (RIG_FIT, BEARING, ROTOR), STUDY_CODE, _ratios, 6),
    Derived('posterior_training', TRAINING, (TRAINING_FILE, BEARING, ROTOR, TABLES), STUDY_CODE,
            _run_study(TRAINING_FILE, 'posterior_training', TRAINING, STUDY_CODE, f'{TRAINING_DIR}/study.json'), 25),
    Derived('posterior', POSTERIOR, (TRAINING, f'{TRAINING_DIR}/study.json', TABLES), POSTERIOR_CODE, _posterior, 10),
    Derived('conclusions_study', CONCLUSIONS, (CONCLUSIONS_FILE, BEARING, ROTOR, TABLES), STUDY_CODE,
            _run_study(CONCLUSIONS_FILE, 'conclusions_study', CONCLUSIONS, STUDY_CODE), 35),
)


def installed_matches(root: Path) -> list[str]:
    """The shipped data files whose installed copy differs from the repository's (a
    rebuild computes with the installed package: ``make build`` first)."""
    from importlib import resources
    data = resources.files('hgb_model') / 'data'
    return [p for p in (BEARING, ROTOR, TABLES) if (data / Path(p).name).read_bytes() != (root / p).read_bytes()]


def rebuild(root: Path, names=None, workers: int | None = None, force: bool = False, say=print) -> list[str]:
    """Rebuild the stale entries (``names``: those only; ``force``: even if current), in
    registry order (an input rebuilt first); the names rebuilt."""
    selected(names)
    differ = installed_matches(root)
    if differ:
        raise DerivedError(f'the installed hgb_model differs from {", ".join(differ)}: run make build first')
    done = []
    fingerprints: dict = {}
    for e in DERIVED:
        if names and e.name not in names:
            continue
        reasons = stale_reasons(e, root, fingerprints)
        if not reasons and not force:
            continue
        say(f'{e.file}: {"; ".join(reasons) or "forced"}: rebuilding (about {e.minutes:g} min on 2 cores) ...')
        record = make_record(e, root, fingerprints.get(tuple(e.code)))
        t = time.perf_counter()
        e.rebuild(root, workers)
        write_record(e, root, record)
        say(f'  done in {time.perf_counter() - t:.0f} s')
        done.append(e.name)
    return done


def selected(names) -> list[Derived]:
    """The entries named (all for none); DerivedError naming an unknown one."""
    unknown = set(names or ()) - {e.name for e in DERIVED}
    if unknown:
        raise DerivedError(f'unknown derived file(s) {", ".join(sorted(unknown))} '
                           f'(known: {", ".join(e.name for e in DERIVED)})')
    return [e for e in DERIVED if not names or e.name in names]


def find_root(start: Path | None = None) -> Path:
    for d in [Path(start or Path.cwd()).resolve(), *Path(start or Path.cwd()).resolve().parents]:
        if (d / DATA).is_dir():
            return d
    raise DerivedError('not inside the repository (no src/hgb_model/hgb_model/data above the current directory): '
                       'give --root')


# -- hgb-model derived ---------------------------------------------------------------------

def add_commands(sub) -> None:
    d = sub.add_parser('derived', help='the shipped derived files (fits, draws, the study): stale or not; rebuild')
    d.add_argument('action', choices=('check', 'rebuild'))
    d.add_argument('names', nargs='*', metavar='NAME', help=', '.join(e.name for e in DERIVED) + ' (default: all)')
    d.add_argument('--root', metavar='DIR', help='the repository (default: found above the current directory)')
    d.add_argument('--workers', type=int, metavar='N', help='Dask workers of the draws and the study')
    d.add_argument('--force', action='store_true', help='rebuild even a current file')
    d.add_argument('--json', action='store_true')


def cmd_derived(a) -> int:
    root = Path(a.root).resolve() if a.root else find_root()
    entries = selected(a.names)
    if a.action == 'rebuild':
        done = rebuild(root, a.names, a.workers, a.force, say=(lambda s: print(s, file=sys.stderr)))
        stale = check(root, entries)
        if a.json:
            print(json_text({'rebuilt': done, 'stale': stale}, indent=2))
        else:
            print(f'rebuilt: {", ".join(done) or "nothing (all current)"}')
        return 1 if stale else 0
    stale = check(root, entries)
    if a.json:
        print(json_text({'stale': stale, 'files': {e.name: e.file for e in entries}}, indent=2))
    else:
        for e in entries:
            reasons = stale.get(e.name)
            print(f'{e.file}: ' + ('current' if not reasons else f'STALE: {"; ".join(reasons)}; rebuild: {e.command}'))
    return 1 if stale else 0


COMMANDS = {'derived': cmd_derived}
