"""Running a case: blockMesh, checkMesh, rhoSimpleFoam (optionally decomposed over
MPI processes), with progress from the solver's log and a verdict in run.json.

The OpenFOAM binaries are the Debian package's (``openfoam``, v1912, in /usr/bin);
they need ``WM_PROJECT_DIR`` to find their etc/ files, which :func:`foam_env` sets
when the environment has not.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hgb_core.errors import ModelError

from . import turbulence as tm
from .case import T_LIMITS, CaseError, control_dict, decompose_dict, read_spec
from .cores import MPI_ENV, choose_processes

#: Where the Debian package puts OpenFOAM's etc/ (WM_PROJECT_DIR).
PROJECT_DIRS = ('/usr/share/openfoam', '/usr/lib/openfoam/openfoam1912', '/usr/lib/openfoam')
INSTALL_HINT = 'OpenFOAM is not installed: run `apt-get install openfoam` (Debian package, v1912), or `make setup` as root'
_RESIDUAL = re.compile(r'Solving for (\w+), Initial residual = ([-+0-9.eE]+)')
_CONVERGED = re.compile(r'SIMPLE solution converged in (\d+) iterations')


class RunError(ModelError, RuntimeError):
    """A tool that failed or is missing; the message names it and its log."""


def foam_env() -> dict:
    env = dict(os.environ)
    if not env.get('WM_PROJECT_DIR'):
        for d in PROJECT_DIRS:
            if Path(d, 'etc', 'controlDict').exists():
                env['WM_PROJECT_DIR'] = d
                break
    return env


def available() -> bool:
    return all(shutil.which(t) for t in ('blockMesh', 'rhoSimpleFoam')) and 'WM_PROJECT_DIR' in foam_env()


def _tool(case: Path, args: list[str], log: str, env: dict) -> None:
    with open(case / log, 'w') as out:
        rc = subprocess.call(args + ['-case', str(case)], stdout=out, stderr=subprocess.STDOUT, env=env)
    if rc != 0:
        tail = (case / log).read_text().strip().splitlines()[-12:]
        msg = next((ln.strip() for ln in tail if ln.strip() and not ln.startswith('#')), '')
        raise RunError(f'{args[0]} failed (exit {rc}): {msg}; see {case / log}')


@dataclass
class RunResult:
    """What a run did: converged (the residual targets were met before the cap),
    iterations, wall time (s), the last initial residuals, the mesh check's
    findings, the temperature range of the result (K) and whether it stayed
    inside the limiter's bounds."""

    converged: bool
    iterations: int
    seconds: float
    residuals: dict
    cells: int
    processes: int
    mesh_warnings: list = field(default_factory=list)
    temperature_range: tuple = (float('nan'), float('nan'))
    temperature_limited: bool = False
    failed: str = ''
    force_change: float = float('nan')
    turbulence: str = 'laminar'
    #: each turbulence field's internal range [min, max] and whether all of them are
    #: finite and positive (a RAS solution with k or epsilon <= 0 is not one)
    turbulence_range: dict = field(default_factory=dict)
    turbulence_bounded: bool = True
    #: y+ of the first cells per wall patch, {patch: [min, mean, max]} (RAS runs)
    y_plus: dict = field(default_factory=dict)
    #: nu_t / nu in the film, at the curtain and in the bore, {region: {max, mean}}
    #: (RAS runs; turbulence.gap_eddy_viscosity)
    eddy_viscosity_ratio: dict = field(default_factory=dict)
    #: the MPI processes asked for, and why the run used fewer ('' when it did not)
    processes_asked: int = 1
    processes_note: str = ''

    # force_change: relative change of the journal force over the last tenth of the
    # iterations (a run stopped at the cap can still be stationary in what it reports)

    def to_dict(self) -> dict:
        d = asdict(self)
        d['temperature_range'] = [_finite(t) for t in self.temperature_range]
        d['force_change'] = _finite(self.force_change)
        return d


