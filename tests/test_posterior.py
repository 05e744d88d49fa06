"""The posterior (hgb-model posterior, hgb_model.studies.posterior): its likelihood
against scipy's multivariate normal, its surrogate's fast prediction against
scikit-learn's own, its priors against scipy's densities, and the whole command on a
synthetic study whose "full model" is a known function, with a truth the intervals
must hold."""
import json
import math

import numpy as np
import pytest
from scipy import stats
from scipy.stats import qmc

from hgb_model.cli import main as model_main
from hgb_model.studies import (
    PRIORS,
    SIGMA_ZETA,
    Likelihood,
    Prior,
    frequency_scatter,
    observable_columns,
    read_points,
    train_surrogate,
)

NAMES = list(PRIORS)


class _Stub:
    """A surrogate that predicts fixed means and standard deviations."""

    def __init__(self, mean, err):
        self.mean, self.err = np.atleast_2d(mean), np.asarray(err)

    def predict(self, U, names, std=True):
        return np.repeat(self.mean, len(U), 0), None

    def error(self, names):
        return self.err


def test_likelihood_is_the_normal_density_with_the_discrepancy_integrated_out():
    """log p(y | theta, psi) against scipy's multivariate normal with the covariance built
    here by hand: measurement variances (0.51 Hz from the table's second differences,
    the rounding's 0.0029), the surrogate's variance and the discrepancy's squared-
    exponential blocks over pressure and speed, frequency and damping apart; the
    surrogate's held-out error in each number's variance."""
    points = read_points()
    rng = np.random.default_rng(3)
    mean = np.r_[[p['frequency_hz'] for p in points], [p['damping_factor'] for p in points]] + rng.normal(0, 0.5, 18)
    std = np.abs(rng.normal(0, 0.2, 18))
    like = Likelihood(_Stub(mean, std), points, observable_columns(points))
    psi = np.array([[1.3, 0.004, 3e5, 3500.0]])
    y = np.r_[[p['frequency_hz'] for p in points], [p['damping_factor'] for p in points]]
    cov = _covariance_by_hand(points, psi[0], std)
    expected = stats.multivariate_normal(mean, cov).logpdf(y) + 0.5 * 18 * math.log(2 * math.pi)
    assert like(np.zeros((1, 9)), psi)[0] == pytest.approx(expected, abs=1e-6)
    assert SIGMA_ZETA == pytest.approx(0.0029, abs=1e-4)
    assert frequency_scatter(points) == pytest.approx(0.51, abs=0.01)   # the table's second differences (docs/fidelity.md)


def _covariance_by_hand(points, psi, std):
    """The data's covariance: the discrepancy's squared-exponential blocks over pressure
    and speed (frequency and damping apart), the measurement variances and the
    surrogate's held-out error."""
    a_f, a_z, lp, lv = psi
    P = np.array([p['pressure_pa'] for p in points])
    V = np.array([p['speed_rpm'] for p in points])
    k = np.exp(-0.5 * (P[:, None] - P) ** 2 / lp ** 2 - 0.5 * (V[:, None] - V) ** 2 / lv ** 2)
    cov = np.zeros((18, 18))
    cov[:9, :9] = a_f ** 2 * k
    cov[9:, 9:] = a_z ** 2 * k
    return cov + np.diag(np.r_[np.full(9, frequency_scatter(points) ** 2), np.full(9, SIGMA_ZETA ** 2)] + std ** 2)


