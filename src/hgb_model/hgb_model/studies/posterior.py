"""Bayesian calibration of the rig model to Tables 3-4 (ROS-free): priors with their
physical basis, a likelihood with separate measurement errors for frequency and damping
and a Kennedy-O'Hagan discrepancy, sampled with emcee on a checked surrogate
(:mod:`.surrogate`), diagnosed with ArviZ (``hgb-model posterior``, docs/fidelity.md).

The data y are the 9 frequencies and 9 damping factors of Tables 3-4; the model eta(theta)
is the full model's (the surrogate's) numbers under the vertical rule.  Then

    y = eta(theta) + delta + eps,   eps ~ N(0, diag(sigma_f^2, sigma_zeta^2) + surrogate error^2)
    delta ~ GP(0, a^2 exp(-dP^2 / 2 l_P^2 - dV^2 / 2 l_V^2)),  a = a_f for frequency, a_zeta for damping

with the discrepancy's hyperparameters (a_f, a_zeta, l_P, l_V) inferred with theta; delta
is integrated out (its covariance adds to the noise's), so the likelihood is one normal
density of y.  The surrogate's error is its RMSE on held-out full-model points, per
output.  sigma_f 0.51 Hz (the table's second differences in speed,
hgb_model.studies.consistency); sigma_zeta 0.0029, the two-decimal rounding's (0.01 /
sqrt 12).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .consistency import frequency_scatter

#: sigma_zeta: a damping factor given to two decimals, rounded: uniform over 0.01.
SIGMA_ZETA = 0.01 / math.sqrt(12.0)


@dataclass(frozen=True)
class Prior:
    """One input's prior in the study's name: ``kind`` 'uniform' on [lo, hi], or
    'normal' / 'lognormal' of (centre, sd of it or of its log) truncated to [lo, hi];
    ``log``: the surrogate and the sampler work on its logarithm; ``basis``: why."""

    kind: str
    lo: float
    hi: float
    centre: float = math.nan
    sd: float = math.nan
    log: bool = False
    basis: str = ''

    def log_density(self, x: np.ndarray) -> np.ndarray:
        """log p(x) up to a constant, on the sampler's coordinate (log x where ``log``)."""
        x = np.asarray(x, float)
        inside = (x >= self.lo) & (x <= self.hi)
        if self.kind == 'uniform':
            out = np.zeros_like(x)                            # flat in the coordinate sampled
        elif self.kind == 'lognormal':
            out = -0.5 * ((np.log(x) - math.log(self.centre)) / self.sd) ** 2
        else:
            out = -0.5 * ((x - self.centre) / self.sd) ** 2
        return np.where(inside, out, -np.inf)


#: The calibration's inputs (the training study's names) and their priors.
PRIORS = {
    'clearance': Prior('normal', 18e-6, 32e-6, 24e-6, 3e-6, basis='an aerostatic journal of 40 mm at C/R about 1e-3 '
                       '(design practice 0.6-1.5e-3); the shipped refit 24.0 µm'),
    'orifices.throttle_area': Prior('uniform', 2.5e-8, 1.5e-7, log=True, basis='from a pin annulus of a few um to '
                                    'the curtain\'s own area 0.7 pi d C = 1.05e-7 m^2; log-uniform'),
    'rotor.ball_stiffness': Prior('lognormal', 1e6, 1e7, 3e6, 0.7, log=True, basis='a small ball bearing in a '
                                  'compliant housing: 1e6-1e7 N/m, median 3e6, a factor 2 at 1 sigma'),
    'rotor.ball_damping': Prior('lognormal', 100.0, 5000.0, 1000.0, 0.7, log=True, basis='of the order of '
                                '1 kN s/m (a ball bearing with its housing), a factor 2 at 1 sigma'),
    'orifices.pocket_volume': Prior('uniform', 1e-9, 5e-8, log=True, basis='the 2 mm bore 1 mm deep (3 mm^3) '
                                    'up to a 50 mm^3 plenum; log-uniform'),
    'length_to_diameter': Prior('uniform', 0.75, 1.25, basis='L / D not given by the paper for the gas bearing'),
    'orifices.axial_fraction': Prior('uniform', 0.3, 0.5, basis='the orifices\' plane centred (0.5) or off it'),
    'orifices.dead_volume': Prior('uniform', 0.0, 1e-6, basis='the unfed orifices\' feed lines, 0 to 1 cm^3'),
    'discharge_coefficient': Prior('uniform', 0.6, 1.2, basis='the curtain\'s C_d over the CFD\'s turbulence '
                                   'models: k-epsilon 0.68-0.72, k-omega SST and its transition model 0.82-1.16, '
                                   'laminar 0.86-1.16 (docs/cfd.md)'),
}
#: The discrepancy's hyperparameters: log-normal (median, sd of the log).
HYPER = {'discrepancy_f_hz': (1.0, 1.0), 'discrepancy_zeta': (0.005, 1.0),
         'length_pressure_pa': (400e3, 0.5), 'length_speed_rpm': (4000.0, 0.5)}
HYPER_BASIS = ('a_f and a_zeta: a form error of the order of the measurement errors, a factor e at 1 sigma; '
               'l_P and l_V: a smooth function over the tables\' 400 kPa x 4000 rpm, a factor 1.6 at 1 sigma')