def _finite(x):
    """JSON has no NaN: a quantity the run could not produce is null."""
    return float(x) if np.isfinite(x) else None


def check_mesh(case: Path, env: dict) -> list[str]:
    """Run checkMesh; its findings (lines starting ``***``).  High aspect ratio is
    expected (a 24 µm film under 0.1-2 mm cells) and reported, not fatal."""
    _tool(case, ['checkMesh'], 'log.checkMesh', env)
    text = (case / 'log.checkMesh').read_text()
    found = [ln.strip().lstrip('*').strip() for ln in text.splitlines() if ln.strip().startswith('***')]
    fatal = [f for f in found if 'aspect ratio' not in f.lower()]
    if fatal:
        raise RunError(f'checkMesh: {fatal[0]}; see {case / "log.checkMesh"}')
    return found


def _latest_time(case: Path) -> Path | None:
    times = [p for p in case.iterdir() if p.is_dir() and re.fullmatch(r'\d+(\.\d+)?', p.name) and p.name != '0']
    return max(times, key=lambda p: float(p.name)) if times else None


def internal_field(path: Path) -> np.ndarray:
    """A volScalarField's internal values (uniform fields: one value)."""
    text = path.read_text()
    m = re.search(r'internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\((.*?)\)\s*;', text, re.S)
    if m:
        return np.array(m.group(2).split(), float)
    m = re.search(r'internalField\s+uniform\s+([-+0-9.eE]+)\s*;', text)
    if m:
        return np.array([float(m.group(1))])
    raise RunError(f'{path}: no internalField')