def test_replicated_data_are_drawn_from_the_likelihoods_normal():
    """The posterior predictive's replicates at one draw: their mean is the surrogate's,
    their covariance the one built by hand (60000 replicates: each entry within 4 of its
    standard errors, sd(c_ij) = sqrt((c_ii c_jj + c_ij^2) / n)); the predictive check's
    quantiles then hold the normal's own (1.645 sd either side)."""
    from hgb_model.studies import predictive_check
    points = read_points()
    rng = np.random.default_rng(8)
    mean = np.r_[[p['frequency_hz'] for p in points], [p['damping_factor'] for p in points]]
    std = np.abs(rng.normal(0, 0.2, 18))
    like = Likelihood(_Stub(mean, std), points, observable_columns(points))
    n = 60000
    psi = np.tile([[1.3, 0.004, 3e5, 3500.0]], (n, 1))
    rep = like.replicate(np.zeros((n, 9)), psi, rng)
    cov = _covariance_by_hand(points, psi[0], std)
    assert np.all(np.abs(rep.mean(axis=0) - mean) < 4 * np.sqrt(np.diag(cov) / n))
    se = np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov ** 2) / n)
    assert np.all(np.abs(np.cov(rep.T) - cov) < 4 * se)

    class _Post:
        pass
    post = _Post()
    post.like = like
    check = predictive_check(post, np.zeros((n, 9)), psi, points, rng)
    assert check['of'] == 18 and check['inside_90'] == 18           # the data are the mean here
    f0 = check['points'][0]['frequency_hz']
    half = 1.645 * math.sqrt(cov[0, 0])
    assert f0['p05'] == pytest.approx(mean[0] - half, abs=0.05 * half)
    assert f0['p95'] == pytest.approx(mean[0] + half, abs=0.05 * half)
    assert 0.45 < f0['share_below'] < 0.55


def test_priors_are_the_stated_densities_and_zero_outside_their_support():
    p = Prior('lognormal', 100.0, 5000.0, 1000.0, 0.7, log=True)
    x = np.array([300.0, 1000.0, 2500.0])
    ref = stats.norm(math.log(1000.0), 0.7).logpdf(np.log(x))        # normal in the log, the sampler's coordinate
    assert np.allclose(p.log_density(x) - p.log_density(x)[1], ref - ref[1])
    assert np.all(np.isneginf(p.log_density(np.array([50.0, 6000.0]))))
    n = Prior('normal', 18e-6, 32e-6, 24e-6, 3e-6)
    assert n.log_density(np.array([27e-6]))[0] - n.log_density(np.array([24e-6]))[0] == pytest.approx(-0.5)
    assert set(PRIORS) >= {'clearance', 'discharge_coefficient', 'rotor.ball_damping'}
    assert all(p.basis for p in PRIORS.values())


def test_history_matchings_cut_takes_only_what_no_measured_rig_could_be():
    """A point whose numbers are the measured ones is plausible; one frequency 41 Hz off,
    a growing (-0.06) or an overdamped (0.7) mode, or a number missing, is not; 39 Hz
    off and -0.04 still are (the cut is far outside the likelihood, not inside it)."""
    from hgb_model.studies import implausible
    points = read_points()
    obs = observable_columns(points)
    row = dict(zip(obs, [p['frequency_hz'] for p in points] + [p['damping_factor'] for p in points]))
    assert not implausible(row, points)
    for col, value, expected in ((obs[4], points[4]['frequency_hz'] + 41.0, True),
                                 (obs[4], points[4]['frequency_hz'] - 39.0, False),
                                 (obs[12], -0.06, True), (obs[12], -0.04, False), (obs[12], 0.7, True),
                                 (obs[0], math.nan, True)):
        assert implausible({**row, col: value}, points) is expected, (col, value)


def _bounds(name):
    p = PRIORS[name]
    return (math.log(p.lo), math.log(p.hi)) if p.log else (p.lo, p.hi)


def _physical(U):
    X = np.empty_like(U)
    for j, n in enumerate(NAMES):
        lo, hi = _bounds(n)
        v = lo + U[:, j] * (hi - lo)
        X[:, j] = np.exp(v) if PRIORS[n].log else v
    return X


def _toy(U, points):
    """The synthetic model: frequencies and damping factors and thresholds, smooth in the
    inputs' unit coordinates (d stable everywhere)."""
    P = np.array([p['pressure_pa'] for p in points]) / 1e5
    V = np.array([p['speed_rpm'] for p in points]) / 1e3
    f = 100 + 20 * U[:, [0]] + 10 * U[:, [2]] + 3 * P[None] + 0.5 * V[None] + U[:, [8]] * P[None]
    z = 0.02 + 0.05 * U[:, [3]] + 0.03 * U[:, [0]] * (8 - P[None]) / 4 + 0.001 * V[None]
    thr = np.c_[10000 + 8000 * U[:, 0] + 3000 * U[:, 3], 15000 + 5000 * U[:, 2], 14000 + 9000 * U[:, 8],
                np.full(len(U), np.nan), 20000 + 15000 * U[:, 3]]
    return f, z, thr


