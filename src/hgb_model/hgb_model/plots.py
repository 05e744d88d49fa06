"""PNG figures of the bearing model (matplotlib, Agg backend)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLOURS = {'a': 'k', 'b': 'tab:green', 'c': 'tab:orange', 'd': 'tab:red', 'e': 'tab:blue'}
LABELS = {'a': 'a) no injection', 'b': 'b) 4 orifices, 400 kPa', 'c': 'c) vertical pair, 400 kPa',
          'd': 'd) 4 orifices, 800.5 kPa', 'e': 'e) vertical pair, 800.5 kPa'}


def _out(folder, name) -> Path:
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    return d / name


def pressure_field(model, op, folder) -> str:
    """Film pressure above ambient (kPa) over the unwrapped bearing."""
    g = model.grid_for(op.feed)
    b = model.bearing
    P = op.solution.P.reshape(g.n_z, g.n_theta)
    th = np.rad2deg(g.theta)
    order = np.argsort(th % 360)
    z = g.z * b.radius * 1e3
    fig, ax = plt.subplots(figsize=(9, 3.6))
    cs = ax.pcolormesh((th % 360)[order], z, (P[:, order] - 1) * b.ambient_pressure / 1e3, shading='nearest',
                       cmap='viridis')
    fig.colorbar(cs, ax=ax, label='p - p_a (kPa)')
    for o in b.orifices:
        ax.plot(o.angle_deg % 360, o.axial_position * 1e3, 'w+', ms=10)
    ax.set_xlabel('theta (deg, from +x towards +y)')
    ax.set_ylabel('z (mm)')
    ax.set_title(f'film pressure at {op.speed_rpm:.0f} rpm, eccentricity ratio {op.eccentricity_ratio:.3f}, '
                 f'feed ' + ', '.join(f'{p / 1e3:.0f}' for p in op.feed) + ' kPa')
    fig.tight_layout()
    path = _out(folder, 'pressure_field.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def equilibrium_locus(model, sweep: dict, folder) -> str:
    """Journal centre over speed for each strategy, in the clearance circle (paper Fig. 16)."""
    C = model.bearing.clearance
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    t = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(t), np.sin(t), color='0.7', lw=1)
    for s, ops in sweep.items():
        e = np.array([op.eccentricity for op in ops]) / C
        ax.plot(e[:, 0], e[:, 1], '-o', ms=3, color=COLOURS.get(s), label=LABELS.get(s, s))
        ax.plot(*e[0], 's', ms=5, color=COLOURS.get(s), mfc='none')       # lowest speed
    ax.set_aspect('equal')
    ax.set_xlabel('e_x / C')
    ax.set_ylabel('e_y / C')
    v = [op.speed_rpm for op in next(iter(sweep.values()))]
    ax.set_title(f'equilibrium locus {v[0]:.0f}-{v[-1]:.0f} rpm\n(square: {v[0]:.0f} rpm; load 4 kg)', fontsize=10)
    ax.legend(fontsize=7, loc='upper right')
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = _out(folder, 'equilibrium_locus.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def coefficients_over_speed(sweep: dict, whirl_hz: float, folder) -> str:
    """K (MN/m) and D (N s/m) over speed for each strategy (paper Fig. 17)."""
    fig, axes = plt.subplots(2, 4, figsize=(13, 6), sharex=True)
    names = ('xx', 'xy', 'yx', 'yy')
    for s, ops in sweep.items():
        v = [op.speed_rpm for op in ops]
        K = np.array([op.coefficients[0].K for op in ops])
        D = np.array([op.coefficients[0].D for op in ops])
        for j, (i, k) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
            axes[0, j].plot(v, K[:, i, k] / 1e6, color=COLOURS.get(s), label=LABELS.get(s, s))
            axes[1, j].plot(v, D[:, i, k], color=COLOURS.get(s))
    for j, n in enumerate(names):
        axes[0, j].set_title(f'K{n} (MN/m)')
        axes[1, j].set_title(f'D{n} (N s/m)')
        axes[1, j].set_xlabel('speed (rpm)')
        for r in (0, 1):
            axes[r, j].grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f'gas bearing coefficients at {whirl_hz:g} Hz whirl, load 4 kg')
    fig.tight_layout()
    path = _out(folder, 'bearing_coefficients.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def _mode_scatter(ax, results: dict, speeds, value) -> None:
    """value(mode) over speed for each strategy's modes: filled forward, open backward."""
    for s, res in results.items():
        n = max(len(ms) for ms in res)
        for j in range(n):
            y = np.array([value(ms[j]) if j < len(ms) else np.nan for ms in res])
            fw = np.array([j < len(ms) and ms[j].whirl == 'forward' for ms in res])
            col = COLOURS.get(s)
            ax.plot(speeds, np.where(fw, y, np.nan), 'o', color=col, ms=3.5,
                    label=LABELS.get(s, s or None) if j == 0 else None)
            ax.plot(speeds, np.where(~fw, y, np.nan), 'o', color=col, ms=3.5, mfc='none')


def _save(fig, ax, path) -> str:
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def campbell_plot(results: dict, speeds, path, title='Campbell diagram') -> str:
    """Damped natural frequencies over speed (paper Fig. 18), with the 1x line.
    ``results``: {strategy: [[Mode, ...] per speed]}."""
    fig, ax = plt.subplots(figsize=(7, 5))
    speeds = np.asarray(speeds, float)
    _mode_scatter(ax, results, speeds, lambda m: m.damped_frequency_hz)
    ax.plot(speeds, speeds / 60, ':', color='0.4', label='1x running speed')
    ax.set_xlabel('speed (rpm)')
    ax.set_ylabel('damped natural frequency (Hz)')
    ax.set_title(title + ' (filled: forward, open: backward whirl)', fontsize=10)
    return _save(fig, ax, path)


def stability_map(results: dict, speeds, path, thresholds: dict | None = None) -> str:
    """Real parts of the eigenvalues over speed (paper Fig. 19), thresholds marked."""
    fig, ax = plt.subplots(figsize=(7, 5))
    speeds = np.asarray(speeds, float)
    _mode_scatter(ax, results, speeds, lambda m: m.eigenvalue.real)
    for s, t in (thresholds or {}).items():
        if t:
            ax.axvline(t, color=COLOURS.get(s), ls=':', lw=1)
    ax.axhline(0, color='k', lw=0.8)
    ax.set_xlabel('speed (rpm)')
    ax.set_ylabel('real part of eigenvalue (1/s)')
    ax.set_title('stability map (filled: forward, open: backward; dotted: thresholds)', fontsize=10)
    return _save(fig, ax, path)