def run_case(case: str | Path, processes: int = 1, max_iterations: int = 20000, progress=None,  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
             exact_processes: bool = False, notice=None) -> RunResult:
    """Mesh and solve the case in ``case``; ``progress(iteration, residuals)`` is
    called every iteration.  Writes ``run.json``.  More than one process: fewer where the
    case is small or the machine busy (:func:`.cores.choose_processes`, said in
    ``processes_note``, and to ``notice(text)`` before the run) unless ``exact_processes``."""
    case = Path(case)
    spec = read_spec(case)
    if not (isinstance(max_iterations, int) and 1 <= max_iterations <= 10_000_000):
        raise CaseError(f'--max-iterations must be a positive integer, got {max_iterations!r}')
    if not (isinstance(processes, int) and 1 <= processes <= 256):
        raise CaseError(f'--processes must be 1..256, got {processes!r}')
    env = foam_env()
    if not available():
        raise RunError(INSTALL_HINT)
    t0 = time.perf_counter()
    asked, note = processes, ''
    if processes > 1 and not exact_processes:
        processes, note = choose_processes(processes, spec.counts.cells)
        if note and notice is not None:
            notice(note)
    for old in [p for p in case.iterdir() if p.is_dir() and (re.fullmatch(r'\d+(\.\d+)?', p.name) and p.name != '0'
                                                            or p.name.startswith('processor')
                                                            or p.name == 'postProcessing')]:
        shutil.rmtree(old)
    (case / 'system' / 'controlDict').write_text(control_dict(max_iterations, spec.outlet_pressure))
    _tool(case, ['blockMesh'], 'log.blockMesh', env)
    warnings = check_mesh(case, env)
    solver = ['rhoSimpleFoam']
    if processes > 1:
        (case / 'system' / 'decomposeParDict').write_text(decompose_dict(processes))
        _tool(case, ['decomposePar', '-force'], 'log.decomposePar', env)
        mpi = ['mpirun', '-np', str(processes)]
        if hasattr(os, 'geteuid') and os.geteuid() == 0:
            mpi.append('--allow-run-as-root')
        solver = mpi + ['--oversubscribe', 'rhoSimpleFoam', '-parallel']
        for k, v in MPI_ENV.items():
            env.setdefault(k, v)
    turbulent = spec.turbulence != 'laminar'
    first = min(LAMINAR_START, max_iterations) if turbulent else max_iterations
    if turbulent:
        # the RAS model started from a laminar flow: from the cold start (gas at rest,
        # 100 kPa against the inlet's 800) the first SIMPLE corrections overshoot by
        # orders of magnitude, which the laminar case rides out (the temperature limiter)
        # and the turbulence equations do not (k, epsilon unbounded within 10 iterations)
        _turbulence_properties(case, 'laminar')
        (case / 'system' / 'controlDict').write_text(control_dict(first, spec.outlet_pressure))
    iterations, residuals, converged, rc = _solve(solver, case, env, progress, 'w')
    if turbulent and rc == 0 and first < max_iterations:
        if processes > 1:
            _tool(case, ['reconstructPar', '-latestTime'], 'log.reconstructPar', env)
        latest = _latest_time(case)
        for name in ['nut', 'alphat'] + tm.variables(spec.turbulence):
            shutil.copy(case / '0' / name, latest / name)
        _turbulence_properties(case, spec.turbulence)
        (case / 'system' / 'controlDict').write_text(control_dict(max_iterations, spec.outlet_pressure))
        if processes > 1:
            _tool(case, ['decomposePar', '-force', '-latestTime'], 'log.decomposePar2', env)
        iterations, residuals, converged, rc = _solve(solver, case, env, progress, 'a')
    failed = ''
    if rc != 0:
        lines = (case / 'log.rhoSimpleFoam').read_text().splitlines()
        i = next((k for k, ln in enumerate(lines) if 'FATAL' in ln), None)
        failed = (lines[i + 1].strip() if i is not None and i + 1 < len(lines) else '') or f'rhoSimpleFoam exited {rc}'
        converged = False
    if processes > 1 and rc == 0:
        _tool(case, ['reconstructPar', '-latestTime'], 'log.reconstructPar', env)
    t_range, limited = (float('nan'), float('nan')), False
    latest = _latest_time(case)
    if latest is not None and (latest / 'T').exists():
        T = internal_field(latest / 'T')
        t_range = (float(T.min()), float(T.max()))
        lo, hi = T_LIMITS
        limited = bool(T.min() <= lo * 1.001 or T.max() >= hi * 0.999)
        converged = converged and not limited
    t_fields, bounded = {}, True
    for v in tm.variables(spec.turbulence):
        if latest is not None and (latest / v).exists():
            x = internal_field(latest / v)
            t_fields[v] = [float(x.min()), float(x.max())]
            if v in tm.bounded_variables(spec.turbulence):
                bounded = bounded and bool(np.all(np.isfinite(x)) and x.min() > 0)
        else:
            bounded = False
    converged = converged and bounded
    y_plus = _y_plus(case, env) if turbulent and rc == 0 else {}
    eddy = _eddy_viscosity(case, latest, spec, env) if turbulent and rc == 0 and latest is not None else {}
    result = RunResult(force_change=force_change(case), converged=converged, iterations=iterations, seconds=time.perf_counter() - t0,
                       residuals=residuals, cells=spec.counts.cells, processes=processes, mesh_warnings=warnings,
                       temperature_range=t_range, temperature_limited=limited, failed=failed,
                       turbulence=spec.turbulence, turbulence_range=t_fields, turbulence_bounded=bounded,
                       y_plus=y_plus, eddy_viscosity_ratio=eddy, processes_asked=asked, processes_note=note)
    (case / 'run.json').write_text(json.dumps(result.to_dict(), indent=2) + '\n')
    return result


_YPLUS = re.compile(r'patch (\w+) y\+ : min = ([-+0-9.eE]+), max = ([-+0-9.eE]+), average = ([-+0-9.eE]+)')