class Likelihood:
    """log p(y | theta, psi) on the surrogate, vectorised over walkers."""

    def __init__(self, surrogate, points, observables: list[str]):
        self.sur = surrogate
        self.obs = observables
        n = len(points)
        self.y = np.array([p['frequency_hz'] for p in points] + [p['damping_factor'] for p in points], float)
        self.noise = np.r_[np.full(n, frequency_scatter(points) ** 2), np.full(n, SIGMA_ZETA ** 2)]
        P = np.array([p['pressure_pa'] for p in points], float)
        V = np.array([p['speed_rpm'] for p in points], float)
        self.dP2 = (P[:, None] - P[None, :]) ** 2
        self.dV2 = (V[:, None] - V[None, :]) ** 2
        self.n = n

    def discrepancy(self, psi: np.ndarray) -> np.ndarray:
        """The discrepancy's covariance (m, 2n, 2n) for hyperparameters psi (m, 4), natural units."""
        a_f, a_z, lp, lv = (psi[:, k][:, None, None] for k in range(4))
        k = np.exp(-0.5 * self.dP2[None] / lp ** 2 - 0.5 * self.dV2[None] / lv ** 2)
        out = np.zeros((psi.shape[0], 2 * self.n, 2 * self.n))
        out[:, :self.n, :self.n] = a_f ** 2 * k
        out[:, self.n:, self.n:] = a_z ** 2 * k
        return out

    def covariance(self, psi: np.ndarray) -> np.ndarray:
        """The data's covariance about the surrogate's mean (m, 2n, 2n): the discrepancy's, the
        measurement noise and the surrogate's held-out error."""
        cov = self.discrepancy(psi)
        idx = np.arange(2 * self.n)
        cov[:, idx, idx] += self.noise[None] + self.sur.error(self.obs)[None] ** 2
        return cov

    def replicate(self, U: np.ndarray, psi: np.ndarray, rng) -> np.ndarray:
        """Replicated data (m, 2n) at posterior draws: one draw of the likelihood's normal
        at each (the posterior predictive of Tables 3-4; frequencies in Hz, then damping
        factors)."""
        mean, _ = self.sur.predict(U, self.obs, std=False)
        L = np.linalg.cholesky(self.covariance(psi))
        return mean + np.einsum('mij,mj->mi', L, rng.standard_normal(mean.shape))

    def __call__(self, U: np.ndarray, psi: np.ndarray) -> np.ndarray:
        mean, _ = self.sur.predict(U, self.obs, std=False)
        cov = self.covariance(psi)
        r = self.y[None] - mean
        L = np.linalg.cholesky(cov)
        z = np.linalg.solve(L, r[..., None])[..., 0]
        return -0.5 * np.sum(z ** 2, axis=1) - np.sum(np.log(np.diagonal(L, axis1=1, axis2=2)), axis=1)


class Posterior:
    """The posterior density over the sampler's coordinates: the inputs on the unit cube
    of the surrogate's cloud, then the log of each hyperparameter."""

    def __init__(self, surrogate, points, observables, priors=None):
        self.sur = surrogate
        self.priors = [(priors or PRIORS)[n] for n in surrogate.inputs]
        self.like = Likelihood(surrogate, points, observables)
        self.names = list(surrogate.inputs) + list(HYPER)
        self.ndim = len(self.names)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(unit-cube inputs, physical inputs, hyperparameters) of sampler points (m, ndim)."""
        d = len(self.sur.inputs)
        U = x[:, :d]
        return U, self.sur.physical(np.clip(U, 0.0, 1.0)), np.exp(x[:, d:])

    def log_prior(self, x: np.ndarray) -> np.ndarray:
        U, X, psi = self.split(x)
        inside = np.all((U >= 0) & (U <= 1), axis=1)
        inside[inside] = self.sur.feasible(U[inside])            # Tables 3-4 were measured on a floating rotor
        out = np.where(inside, 0.0, -np.inf)
        for j, p in enumerate(self.priors):
            out = out + p.log_density(X[:, j])
        for k, (median, sd) in enumerate(HYPER.values()):
            out = out - 0.5 * ((np.log(psi[:, k]) - math.log(median)) / sd) ** 2
        return out

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        lp = self.log_prior(x)
        ok = np.isfinite(lp)
        out = np.full(x.shape[0], -np.inf)
        if ok.any():
            U, _, psi = self.split(x[ok])
            out[ok] = lp[ok] + self.like(U, psi)
        return out

    def prior_draws(self, n: int, rng) -> np.ndarray:
        """n draws of the sampler's coordinates from the prior (a normal truncated to the support:
        scipy's ``truncnorm``)."""
        from scipy.stats import truncnorm              # scipy.stats costs a command's start-up: here only
        d = len(self.sur.inputs)
        cols = []
        for p in self.priors:
            lo, hi = (math.log(p.lo), math.log(p.hi)) if p.log else (p.lo, p.hi)
            if p.kind == 'uniform':
                v = rng.uniform(lo, hi, n)
            else:
                c = math.log(p.centre) if p.kind == 'lognormal' else p.centre
                v = truncnorm.rvs((lo - c) / p.sd, (hi - c) / p.sd, loc=c, scale=p.sd, size=n, random_state=rng)
            cols.append(np.exp(v) if p.log else v)
        U = self.sur.unit(np.array(cols).T)
        psi = np.array([rng.normal(math.log(m), s, n) for m, s in HYPER.values()]).T
        return np.hstack([U[:, :d], psi])
