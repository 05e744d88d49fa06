"""Bounded input and early checks of the model's tools: a YAML alias bomb, a huge
file, a rotor of thousands of elements, a table with an impossible speed, a CFD case
at 1e300 Pa, an unwritable output, a record of no samples: each is refused at once
with one line and exit code 2, before any computation; calibrate refuses a fit
with fewer residuals than parameters, and damping factors given as percentages."""

import pytest

from hgb_model.cli import main as model_main
from hgb_model.film import Bearing, BearingError
from hgb_model.rotor import Rotor, RotorError
from hgb_model.studies import calibrate, read_points
from hgb_model.twin.cli import main as twin_main

BOMB = '''a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]
b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
radius: *f
'''


@pytest.fixture
def quick(monkeypatch):
    """Refused at once, held structurally (no clock: the machine may be loaded): the
    model's work never starts, neither a Reynolds film, nor the FE rotor's matrices, nor
    the twin's model."""
    from hgb_model.film import Reynolds
    from hgb_model.twin import TwinModel

    def reached(what):
        def fail(*args, **kwargs):
            raise AssertionError(f'refused, but only after the {what} was reached')
        return fail
    monkeypatch.setattr(Reynolds, '__init__', reached('Reynolds solver'))
    monkeypatch.setattr(Rotor, 'matrices', reached('FE rotor assembly'))
    monkeypatch.setattr(TwinModel, '__init__', reached('twin model'))
    yield


def test_a_yaml_bomb_is_refused_in_the_bearing_and_the_rotor_file(tmp_path, quick):
    p = tmp_path / 'bomb.yaml'
    p.write_text(BOMB)
    with pytest.raises(BearingError, match='alias'):
        Bearing.from_file(p)
    with pytest.raises(RotorError, match='alias'):
        Rotor.from_file(p)


def test_a_huge_file_and_thousands_of_orifices_or_elements_are_refused(tmp_path, quick, capsys):
    big = tmp_path / 'big.yaml'
    big.write_text('orifices:\n' + '  - {angle_deg: 0, axial_position: 0.02, diameter: 0.002}\n' * 30000)
    with pytest.raises(BearingError, match='more than the limit'):
        Bearing.from_file(big)
    from importlib import resources

    import yaml
    shipped = yaml.safe_load(resources.files('hgb_model').joinpath('data/rig_bearing.yaml').read_text())
    many = tmp_path / 'many.yaml'
    many.write_text(yaml.safe_dump({**shipped, 'orifices': [dict(shipped['orifices'][0]) for _ in range(2000)]}))
    with pytest.raises(BearingError, match='2000 orifices, more than the limit'):
        Bearing.from_file(many)
    rotor = tmp_path / 'rotor.yaml'
    rotor.write_text('material: {E: 2.1e11, G: 8.1e10, rho: 7800}\nshaft:\n'
                     + '  - {length: 0.01, outer_diameter: 0.02}\n' * 2000)
    assert model_main(['modes', '--rotor', str(rotor), '--speed', '0']) == 2
    assert '2000 shaft entries, more than the limit' in capsys.readouterr().err


def test_an_error_quotes_a_short_prefix_of_a_nested_value(tmp_path):
    p = tmp_path / 'b.yaml'
    p.write_text('radius: [' + ', '.join(['[1, 2, 3]'] * 500) + ']\n')
    with pytest.raises(BearingError) as exc:
        Bearing.from_file(p)
    assert len(str(exc.value)) < 200


def test_measured_points_are_bounded(tmp_path):
    t = tmp_path / 't.csv'
    t.write_text('pressure_pa,speed_rpm,frequency_hz,damping_factor\n400000,1e9,110,0.05\n')
    with pytest.raises(BearingError, match='speed_rpm 1e\\+09 is outside'):
        read_points(t)
    t.write_text('pressure_pa,speed_rpm,frequency_hz,damping_factor\n400000,4000,110,12\n')
    with pytest.raises(BearingError, match='not a percentage'):
        read_points(t)


def test_calibrate_refuses_fewer_residuals_than_parameters(tmp_path, quick):
    pts = [{'pressure_pa': 400e3, 'speed_rpm': 2000.0, 'frequency_hz': 112.0, 'damping_factor': 0.05},
           {'pressure_pa': 800.5e3, 'speed_rpm': 2000.0, 'frequency_hz': 137.0, 'damping_factor': 0.02}]
    with pytest.raises(BearingError, match='4 residuals for 4 parameters'):
        calibrate(pts, ['clearance', 'throttle_area', 'ball_stiffness', 'ball_damping'])


def test_outputs_are_checked_before_the_work(tmp_path, capsys, quick):
    assert model_main(['schedule', '--speeds', '5000:20000:2500', '--out', '/proc/x.yaml']) == 2
    assert '--out /proc/x.yaml: cannot write there' in capsys.readouterr().err
    assert model_main(['calibrate', '--write', '/proc/x']) == 2
    assert '--write /proc/x: cannot write there' in capsys.readouterr().err


def test_a_twin_record_of_no_samples_is_refused(tmp_path, capsys, quick):
    assert twin_main(['--ramp', '8000:8500:1e12', '--out', str(tmp_path / 'x.csv')]) == 2
    assert 'faster than the twin' in capsys.readouterr().err
    assert twin_main(['--speed', '4000', '--duration', '0.001', '--fs', '1000', '--out', str(tmp_path / 'y.csv')]) == 2
    assert 'shorter than' in capsys.readouterr().err
    assert not (tmp_path / 'x.csv').exists() and not (tmp_path / 'y.csv').exists()


def test_a_cfd_case_is_bounded_and_never_over_old_results(tmp_path, capsys):
    from hgb_model.cfd import cli
    assert cli.main(['case', '--pressure', '1e300', '--out', str(tmp_path / 'c')]) == 2
    assert 'above' in capsys.readouterr().err and not (tmp_path / 'c').exists()
    assert cli.main(['case', '--pressure', '800.5e3', '--out', str(tmp_path / 'c')]) == 0
    (tmp_path / 'c' / 'run.json').write_text('{"converged": true}')      # results of a run
    (tmp_path / 'c' / 'postProcessing').mkdir()
    capsys.readouterr()
    assert cli.main(['case', '--pressure', '400e3', '--out', str(tmp_path / 'c')]) == 2
    assert '--force' in capsys.readouterr().err
    assert cli.main(['case', '--pressure', '400e3', '--out', str(tmp_path / 'c'), '--force']) == 0
    assert not (tmp_path / 'c' / 'run.json').exists() and not (tmp_path / 'c' / 'postProcessing').exists()
    assert '400000' in (tmp_path / 'c' / 'case.json').read_text()
