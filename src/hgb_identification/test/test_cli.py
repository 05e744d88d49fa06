"""hgb-identify on files and bags: the JSON contract, the same result from a bag
written with the project's codec as from the same samples in CSV, gaps split and
reported, plots, and exit code 2 with a one-line message on bad input."""
import json

import numpy as np
import pytest
from groundtruth import record, system
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from twostep import two_step_bag

from hgb_core import interfaces as itf
from hgb_core.probe_codec import encode_probe, rosbags_types, split_blocks
from hgb_identification.cli import main

FS = 10000.0


@pytest.fixture(scope='module')
def signal():
    A, B = system(100.0, 120.0, 0.03)
    x, y, truth = record(A, B, FS, 30, 11, harmonic_rpm=6600.0)
    return x, y, truth


def write_csv(path, x, y, fs=FS, t0=0.0):
    t = t0 + np.arange(x.size) / fs
    np.savetxt(path, np.column_stack([t, x, y]), delimiter=',', header='t,x,y', comments='', fmt='%.17g')


def write_bag(path, x, y, fs=FS, drop=None, angle=None):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = rosbags_types(store)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(itf.PROBE.name, 'sensor_msgs/msg/PointCloud2', typestore=store)
        for k, b in enumerate(split_blocks(x, y, fs, 500, stamp_ns=1_765_000_000 * 10**9, angle=angle)):
            if drop is not None and k in drop:
                continue
            w.write(conn, b.stamp_ns, store.serialize_cdr(encode_probe(b, types), conn.msgtype))


def run(capsys, *args):
    code = main([*args, '--json'])
    out = capsys.readouterr()
    return code, (json.loads(out.out) if code == 0 else out.err)


def test_json_contract_and_truth(signal, tmp_path, capsys):
    x, y, truth = signal
    write_csv(tmp_path / 'r.csv', x, y)
    code, o = run(capsys, str(tmp_path / 'r.csv'), '--method', 'ssi')
    assert code == 0
    assert set(o) >= {'modes', 'method', 'excluded_harmonics_hz', 'seconds'} and o['method'] == 'ssi'
    for m, (f, _z, whirl) in zip(o['modes'], truth):
        assert set(m) >= {'frequency_hz', 'damped_frequency_hz', 'damping_factor', 'whirl', 'frequency_std_hz',
                          'damping_std'}
        assert abs(m['frequency_hz'] / f - 1) < 0.005 and m['whirl'] == whirl
    assert o['excluded_harmonics_hz'] == pytest.approx([110.0, 220.0], rel=1e-4)     # found in the data
    assert o['record']['sample_rate_hz'] == pytest.approx(FS)


def test_bag_gives_the_same_result_as_csv(signal, tmp_path, capsys):
    x, y, _ = signal
    write_csv(tmp_path / 'r.csv', x, y)
    write_bag(tmp_path / 'bag', x, y)
    _, a = run(capsys, str(tmp_path / 'r.csv'), '--speed', '6600')
    _, b = run(capsys, str(tmp_path / 'bag'), '--speed', '6600')
    mcap = next((tmp_path / 'bag').glob('*.mcap'))
    _, c = run(capsys, str(mcap), '--speed', '6600')
    # the samples are the same bit for bit; the sample rate each reader derives from
    # the times differs in the 13th digit, and so do the results
    for other in (b, c):
        assert len(other['modes']) == len(a['modes'])
        for ma, mb in zip(a['modes'], other['modes']):
            assert ma['whirl'] == mb['whirl']
            for k in ('frequency_hz', 'damped_frequency_hz', 'damping_factor'):
                assert mb[k] == pytest.approx(ma[k], rel=1e-8)
            for k in ('frequency_std_hz', 'damping_std'):           # jackknife: differences of near-equals
                assert mb[k] == pytest.approx(ma[k], rel=1e-4)


def test_npz_input(signal, tmp_path, capsys):
    x, y, _ = signal
    np.savez(tmp_path / 'r.npz', t=np.arange(x.size) / FS, x=x, y=y)
    code, o = run(capsys, str(tmp_path / 'r.npz'), '--fs', str(FS))
    assert code == 0 and len(o['modes']) == 2


def test_gaps_are_split_and_reported(signal, tmp_path, capsys):
    x, y, _ = signal
    write_bag(tmp_path / 'bag', x, y, drop={100, 101})
    code, o = run(capsys, str(tmp_path / 'bag'), '--speed', '6600')
    assert code == 0
    assert o['gaps'] == [{'after_s': pytest.approx(1_765_000_000 + 100 * 500 / FS - 1 / FS, abs=1e-5),
                          'missing_samples': 1000}]
    assert o['record']['parts'] == 2 and o['record']['samples'] == x.size - 102 * 500
    t = np.arange(x.size) / FS
    keep = (t < 5.0) | (t >= 5.5)
    np.savetxt(tmp_path / 'g.csv', np.column_stack([t[keep], x[keep], y[keep]]), delimiter=',', header='t,x,y',
               comments='', fmt='%.17g')
    code, o = run(capsys, str(tmp_path / 'g.csv'))
    assert code == 0 and len(o['gaps']) == 1 and o['gaps'][0]['missing_samples'] == 5000


def test_plots(signal, tmp_path, capsys):
    x, y, _ = signal
    write_csv(tmp_path / 'r.csv', x[:100000], y[:100000])
    code, o = run(capsys, str(tmp_path / 'r.csv'), '--plot', str(tmp_path / 'png'))
    assert code == 0
    assert (tmp_path / 'png' / 'stabilisation_diagram.png').read_bytes()[:4] == b'\x89PNG'


