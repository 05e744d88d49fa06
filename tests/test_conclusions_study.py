"""The conclusions study of docs/fidelity.md, three of the first eight points of the very
study file (docs/study/conclusions.yaml, its Sobol design): the first (a refit the screen
gives up) by the ``study`` command itself, the sixth (a film that cannot carry the rotor)
and the eighth (the first consistent one) by the function each of the study's tasks runs
(``evaluate``).  Each row is what the commands give on files carrying its values (the
refitted clearance and ball bearing included), its ``consistent`` is its chi-square
against the 95 % limit, and the rows are those of the committed table
(docs/study/conclusions.parquet).  (Three points, not all eight: 68 s of computing
against 226 s, and the five left out are rows of the same kinds.)"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hgb_model.cli import main as model_main
from hgb_model.studies import chi_square, limit, read_results

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / 'docs' / 'study' / 'conclusions.yaml'
TABLE = ROOT / 'docs' / 'study' / 'conclusions.parquet'


#: the points of the first eight computed here (the first by the study command, the others by ``evaluate``)
FIRST, OTHERS = 0, (5, 7)


@pytest.fixture(scope='module')
def cut(tmp_path_factory):
    from hgb_model.studies import evaluate, load_study
    d = tmp_path_factory.mktemp('conclusions')
    spec = yaml.safe_load(STUDY.read_text())
    assert spec['design']['sobol'] >= 500 and spec['refit'] == ['clearance', 'ball_stiffness', 'ball_damping']
    seed = spec['design']['seed']
    spec['design'] = {'sobol': 1, 'seed': seed}          # a Sobol sequence's first point is that of any length
    (d / 'cut.yaml').write_text(yaml.safe_dump(spec, sort_keys=False))     # the parameters' order is the design's
    assert model_main(['study', str(d / 'cut.yaml'), '--out', str(d / 'out'), '--workers', '1', '--json']) == 0
    rows = read_results(d / 'out' / 'results.parquet')
    (d / 'eight.yaml').write_text(yaml.safe_dump(dict(spec, design={'sobol': 8, 'seed': seed}), sort_keys=False))
    eight = load_study(d / 'eight.yaml')
    return d, rows + [evaluate(eight, i) for i in OTHERS], spec


def _files(d: Path, row: dict, spec: dict):
    """The shipped bearing and rotor files carrying a row's values and refit."""
    from hgb_model.studies import load_study, row_files
    b, r = row_files(load_study(d / 'cut.yaml'), row)
    fb, fr = d / f'bearing_{row["point"]}.yaml', d / f'rotor_{row["point"]}.yaml'
    fb.write_text(yaml.safe_dump(b))
    fr.write_text(yaml.safe_dump(r))
    return fb, fr, {k: row[k] for k in spec['parameters']}


def test_rows_carry_chi_square_consistency_and_verdicts(cut):
    d, rows, spec = cut
    assert [r['point'] for r in rows] == [FIRST, *OTHERS]
    assert any(r['status'] != 'ok' for r in rows) and any(r['consistent'] for r in rows)
    from hgb_model.studies import read_points
    points = read_points()
    for r in rows:
        if r['status'] != 'ok':
            assert 'BearingError' in r['status'], r['status']      # a film that cannot carry the rotor
            continue
        assert r['consistent'] == (r['chi_square'] <= limit(points, 3))
        if r['consistent']:
            assert not r['screened']
            assert all(isinstance(r[f'conclusion_{c}'], bool) for c in ('i', 'ii', 'iii'))


def test_a_consistent_row_is_what_the_commands_give_on_its_files(cut, capsys):
    """Its chi-square from hgb-model's own prediction on the files, its threshold c from
    hgb-model stability on them."""
    from hgb_model.film import Bearing
    from hgb_model.studies import base_inputs, predict, read_points
    d, rows, spec = cut
    ok = [r for r in rows if r['status'] == 'ok' and r['consistent']]
    assert ok, 'point 7 is consistent'
    r = ok[0]
    fb, fr, point = _files(d, r, spec)
    points = read_points()
    _, rotor, source = base_inputs(fr, None)
    grid = tuple(int(v) for v in spec['grid'].split('x'))
    pred = predict(points, {}, Bearing.from_file(fb), rotor, source, grid, None, 'vertical',
                   measured_mode=point['measured_mode'])
    assert chi_square(points, [q[0] for q in pred], [q[1] for q in pred]) == pytest.approx(r['chi_square'], rel=1e-6)
    code = model_main(['stability', '--bearing', str(fb), '--rotor', str(fr), '--strategy', 'c', '--speeds',
                       spec['speeds'], '--grid', spec['grid'], '--json'])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    thr = out['threshold_speed_rpm']
    assert (math.isnan(r['threshold_c_rpm']) if thr is None else r['threshold_c_rpm'] == pytest.approx(thr, rel=1e-6))