@pytest.fixture(scope='module')
def toy_study(tmp_path_factory):
    import pyarrow as pa
    import pyarrow.parquet as pq
    points = read_points()
    U = qmc.Sobol(len(NAMES), seed=3).random(128)
    f, z, thr = _toy(U, points)
    cols = {'point': np.arange(len(U)), **{n: _physical(U)[:, j] for j, n in enumerate(NAMES)}}
    obs = observable_columns(points)
    cols.update({c: f[:, k] for k, c in enumerate(obs[:9])})
    cols.update({c: z[:, k] for k, c in enumerate(obs[9:])})
    cols.update({f'threshold_{s}_rpm': thr[:, k] for k, s in enumerate('abcde')})
    # where the clearance is the smallest tenth the bearing "cannot carry the rotor"
    carried = U[:, 0] >= 0.1
    for c in obs + [f'threshold_{s}_rpm' for s in 'abcde']:
        cols[c] = np.where(carried, cols[c], np.nan)
    cols['status'] = ['ok' if c else "BearingError: 'no equilibrium found inside the clearance: the load is too "
                      "large'" for c in carried]
    d = tmp_path_factory.mktemp('toy_study')
    pq.write_table(pa.table(cols), d / 'results.parquet')
    (d / 'study.json').write_text(json.dumps({'digest': 'toy', 'spec': {
        'parameters': NAMES, 'observables': 'vertical', 'refit': [], 'strategies': list('abcde'),
        'speeds': [2000.0, 40000.0], 'grid': [48, 16]}}))
    return d


def test_the_fast_prediction_is_scikit_learns(toy_study):
    from hgb_model.studies import read_results
    rows = read_results(toy_study / 'results.parquet')
    sur = train_surrogate(rows, NAMES, ['obs_f_400000_2000', 'threshold_a_rpm'],
                          {n for n, p in PRIORS.items() if p.log}, 40000.0, restarts=0)
    U = np.random.default_rng(1).random((20, len(NAMES)))
    mean, std = sur.predict(U)
    for k, name in enumerate(sur.outputs):
        m, s = sur.models[name].predict(U, return_std=True)
        # the standard deviation to the last digits the variance's cancellation leaves (const - k^T K^-1 k)
        assert np.allclose(mean[:, k], m, rtol=1e-9, atol=1e-7) and np.allclose(std[:, k], s, rtol=1e-3, atol=1e-9)
    assert sur.rmse['obs_f_400000_2000'] < 0.05           # Hz, held out: the toy is smooth
    assert 0.0 <= sur.coverage['threshold_a_rpm'] <= 1.0
    # the points without an equilibrium: the classifier says "not carried" there, and the posterior's prior is 0
    assert sur.infeasible == int(np.sum(qmc.Sobol(len(NAMES), seed=3).random(128)[:, 0] < 0.1))
    grid = np.full((5, len(NAMES)), 0.5)
    grid[:, 0] = [0.02, 0.05, 0.3, 0.6, 0.9]
    physical = _physical(grid)
    assert list(sur.feasible(sur.unit(physical))) == [False, False, True, True, True]
    assert sur.feasible(np.zeros((0, len(NAMES)))).shape == (0,)


