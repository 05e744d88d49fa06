"""``hgb-model study`` on Dask: a 2x2 study equals ``hgb-model stability --bearing
FILE`` at each point (FILE: the shipped bearing file carrying that point's values);
a running cluster (``dask scheduler`` and two ``dask worker`` processes) gives the
same rows as the embedded LocalCluster; a study killed mid-run and restarted
computes only its missing points; bad study files are refused in one line."""
import json
import os
import signal
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml

from hgb_model.cli import main as model_main
from hgb_model.studies import StudyError, design_points, load_study, read_results

GRID = '24x8'
SPEEDS = '2000:40000:250'
STUDY = f'''grid: {GRID}
design: grid
parameters:
  orifices.pocket_volume: {{values: [1.0e-9, 3.0e-9]}}
  orifices.throttle_area: {{values: [5.0e-8, 7.0e-8]}}
strategies: [b, d]
speeds: {SPEEDS}
'''


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def run(capsys, *argv) -> dict:
    code = model_main(list(argv))
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


@pytest.fixture(scope='module')
def two_by_two(tmp_path_factory):
    d = tmp_path_factory.mktemp('study')
    study = write(d / 'study.yaml', STUDY)
    code = model_main(['study', str(study), '--out', str(d / 'local'), '--workers', '2', '--json'])
    assert code == 0
    return d, read_results(d / 'local' / 'results.parquet')


def test_a_2x2_study_is_what_hgb_model_stability_gives_on_the_points_files(two_by_two, capsys):
    d, rows = two_by_two
    assert len(rows) == 4 and all(r['status'] == 'ok' for r in rows)
    shipped = yaml.safe_load(resources.files('hgb_model').joinpath('data/rig_bearing.yaml').read_text())
    for r in rows:
        b = dict(shipped, orifices=[dict(o, pocket_volume=r['orifices.pocket_volume'],
                                         throttle_area=r['orifices.throttle_area']) for o in shipped['orifices']])
        f = write(d / f'bearing_{r["point"]}.yaml', yaml.safe_dump(b))
        for s in ('b', 'd'):
            o = run(capsys, 'stability', '--bearing', str(f), '--strategy', s, '--speeds', SPEEDS, '--grid', GRID,
                    '--json')
            thr = o['threshold_speed_rpm']
            got = r[f'threshold_{s}_rpm']
            if thr is None:
                assert np.isnan(got), (r, s)
            else:
                assert got == pytest.approx(thr, rel=1e-6), (r, s)


def dask_cli(name: str) -> str:
    return str(Path(sys.executable).with_name('dask'))


