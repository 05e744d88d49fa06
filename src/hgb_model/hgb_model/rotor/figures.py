"""PNG figures of the rotor commands: mode shapes, the tracked Campbell diagram, the
unbalance response (Bode and polar), the static deflection and the undamped critical
speed map (matplotlib, Agg)."""
from __future__ import annotations

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hgb_model.plots import _out  # noqa: E402

from .analysis import lateral_shape, log_decrement, peak_instant  # noqa: E402


def _finish(fig, path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def _mark_rotor(ax, rotor, z_mm):
    """Nodes as ticks, discs and bearings as symbols on the shaft line."""
    ax.plot(z_mm, np.zeros_like(z_mm), '|', color='0.5', ms=6)
    for d in rotor.discs:
        ax.plot(z_mm[d.node - 1], 0, 's', color='tab:brown', ms=9, label='disc')
    for b in rotor.bearings:
        ax.plot(z_mm[b.node - 1], 0, '^', color='tab:green' if b.kind == 'gas' else 'tab:gray', ms=10,
                label='gas bearing' if b.kind == 'gas' else 'ball bearing')


def mode_shapes(rotor, modes, speed_rpm, folder) -> list[str]:
    """One PNG per mode: x and y of the shape along the shaft (real part at the phase
    of the largest orbit, and the orbit's semi-axes as an envelope), and the orbits at
    the stations (nodes), forward in blue, backward in red."""
    z_mm = rotor.node_positions * 1e3
    out = []
    t = np.linspace(0, 2 * np.pi, 60)
    step = float(np.min(np.diff(z_mm))) if len(z_mm) > 1 else 1.0
    for k, m in enumerate(modes, 1):
        x, y = lateral_shape(m.shape)
        ph = peak_instant(x, y)
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), gridspec_kw={'height_ratios': [1.2, 0.8]})
        major = (np.abs(x + 1j * y) + np.abs(x - 1j * y)) / 2
        a1.fill_between(z_mm, -major, major, color='0.9', label='orbit semi-major axis')
        a1.plot(z_mm, (x * ph).real, 'o-', color='tab:blue', ms=3, label='x (horizontal), at the largest orbit\'s peak')
        a1.plot(z_mm, (y * ph).real, 's--', color='tab:orange', ms=3, label='y (vertical), same instant')
        _mark_rotor(a1, rotor, z_mm)
        h, lab = a1.get_legend_handles_labels()
        keep = dict(zip(lab, h))
        a1.legend(keep.values(), keep.keys(), fontsize=7, loc='best')
        a1.set_xlabel('axial position z (mm)')
        a1.set_ylabel('displacement (largest orbit = 1)')
        a1.grid(alpha=0.3)
        s = 0.8 * step                                    # each orbit drawn to one scale, x and y alike
        for n in range(len(z_mm)):
            px, py = (x[n] * np.exp(1j * t)).real, (y[n] * np.exp(1j * t)).real
            f, b = abs(x[n] + 1j * y[n]), abs(x[n] - 1j * y[n])
            a2.plot(z_mm[n] + s * px, s * py, color='tab:blue' if f >= b else 'tab:red', lw=0.9)
            a2.plot(z_mm[n] + s * px[0], s * py[0], '.', color='k', ms=3)
        _mark_rotor(a2, rotor, z_mm)
        a2.set_aspect('equal')
        a2.set_ylim(-1.15 * s, 1.15 * s)
        a2.set_xlabel('axial position z (mm); the orbit (x, y) at each node, a dot at t = 0')
        a2.set_yticks([])
        a2.set_title('orbits at the nodes: blue forward, red backward whirl', fontsize=9)
        fig.suptitle(f'mode {k} at {speed_rpm:.0f} rpm: {m.frequency_hz:.1f} Hz, zeta {m.damping_factor:.4f}, '
                     f'log dec {log_decrement(m):.3f}, {m.whirl}', fontsize=10)
        out.append(_finish(fig, _out(folder, f'mode_{k}.png')))
    return out


def campbell_tracked(speeds, tracks, criticals, path, orders=(1, 2), color_by='log_dec') -> str:
    """Each tracked mode as a line over speed, its points coloured by log decrement,
    the 1x (and 2x) lines and the critical speeds marked."""
    sp = np.asarray(speeds, float)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    vals = [t.values(log_decrement) for t in tracks]
    finite = np.concatenate([v[np.isfinite(v)] for v in vals]) if vals else np.array([0.0])
    vmax = float(np.percentile(np.abs(finite), 95)) if finite.size else 1.0
    sc = None
    for t, v in zip(tracks, vals):
        f = t.values(lambda m: abs(m.damped_frequency_hz))
        whirl = next((m.whirl for m in t.modes if m is not None), 'forward')
        ax.plot(sp, f, '-' if whirl == 'forward' else '--', color='0.6', lw=0.8)
        sc = ax.scatter(sp, f, c=v, cmap='RdYlGn', vmin=-vmax, vmax=vmax, s=12, zorder=3)
    top = np.nanmax([np.nanmax(t.values(lambda m: abs(m.damped_frequency_hz))) for t in tracks]) if tracks else 1
    for o in orders:
        ax.plot(sp, o * sp / 60, 'k:' if o > 1 else 'k-', lw=1, label=f'{o}x running speed')
    for c in criticals:
        ax.plot(c['speed_rpm'], c['frequency_hz'], 'kx', ms=8)
        ax.annotate(f'{c["speed_rpm"]:.0f}', (c['speed_rpm'], c['frequency_hz']), fontsize=7,
                    xytext=(3, 3), textcoords='offset points')
    if sc is not None:
        fig.colorbar(sc, ax=ax, label='log decrement (< 0: unstable)')
    ax.plot([], [], 'kx', label='critical speed')
    ax.plot([], [], '-', color='0.6', label='forward whirl')
    ax.plot([], [], '--', color='0.6', label='backward whirl')
    ax.set_ylim(0, 1.05 * top)
    ax.set_xlabel('speed (rpm)')
    ax.set_ylabel('damped natural frequency (Hz)')
    ax.set_title('Campbell diagram: modes tracked by MAC', fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='upper left')
    return _finish(fig, path)