def _y_plus(case: Path, env: dict) -> dict:
    """y+ per wall patch of the latest time (OpenFOAM's yPlus function object); empty
    if it cannot be had (log.yPlus says why): a diagnostic, not a reason to fail a run."""
    try:
        _tool(case, ['rhoSimpleFoam', '-postProcess', '-func', 'yPlus', '-latestTime'], 'log.yPlus', env)
    except RunError:
        return {}
    return {m.group(1): [float(m.group(2)), float(m.group(4)), float(m.group(3))]
            for m in _YPLUS.finditer((case / 'log.yPlus').read_text())}


def _eddy_viscosity(case: Path, latest: Path, spec, env: dict) -> dict:
    """nu_t / nu per region of the latest time (:func:`turbulence.gap_eddy_viscosity`),
    from OpenFOAM's cell centres and volumes; empty if they cannot be had (a
    diagnostic, as y+)."""
    try:
        for func in ('writeCellCentres', 'writeCellVolumes'):
            _tool(case, ['postProcess', '-func', func, '-latestTime'], f'log.{func}', env)
        f = {n: internal_field(latest / n) for n in ('nut', 'rho', 'Cx', 'Cy', 'Cz', 'V')}
    except (RunError, OSError):
        return {}
    return tm.gap_eddy_viscosity(f['nut'], f['rho'], spec.viscosity, f['Cy'], np.hypot(f['Cx'], f['Cz']), f['V'],
                                 spec.film_thickness, spec.orifice_diameter / 2)


#: Iterations of laminar flow a RAS run starts from (see run_case).
LAMINAR_START = 1500


def _turbulence_properties(case: Path, model: str) -> None:
    from .foam import dictionary
    (case / 'constant' / 'turbulenceProperties').write_text(
        dictionary('turbulenceProperties', 'constant', tm.properties(model)))


def _solve(solver: list, case: Path, env: dict, progress, mode: str):
    """Run the solver to its controlDict's end (from the latest time), the log
    appended with ``mode`` 'a'; returns (iteration, last residuals, converged, exit code)."""
    iterations, residuals, converged = 0, {}, False
    with open(case / 'log.rhoSimpleFoam', mode) as log:
        proc = subprocess.Popen(solver + ['-case', str(case)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                env=env, text=True, bufsize=1)
        for line in proc.stdout:
            log.write(line)
            if line.startswith('Time = '):
                if iterations and progress:
                    progress(iterations, residuals)
                iterations = int(float(line.split()[2]))
                residuals = {}
            elif (m := _RESIDUAL.search(line)) and m.group(1) not in residuals:
                residuals[m.group(1)] = float(m.group(2))
            elif _CONVERGED.search(line):
                converged = True
        rc = proc.wait()
    return iterations, residuals, converged, rc


def function_object_rows(case: Path, name: str, file: str) -> list[list[float]]:
    """The rows a function object wrote over the whole run: one file per start time
    (``postProcessing/NAME/START/FILE``; a RAS run restarts from its laminar start),
    concatenated in time order."""
    base = case / 'postProcessing' / name
    starts = sorted((d for d in base.iterdir() if d.is_dir() and re.fullmatch(r'\d+(\.\d+)?', d.name)),
                    key=lambda d: float(d.name)) if base.exists() else []
    rows = []
    for d in starts:
        if (d / file).exists():
            rows += [[float(x) for x in re.findall(r'[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?', ln)]
                     for ln in (d / file).read_text().splitlines() if ln.strip() and not ln.startswith('#')]
    return rows


def force_change(case: Path) -> float:
    """|F(N) - F(0.9 N)| / |F(N)| of the journal's radial force over the run's N iterations."""
    rows = function_object_rows(case, 'journalForce', 'force.dat')
    fy = np.array([r[2] for r in rows])
    if fy.size < 10 or fy[-1] == 0:
        return float('nan')
    return float(abs(fy[-1] - fy[int(0.9 * (fy.size - 1))]) / abs(fy[-1]))


def read_run(case: str | Path) -> dict:
    path = Path(case) / 'run.json'
    if not path.exists():
        raise CaseError(f'{case} has not been run: `hgb-cfd run {case}` first')
    return json.loads(path.read_text())
