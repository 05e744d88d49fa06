"""The commands' fast paths against what they replace: the twin's block recursion
against the sample-by-sample one, the equilibrium's Schur-complement step against the
bordered LU, stored twin points against computed ones (and never read for other
inputs), and the imports a command pays for (structural: what is loaded, not how
long it takes)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.signal import lfilter

from hgb_model.film import PAPER_LOAD, BearingModel, feed_pressures
from hgb_model.twin import PointStore, TwinModel, first_order_response

#: a lightly damped, a well damped, a growing and a high mode (1/s), sampled at 10 kHz
LAM = np.array([-5 + 2j * np.pi * 114, -80 + 2j * np.pi * 137, 3 + 2j * np.pi * 86, -0.1 + 2j * np.pi * 850])
T = 1e-4


@pytest.mark.parametrize('n', [1, 2, 3, 7, 64, 500, 2000])
def test_block_recursion_is_the_sample_by_sample_one(n):
    rng = np.random.default_rng(n)
    drive = rng.standard_normal((n, LAM.size)) + 1j * rng.standard_normal((n, LAM.size))
    eta0 = rng.standard_normal(LAM.size) + 1j * rng.standard_normal(LAM.size)
    a = np.exp(LAM * T)
    loop = np.empty_like(drive)
    eta = eta0.copy()
    for k in range(n):                         # eta[k] = a eta[k-1] + drive[k], the definition
        eta = a * eta + drive[k]
        loop[k] = eta
    got = first_order_response(LAM * T, drive, eta0)
    scale = np.abs(loop).max()
    assert np.abs(got - loop).max() < 1e-12 * scale
    filt = np.column_stack([lfilter([1.0], [1.0, -a[r]], drive[:, r], zi=[a[r] * eta0[r]])[0] for r in range(LAM.size)])
    assert np.abs(got - filt).max() < 1e-12 * scale


@pytest.mark.parametrize('strategy', ['a', 'e'])
def test_schur_step_is_the_bordered_lu_step(strategy):
    bm = BearingModel.from_file(None, (36, 12))
    feed = feed_pressures(bm.bearing, strategy)
    rey = bm._problem(6000.0, feed)
    sol = rey.solve(np.array([0.1, -0.3]))
    R, J, dRe, *_ = rey.assemble(sol.state, sol.eps, jacobian=True)
    Fm = np.asarray(rey.force_matrix())
    rhs_p, rhs_f = -R, -(rey.force_nd(sol.state) + np.asarray(PAPER_LOAD) / rey.force_scale)
    A = sp.bmat([[J, sp.csc_matrix(dRe)], [sp.csc_matrix(Fm), None]], format='csc')
    ref = spla.splu(A).solve(np.r_[rhs_p, rhs_f])
    dP, de = rey.bordered_step(J, dRe, Fm, rhs_p, rhs_f)
    assert np.abs(de - ref[-2:]).max() < 1e-9 * np.abs(ref[-2:]).max()
    assert np.abs(dP - ref[:-2]).max() < 1e-9 * np.abs(ref[:-2]).max()


def _same_point(p, q):
    for k in ('lam', 'disc', 'bearing', 'g_disc', 'g_bearing', 'unb_disc', 'unb_bearing', 'e0'):
        assert np.array_equal(getattr(p, k), getattr(q, k)), k
    assert [(m.eigenvalue, m.whirl, m.iterations) for m in p.modes] == [(m.eigenvalue, m.whirl, m.iterations)
                                                                          for m in q.modes]
    for m, n in zip(p.modes, q.modes):
        assert np.array_equal(m.shape, n.shape) and np.array_equal(m.left, n.left)


def test_a_stored_point_is_the_computed_one_and_only_for_its_inputs(tmp_path):
    pressures = (101325.0, 400000.0, 101325.0, 400000.0)
    computed = TwinModel(grid=(36, 12)).point(4000.0, pressures)
    first = TwinModel(grid=(36, 12))
    first.use_store(tmp_path / 'store')
    _same_point(first.point(4000.0, pressures), computed)
    assert (first.store.hits, first.store.misses) == (0, 1)
    again = TwinModel(grid=(36, 12))
    again.use_store(tmp_path / 'store')
    _same_point(again.point(4000.0, pressures), computed)
    assert (again.store.hits, again.store.misses) == (1, 0)
    # another speed, grid or bearing file: another name, computed anew
    keys = {again.store.key(4000.0, pressures), again.store.key(4001.0, pressures)}
    coarse = TwinModel(grid=(24, 8))
    coarse.use_store(tmp_path / 'store')
    keys.add(coarse.store.key(4000.0, pressures))
    text = (Path(__file__).resolve().parents[1] / 'hgb_model' / 'data' / 'rig_bearing.yaml').read_text()
    edited = tmp_path / 'bearing.yaml'
    edited.write_text(text + '\n# a comment is a change of the file\n')
    other = TwinModel(bearing_file=str(edited), grid=(36, 12))
    other.use_store(tmp_path / 'store')
    keys.add(other.store.key(4000.0, pressures))
    assert len(keys) == 4
    # a damaged file is computed anew, never read
    stored = tmp_path / 'store' / f'{again.store.key(4000.0, pressures)}.npz'
    stored.write_bytes(stored.read_bytes()[:100])
    damaged = TwinModel(grid=(36, 12))
    damaged.use_store(tmp_path / 'store')
    _same_point(damaged.point(4000.0, pressures), computed)
    assert (damaged.store.hits, damaged.store.misses) == (0, 1)


def test_the_store_is_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(PointStore, 'max_entries', 3)
    model = TwinModel(grid=(24, 8))
    model.use_store(tmp_path / 's')
    p = model.point(3000.0)
    for v in range(6):
        p.speed_rpm = 3000.0 + v
        model.store.save(p)
    assert len(list((tmp_path / 's').glob('*.npz'))) == 3


def _modules_after(code: str, tmp_path) -> dict:
    script = 'import json, sys\n' + code + '\nprint(json.dumps(sorted(m for m in sys.modules if "." not in m)))'
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, cwd=tmp_path,
                         env={'HGB_CACHE_DIR': '', 'PATH': '/usr/bin:/bin', 'MPLBACKEND': 'Agg'})
    assert out.returncode == 0, out.stderr[-2000:]
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_a_command_imports_what_it_uses_only(tmp_path):
    """hgb-model and hgb-twin load neither matplotlib nor scipy.stats nor scipy.signal
    until a command needs them (about 1.5 s of a run), and a twin record that never
    touches down never loads numba (0.45 s)."""
    mods = _modules_after('import hgb_model.cli, hgb_model.twin.cli, scipy\n'
                          'loaded = [m for m in ("scipy.stats", "scipy.signal") if m in sys.modules]\n'
                          'assert not loaded, loaded', tmp_path)
    assert 'matplotlib' not in mods and 'numba' not in mods
    steady = _modules_after(f'from hgb_model.twin.cli import main\nassert main(["--speed", "4000", "--duration", '
                            f'"0.5", "--out", "{tmp_path / "s.npz"}", "--json"]) == 0', tmp_path)
    assert 'numba' not in steady


def test_a_twin_record_reads_its_points_back_and_is_the_same(tmp_path, monkeypatch, capsys):
    from hgb_model.twin.cli import main
    monkeypatch.setenv('HGB_CACHE_DIR', str(tmp_path / 'cache'))
    argv = ['--ramp', '9000:10500:1500', '--strategy', 'a', '--seed', '3', '--json']
    runs = []
    for k in range(2):
        assert main(argv + ['--out', str(tmp_path / f'r{k}.npz')]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0]['stored_points']['computed'] == 3 and runs[0]['stored_points']['read'] == 0
    assert runs[1]['stored_points']['computed'] == 0 and runs[1]['stored_points']['read'] == 3
    assert runs[0]['threshold_speed_rpm'] == runs[1]['threshold_speed_rpm']
    a, b = np.load(tmp_path / 'r0.npz'), np.load(tmp_path / 'r1.npz')
    for k in ('x', 'y', 'angle', 'speed_rpm'):
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert main(argv + ['--no-cache', '--out', str(tmp_path / 'r2.npz')]) == 0
    assert json.loads(capsys.readouterr().out)['stored_points'] is None
    assert np.array_equal(np.load(tmp_path / 'r2.npz')['x'], a['x'])


def test_the_console_script_flushes_its_output_and_keeps_its_exit_code(tmp_path):
    """hgb-twin leaves without the interpreter's teardown: its JSON and record are whole,
    and its exit codes are main()'s (the module run as a script: the console script's
    ``run``, in any venv, with or without the console script installed)."""
    exe = [sys.executable, '-m', 'hgb_model.twin.cli']
    ok = subprocess.run([*exe, '--speed', '3000', '--duration', '2', '--out', str(tmp_path / 'r.csv'), '--json'],
                        capture_output=True, text=True, env={'HGB_CACHE_DIR': '', 'PATH': '/usr/bin:/bin'})
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)['samples'] == 20000
    assert len((tmp_path / 'r.csv').read_text().splitlines()) == 20001
    bad = subprocess.run([*exe, '--speed', '3000', '--strategy', 'spiral', '--out', str(tmp_path / 'b.csv')],
                         capture_output=True, text=True, env={'HGB_CACHE_DIR': '', 'PATH': '/usr/bin:/bin'})
    assert bad.returncode == 2 and bad.stderr.count('\n') == 1 and 'spiral' in bad.stderr, bad.stderr


def test_impedance_on_a_nearby_lu_is_the_direct_solve():
    """Z(s) at a run of nearby complex s (as the complex-s fixed point asks for them),
    each after the first by refinement on the first one's LU, against a direct sparse
    solve of (J + s S) x = -(dRe + s G) at each."""
    bm = BearingModel.from_file(None, (36, 12))
    feed = feed_pressures(bm.bearing, 'b')
    s0 = -20.0 + 2j * np.pi * 120.0
    run = [s0, s0 * (1 + 1e-3), s0 * (1 - 2e-4) + 0.5, s0 * 1.04, 3 * s0]       # the last: far, a new LU
    got = bm.impedance(5000.0, feed, run)
    rey = bm._problem(5000.0, bm.operating_point(5000.0, feed, ()).feed)
    sol = bm.operating_point(5000.0, feed, ()).solution
    x0, J, dRe, H0, G, Fm, S = rey._first_order(sol)
    for s, Z in zip(run, got):
        x = spla.spsolve((J + s * S).tocsc(), -(dRe + s * rey.sigma * G).astype(complex))
        ref = -(Fm @ x) * rey.force_scale / bm.bearing.clearance
        assert np.abs(Z - ref).max() < 1e-11 * np.abs(ref).max(), s


def test_the_random_force_and_noise_are_drawn_chunk_by_chunk_force_then_noise():
    """The twin's draws, taken several chunks at once, are the stream of one chunk's
    force then its noise, chunk after chunk (what makes a record independent of its
    blocks), for blocks shorter and longer than a chunk."""
    from hgb_model.twin import TwinConfig, TwinRig
    point = TwinModel(grid=(24, 8)).point(3000.0)
    rig = TwinRig(TwinConfig(seed=11), point, 25e-6)
    got_f, got_n = zip(*(rig._normal(n) for n in (1, 150, 49, 1000, 3, 797)))
    got_f, got_n = np.concatenate(got_f), np.concatenate(got_n)
    rng, c = np.random.default_rng(11), TwinRig.RNG_CHUNK
    ref = [(rng.standard_normal((c, 2)), rng.standard_normal((c, 2))) for _ in range(-(-got_f.shape[0] // c))]
    ref_f, ref_n = np.concatenate([f for f, _ in ref]), np.concatenate([n for _, n in ref])
    assert np.array_equal(got_f, ref_f[:got_f.shape[0]]) and np.array_equal(got_n, ref_n[:got_n.shape[0]])