def test_posterior_of_a_known_truth_holds_it_and_says_when_it_has_not_converged(toy_study, tmp_path):
    """Data made from the toy at a truth with the stated noise: every threshold's 90 %
    interval holds the truth's, the clearance's too; a run too short for R-hat 1.01 and
    an ESS of 400 exits 1 naming the parameters that failed."""
    points = read_points()
    truth = np.array([[0.5, 0.5, 0.4, 0.5, 0.5, 0.5, 0.5, 0.5, 0.6]])
    f, z, thr = _toy(truth, points)
    rng = np.random.default_rng(5)
    table = tmp_path / 'measured.csv'
    table.write_text('pressure_pa,speed_rpm,frequency_hz,damping_factor\n' + ''.join(
        f'{p["pressure_pa"]:.0f},{p["speed_rpm"]:.0f},{f[0, k] + rng.normal(0, 0.5):.4f},'
        f'{z[0, k] + rng.normal(0, SIGMA_ZETA):.5f}\n' for k, p in enumerate(points)))
    out = tmp_path / 'post'
    rc = model_main(['posterior', str(toy_study), '--out', str(out), '--burn', '200', '--steps', '300',
                     '--check', '0', '--refine', '0', '--gp-restarts', '0', '--table', str(table), '--json'])
    s = json.loads((out / 'summary.json').read_text())
    assert (out / 'draws.parquet').exists()
    for k, st in enumerate('abcde'):
        q = s['thresholds'][st]
        if np.isnan(thr[0, k]):
            assert q['p_stable'] > 0.99 and q['p50'] is None
        else:
            assert q['p05'] <= thr[0, k] <= q['p95'], (st, q, thr[0, k])
    c = s['parameters']['clearance']
    assert c['p05'] <= 25e-6 <= c['p95']
    for _name, v in s['conclusions'].items():
        assert 0 <= v['interval'][0] <= v['p'] <= v['interval'][1] <= 1
    # the posterior predictive of the data made from the truth: most measured numbers inside their 90 %
    assert s['predictive']['of'] == 18 and s['predictive']['inside_90'] >= 14
    assert s['threshold_range_rpm'] == [2000.0, 40000.0]
    d = s['diagnostics']
    assert rc == (0 if d['passed'] else 1)
    if not d['passed']:
        assert d['failed'] and all(('R-hat of' in f) or ('bulk ESS of' in f) for f in d['failed'])


