"""Every tool's contract under bad input: one line on stderr naming the problem, exit
code 2, never a traceback.  The cases are those a hostile user found, and the classes
they stand for; the parsers of numbers, ranges, bands and grids are then checked
with hypothesis over any text."""
import os
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import INSTALL

from hgb_bringup.graph import main as graph_main
from hgb_bringup.graph import ros_env
from hgb_core.cli_common import UsageError, finite
from hgb_identification.cli import band
from hgb_identification.cli import main as identify_main
from hgb_model.cli import main as model_main
from hgb_model.film import MAX_GRID_CELLS, MAX_SPEEDS, BearingError, numbers, parse_grid, speed_range

ROTOR = 'src/hgb_model/hgb_model/data/rig_rotor.yaml'


def one_line_exit_2(capsys, main, argv, message):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, (argv, err)
    assert len(err.splitlines()) == 1 and 'Traceback' not in err, err
    assert message in err, err


def write(tmp_path, name, content: bytes):
    p = tmp_path / name
    p.write_bytes(content)
    return str(p)


IDENTIFY_CASES = [
    ('header.csv', b't,x,y\n', [], 'no data rows'),
    ('one_col.csv', b't,x,y\n0\n1\n2\n', [], 'malformed rows'),
    ('latin1.csv', 't,x,y\n0,1,\xe9\n'.encode('latin-1'), [], 'not a UTF-8'),
    ('corrupt.npz', b'PK\x03\x04 this is no zip', [], 'not a readable .npz'),
    ('ok.csv', None, ['--speed', 'nan'], "--speed 'nan' is not a finite"),
    ('ok.csv', None, ['--fs', 'inf'], "--fs 'inf' is not a finite"),
    ('ok.csv', None, ['--band', '300:100'], 'need finite 0 < LO < HI'),
    ('ok.csv', None, ['--plot', '/proc/no/such/dir'], 'cannot write plots'),
    ('no_header.csv', b'1,2,3\n', [], 'missing column'),
]


@pytest.mark.parametrize('name, content, args, message', IDENTIFY_CASES, ids=[c[0] + ''.join(c[2]) for c in
                                                                            IDENTIFY_CASES])
def test_hgb_identify_bad_input(name, content, args, message, tmp_path, capsys):
    if content is None:
        t = np.arange(40000) / 10000.0
        rows = '\n'.join(f'{a:.6f},{np.cos(2 * np.pi * 130 * a) * 1e-6:.6e},{np.sin(2 * np.pi * 130 * a) * 1e-6:.6e}'
                         for a in t)
        content = ('t,x,y\n' + rows + '\n').encode()
    path = write(tmp_path, name, content)
    one_line_exit_2(capsys, identify_main, [path, *args], message)


MODEL_CASES = [
    (['bearing', '--speed', '0'], 'no load capacity'),
    (['bearing', '--speed', '-100'], 'below 0'),
    (['bearing', '--whirl-frequency', 'nan'], "'nan' is not a finite"),
    (['bearing', '--grid', '3000x1000'], f'limit of {MAX_GRID_CELLS}'),
    (['modes', ROTOR, '--speed', '-6000'], 'below 0'),
    (['modes', ROTOR, '--speed', 'inf'], 'not a finite'),
    (['campbell', ROTOR, '--speeds', '0:0:1', '--json'], 'no speed of --speeds 0:0:1 can be computed'),
    (['campbell', ROTOR, '--speeds', '0:80000:1'], f'limit of {MAX_SPEEDS}'),
    (['stability', '--speeds', '5000:5000:100'], 'at least 2'),
    (['stability', '--speeds', '0:nan:100'], 'not finite'),
    (['stability', '--speeds', '10:0:100'], 'START <= STOP'),
    (['stability', '--grid', '3000x1000'], f'limit of {MAX_GRID_CELLS}'),
]


@pytest.mark.parametrize('argv, message', MODEL_CASES, ids=[' '.join(c[0][:3]) for c in MODEL_CASES])
def test_hgb_model_bad_input(argv, message, capsys, monkeypatch):
    monkeypatch.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    one_line_exit_2(capsys, model_main, argv, message)


def test_bearing_file_with_orifices_not_a_list(tmp_path, capsys):
    f = tmp_path / 'b.yaml'
    f.write_text('radius: 0.02\nlength: 0.04\nclearance: 2.5e-5\nviscosity: 1.8e-5\nambient_pressure: 101325.0\n'
                 'supply_pressure: 851325.0\norifices: 4\n')
    one_line_exit_2(capsys, model_main, ['bearing', '--bearing', str(f)], 'orifices must be a list')


@pytest.mark.parametrize('field, value', [('viscosity', '1.0e+300'), ('clearance', '1.0e-300'), ('radius', '1.0e+300'),
                                          ('viscosity', 'true')])
