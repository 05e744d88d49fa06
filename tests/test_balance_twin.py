"""Balancing on the twin with random unbalances: one plane at the operating
speed, and two planes on a two-disc rotor file (docs/runup/two_disc_rotor.yaml) over a
run-up band; the twin's unbalance in a second plane against the model's steady-state
response (hgb-model unbalance, a frequency-domain solution with both unbalances); and a
touchdown past what the twin's contact model holds refused, not written as NaN.
benchmarks/bench_balance.py runs 20 seeds of each kind."""
import json
from pathlib import Path

import numpy as np
import pytest

from hgb_bringup.balance import main as balance_main
from hgb_bringup.runup import track_file
from hgb_identification import balance as bal
from hgb_model.cli import main as model_main
from hgb_model.twin.cli import main as twin_main

ROOT = Path(__file__).resolve().parents[1]
TWO_DISC = str(ROOT / 'docs' / 'runup' / 'two_disc_rotor.yaml')
OPERATING = 9000.0


def twin(capsys, folder, name, U, seed, two_disc=False, dwell=True):
    """A twin record with unbalance U (complex g mm: the disc's, and node 18's on the two-disc rotor)."""
    out = folder / f'{name}.npz'
    argv = ['--strategy', 'b', '--unbalance', f'{abs(U[0]):.9f}', '--unbalance-angle',
            f'{np.degrees(np.angle(U[0])):.9f}', '--seed', str(seed), '--out', str(out), '--json']
    argv += ['--speed', str(OPERATING), '--duration', '10'] if dwell else ['--ramp', '5000:9300:50']
    if two_disc:
        argv += ['--rotor', TWO_DISC, '--unbalance-at', f'{abs(U[1]):.9f}@{np.degrees(np.angle(U[1])):.9f},18']
    assert twin_main(argv) == 0
    assert json.loads(capsys.readouterr().out)['contact_samples'] == 0       # balancing runs never touch down
    return str(out)


def balance(capsys, ref, trials, T, band):
    argv = [ref, *trials]
    for p, t in enumerate(T):
        argv += ['--trial', f'{abs(t):.9f}@{np.degrees(np.angle(t)):.9f},{p + 1}']
    assert balance_main([*argv, *band, '--json']) == 0
    o = json.loads(capsys.readouterr().out)
    return np.array([c['mass'] * np.exp(1j * np.radians(c['angle_deg'])) for c in o['correction']])


def reduction(capsys, tmp_path, U, W, seed, two_disc):
    before = twin(capsys, tmp_path, 'before', U, seed, two_disc)
    after = twin(capsys, tmp_path, 'after', U + W, seed + 1, two_disc)
    v0, v1 = (bal.vectors_at(track_file(f), np.array([OPERATING]))[0] for f in (before, after))
    return 1 - np.linalg.norm(v1) / np.linalg.norm(v0)


def test_single_plane_balance_of_a_random_unbalance_at_the_operating_speed(tmp_path, capsys):
    rng = np.random.default_rng(2024)
    U = rng.uniform(1, 4, 1) * np.exp(1j * np.radians(rng.uniform(0, 360, 1)))
    T = 3.0 * np.exp(1j * np.radians(rng.uniform(0, 360, 1)))
    ref = twin(capsys, tmp_path, 'ref', U, 11)
    trial = twin(capsys, tmp_path, 'trial', U + T, 12)
    W = balance(capsys, ref, [trial], T, ['--speed', str(OPERATING)])
    assert abs(W[0] + U[0]) < 0.05 * abs(U[0])                         # the correction: minus the unbalance
    assert reduction(capsys, tmp_path, U, W, 13, False) >= 0.9


def test_the_twins_second_plane_is_the_models_response(tmp_path, capsys):
    """4 g mm at 30 deg at the disc (node 2) and 3 g mm at 200 deg at node 18 of the
    two-disc rotor, 7000 rpm: the twin's mean 1X (20 s) against hgb-model unbalance's."""
    rec = tmp_path / 'two.npz'
    assert twin_main(['--rotor', TWO_DISC, '--speed', '7000', '--strategy', 'b', '--unbalance', '4',
                      '--unbalance-angle', '30', '--unbalance-at', '3@200,18', '--duration', '20', '--seed', '2',
                      '--out', str(rec), '--json']) == 0
    capsys.readouterr()
    X = track_file(str(rec)).X[:, 0, :].mean(axis=0)
    assert model_main(['unbalance', '--rotor', TWO_DISC, '--strategy', 'b', '--speeds', '6990:7010:3',
                       '--unbalance', '4@2:30', '3@18:200', '--json']) == 0
    m = json.loads(capsys.readouterr().out)['probe']
    for i, q in enumerate('xy'):
        truth = m[q]['amplitude_m'][1] * np.exp(1j * np.radians(m[q]['phase_deg'][1]))
        # the twin's random response leaves about 0.05 um on the 20 s mean of a 13 um vector
        assert abs(X[i] / truth - 1) < 0.02, (q, X[i], truth)


