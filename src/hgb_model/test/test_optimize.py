"""Optimal injection pressures: at 15000 rpm the optimum is at least as damped as the best
of the paper's strategies a-e, and hgb-model modes with those pressures gives the same
least damping factor; the schedule's bands and their hysteresis."""
import json

import numpy as np
import pytest
import yaml

from hgb_core.schedule import pressures_for
from hgb_model.cli import main
from hgb_model.studies import Objective, schedule

ROTOR = 'src/hgb_model/hgb_model/data/rig_rotor.yaml'


@pytest.fixture(autouse=True)
def _root(monkeypatch):
    from pathlib import Path
    monkeypatch.chdir(Path(__file__).resolve().parents[3])


def test_optimum_at_15000_rpm_beats_the_paper_and_is_what_modes_computes(capsys):
    assert main(['optimize', '--speed', '15000', '--orifices', '1,2,3,4', '--max-evaluations', '24', '--json']) == 0
    o = json.loads(capsys.readouterr().out)
    assert set(o) == {'objective', 'speed_rpm', 'pressures', 'value', 'strategies', 'evaluations', 'seconds', 'inputs'}
    assert o['inputs']['command'] == 'optimize' and len(o['inputs']['bearing']['sha256']) == 64
    assert o['objective'] == 'damping' and set(o['strategies']) == set('abcde')
    assert o['value'] >= max(o['strategies'].values())
    assert all(101325.0 - 1e-6 <= p <= 851325.0 + 1e-6 for p in o['pressures'])
    assert main(['modes', ROTOR, '--speed', '15000', '--pressures', ','.join(repr(p) for p in o['pressures']),
                 '--count', '6', '--reduction', '12', '--json']) == 0
    modes = json.loads(capsys.readouterr().out)['modes']
    assert min(m['damping_factor'] for m in modes) == pytest.approx(o['value'], abs=1e-9)


def test_only_actuated_orifices_move(capsys):
    assert main(['optimize', '--speed', '8000', '--orifices', '2,4', '--max-evaluations', '8', '--json']) == 0
    o = json.loads(capsys.readouterr().out)
    assert o['pressures'][0] == 101325.0 and o['pressures'][2] == 101325.0
    assert main(['optimize', '--speed', '8000', '--orifices', '2,7']) == 2
    assert 'orifices' in capsys.readouterr().err


def test_schedule_bands_and_hysteresis(tmp_path, capsys):
    # the bands' rules do not depend on the film's mesh: a coarse one (the optimum's value
    # at the shipped 72x24 is test_optimum_at_15000_rpm_beats_the_paper_and_is_what_modes_computes's)
    obj = Objective(grid=(36, 12))
    sch = schedule(obj, np.array([6000.0, 9000.0, 12000.0]), (2, 4), hysteresis_rpm=300.0, max_evaluations=8)
    bands = sch['bands']
    assert bands[0]['from_rpm'] == 6000.0 and bands[-1]['to_rpm'] == 12000.0
    for b in bands:                     # each band's pressures: actuated orifices only, within the feed's range
        assert b['pressures'][0] == 101325.0 and 101325.0 <= b['pressures'][1] <= 851325.0
        assert b['stable_to_next']      # and stable up to the next grid speed
    # the band in force: up at a band's start, down only 300 rpm below it (no chatter)
    two = {'hysteresis_rpm': 300.0, 'bands': [{'from_rpm': 0.0}, {'from_rpm': 10000.0}]}
    assert pressures_for(two, 9999.0) == 0 and pressures_for(two, 10000.0) == 1
    assert pressures_for(two, 10000.0, current_band=0) == 1        # up: at once
    assert pressures_for(two, 9800.0, current_band=1) == 1         # down: within the hysteresis it stays
    assert pressures_for(two, 9600.0, current_band=1) == 0
    out = tmp_path / 's.yaml'
    assert main(['schedule', '--speeds', '8000:8000:1000', '--grid', '24x8', '--out', str(out), '--json']) == 0
    capsys.readouterr()
    data = yaml.safe_load(out.read_text())['schedule']
    assert data['objective'] == 'damping' and data['bands'][0]['from_rpm'] == 8000.0