def test_bearing_file_with_absurd_numbers(tmp_path, capsys, field, value):
    """Legal YAML numbers no gas bearing has: one line naming the field (a viscosity of
    1e300 made the film's factor singular: an internal error with a traceback)."""
    from importlib import resources

    import yaml
    b = yaml.safe_load(resources.files('hgb_model').joinpath('data/rig_bearing.yaml').read_text())
    f = tmp_path / 'b.yaml'
    f.write_text(yaml.safe_dump({**b, field: yaml.safe_load(value)}))
    one_line_exit_2(capsys, model_main, ['bearing', '--bearing', str(f), '--strategy', 'b'], f'bearing {field}')


def test_calibration_table_with_nan(tmp_path, capsys):
    f = tmp_path / 't.csv'
    f.write_text('pressure_pa,speed_rpm,frequency_hz,damping_factor\n400000,2000,nan,0.1\n')
    one_line_exit_2(capsys, model_main, ['calibrate', '--table', str(f)], 'not finite')


@pytest.mark.parametrize('argv, message', [
    (['--duration', 'x'], "malformed --duration"),
    (['--domain-id', '999'], 'integer 0..232'),
    (['--command', 'soon:e'], 'SECONDS:STRATEGY'),
    (['--command', '2:ee'], "unknown strategy 'ee'"),
    (['--command', '2:e@400000'], "takes no pressure"),
    (['--bogus'], 'unrecognized arguments'),
    (['--params', '/nonexistent.yaml'], 'does not exist'),
])
def test_hgb_graph_bad_input(argv, message, capsys):
    one_line_exit_2(capsys, graph_main, argv, message)


# --- the parsers, over any text ------------------------------------------------
text = st.one_of(st.text(max_size=40),
                 st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                                    st.integers(-10**6, 10**9).map(str), st.sampled_from(['', ' ', 'x'])),
                          max_size=5).flatmap(lambda xs: st.sampled_from([',', ':', 'x']).map(lambda s: s.join(xs))))


@settings(max_examples=400, deadline=None)
@given(text)
def test_parsers_accept_only_what_they_promise(t):
    try:
        v = numbers(t, what='--pressures')
        assert all(np.isfinite(v))
    except UsageError:
        pass
    try:
        s = speed_range(t)
        assert 1 <= s.size <= MAX_SPEEDS and np.all(np.isfinite(s)) and np.all(s >= 0) and np.all(np.diff(s) > 0)
    except UsageError:
        pass
    try:
        lo, hi = band(t)
        assert 0 < lo < hi and np.isfinite(hi)
    except Exception as exc:          # argparse's ArgumentTypeError: the parser turns it into UsageError
        assert type(exc).__name__ == 'ArgumentTypeError'
    try:
        nt, nz = parse_grid(t)
        assert nt >= 8 and nz >= 2 and nt * nz <= MAX_GRID_CELLS
    except BearingError:
        pass
    try:
        assert np.isfinite(finite(t, 'v', 0.0))
    except Exception as exc:
        assert type(exc).__name__ == 'ArgumentTypeError'


# hgb-dashboard's own command line (no graph: it exits before it joins one)
def test_dashboard_cli_bad_input_and_help(domain_id):
    exe = INSTALL / 'hgb_dashboard' / 'lib' / 'hgb_dashboard' / 'hgb-dashboard'
    env = ros_env(INSTALL, domain_id)
    out = subprocess.run([str(exe), '--help'], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0 and '--host' in out.stdout and '--ros-args' in out.stdout
    for args, msg in ((['--port', '0'], '--port must be 1..65535'), (['--host', 'lab pc'], '--host wants an IP'),
                      (['--host', '0.0.0.0'], '--host 0.0.0.0: every interface'),
                      (['--host', '::'], '--host ::: every interface'),
                      (['--ros-args', '-p', 'host:=lab'], 'parameter host wants an IP')):
        out = subprocess.run([str(exe), *args], capture_output=True, text=True, env=env, timeout=60)
        assert out.returncode == 2 and msg in out.stderr, out.stderr


def test_dashboard_bad_ros_args_are_one_line_and_exit_2(domain_id):
    exe = INSTALL / 'hgb_dashboard' / 'lib' / 'hgb_dashboard' / 'hgb-dashboard'
    out = subprocess.run([str(exe), '--ros-args', '-p', 'port:=0'], capture_output=True, text=True,
                         env=ros_env(INSTALL, domain_id), timeout=60)
    assert out.returncode == 2 and out.stderr.startswith('hgb-dashboard: error:') and \
        len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_a_relative_shipped_file_name_not_found_says_where_the_shipped_one_is(tmp_path, monkeypatch, capsys):
    """--rotor rig_rotor.yaml in a folder without it: exit 2, one line naming the folder
    looked in and where the shipped file is (it is used when --rotor is not given)."""
    from hgb_model.cli import main as model_main
    monkeypatch.chdir(tmp_path)
    assert model_main(['modes', '--rotor', 'rig_rotor.yaml', '--strategy', 'b', '--speed', '4000']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(tmp_path) in err
    assert 'the shipped rig_rotor.yaml' in err and err.endswith('data/rig_rotor.yaml)')
