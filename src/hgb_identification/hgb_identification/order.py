"""Order tracking of a run-up or coast-down from the probes and the shaft's encoder angle
(ROS-free): the 1X and 2X vectors against speed, their noise, slow-roll compensation,
the shaft's centreline and the full spectrum over speed.

Conventions (as machinery-diagnostics systems state them; the window's equation is
:mod:`hgb_core.orders`, shared with the dashboard's live 1X):

- the shaft angle ``phi`` (rad) grows with rotation from the keyphasor mark (the
  encoder's zero); order k's vector is ``X_k`` with ``x(t) = Re(X_k e^{i k phi(t)})``,
  so an unbalance at angle 0 gives the model's ``X`` (:meth:`RotorModel.unbalance_response`);
- amplitude ``|X_k|`` in m pk; phase as a lag, ``-arg X_k`` in degrees 0-360: the
  angle the shaft turns from the keyphasor mark to the probe's positive peak;
- per window of ``revolutions`` whole revolutions, a Hann-weighted least-squares fit of
  the vectors and their change across the window (:func:`hgb_core.orders.window_vectors`:
  a sweep through a critical neither biases ``X_k`` at the centre nor leaks into the
  noise); its constant is the centreline;
- the vectors' noise: from the scatter of independent windows about a straight trend
  (:func:`scatter`), so that it holds whatever the residual's spectrum near the order
  (a mode a few Hz away included), where a noise from the residual's level near the order
  was off by a factor 0.65-1.55 for a mode 15-45 Hz from it (measured on synthetic records);
- slow-roll compensation: the vector at a slow-roll speed (or the mean over a band),
  where the response to unbalance is negligible and what remains is runout, subtracted
  from every vector of the same order and probe.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hgb_core.criticals import half_power, judge, orbit_axes
from hgb_core.modal import TWO_PI
from hgb_core.orders import lag_deg, unwrap_angle, window_vectors

from .identify import IdentificationError

#: Revolutions per order-tracking window (a 16-revolution window at 6000 rpm is 0.16 s).
REVOLUTIONS = 16
#: Windows advance by this fraction of a window.
HOP = 0.5
#: Fewest samples per revolution for order 2 to be resolved (Nyquist with margin).
MIN_SAMPLES_PER_REV = 8
#: Windows over which a vector's scatter is averaged into its noise (:func:`scatter`).
SCATTER_WINDOWS = 17


@dataclass
class OrderTrack:
    """Per window: centre time (s from the record's start), speed (rpm, from the angle),
    vectors ``X`` (window, order, probe x/y; complex, m pk), their noise ``sigma``
    (m, each of the real and imaginary parts) and the centreline ``mean`` (window, x/y; m)."""

    time_s: np.ndarray
    speed_rpm: np.ndarray
    orders: tuple
    X: np.ndarray
    sigma: np.ndarray
    mean: np.ndarray

    def sorted_by_speed(self) -> 'OrderTrack':
        k = np.argsort(self.speed_rpm, kind='stable')
        return OrderTrack(self.time_s[k], self.speed_rpm[k], self.orders, self.X[k], self.sigma[k], self.mean[k])

    def columns(self, tag: str = '') -> dict:
        """The track as named columns, one row per window (s, rpm, m; per order and probe
        the amplitude m pk, the lag in degrees and the noise m): ``{k}X_{q}{tag}_amplitude_m``,
        ``..._lag_deg``, ``..._sigma_m``; the time, speed and centreline only untagged."""
        cols = {} if tag else {'time_s': self.time_s, 'speed_rpm': self.speed_rpm, 'mean_x_m': self.mean[:, 0],
                               'mean_y_m': self.mean[:, 1]}
        for j, k in enumerate(self.orders):
            for i, q in enumerate('xy'):
                cols[f'{k}X_{q}{tag}_amplitude_m'] = np.abs(self.X[:, j, i])
                cols[f'{k}X_{q}{tag}_lag_deg'] = lag_deg(self.X[:, j, i])
                cols[f'{k}X_{q}{tag}_sigma_m'] = self.sigma[:, j, i]
        return cols

    def compensated(self, slow_roll: np.ndarray, slow_roll_sigma: np.ndarray) -> 'OrderTrack':
        """The vectors less ``slow_roll`` (order, probe), its noise added in quadrature."""
        return OrderTrack(self.time_s, self.speed_rpm, self.orders, self.X - slow_roll[None],
                          np.hypot(self.sigma, slow_roll_sigma[None]), self.mean)


def track(x, y, angle, fs: float, orders=(1, 2), revolutions: int = REVOLUTIONS, hop: float = HOP) -> OrderTrack:
    """The order vectors, their noise and the centreline per window of whole revolutions
    (module docstring).  ``angle``: the encoder angle per sample (rad)."""
    if angle is None:
        raise IdentificationError('the record has no encoder angle: order tracking needs the shaft angle')
    x, y = np.asarray(x, float), np.asarray(y, float)
    phi = unwrap_angle(angle)
    orders = tuple(int(k) for k in orders)
    if not orders or min(orders) < 1:
        raise IdentificationError(f'orders {orders}: need positive integers')
    revs = (phi - phi[0]) / TWO_PI
    starts = np.arange(0.0, max(revs[-1] - revolutions, -1.0) + 1e-9, max(revolutions * hop, 1e-9))
    t = np.arange(x.size) / fs
    rows = []
    for r0 in starts:
        i0, i1 = np.searchsorted(revs, [r0, r0 + revolutions])
        m = i1 - i0
        if m < MIN_SAMPLES_PER_REV * max(orders) * revolutions / 2 or m < 2 + 4 * len(orders) + 8:
            continue
        rows.append(window_vectors(t[i0:i1], phi[i0:i1], x[i0:i1], y[i0:i1], orders))
    if not rows:
        raise IdentificationError(f'the record holds no window of {revolutions} whole revolutions with at least '
                                  f'{MIN_SAMPLES_PER_REV} samples per revolution per order '
                                  f'({revs[-1]:.1f} revolutions in {x.size / fs:.2f} s)')
    tc, sp, X, mean = (np.array(v) for v in zip(*rows))
    return OrderTrack(tc, sp, orders, X, scatter(X, max(int(round(1 / hop)), 1)), mean)


def scatter(X: np.ndarray, apart: int) -> np.ndarray:
    """The noise of each vector (m; each of its real and imaginary parts) from the scatter
    of independent windows (``apart`` windows apart: no shared samples): the second
    differences ``X[i-a] - 2 X[i] + X[i+a]`` (a straight trend over speed cancels;
    variance 6 sigma^2 for independent windows), their mean square over
    :data:`SCATTER_WINDOWS` windows about each.  Whatever moves the vector at random
    (the sensor's noise, a mode's random response leaking in, the encoder's quantisation)
    is in it; NaN for a track of fewer than 2a + 1 windows."""
    from scipy.ndimage import uniform_filter1d
    a = apart
    n = X.shape[0]
    if n < 2 * a + 1:
        return np.full(X.shape, np.nan)
    d = np.empty(X.shape, complex)
    d[a:n - a] = X[:n - 2 * a] - 2 * X[a:n - a] + X[2 * a:]
    d[:a], d[n - a:] = d[a], d[n - a - 1]
    ms = uniform_filter1d(np.abs(d) ** 2 / 2, min(SCATTER_WINDOWS, n), axis=0, mode='nearest')
    return np.sqrt(ms / 6)


def slow_roll_vector(tr: OrderTrack, rpm: float | None = None, band: tuple[float, float] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, dict]:
    """The runout vector (order, probe) at a slow-roll speed (the window nearest ``rpm``,
    refused beyond 10 % of it) or the mean over the windows in ``band`` (rpm), its
    noise, and what was used."""
    sp = tr.speed_rpm
    if band is not None:
        sel = (sp >= band[0]) & (sp <= band[1])
        if not sel.any():
            raise IdentificationError(f'--slow-roll-band {band[0]:g}:{band[1]:g}: no window of the record there '
                                      f'(it spans {sp.min():.0f}-{sp.max():.0f} rpm)')
        n = int(sel.sum())
        return (tr.X[sel].mean(axis=0), np.sqrt((tr.sigma[sel] ** 2).sum(axis=0)) / n,
                {'band_rpm': list(band), 'windows': n})
    k = int(np.argmin(np.abs(sp - rpm)))
    if abs(sp[k] - rpm) > 0.1 * rpm:
        raise IdentificationError(f'--slow-roll {rpm:g}: the record spans {sp.min():.0f}-{sp.max():.0f} rpm, '
                                  f'nearest {sp[k]:.0f}')
    return tr.X[k], tr.sigma[k], {'speed_rpm': float(sp[k]), 'windows': 1}


def critical_speeds(tr: OrderTrack, order: int = 1, operating: tuple[float, float] | None = None) -> list[dict]:
    """The critical speeds of a (compensated) track: the peaks of the order's orbit
    semi-major axis over speed that stand out as resonances (prominence at least
    1 - 1/sqrt(2) of the peak, so both half-power points can exist, and 5 sigma), each
    with its half-power AF, API 684's margins (:func:`hgb_core.criticals.judge`) and the
    phase lag's change across the half-power band per probe (90 deg for one mode)."""
    from scipy.signal import find_peaks
    s = tr.sorted_by_speed()
    j = s.orders.index(order)
    major, _ = orbit_axes(s.X[:, j, :])
    noise = float(np.median(np.hypot(*s.sigma[:, j, :].T)))
    idx, props = find_peaks(major, prominence=5 * noise)
    out = []
    for k, prom in zip(idx, props['prominences']):
        if prom < (1 - 1 / np.sqrt(2)) * major[k]:
            continue
        p = judge(half_power(s.speed_rpm, major, int(k)), operating)
        n1, n2 = p['half_power_rpm']
        if n1 is not None and n2 is not None:
            lag = np.degrees(np.unwrap(-np.angle(s.X[:, j, :]), axis=0))
            p['phase_change_deg'] = [float(abs(np.interp(n2, s.speed_rpm, lag[:, q]) -
                                              np.interp(n1, s.speed_rpm, lag[:, q]))) for q in range(2)]
        out.append(p)
    return out


def interp_vectors(speeds_rpm, sp, X: np.ndarray) -> np.ndarray:
    """Complex vectors ``X`` (speed, column) given at increasing speeds ``sp``, linearly
    interpolated (real and imaginary parts) at ``speeds_rpm``: (len(speeds_rpm), column)."""
    return np.column_stack([np.interp(speeds_rpm, sp, X[:, q].real) + 1j * np.interp(speeds_rpm, sp, X[:, q].imag)
                            for q in range(X.shape[1])])


def full_spectrum(x, y, angle, fs: float, nperseg: int | None = None):
    """The full spectrum of ``x + i y`` per window (Hann, half overlap): frequencies (Hz,
    negative: backward whirl), amplitudes (window, frequency; m, a circular orbit of
    radius r at +f or -f reads r) and each window's speed (rpm, from the angle)."""
    z = np.asarray(x, float) + 1j * np.asarray(y, float)
    n = nperseg or int(2 ** np.ceil(np.log2(0.4 * fs)))
    n = min(n, z.size)
    phi = unwrap_angle(angle)
    w = np.hanning(n)
    f = np.fft.fftshift(np.fft.fftfreq(n, 1 / fs))
    rows, speeds = [], []
    for i0 in range(0, z.size - n + 1, n // 2):
        seg = z[i0:i0 + n]
        rows.append(np.abs(np.fft.fftshift(np.fft.fft((seg - seg.mean()) * w))) / w.sum())
        speeds.append((phi[i0 + n - 1] - phi[i0]) / ((n - 1) / fs) * 60 / TWO_PI)
    return f, np.array(rows), np.array(speeds)


def non_synchronous_peaks(f, A, speeds, orders=(1, 2), above: float = 10.0, per_row: int = 4
                          ) -> list[tuple[float, float]]:
    """The full spectrum's peaks that are not at +-kX (nor at 0 Hz): per window, up to
    ``per_row`` maxima standing ``above`` times the window's median level (20 dB), as
    (frequency Hz, speed rpm): the modes excited by the broadband forcing, a whirl."""
    from scipy.signal import find_peaks
    df = float(f[1] - f[0])
    out = []
    for row, rpm in zip(A, speeds):
        idx, props = find_peaks(row, height=above * np.median(row))
        sync = [0.0] + [s * k * rpm / 60 for k in orders for s in (1, -1)]
        idx = [i for i in idx if min(abs(f[i] - v) for v in sync) > 3 * df]
        idx = sorted(idx, key=lambda i: -row[i])[:per_row]
        out += [(float(f[i]), float(rpm)) for i in idx]
    return out
