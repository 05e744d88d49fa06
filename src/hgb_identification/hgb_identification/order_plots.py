"""PNG figures of a run-up's order tracking (:mod:`hgb_identification.order`): Bode and
polar plots of the 1X and 2X vectors (raw and slow-roll compensated, the operating range
shaded, a model's curve beside them where given), the shaft centreline, and the full
spectrum's cascade over speed with 1X, 2X and the non-synchronous peaks marked."""
from __future__ import annotations

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .order import lag_deg  # noqa: E402
from .plots import save  # noqa: E402

PROBES = ('x', 'y')


def _shade(ax, operating):
    if operating:
        ax.axvspan(*operating, color='tab:green', alpha=0.08, label='operating range')


def _broken_at_wraps(lag):
    """A phase curve with a gap where it wraps between 0 and 360 deg (no vertical line)."""
    lag = np.array(lag, float)
    lag[1:][np.abs(np.diff(lag)) > 180] = np.nan
    return lag


def bode(raw, comp, criticals, operating, folder, title, model=None) -> str:
    """Amplitude (um pk) and phase lag (deg) against speed per order and probe; ``model``:
    (speeds, X (speed, probe)) of order 1."""
    fig, axes = plt.subplots(2, len(raw.orders), figsize=(6.5 * len(raw.orders), 6.5), sharex=True, squeeze=False)
    for j, k in enumerate(raw.orders):
        a1, a2 = axes[0, j], axes[1, j]
        for q, name in enumerate(PROBES):
            style = '-' if q == 0 else '--'
            if comp is not None:
                a1.plot(raw.speed_rpm, np.abs(raw.X[:, j, q]) * 1e6, style, color='0.7', lw=0.8,
                        label=f'{name} raw')
            tr = comp if comp is not None else raw
            amp = np.abs(tr.X[:, j, q]) * 1e6
            line, = a1.plot(tr.speed_rpm, amp, style, lw=1.2, label=f'{name}' + (' compensated' if comp is not None
                                                                                   else ''))
            a1.fill_between(tr.speed_rpm, np.maximum(amp - 2e6 * tr.sigma[:, j, q], 0), amp + 2e6 * tr.sigma[:, j, q],
                            color=line.get_color(), alpha=0.2, lw=0)
            lag = np.where(np.abs(tr.X[:, j, q]) > 3 * tr.sigma[:, j, q], lag_deg(tr.X[:, j, q]), np.nan)
            a2.plot(tr.speed_rpm, lag, '.', ms=2, color=line.get_color(), label=f'{name} (where |X| > 3 sigma)')
            if model is not None and k == 1:
                a1.plot(model[0], np.abs(model[1][:, q]) * 1e6, ':', color='k', lw=1,
                        label=f'model {name} (unbalance fitted)')
                a2.plot(model[0], _broken_at_wraps(lag_deg(model[1][:, q])), ':', color='k', lw=1)
        for a in (a1, a2):
            _shade(a, operating)
            a.grid(alpha=0.3)
        if k == 1:
            for c in criticals:
                a1.axvline(c['speed_rpm'], color='tab:red', lw=0.8)
                af = c['amplification_factor']
                a1.annotate(f'{c["speed_rpm"]:.0f} rpm' + (f', AF {af:.1f}' if af else ''),
                            (c['speed_rpm'], c['amplitude_m'] * 1e6), fontsize=7, xytext=(4, 4),
                            textcoords='offset points')
        a1.set_ylabel(f'{k}X amplitude (um pk, band 2 sigma)')
        a2.set_ylabel(f'{k}X phase lag (deg from the keyphasor)')
        a2.set_ylim(0, 360)
        a2.set_xlabel('speed (rpm)')
        a1.legend(fontsize=7)
        a2.legend(fontsize=7)
        a1.set_title(f'{title}: {k}X', fontsize=9)
    return save(fig, folder, 'runup_bode.png')


