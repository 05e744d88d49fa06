"""hgb-model bearing / bearing-plot / table2: the JSON contract, readable text,
PNG output, the paper's Table 2 beside this model, and exit code 2 on bad input."""
import json
import subprocess
import sys

import numpy as np
import pytest

from hgb_core.paper import TABLE2
from hgb_model.cli import main
from hgb_model.rotor import gas_bearing_load, load_yaml

KEYS = {'speed_rpm', 'bearing_number', 'eccentricity', 'eccentricity_ratio', 'attitude_angle_deg', 'force',
        'mass_flow', 'coefficients', 'grid', 'converged', 'seconds'}


def run_json(capsys, *args):
    code = main(['bearing', *args, '--json'])
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_json_contract(capsys):
    code, o = run_json(capsys, '--speed', '8000', '--strategy', 'b', '--whirl-frequency', '0',
                       '--whirl-frequency', '50', '100')
    assert code == 0 and KEYS <= set(o)
    assert o['converged'] and o['grid'] == '72x24' and o['seconds'] > 0
    assert [c['whirl_frequency_hz'] for c in o['coefficients']] == [0.0, 50.0, 100.0]
    assert np.array(o['coefficients'][0]['K']).shape == (2, 2)
    # the film balances the rig rotor's static reaction at the gas bearing (its moment balance:
    # test_bearing_load.py), not the paper's 4 kg
    assert o['force'] == pytest.approx([-v for v in gas_bearing_load(*load_yaml(None, 'rig_rotor.yaml'))], abs=1e-6)
    assert {'injected', 'outflow'} <= set(o['mass_flow'])
    assert o['mass_flow']['injected'] == pytest.approx(sum(o['mass_flow']['injected_per_orifice']))
    assert o['mass_flow']['outflow'] == pytest.approx(o['mass_flow']['injected'], rel=1e-6)
    from hgb_model.film import Bearing
    assert o['eccentricity_ratio'] == pytest.approx(np.hypot(*o['eccentricity']) / Bearing.from_file().clearance)


def test_feed_in_json_and_feed_volume(capsys):
    """feed[]: per orifice its pocket pressure (Pa abs) and mass flow (kg/s); a fed
    orifice's pocket lies between ambient and its feed; --feed-volume moves no steady state."""
    code, o = run_json(capsys, '--speed', '4000', '--strategy', 'e', '--grid', '36x12')
    assert code == 0 and o['injection_model'] == 'orifice'
    feed = o['feed']
    assert [f['orifice'] for f in feed] == [1, 2, 3, 4]
    assert sum(f['mass_flow'] for f in feed) == pytest.approx(o['mass_flow']['injected'])
    for f in feed:
        fed = f['feed_pressure'] > 101325.0
        assert (f['mass_flow'] > 0) == fed
        if fed:
            assert 101325.0 < f['pocket_pressure'] < f['feed_pressure']
    code, o2 = run_json(capsys, '--speed', '4000', '--strategy', 'e', '--grid', '36x12', '--feed-volume', '5e-8')
    assert code == 0 and o2['eccentricity'] == pytest.approx(o['eccentricity'], rel=1e-8)
    assert not np.allclose(o2['coefficients'][0]['D'], o['coefficients'][0]['D'], rtol=1e-3)
    assert main(['bearing', '--feed-volume', '-1']) == 2
    # --pocket-volume is the option's name, --feed-volume its older alias: the same result
    code, o3 = run_json(capsys, '--speed', '4000', '--strategy', 'e', '--grid', '36x12', '--pocket-volume', '5e-8')
    assert o3['feed'] == o2['feed'] and o3['inputs']['pocket_volume'] == 5e-8
    # the JSON names its inputs: the shipped bearing file, by the hash of its bytes
    import hashlib
    from importlib import resources
    shipped = resources.files('hgb_model').joinpath('data/rig_bearing.yaml').read_bytes()
    assert o3['inputs']['bearing']['sha256'] == hashlib.sha256(shipped).hexdigest()


def test_modes_without_rotor_file_and_synchronous_coefficients(capsys):
    assert main(['modes', '--speed', '6000', '--strategy', 'e', '--grid', '36x12', '--count', '2', '--json']) == 0
    whirl = json.loads(capsys.readouterr().out)
    assert whirl['coefficients'] == 'whirl' and len(whirl['modes']) == 2
    assert main(['modes', '--speed', '6000', '--strategy', 'e', '--grid', '36x12', '--count', '2', '--json',
                 '--coefficients', 'synchronous']) == 0
    sync = json.loads(capsys.readouterr().out)
    assert sync['coefficients'] == 'synchronous'
    # the coefficients at 100 Hz instead of each mode's ~140 Hz: close, not equal
    for a, b in zip(whirl['modes'], sync['modes']):
        assert a['frequency_hz'] == pytest.approx(b['frequency_hz'], rel=0.1)
        assert a['frequency_hz'] != pytest.approx(b['frequency_hz'], rel=1e-6)


