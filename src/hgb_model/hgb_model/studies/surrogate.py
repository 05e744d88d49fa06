"""A Gaussian-process surrogate of the full model on a study's evaluations (ROS-free;
scikit-learn): the model's 18 numbers of Tables 3-4 and thresholds a-e as functions of
the uncertain inputs, with its error measured on held-out full-model points.

Inputs are mapped to the unit cube of the training cloud (log first where the prior is
on the log); one GP per output (a constant times an anisotropic squared-exponential
kernel plus a white term, hyperparameters by maximum marginal likelihood, scikit-learn's
``GaussianProcessRegressor``).  A threshold is fitted on its logarithm; a point stable in
the searched range enters at the range's top (the surrogate then says "stable" where it
predicts the top: :data:`STABLE_MARGIN`).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

#: A predicted log-threshold within this of the range's top reads as stable in range.
STABLE_MARGIN = 0.01
#: The share of the cloud held out to measure the surrogate's error.
HOLD_OUT = 0.2
#: A study's status where the bearing cannot carry the rotor: no such rotor floated on the rig.
NO_EQUILIBRIUM = 'no equilibrium found inside the clearance'


@dataclass
class Surrogate:
    """GPs of ``outputs`` over ``inputs`` (names); ``log_inputs`` those mapped by log;
    ``lo``, ``hi`` the transformed training cloud's box; ``rmse`` each output's error on
    the held-out points (its units; log units for thresholds) and ``coverage`` the share
    of held-out points within the GP's own 2-sigma band."""

    inputs: list[str]
    outputs: list[str]
    log_inputs: set[str]
    lo: np.ndarray
    hi: np.ndarray
    models: dict = field(default_factory=dict)
    rmse: dict = field(default_factory=dict)
    coverage: dict = field(default_factory=dict)
    trained_on: int = 0
    #: a GP of +1 (the bearing carries the rotor, the point is plausible) / -1 (no
    #: equilibrium in the clearance, or excluded) over the cloud; None: no such point
    feasible_model: object = None
    infeasible: int = 0
    _fast: dict = field(default_factory=dict, repr=False)

    def feasible(self, U: np.ndarray) -> np.ndarray:
        """Where the bearing carries the rotor (the classifier's sign), at unit-cube points."""
        U = np.atleast_2d(np.asarray(U, float))
        if self.feasible_model is None or U.shape[0] == 0:
            return np.ones(U.shape[0], bool)
        if 'feasible' not in self._fast:
            self._fast['feasible'] = _fast(self.feasible_model)
        return _fast_predict(self._fast['feasible'], U, False)[0] > 0

    def unit(self, X: np.ndarray) -> np.ndarray:
        """Physical inputs (n, d) to the unit cube of the training cloud."""
        return (logged(X, self.inputs, self.log_inputs) - self.lo) / (self.hi - self.lo)

    def physical(self, U: np.ndarray) -> np.ndarray:
        """Unit-cube points back to physical inputs."""
        X = self.lo + np.asarray(U, float) * (self.hi - self.lo)
        for j, name in enumerate(self.inputs):
            if name in self.log_inputs:
                X[:, j] = np.exp(X[:, j])
        return X

    def predict(self, U: np.ndarray, names=None, std: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Mean and standard deviation (n, k) of outputs ``names`` (default all) at
        unit-cube points U (n, d): scikit-learn's ``predict(return_std=True)``, computed
        from the fitted GPs' own factors (:func:`_fast`; the sampler calls it a hundred
        thousand times); ``std`` False: the mean alone (and None), without the variance's
        triangular solve."""
        names = list(names or self.outputs)
        U = np.atleast_2d(np.asarray(U, float))
        mean = np.empty((U.shape[0], len(names)))
        sd = np.empty_like(mean) if std else None
        for k, name in enumerate(names):
            if name not in self._fast:
                self._fast[name] = _fast(self.models[name])
            m, s = _fast_predict(self._fast[name], U, std)
            mean[:, k] = m
            if std:
                sd[:, k] = s
        return mean, sd

    def error(self, names) -> np.ndarray:
        """The held-out RMSE of outputs ``names`` (0 where none was measured)."""
        return np.nan_to_num(np.array([self.rmse.get(n, 0.0) for n in names], float))


def logged(X: np.ndarray, inputs, log_inputs) -> np.ndarray:
    """Physical inputs (n, d) with the columns of ``log_inputs`` by their logarithm."""
    X = np.array(X, float, copy=True)
    for j, name in enumerate(inputs):
        if name in log_inputs:
            X[:, j] = np.log(X[:, j])
    return X


def _fast(gp) -> tuple:
    """A fitted GaussianProcessRegressor's prediction factors: training inputs over the
    length scales, alpha, its Cholesky factor L, the constant, the white noise, the
    targets' normalisation."""
    k = gp.kernel_
    const, rbf, white = k.k1.k1.constant_value, k.k1.k2.length_scale, k.k2.noise_level
    return (gp.X_train_ / rbf, np.asarray(rbf, float), gp.alpha_.ravel(), gp.L_, const, white,
            float(np.ravel(gp._y_train_mean)[0]), float(np.ravel(gp._y_train_std)[0]))