def unbalance(speeds, probe, journal, peaks, clearance, folder, title) -> list[str]:
    """Bode (amplitude and phase at the probe, x and y, and the journal's orbit) and
    polar (the probe's x) plots, and the journal's orbit against the clearance."""
    sp = np.asarray(speeds, float)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for X, name, style in ((probe['X'][:, 0], f'probe x (node {probe["node"]})', '-'),
                           (probe['X'][:, 1], f'probe y (node {probe["node"]})', '--'),
                           (journal['X'][:, 0], f'journal x (node {journal["node"]})', '-.')):
        a1.semilogy(sp, np.abs(X) * 1e6, style, label=name)
        a2.plot(sp, np.degrees(np.unwrap(np.angle(X))), style, label=name)
    for p in peaks:
        a1.axvline(p['speed_rpm'], color='0.6', lw=0.8)
        af = p['amplification_factor']
        a1.annotate(f'{p["speed_rpm"]:.0f} rpm' + (f', AF {af:.1f}' if af else ''), (p['speed_rpm'],
                    p['amplitude_m'] * 1e6), fontsize=7, xytext=(4, 4), textcoords='offset points')
    a1.set_ylabel('1x amplitude (µm)')
    a2.set_ylabel('phase (deg)')
    a2.set_xlabel('speed (rpm)')
    for a in (a1, a2):
        a.grid(alpha=0.3, which='both')
        a.legend(fontsize=7)
    a1.set_title(title, fontsize=10)
    out = [_finish(fig, _out(folder, 'unbalance_bode.png'))]
    fig, (b1, b2) = plt.subplots(1, 2, figsize=(10, 4.5))
    X = probe['X'][:, 0] * 1e6
    b1.plot(X.real, X.imag, '.-', ms=3)
    big = np.nonzero(np.abs(X) >= 0.25 * np.abs(X).max())[0]       # label the loop, where the points part
    for i in big[::max(big.size // 6, 1)]:
        b1.annotate(f'{sp[i]:.0f}', (X[i].real, X[i].imag), fontsize=7, xytext=(3, 3), textcoords='offset points')
    b1.axhline(0, color='0.7', lw=0.6)
    b1.axvline(0, color='0.7', lw=0.6)
    b1.set_aspect('equal', adjustable='datalim')
    b1.set_xlabel('Re X (µm)')
    b1.set_ylabel('Im X (µm)')
    b1.set_title(f'polar plot, probe x (node {probe["node"]}), speeds (rpm) marked', fontsize=9)
    b1.grid(alpha=0.3)
    b2.plot(sp, journal['major_m'] / clearance, label=f'journal orbit / clearance (C = {clearance * 1e6:.1f} µm)')
    b2.set_xlabel('speed (rpm)')
    b2.set_ylabel('semi-major axis / C')
    b2.set_title('the journal\'s 1x orbit against the bearing clearance', fontsize=9)
    b2.grid(alpha=0.3)
    b2.legend(fontsize=7)
    out.append(_finish(fig, _out(folder, 'unbalance_polar.png')))
    return out


def static(rotor, result, folder, title) -> str:
    z_mm = rotor.node_positions * 1e3
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(z_mm, np.asarray(result['y']) * 1e6, 'o-', ms=3, label='y (vertical)')
    ax.plot(z_mm, np.asarray(result['x']) * 1e6, 's--', ms=3, label='x (horizontal: the gas film\'s cross-coupling)')
    _mark_rotor(ax, rotor, z_mm)
    h, lab = ax.get_legend_handles_labels()
    keep = dict(zip(lab, h))
    ax.legend(keep.values(), keep.keys(), fontsize=7)
    ax.set_xlabel('axial position z (mm)')
    ax.set_ylabel('static deflection (µm)')
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    return _finish(fig, _out(folder, 'static.png'))


def ucs(stiffness, criticals_rpm, curves, ball, folder) -> str:
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for j in range(criticals_rpm.shape[1]):
        ax.loglog(stiffness, criticals_rpm[:, j], '-', lw=1.5, label=f'critical {j + 1}')
    for name, c in curves.items():
        ax.loglog(c['k'], c['speeds_rpm'], '.--', lw=0.8, ms=4, label=f'gas bearing K(speed), {name}')
    if ball is not None:
        ax.axvline(ball, color='0.4', lw=1, ls=':', label=f'ball bearing {ball:.2g} N/m')
    ax.set_xlabel('bearing stiffness (N/m), every bearing')
    ax.set_ylabel('undamped critical speed (rpm)')
    ax.set_title('undamped critical speed map (non-rotating, no damping)', fontsize=10)
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=7, loc='upper left')
    return _finish(fig, _out(folder, 'ucs.png'))