def test_two_plane_balance_on_a_two_disc_rotor(tmp_path, capsys):
    rng = np.random.default_rng(39)
    U = rng.uniform(1, 2.5, 2) * np.exp(1j * np.radians(rng.uniform(0, 360, 2)))
    T = 2.0 * np.exp(1j * np.radians(rng.uniform(0, 360, 2)))
    ref = twin(capsys, tmp_path, 'ref', U, 21, True, dwell=False)
    trials = [twin(capsys, tmp_path, f't{p}', U + T * (np.arange(2) == p), 22 + p, True, dwell=False)
              for p in range(2)]
    W = balance(capsys, ref, trials, T, ['--speeds', '5500:9200'])
    assert np.all(np.abs(W + U) < 0.1 * np.abs(U)), (W, U)
    assert reduction(capsys, tmp_path, U, W, 25, True) >= 0.9


def test_a_touchdown_beyond_the_contact_model_is_refused_not_written_as_nan(tmp_path, capsys):
    """30 g mm through the rig rotor's first critical pushes the journal's 1x past the
    clearance: the twin's penalty contact on its truncated modes diverges there; the
    record is refused with the cause (it was written with NaN samples and exit 0)."""
    out = tmp_path / 'big.npz'
    assert twin_main(['--ramp', '7000:9000:400', '--strategy', 'b', '--unbalance', '30', '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'touchdown integration diverged' in err and 'clearance' in err
    assert not out.exists()


@pytest.mark.parametrize('argv, message', [
    (['--unbalance-at', '3@0,2'], 'other than the disc'),
    (['--unbalance-at', '3@0,99'], 'node 1..18'),
    (['--unbalance-at', '3@0'], 'malformed --unbalance-at'),
])
def test_bad_planes_are_exit_2(tmp_path, capsys, argv, message):
    assert twin_main(['--speed', '4000', '--duration', '1', '--out', str(tmp_path / 'r.npz'), *argv]) == 2
    assert message in capsys.readouterr().err


def test_the_twin_backend_stops_publishing_with_an_error_where_the_twin_diverges():
    """sensor_node's twin backend at 30 g mm in a run-up through the critical (strategy b):
    once the touchdown integration diverges, no block is served (the probe stream goes
    stale: the supervisor's guard acts on it), /diagnostics has the cause at ERROR, and no
    sample served before it was anything but finite."""
    import time

    from hgb_core.strategy import AMBIENT_PA, resolve
    from hgb_model.twin import TwinSource
    from hgb_sensors.sensor_node import PARAMS
    p = {q.name: q.default for q in PARAMS}
    p.update({'twin.unbalance_gmm': 30.0, 'sim.speed_rpm': 3000.0, 'twin.ramp_rpm_per_s': 400.0})
    src = TwinSource.create(p, 10000.0, AMBIENT_PA)
    b = resolve('b', AMBIENT_PA).pressures
    try:
        end = time.monotonic() + 120
        # at 3000 rpm until the feed has reached b's pressures and the twin runs on their point
        while time.monotonic() < end and not (src.readiness().up_to_date and
                                              np.allclose(src.session.current.pressures, b, atol=1.0)):
            assert src.block(200, b, 3000.0) is not None
            time.sleep(0.01)
        src.apply('twin.prefetch_to_rpm', 9000.0)
        while not src.prefetched and time.monotonic() < end:
            time.sleep(0.05)
        served = 0
        for _ in range(2000):                             # up to 40 s at 400 rpm/s towards 9000 rpm
            out = src.block(200, b, 9000.0)
            if out is None:
                break
            assert np.all(np.isfinite(out[1])) and np.all(np.isfinite(out[2]))
            served += 1
        assert out is None and served > 0
        assert src.block(200, b, 9000.0) is None                            # it stays stopped
        problems = {k: (level, msg) for k, level, msg in src.problems()}
        assert problems['model'][0] == 'error' and 'the twin stopped' in problems['model'][1]
        assert 'diverged' in problems['model'][1]
    finally:
        src.close()