def _fast_predict(f: tuple, U: np.ndarray, std: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    from scipy.linalg import solve_triangular
    from scipy.spatial.distance import cdist
    Xs, ls, alpha, L, const, white, y_mean, y_std = f
    Ks = const * np.exp(-0.5 * cdist(U / ls, Xs, 'sqeuclidean'))
    mean = Ks @ alpha * y_std + y_mean
    if not std:
        return mean, None
    v = solve_triangular(L, Ks.T, lower=True, check_finite=False)
    var = np.clip(const + white - np.sum(v ** 2, axis=0), 0, None)
    return mean, np.sqrt(var) * y_std


def _gp(d: int, restarts: int = 1):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.full(d, 0.5), (1e-2, 1e2)) + WhiteKernel(1e-4, (1e-9, 1e-1))
    return GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=restarts, random_state=0)


def target(rows: list[dict], name: str, top_rpm: float) -> np.ndarray:
    """An output's training values: thresholds as log rpm (stable in range: the top)."""
    v = np.array([r.get(name, math.nan) for r in rows], float)
    if name.startswith('threshold_'):
        v = np.where(np.isnan(v), top_rpm, v)
        return np.log(v)
    return v


def train(rows: list[dict], inputs: list[str], outputs: list[str], log_inputs, top_rpm: float,  # noqa: PLR0913 - keyword options of a public entry point, each documented
          seed: int = 0, progress=None, restarts: int = 1, excluded=None) -> Surrogate:
    """A surrogate of ``outputs`` trained on the study's ok rows but the ``excluded``
    ones (a predicate of a row); each output's error measured on a held-out fifth first
    (then it is refitted on every row); ``restarts`` of each GP's hyperparameter search
    from random starts.  The classifier's "no" class: the rows without an equilibrium
    and the excluded ones."""
    excluded = excluded or (lambda row: False)
    ok, bad = [], []
    for r in rows:
        if r.get('status') == 'ok':
            (bad if excluded(r) else ok).append(r)
        elif NO_EQUILIBRIUM in str(r.get('status')):
            bad.append(r)
    X = np.array([[r[n] for n in inputs] for r in ok], float)
    T = logged(X, inputs, log_inputs)
    lo, hi = T.min(axis=0), T.max(axis=0)
    sur = Surrogate(list(inputs), list(outputs), set(log_inputs), lo, hi, trained_on=len(ok))
    U = sur.unit(X)
    rng = np.random.default_rng(seed)
    held = rng.random(len(ok)) < HOLD_OUT
    for k, name in enumerate(outputs):
        y = target(ok, name, top_rpm)
        use = np.isfinite(y)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')          # hyperparameters at their bounds: reported by the error below
            gp = _gp(len(inputs), restarts).fit(U[use & ~held], y[use & ~held])
            test = use & held
            mu, sd = gp.predict(U[test], return_std=True)
            sur.rmse[name] = float(np.sqrt(np.mean((mu - y[test]) ** 2))) if test.any() else math.nan
            sur.coverage[name] = float(np.mean(np.abs(mu - y[test]) <= 2 * sd)) if test.any() else math.nan
            sur.models[name] = _gp(len(inputs), restarts).fit(U[use], y[use])
        if progress:
            progress(k + 1, len(outputs))
    if bad:
        Xb = sur.unit(np.array([[r[n] for n in inputs] for r in bad], float))
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            sur.feasible_model = _gp(len(inputs), restarts).fit(np.vstack([U, Xb]), np.r_[np.ones(len(ok)), -np.ones(len(bad))])
        sur.infeasible = len(bad)
    return sur
