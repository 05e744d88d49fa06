"""PNG figures of an identification: the stabilisation diagram over the full
spectrum of x + i y (forward at positive, backward at negative frequencies) and
the fitted free decays."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.signal import welch  # noqa: E402


def _folder(d) -> Path:
    p = Path(d)
    p.mkdir(parents=True, exist_ok=True)
    return p


def save(fig, folder, name: str) -> str:
    """Lay out, write FOLDER/NAME (PNG, 110 dpi; the folder made) and close a figure."""
    fig.tight_layout()
    path = _folder(folder) / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def stabilisation_diagram(res, folder, band) -> str:
    z = res.z
    fs = res.fs_used
    nper = min(len(z), 2048)
    f, P = welch(z, fs, nperseg=nper, return_onesided=False)
    order = np.argsort(f)
    f, P = f[order], P[order]
    fig, ax = plt.subplots(figsize=(10, 5))
    ax2 = ax.twinx()
    ax2.semilogy(f, P, color='0.6', lw=0.8)
    ax2.set_ylabel('PSD of x + i y (m^2/Hz)')
    if res.ssi is not None:
        for p in res.ssi.poles:
            if not band[0] <= p.frequency_hz <= band[1]:
                continue
            from .ssi import whirl_of
            sign = 1 if whirl_of(p.shape) == 'forward' else -1
            ax.plot(sign * p.frequency_hz, p.order, 'o' if p.stable else 'x', ms=3,
                    color='tab:green' if p.stable else 'tab:red', mfc='none' if not p.stable else None)
        ax.set_ylabel('model order')
    for m in res.modes:
        sign = 1 if m.whirl == 'forward' else -1
        ax.axvline(sign * m.frequency_hz, color='tab:blue', lw=1)
        ax.annotate(f'{m.frequency_hz:.1f} Hz\nzeta {m.damping_factor:.3f}', (sign * m.frequency_hz, 0.95),
                    xycoords=('data', 'axes fraction'), fontsize=7, ha='center', va='top')
    for h in res.excluded_harmonics_hz:
        ax.axvline(h, color='tab:orange', ls=':', lw=1)
    ax.set_xlim(-band[1], band[1])
    ax.set_xlabel('frequency (Hz): forward whirl > 0, backward < 0')
    ax.set_title(f'{res.method}: stabilisation diagram (green: stable poles) over the spectrum; '
                 'dotted: harmonics removed', fontsize=9)
    return save(fig, folder, 'stabilisation_diagram.png')


def decay_plot(res, folder, length_s: float = 0.4) -> str:
    fs = res.fs_used
    z = res.z
    n = min(len(res.impacts), 4)
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.2 * max(n, 1)), squeeze=False)
    for ax, start, poles in zip(axes[:, 0], res.impacts, res.decays):
        seg = z[start + 1:start + 1 + int(length_s * fs)]
        t = np.arange(seg.size) / fs
        ax.plot(t * 1e3, seg.real * 1e6, color='0.3', lw=0.8, label='x (measured)')
        if poles:
            lam = np.array([p.eigenvalue for p in poles])
            B = np.exp(np.outer(t, np.concatenate([lam, np.conj(lam)])))      # each mode a real oscillation
            a, *_ = np.linalg.lstsq(B, seg.real.astype(complex), rcond=None)
            ax.plot(t * 1e3, (B @ a).real * 1e6, color='tab:red', lw=0.8, ls='--', label='fit')
        ax.set_ylabel('x (µm)')
        ax.legend(fontsize=7, loc='upper right')
    axes[-1, 0].set_xlabel('time after the impact (ms)')
    fig.suptitle('free decays and their matrix-pencil fits', fontsize=10)
    return save(fig, folder, 'decays.png')