def test_schedule_margin_from_the_posteriors_draws(tmp_path, capsys):
    """The factor from a posterior's draws: the smallest over a-e of the (1 - C) quantile
    of draw / point (a draw stable in range above any), at most 1; a strategy stable at
    its point has none; a folder without draws, or --posterior without --confidence,
    is refused (exit 2)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from hgb_model.studies import posterior_factor
    rng = np.random.default_rng(4)
    n = 2000
    cols = {'threshold_a_rpm': rng.normal(10000, 500, n), 'threshold_b_rpm': rng.normal(18000, 3000, n),
            'threshold_c_rpm': rng.normal(15000, 1000, n), 'threshold_d_rpm': np.full(n, np.nan),
            'threshold_e_rpm': np.where(rng.random(n) < 0.5, np.nan, rng.normal(30000, 2000, n))}
    pq.write_table(pa.table(cols), tmp_path / 'draws.parquet')
    points = {'a': 10000.0, 'b': 18000.0, 'c': 15000.0, 'd': None, 'e': 30000.0}
    f, info = posterior_factor(0.95, tmp_path, points)
    expected = {s: np.quantile(np.where(np.isnan(cols[f'threshold_{s}_rpm']), np.inf, cols[f'threshold_{s}_rpm'])
                               / points[s], 0.05, method='inverted_cdf') for s in 'abce'}
    assert set(info['per_strategy']) == set('abce')
    assert all(info['per_strategy'][s] == pytest.approx(expected[s]) for s in 'abce')
    assert f == pytest.approx(min(expected.values()))
    assert 0.70 < info['per_strategy']['b'] < 0.76          # 1 - 1.645 x 3000 / 18000 = 0.726
    assert info['per_strategy']['e'] > info['per_strategy']['c'] - 0.2      # half its draws stable
    # a summary without its draws: the thresholds' lower quantiles it keeps give the same factor at a level,
    # a lower (safer) one between levels
    levels = [round(0.01 * k, 2) for k in range(1, 51)]
    tails = {st: [None if np.isinf(x) else float(x) for x in np.quantile(
        np.where(np.isnan(cols[f'threshold_{st}_rpm']), np.inf, cols[f'threshold_{st}_rpm']), levels,
        method='inverted_cdf')] for st in 'abcde'}
    summary = tmp_path / 'summary' / 'summary.json'
    summary.parent.mkdir()
    q = {'p05': 1.0, 'p50': 1.0, 'p95': 1.0, 'p_stable': 0.0}
    body = {'thresholds': {st: q for st in 'abcde'},
            'conclusions': {c: {'p': 0.5, 'mc_se': 0.01, 'interval': [0.4, 0.6]} for c in ('i', 'ii', 'iii')},
            'sampler': {'draws': n}}
    summary.write_text(json.dumps({**body, 'threshold_tails': {'levels': levels, 'rpm': tails}}))
    f_tail, info_tail = posterior_factor(0.95, summary.parent, points)
    assert f_tail == pytest.approx(f) and info_tail['quantile_level'] == 0.05 and info_tail['samples'] == n
    assert posterior_factor(0.955, summary, points)[0] <= f_tail
    summary.write_text(json.dumps(body))
    with pytest.raises(Exception, match='no threshold_tails'):
        posterior_factor(0.95, summary, points)
    summary.write_text(json.dumps({'sampler': {'draws': n}}))
    with pytest.raises(Exception, match='not a summary.json of hgb-model posterior'):
        posterior_factor(0.95, summary, points)
    # the shipped posterior is of the shipped files: refused for a schedule on other files
    other = {'bearing': {'sha256': '0' * 64}, 'rotor': {'sha256': '0' * 64}}
    with pytest.raises(Exception, match='the shipped posterior is of the shipped bearing and rotor'):
        posterior_factor(0.95, 'shipped', points, made_from=other)
    assert model_main(['schedule', '--speeds', '4000:6000:1000', '--out', str(tmp_path / 's.yaml'),
                       '--confidence', '0.95', '--posterior', str(tmp_path / 'none')]) == 2
    assert 'no draws.parquet' in capsys.readouterr().err
    assert model_main(['schedule', '--speeds', '4000:6000:1000', '--out', str(tmp_path / 's.yaml'),
                       '--posterior', str(tmp_path)]) == 2
    assert 'read with --confidence' in capsys.readouterr().err


def test_the_reports_table_5_is_the_shipped_posteriors_for_the_shipped_files_only(tmp_path):
    """The report's Table 5 intervals: the shipped posterior's quantiles when the report
    runs the shipped bearing and rotor (by their SHA-256), none for other files (it says
    why), a summary given by --posterior (a file or its folder), a file that is not one
    refused naming what it lacks."""
    import hashlib
    from importlib import resources

    from hgb_core.cli_common import UsageError
    from hgb_model.studies import posterior_section, read_posterior
    data = resources.files('hgb_model') / 'data'
    made = {k: {'sha256': hashlib.sha256((data / f'rig_{k}.yaml').read_bytes()).hexdigest()} for k in ('bearing', 'rotor')}
    shipped = json.loads((data / 'posterior_summary.json').read_text())
    post, why = read_posterior(None, made)
    assert post == shipped and 'posterior_summary.json' in why
    text = '\n'.join(posterior_section(post, why))
    for s in 'abcde':
        q = shipped['thresholds'][s]
        cells = ['stable' if q[k] is None else f'{q[k]:.0f}' for k in ('p05', 'p50', 'p95')]
        assert f'| {s} | ' in text and ' | '.join(cells) in text
    assert f'i {shipped["conclusions"]["i"]["p"]:.3f}' in text
    other = {**made, 'rotor': {'sha256': '0' * 64}}
    post, why = read_posterior(None, other)
    assert post is None and 'No posterior intervals' in posterior_section(post, why)[0]
    (tmp_path / 'summary.json').write_text(json.dumps(shipped))
    assert read_posterior(tmp_path, other)[0] == shipped
    (tmp_path / 'bad.json').write_text(json.dumps({'thresholds': {'a': {}}}))
    with pytest.raises(UsageError, match='not a summary.json of hgb-model posterior'):
        read_posterior(tmp_path / 'bad.json', other)
    with pytest.raises(UsageError, match='summary.json'):
        read_posterior(tmp_path / 'missing', other)
