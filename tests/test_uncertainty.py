"""``hgb-model uncertainty``: the calibration's distribution carried into thresholds
a-e.  A zero-width distribution collapses every interval onto the point estimate
(each sample is the point: the thresholds of ``hgb-model stability`` on the
calibration's files); with a narrow one the point lies within [p05, p95]; the
samples keep the fit's correlation and the physical bounds; the JSON contract."""
import json
import shutil
from importlib import resources

import numpy as np
import pytest
import yaml

from hgb_model.cli import main as model_main
from hgb_model.studies import parameter_samples as samples

GRID = '24x8'


def calibration(tmp_path, std_rel: dict, corr=None):
    """A calibration folder on the shipped files: clearance and ball stiffness at their
    shipped values with the given relative 1-sigma."""
    d = tmp_path / 'cal'
    d.mkdir()
    data = resources.files('hgb_model').joinpath('data')
    shutil.copy(str(data / 'rig_bearing.yaml'), d / 'bearing.yaml')
    shutil.copy(str(data / 'rig_rotor.yaml'), d / 'rotor.yaml')
    b = yaml.safe_load((d / 'bearing.yaml').read_text())
    r = yaml.safe_load((d / 'rotor.yaml').read_text())
    ball = next(x for x in r['bearings'] if x.get('type') != 'gas')['kxx']
    values = {'clearance': b['clearance'], 'ball_stiffness': ball}
    fit = {'parameters': {k: {'fitted': v, 'std': v * std_rel[k], 'unit': '', 'description': ''}
                          for k, v in values.items()},
           'correlation': {'names': list(values), 'matrix': (corr or np.eye(2)).tolist()
                           if not isinstance(corr, list) else corr}}
    (d / 'fit.json').write_text(json.dumps(fit))
    return d, fit


def run(capsys, *argv):
    code = model_main(list(argv))
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_a_zero_width_distribution_collapses_onto_the_point(tmp_path, capsys):
    d, _ = calibration(tmp_path, {'clearance': 0.0, 'ball_stiffness': 0.0})
    o = run(capsys, 'uncertainty', '--samples', '3', '--calibration', str(d), '--grid', GRID, '--workers', '2',
            '--out', str(tmp_path / 'u'), '--json')
    assert set(o) == {'samples', 'thresholds', 'conclusions', 'sensitivity', 'inputs', 'warnings'} and o['samples'] == 3
    assert o['inputs']['command'] == 'uncertainty' and o['inputs']['samples'] == 3
    for s, q in o['thresholds'].items():
        assert q['p05'] == q['p50'] == q['p95'] == q['point'], (s, q)
    # three draws: every probability 0 or 1, with its Wilson interval (3 of 3: 0.44-1), and said to be a small sample
    for _c, v in o['conclusions'].items():
        assert v['p'] in (0.0, 1.0) and v['n'] == 3 and v['small_sample'] is True
        assert v['interval_95'] == pytest.approx([0.0, 0.5615] if v['p'] == 0 else [0.4385, 1.0], abs=1e-3)
    assert len(o['warnings']) == 3 and all('a small sample' in w for w in o['warnings'])
    # the point is what hgb-model stability gives on the calibration's files, to Brent's 1 rpm
    # (their films' tables differ, so their scans bracket the crossing apart)
    st = run(capsys, 'stability', '--bearing', str(d / 'bearing.yaml'), '--rotor', str(d / 'rotor.yaml'),
             '--strategy', 'a', '--grid', GRID, '--json')
    assert o['thresholds']['a']['point'] == pytest.approx(st['threshold_speed_rpm'], abs=2.0)


def test_with_a_narrow_distribution_the_point_lies_in_its_interval(tmp_path, capsys):
    d, _ = calibration(tmp_path, {'clearance': 0.02, 'ball_stiffness': 0.05})
    o = run(capsys, 'uncertainty', '--samples', '8', '--seed', '3', '--calibration', str(d), '--grid', GRID,
            '--workers', '2', '--out', str(tmp_path / 'u'), '--json')
    for s, q in o['thresholds'].items():
        if q['point'] is None:
            continue
        lo, hi = q['p05'], q['p95'] if q['p95'] is not None else np.inf
        assert lo <= q['point'] <= hi, (s, q)
        assert lo < hi, (s, q)                                # a real interval, not a collapsed one
    assert (tmp_path / 'u' / 'uncertainty.json').exists()


def test_samples_follow_the_fits_covariance_within_the_physical_bounds():
    fit = {'parameters': {'clearance': {'fitted': 2.4e-5, 'std': 0.1 * 2.4e-5},
                          'ball_stiffness': {'fitted': 3e6, 'std': 0.2 * 3e6}},
           'correlation': {'names': ['clearance', 'ball_stiffness'], 'matrix': [[1.0, 0.8], [0.8, 1.0]]}}
    pts = samples(fit, 4000, seed=1)
    assert pts[0] == {'clearance': 2.4e-5, 'ball_stiffness': 3e6}            # the point estimate first
    x = np.log([[p['clearance'], p['ball_stiffness']] for p in pts[1:]])
    assert np.std(x, axis=0) == pytest.approx([0.1, 0.2], rel=0.05)
    assert np.corrcoef(x.T)[0, 1] == pytest.approx(0.8, abs=0.03)
    narrow = {'parameters': {'clearance': {'fitted': 6e-6, 'std': 6e-6}}, 'correlation': {'matrix': [[1.0]]}}
    assert min(p['clearance'] for p in samples(narrow, 200, seed=2)) >= 5e-6       # PHYSICAL's lower bound