def test_a_running_cluster_gives_the_same_rows(two_by_two, tmp_path):
    d, local = two_by_two
    sched_file = tmp_path / 'scheduler.json'
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1', MKL_NUM_THREADS='1')
    procs = [subprocess.Popen([dask_cli('dask'), 'scheduler', '--host', '127.0.0.1', '--port', '0',
                               '--no-dashboard', '--scheduler-file', str(sched_file)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        end = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < end:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())['address']
        assert address.startswith('tcp://127.0.0.1:')                   # loopback only
        for _ in range(2):
            procs.append(subprocess.Popen([dask_cli('dask'), 'worker', address, '--nthreads', '1', '--no-dashboard',
                                           '--host', '127.0.0.1'], env=env, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client
        with Client(address, timeout='60s') as c:          # both workers in (under load they join late)
            c.wait_for_workers(2, timeout=120)
        code = subprocess.run([sys.executable, '-m', 'hgb_model.cli', 'study', str(d / 'study.yaml'), '--out',
                               str(tmp_path / 'remote'), '--scheduler', address, '--json'], capture_output=True,
                              text=True, timeout=300)
        assert code.returncode == 0, code.stderr
        summary = json.loads(code.stdout)
        assert summary['workers'] == 2 and summary['done'] == 4
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            p.wait(timeout=20)
    remote = read_results(tmp_path / 'remote' / 'results.parquet')
    for a, b in zip(local, remote):
        for k, v in a.items():
            if k == 'seconds':
                continue
            if isinstance(v, float) and np.isnan(v):
                assert np.isnan(b[k]), k
            elif isinstance(v, float):
                assert b[k] == pytest.approx(v, rel=1e-9, abs=0.0), k
            else:
                assert b[k] == v, k


def test_a_killed_study_restarted_computes_only_the_missing_points(tmp_path):
    study = write(tmp_path / 's.yaml', f'''grid: {GRID}
parameters:
  orifices.pocket_volume: {{range: [1.0e-9, 3.0e-9], n: 6}}
strategies: [b]
speeds: {SPEEDS}
''')
    out = tmp_path / 'out'
    cmd = [sys.executable, '-m', 'hgb_model.cli', 'study', str(study), '--out', str(out), '--workers', '1', '--json']
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    end = time.monotonic() + 240
    parts = out / 'parts'
    while time.monotonic() < end and len(list(parts.glob('*.parquet'))) < 2:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)                      # the study and its cluster, at once
    proc.wait(timeout=20)
    before = {p.name: p.stat().st_mtime_ns for p in parts.glob('*.parquet')}
    assert 2 <= len(before) < 6
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert summary['skipped'] == len(before) and summary['done'] == 6 - len(before) and summary['points'] == 6
    for name, mtime in before.items():                          # none computed twice
        assert (parts / name).stat().st_mtime_ns == mtime
    rows = read_results(out / 'results.parquet')
    assert [r['point'] for r in rows] == list(range(6)) and all(r['status'] == 'ok' for r in rows)


@pytest.mark.parametrize('text, message', [
    ('parameters: {clearance: {values: [2.0e-5]}}\ncolour: red\n', "unknown key"),
    ('parameters: {clearance: {range: [3.0e-5, 2.0e-5], n: 3}}\n', 'empty range'),
    ('parameters: {clearance: {range: [2.0e-5, 3.0e-5], n: 0}}\n', 'n must be an integer >= 1'),
    ('parameters: {clearance: {values: [-1.0]}}\n', 'clearance = -1'),
    ('parameters: {orifices.9.pocket_volume: {values: [1.0e-9]}}\n', 'the bearing has orifices 1..4'),
    ('parameters: {spin: {values: [1.0]}}\n', 'unknown parameter spin'),
    ('parameters: {clearance: {values: [2.0e-5]}}\nstrategies: [z]\n', 'strategies must be'),
])
def test_bad_study_files_are_refused_in_one_line(tmp_path, capsys, text, message):
    f = write(tmp_path / 'bad.yaml', text)
    with pytest.raises(StudyError, match=message):
        load_study(f)
    assert model_main(['study', str(f), '--out', str(tmp_path / 'o')]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and message.split()[0] in err[0]
    assert not (tmp_path / 'o' / 'parts').exists()              # refused before any work


def test_lhs_and_sobol_designs_fill_their_ranges_reproducibly():
    params = {'clearance': {'range': [2.0e-5, 3.0e-5]}, 'orifices.throttle_area': {'range': [3e-8, 1e-7], 'log': True}}
    for design in ({'lhs': 64, 'seed': 1}, {'sobol': 64, 'seed': 1}):
        a, b = design_points(params, design), design_points(params, design)
        assert a == b and len(a) == 64
        c = np.array([p['clearance'] for p in a])
        t = np.array([p['orifices.throttle_area'] for p in a])
        assert 2.0e-5 <= c.min() and c.max() <= 3.0e-5 and 3e-8 <= t.min() and t.max() <= 1e-7
        # a Latin hypercube has one point in each of the 64 strata of each parameter
        if 'lhs' in design:
            assert len(set(np.floor((c - 2.0e-5) / 1e-5 * 64).astype(int))) == 64
            assert len(set(np.floor(np.log(t / 3e-8) / np.log(1e-7 / 3e-8) * 64).astype(int))) == 64
    assert design_points(params, {'lhs': 8, 'seed': 2}) != design_points(params, {'lhs': 8, 'seed': 1})