def test_fixed_eccentricity_and_load(capsys):
    code, o = run_json(capsys, '--eccentricity', '0,-5e-6', '--pressures', '400000,101325,400000,101325',
                       '--grid', '48x16')
    assert code == 0 and o['eccentricity'] == [0.0, -5e-6] and o['grid'] == '48x16'
    code, o = run_json(capsys, '--load', '10,-20', '--strategy', 'd', '--injection-model', 'orifice')
    assert code == 0 and o['force'] == pytest.approx([-10.0, 20.0], abs=1e-6)


def test_readable_text(capsys):
    assert main(['bearing', '--strategy', 'e', '--speed', '6000']) == 0
    out = capsys.readouterr().out
    assert 'eccentricity ratio' in out and 'K (MN/m)' in out and 'converged' in out


@pytest.mark.parametrize('args, message', [
    (['--strategy', 'spiral'], 'unknown strategy'),
    (['--pressures', '4e5,4e5'], '4 comma-separated'),
    (['--pressures', '4e5,4e5,x,4e5'], 'malformed'),
    (['--pressures', '5e4,4e5,4e5,4e5'], 'below ambient'),
    (['--strategy', 'all@2000000'], 'above the supply'),
    (['--eccentricity', '3e-5,0'], 'not inside the clearance'),
    (['--grid', '72by24'], 'malformed grid'),
    (['--speed', 'fast'], 'malformed --speed'),
    (['--injection-model', 'magic'], 'invalid choice'),
    (['--bearing', '/nonexistent.yaml'], 'cannot read'),
])
def test_bad_input_exit_2_one_line(args, message, capsys):
    assert main(['bearing', *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and 'Traceback' not in err


def test_bad_bearing_file(tmp_path, capsys):
    f = tmp_path / 'b.yaml'
    f.write_text('radius: 0.02\nlength: 0.04\nclearance: -2.0e-5\nviscosity: 1.8e-5\n'
                 'ambient_pressure: 101325.0\nsupply_pressure: 851325.0\n')
    assert main(['bearing', '--bearing', str(f)]) == 2
    assert 'clearance must be a positive' in capsys.readouterr().err
    f.write_text('radius: 0.02\n')
    assert main(['bearing', '--bearing', str(f)]) == 2
    assert 'missing field' in capsys.readouterr().err


def test_table2_beside_the_paper(capsys):
    assert main(['table2', '--json']) == 0
    rows = json.loads(capsys.readouterr().out)['rows']
    assert len(rows) == 6
    by = {(r['speed_rpm'], r['pressure_bar']): r for r in rows}
    for rpm in TABLE2:
        f = [by[(rpm, bar)]['force_n'] for bar in (4, 6, 8)]
        assert f[0] < f[1] < f[2]                        # force grows with the feed pressure
        for bar in (4, 6, 8):                            # like the paper's MRE, speed barely matters
            assert by[(5000, bar)]['force_n'] == pytest.approx(by[(10000, bar)]['force_n'], rel=0.01)
    # the 8 bar / 4 bar force ratio: paper MRE 1.88, paper CFD 1.35; a pipe feed law with
    # a length chosen for 4 bar gave 2.9 (docs/fidelity.md): the orifice law stays below 2
    ratio = by[(5000, 8)]['force_n'] / by[(5000, 4)]['force_n']
    print(f'8/4 bar force ratio {ratio:.2f}')
    assert 1.0 < ratio < 2.0
    main(['table2'])
    print(capsys.readouterr().out)


def test_bearing_plot_writes_pngs(tmp_path, capsys):
    assert main(['bearing-plot', '--out', str(tmp_path), '--speeds', '4000:12000:4000', '--grid', '36x12']) == 0
    for name in ('pressure_field.png', 'equilibrium_locus.png', 'bearing_coefficients.png'):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10000


def test_installed_tool_help():
    out = subprocess.run([sys.executable, '-m', 'hgb_model.cli', '--help'], capture_output=True, text=True)
    assert out.returncode == 0 and 'bearing' in out.stdout