def test_schedule_with_a_confidence_reaches_past_the_next_speed_by_the_threshold_factor(tmp_path):
    """--confidence: a band must be stable to the next grid speed (+ its margin) divided by
    the factor that maps a threshold's point value onto its (1 - C) quantile; the factor is
    the smallest of the strategies' quantiles of draw / point."""
    from hgb_model.studies import threshold_factor
    d = tmp_path / 'unc'
    d.mkdir()
    (d / 'uncertainty.json').write_text('{}')              # the mark of an uncertainty run's folder
    (d / 'threshold_ratios.json').write_text(json.dumps(
        {'samples': 20, 'ratios': {'a': sorted([0.80 + 0.02 * k for k in range(20)]),
                                   'b': sorted([0.95 + 0.005 * k for k in range(20)])}}))
    factor, info = threshold_factor(0.95, d)
    assert factor == pytest.approx(0.80) and info['per_strategy']['b'] == pytest.approx(0.95)
    assert threshold_factor(0.90, d)[0] == pytest.approx(0.82)          # the 2nd of 20: the 10 % quantile

    class Spy(Objective):
        asked = []

        def threshold(self, pressures, lo, hi):
            self.asked.append((lo, hi))
            return super().threshold(pressures, lo, hi)
    for f in (1.0, 0.8):
        Spy.asked = []
        schedule(Spy(grid=(24, 8)), np.array([6000.0, 9000.0]), (2, 4), max_evaluations=4, threshold_factor=f)
        assert (6000.0, (9000.0 + 500.0) / f) in Spy.asked, Spy.asked


def test_the_confidence_factor_comes_only_from_an_uncertainty_runs_positive_ratios(tmp_path, capsys):
    """A design study's folder (results.parquet, no uncertainty.json) gave factor 1.0 and
    got a ratios file written into it; ratios <= 0 gave a factor of -2 in the schedule;
    no ratio at all gave 1.0.  Each is refused, naming the file (exit 2 from schedule)."""
    from hgb_model.studies import StudyError, threshold_factor
    study = tmp_path / 'study'
    study.mkdir()
    (study / 'results.parquet').write_bytes(b'PAR1')
    with pytest.raises(StudyError, match='not an hgb-model uncertainty folder'):
        threshold_factor(0.95, study)
    assert not (study / 'threshold_ratios.json').exists()
    unc = tmp_path / 'unc'
    unc.mkdir()
    (unc / 'uncertainty.json').write_text('{}')
    for ratios, why in (({'a': [-2.0, 0.9]}, 'numbers > 0'), ({'a': [float('nan'), 0.9]}, 'numbers > 0'),
                        ({'a': [], 'b': []}, 'no threshold ratio'),
                        ([1, 2], 'not a ratios file')):
        (unc / 'threshold_ratios.json').write_text(json.dumps({'samples': 2, 'ratios': ratios}))
        with pytest.raises(StudyError, match=why):
            threshold_factor(0.95, unc)
    (unc / 'threshold_ratios.json').write_text(json.dumps({'samples': 2, 'ratios': {'a': [-2.0, 0.9]}}))
    assert main(['schedule', '--speeds', '8000:8000:1000', '--grid', '24x8', '--confidence', '0.95',
                 '--uncertainty', str(unc), '--out', str(tmp_path / 's.yaml')]) == 2
    assert 'numbers > 0' in capsys.readouterr().err and not (tmp_path / 's.yaml').exists()
    # a draw stable in range is a ratio of inf (as hgb-model uncertainty writes it): taken, not refused
    (unc / 'threshold_ratios.json').write_text(json.dumps({'samples': 3, 'ratios': {'a': [0.9, 1.0, float('inf')]}}))
    assert threshold_factor(0.5, unc)[0] == pytest.approx(1.0) and threshold_factor(0.9, unc)[0] == 0.9