def polar(comp, folder, title) -> str:
    """The 1X vectors of each probe in the complex plane (µm), speeds marked."""
    tr = comp
    j = tr.orders.index(1) if 1 in tr.orders else 0
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.8))
    for q, ax in enumerate(axes):
        X = tr.X[:, j, q] * 1e6
        ax.plot(X.real, X.imag, '.-', ms=2, lw=0.6)
        big = np.nonzero(np.abs(X) >= 0.25 * np.abs(X).max())[0]
        for i in big[::max(big.size // 6, 1)]:
            ax.annotate(f'{tr.speed_rpm[i]:.0f}', (X[i].real, X[i].imag), fontsize=7, xytext=(3, 3),
                        textcoords='offset points')
        ax.axhline(0, color='0.7', lw=0.6)
        ax.axvline(0, color='0.7', lw=0.6)
        ax.set_aspect('equal', adjustable='datalim')
        ax.set_xlabel('Re X (µm)')
        ax.set_ylabel('Im X (µm)')
        ax.set_title(f'{title}: {tr.orders[j]}X polar, probe {PROBES[q]} (rpm marked)', fontsize=9)
        ax.grid(alpha=0.3)
    return save(fig, folder, 'runup_polar.png')


def centreline(tr, clearance, folder, title) -> str:
    """The mean position (µm) against speed, and in the plane with the bearing's
    clearance circle for scale."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    m = tr.mean * 1e6
    a1.plot(tr.speed_rpm, m[:, 0], '.', ms=2, label='x (horizontal)')
    a1.plot(tr.speed_rpm, m[:, 1], '.', ms=2, label='y (vertical)')
    a1.set_xlabel('speed (rpm)')
    a1.set_ylabel('mean position (µm)')
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7)
    sc = a2.scatter(m[:, 0], m[:, 1], c=tr.speed_rpm, s=4, cmap='viridis')
    fig.colorbar(sc, ax=a2, label='speed (rpm)')
    if clearance:
        th = np.linspace(0, 2 * np.pi, 200)
        a2.plot(clearance * 1e6 * np.cos(th), clearance * 1e6 * np.sin(th), color='0.5', lw=0.8,
                label=f'gas bearing clearance {clearance * 1e6:.1f} µm (scale)')
        a2.legend(fontsize=7, loc='upper right')
    a2.set_aspect('equal', adjustable='datalim')
    a2.set_xlabel('x (µm)')
    a2.set_ylabel('y (µm)')
    a2.grid(alpha=0.3)
    a1.set_title(f'{title}: shaft centreline at the probes', fontsize=9)
    return save(fig, folder, 'runup_centreline.png')


def cascade(f, A, speeds, peaks, folder, title, fmax=None) -> str:
    """The full spectrum (dB re 1 µm) over speed, forward at positive and backward at
    negative frequency, with +-1X, +-2X and the non-synchronous peaks marked."""
    fmax = fmax or max(2.5 * speeds.max() / 60, 50.0)
    keep = np.abs(f) <= fmax
    k = np.argsort(speeds, kind='stable')
    fig, ax = plt.subplots(figsize=(10, 6))
    db = 20 * np.log10(np.maximum(A[k][:, keep], 1e-12) / 1e-6)
    top = float(db.max())
    mesh = ax.pcolormesh(f[keep], speeds[k], db, shading='nearest', vmin=top - 60, vmax=top, cmap='magma')
    fig.colorbar(mesh, ax=ax, label='amplitude (dB re 1 µm)')
    s = speeds[k]
    for order in (1, 2):
        for sign in (1, -1):
            ax.plot(sign * order * s / 60, s, color='w', lw=0.7, ls='-' if sign > 0 else ':',
                    label=f'{"+" if sign > 0 else "-"}{order}X' if order == 1 else None)
    if peaks:
        pf, ps = zip(*peaks)
        ax.plot(pf, ps, 'o', ms=3, mfc='none', color='tab:cyan', label='non-synchronous peaks')
    ax.set_xlim(-fmax, fmax)
    ax.set_xlabel('frequency (Hz): forward > 0, backward < 0')
    ax.set_ylabel('speed (rpm)')
    ax.set_title(f'{title}: full-spectrum cascade of x + i y', fontsize=9)
    ax.legend(fontsize=7, loc='upper left')
    return save(fig, folder, 'runup_cascade.png')
