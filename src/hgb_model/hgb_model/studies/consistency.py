"""What "consistent with Tables 3-4" means (ROS-free): a chi-square of the model's
natural frequencies and damping factors against the measured ones, each residual
over its measurement's standard deviation, against the chi-square distribution's
95 % point.

The standard deviations (docs/fidelity.md says why):

* **sigma_f, from the data's own scatter.**  The paper gives one frequency per
  pressure and speed and no method or record length, so the scatter is estimated
  from the table itself.  At each pressure the three speeds are equally spaced, and
  the frequency is smooth in speed, so the second difference d = f_1 - 2 f_2 + f_3
  is noise: var d = 6 sigma^2.  Pooled over the pressures: sigma_f = sqrt(mean d^2 / 6),
  0.51 Hz on Tables 3-4 (:func:`frequency_scatter`).
* **sigma_zeta = 0.005**: the damping factors are given to two decimals (a rounding
  error of at most 0.005), and their own scatter over speed is within it (0.12,
  0.11, 0.11 at 400 kPa).  The bound, not the rounding's standard deviation 0.0029
  (:data:`hgb_model.studies.posterior.SIGMA_ZETA`, the posterior's): a conservative cut.
* **The model's form error.**  No rotor-bearing model with these parameters follows
  the rig's frequency rising 4 % with speed at 400 kPa (docs/fidelity.md); with
  the measurement sigmas alone the shipped default has chi^2 / dof = B^2 = 82.4 / 14
  = 5.9 at 48x16 (18 numbers, its four fitted parameters; B = 2.4; its fit is the best known).  As for inconsistent data (the Particle Data Group's scale factor), both
  sigmas are scaled by B, :data:`SCALE`: the best model is then a typical fit, and a
  parameter set is consistent when its chi^2 / B^2 is below the 95 % point of
  chi^2 with m - p degrees of freedom (m residuals, p parameters fitted to them).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hgb_core.errors import ModelError

#: The damping factor's standard deviation: the two-decimal rounding's bound.
DAMPING_SIGMA = 0.005
#: The scale factor B of the sigmas: sqrt(chi^2 / dof) of the shipped default's fit
#: at 48x16 with the measurement sigmas alone (test_consistency recomputes it).
SCALE = 2.4
#: The confidence level of the consistent region.
LEVEL = 0.95


def frequency_scatter(points) -> float:
    """sigma_f (Hz) from the second differences in speed at each pressure (three or
    more equally spaced speeds; others are skipped)."""
    by_p: dict = {}
    for p in points:
        by_p.setdefault(round(p['pressure_pa']), []).append((p['speed_rpm'], p['frequency_hz']))
    d2 = []
    for rows in by_p.values():
        rows.sort()
        for a, b, c in zip(rows, rows[1:], rows[2:]):
            if abs((b[0] - a[0]) - (c[0] - b[0])) < 1e-6 * max(1.0, c[0]):
                d2.append((a[1] - 2 * b[1] + c[1]) ** 2)
    if not d2:
        raise ModelError('no three equally spaced speeds at one pressure: the frequency scatter is unknown')
    return float(np.sqrt(np.mean(d2) / 6))


@dataclass(frozen=True)
class Sigma:
    """The residuals' standard deviations: sigma_f (Hz; None: :func:`frequency_scatter`
    of the points), sigma_zeta, both times ``scale``."""

    frequency_hz: float | None = None
    damping: float = DAMPING_SIGMA
    scale: float = SCALE

    def of(self, points) -> tuple[float, float]:
        sf = self.frequency_hz if self.frequency_hz is not None else frequency_scatter(points)
        return sf * self.scale, self.damping * self.scale

    def residuals(self, points, f, z) -> np.ndarray:
        """(f - f_meas) / sigma_f and, where measured, (zeta - zeta_meas) / sigma_zeta."""
        sf, sz = self.of(points)
        fm = np.array([p['frequency_hz'] for p in points])
        zm = np.array([p.get('damping_factor', np.nan) for p in points], float)
        use = np.isfinite(zm)
        return np.r_[(np.asarray(f) - fm) / sf, (np.asarray(z) - zm)[use] / sz]


def chi_square(points, f, z, sigma: Sigma | None = None) -> float:
    """The chi-square of model frequencies f (Hz) and damping factors z at the points."""
    r = (sigma or Sigma()).residuals(points, f, z)
    return float(r @ r)


def reference_points(points, reference: str = 'frequency_hz'):
    """The points with the columns fitted to as ``frequency_hz`` and ``damping_factor``:
    the measured ones, or ``mre_frequency_hz`` (and ``mre_damping_factor``), the paper's
    own model's.  BearingError when a point lacks them."""
    if reference == 'frequency_hz':
        return points
    from hgb_model.film import BearingError
    damping = reference.replace('frequency_hz', 'damping_factor')
    missing = [k for k, p in enumerate(points, start=1) if reference not in p]
    if missing:
        raise BearingError(f'the measured table has no {reference} column at point(s) {missing[:5]} '
                           '(--reference paper-mre needs the paper\'s MRE columns, as paper_tables34.csv has)')
    return [{**p, 'frequency_hz': p[reference], 'damping_factor': p.get(damping, np.nan)} for p in points]


def residual_count(points) -> int:
    """m: one residual per measured frequency and one per measured damping factor."""
    return len(points) + sum(np.isfinite(p.get('damping_factor', np.nan)) for p in points)


def limit(points, fitted: int, level: float = LEVEL) -> float:
    """The largest consistent chi-square: the ``level`` point of chi^2 with m - p degrees
    of freedom (m residuals, p = ``fitted`` parameters fitted to them)."""
    dof = residual_count(points) - fitted
    if dof < 1:
        raise ModelError(f'{residual_count(points)} residuals for {fitted} fitted parameters: no degrees of freedom')
    from scipy.stats import chi2                 # here: scipy.stats takes 0.6 s to import
    return float(chi2.ppf(level, dof))


def consistent(points, chi_sq: float, fitted: int, level: float = LEVEL) -> bool:
    """Whether a chi-square (:func:`chi_square`) is within the consistent region."""
    return bool(np.isfinite(chi_sq) and chi_sq <= limit(points, fitted, level))


__all__ = ['reference_points', 'DAMPING_SIGMA', 'SCALE', 'LEVEL', 'Sigma', 'frequency_scatter', 'chi_square', 'limit', 'consistent',
           'residual_count']