def test_the_rows_are_those_of_the_committed_table(cut):
    """Reproducibility: these rows of the committed 512-point table (computed
    on another run, in another order) are these, to 1e-5: a refitted point is defined to
    its fit's tolerance (the study's xtol and ftol are 1e-3), and round-off (the sparse
    LU's, the order of a solve's operations) moves where the fit stops within it: 1.6e-8
    between two runs of the same code, 1.4e-7 after the equilibrium's Newton step went
    from the bordered LU to its Schur complement.  A threshold is defined to Brent's
    1 rpm: where the scan brackets its crossing differently (it halves its step near zero
    since the table was made) it lands within that."""
    d, rows, spec = cut
    committed = {r['point']: r for r in read_results(TABLE)}
    for r in rows:
        c = committed[r['point']]
        assert c['status'] == r['status']
        for k, v in r.items():
            if k in ('seconds', 'status') or isinstance(v, (str, bool)) or v is None:
                assert k in ('seconds', 'status') or c[k] == v, k
                continue
            near = pytest.approx(v, abs=2.0) if k.startswith('threshold_') else pytest.approx(v, rel=1e-5)
            assert np.isnan(v) == np.isnan(c[k]) and (np.isnan(v) or c[k] == near), k


def _stamped(path: Path, table, digest: str, points: int) -> Path:
    import pyarrow.parquet as pq

    from hgb_model.studies import IDENTITY
    meta = None if digest is None else {IDENTITY[0]: digest.encode(), IDENTITY[1]: str(points).encode()}
    pq.write_table(table.replace_schema_metadata(meta), path)
    return path


def test_verdicts_are_drawn_only_from_the_study_that_made_them(cut, tmp_path, capsys):
    """The committed table carries its study's digest and gives verdicts with it; with the
    1-point cut of the same study, an unstamped copy, a table of 0 rows or a study that
    lacks strategies, verdicts exit 2 naming why (they printed 512-point verdicts, or
    P = nan, with exit 0)."""
    import pyarrow.parquet as pq

    from hgb_model.studies import load_study, results_identity
    d, rows, spec = cut
    study = load_study(STUDY)
    assert results_identity(TABLE) == (study.digest, 512)
    assert results_identity(d / 'out' / 'results.parquet') == (load_study(d / 'cut.yaml').digest, 1)
    assert model_main(['verdicts', str(STUDY), str(TABLE), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['points'] == 512
    table = pq.read_table(TABLE)

    def refused(study_file, results, why):
        assert model_main(['verdicts', str(study_file), str(results)]) == 2
        err = capsys.readouterr().err
        assert why in err and 'Traceback' not in err, err
    refused(d / 'cut.yaml', TABLE, 'the results of another study')
    (tmp_path / 'cut.parquet').write_bytes(TABLE.read_bytes()[:5000])            # a truncated copy
    refused(STUDY, tmp_path / 'cut.parquet', 'not a results file of hgb-model study')
    refused(STUDY, _stamped(tmp_path / 'plain.parquet', table, None, 0), 'carries no study identity')
    refused(STUDY, _stamped(tmp_path / 'empty.parquet', table.slice(0, 0), study.digest, 512), '0 rows')
    lacking = dict(spec, strategies=['a', 'c'])
    (tmp_path / 'ac.yaml').write_text(yaml.safe_dump(lacking, sort_keys=False))
    ac = load_study(tmp_path / 'ac.yaml')
    refused(tmp_path / 'ac.yaml', _stamped(tmp_path / 'ac.parquet', pq.read_table(d / 'out' / 'results.parquet'),
                                           ac.digest, 1), 'lacks b, d, e')