def test_readable_text(signal, tmp_path, capsys):
    x, y, _ = signal
    write_csv(tmp_path / 'r.csv', x[:100000], y[:100000])
    assert main([str(tmp_path / 'r.csv')]) == 0
    out = capsys.readouterr().out
    assert 'damping' in out and 'whirl' in out and 'harmonics removed' in out


@pytest.mark.parametrize('make, args, message', [
    ('nan', [], 'NaN'),
    ('short', [], 'too short'),
    ('txt', [], 'unknown file type'),
    ('nocol', [], 'missing column'),
    ('bag', ['--topic', '/other'], 'no topic /other'),
    ('missing', [], 'no such file'),
    ('csv', ['--band', '20:9000'], 'band'),
    ('csv', ['--band', 'low:high'], 'malformed band'),
])
def test_bad_input_exit_2(make, args, message, signal, tmp_path, capsys):
    x, y, _ = signal
    path = tmp_path / {'nan': 'n.csv', 'short': 's.csv', 'txt': 'r.txt', 'nocol': 'c.csv', 'bag': 'bag',
                       'missing': 'none.csv', 'csv': 'r.csv'}[make]
    if make == 'nan':
        xn = x[:50000].copy()
        xn[123] = np.nan
        write_csv(path, xn, y[:50000])
    elif make == 'short':
        write_csv(path, x[:500], y[:500])
    elif make in ('txt', 'csv'):
        write_csv(path, x[:50000], y[:50000])
    elif make == 'nocol':
        path.write_text('time,x\n0,1\n')
    elif make == 'bag':
        write_bag(path, x[:50000], y[:50000])
    assert main([str(path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and 'Traceback' not in err


def test_step_and_window_identify_one_operating_point_and_a_mixed_record_warns(tmp_path, capsys):
    truth1, truth2 = two_step_bag(tmp_path / 'camp')
    code, o = run(capsys, str(tmp_path / 'camp'))
    assert code == 0 and len(o['operating_points']) == 2
    assert o['warnings'] and 'step 1' in o['warnings'][0] and 'step 2' in o['warnings'][0]
    for step, truth in ((1, truth1), (2, truth2)):
        code, o = run(capsys, str(tmp_path / 'camp'), '--step', str(step))
        assert code == 0 and not o['warnings'] and o['record']['duration_s'] == pytest.approx(20.0, abs=0.1)
        for f, _, whirl in truth:
            m = min(o['modes'], key=lambda m: abs(m['frequency_hz'] - f))
            assert abs(m['frequency_hz'] / f - 1) < 0.005 and m['whirl'] == whirl
    code, o = run(capsys, str(tmp_path / 'camp'), '--window', '22:38')
    assert code == 0 and o['record']['duration_s'] == pytest.approx(16.0, abs=0.01)
    assert abs(min(m['frequency_hz'] for m in o['modes']) / truth2[0][0] - 1) < 0.005
    # without step events, the speeds recorded beside the probes name the mixture
    two_step_bag(tmp_path / 'plain', with_events=False)
    code, o = run(capsys, str(tmp_path / 'plain'))
    assert code == 0 and o['warnings'] and '4000-8000 rpm' in o['warnings'][0]
    code, o = run(capsys, str(tmp_path / 'plain'), '--window', '0:19')
    assert code == 0 and not o['warnings']


@pytest.mark.parametrize('args, message', [
    (['--step', '3'], 'the bag has steps 1, 2'),
    (['--window', '50:60'], 'no probe samples in the selected span'),
    (['--window', '5:2'], 'need finite 0 <= T0 < T1'),
    (['--step', '1', '--window', '0:1'], 'not allowed with argument'),
])
def test_step_and_window_bad_input(args, message, tmp_path, capsys):
    two_step_bag(tmp_path / 'camp')
    code = main([str(tmp_path / 'camp'), *args])
    assert code == 2 and message in capsys.readouterr().err


def test_a_structure_with_no_rotor_and_its_modes_below_the_band(tmp_path, capsys):
    """Two modes at 2.6 and 5.26 Hz (about 2:1, as pyOMA2's 5-DOF example's first two),
    no rotor: by default a "running speed" is taken from the 2:1 lines and said so, no
    mode is found in 20-400 Hz, the peaks outside it are named, exit 1; with
    --no-rotor and the band around them, both modes, no warning, exit 0."""
    fs = 200.0
    A, B = system(2.6, 5.26, 0.02)
    x, y, truth = record(A, B, fs, 120, 5)
    path = tmp_path / 'structure.csv'
    write_csv(path, x, y, fs=fs)
    assert main([str(path), '--band', '20:80', '--json']) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out['modes']
    text = ' | '.join(out['warnings'])
    assert 'found in the data' in text and '--no-rotor' in text, text       # the "running speed" it took
    (note,) = [w for w in out['warnings'] if w.startswith('no mode found in 20-80 Hz')]
    named = [float(v) for v in note.split('lie at ')[1].split(' Hz')[0].split(', ')]
    assert all(any(abs(f / t[0] - 1) < 0.03 for f in named) for t in truth), (named, truth)
    assert main([str(path), '--no-rotor', '--band', '1:20', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['running_speed_hz'] is None and not out['excluded_harmonics_hz'] and not out['warnings']
    got = sorted(m['frequency_hz'] for m in out['modes'])
    assert got == pytest.approx([t[0] for t in truth], rel=0.01)
    assert main([str(path), '--no-rotor', '--speed', '3000']) == 2
    assert 'a rotor turning or not' in capsys.readouterr().err
