"""A study's figures (DIR/plots/, PNG): threshold maps over two parameters with the
points consistent with Tables 3-4 outlined, each conclusion's region, and the
sensitivity of each threshold to each parameter (Spearman's rank correlation)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

#: "Consistent with Tables 3-4" here (docs/fidelity.md discusses it): the calibrated
#: default's own targets, mean frequency error under 3 % and mean |dzeta| under 0.02.
CONSISTENT = {'freq_error_mean': 0.03, 'zeta_error_mean': 0.02}


def consistent(rows) -> np.ndarray:
    return np.array([r['status'] == 'ok' and all(r[k] < v for k, v in CONSISTENT.items()) for r in rows])


def sensitivity(rows, parameters, strategies) -> dict[str, dict[str, float]]:
    """{threshold_S_rpm: {parameter: Spearman rho}} over the rows computed (stable: the range's top)."""
    from scipy.stats import spearmanr
    ok = [r for r in rows if r['status'] == 'ok']
    out = {}
    for s in strategies:
        key = f'threshold_{s}_rpm'
        y = np.array([r[key] for r in ok], float)
        y = np.where(np.isnan(y), np.nanmax(y) * 1.05 if np.isfinite(y).any() else 0.0, y)
        out[key] = {}
        for p in parameters:
            x = np.array([r[p] for r in ok], float)
            rho = spearmanr(x, y).statistic if len(ok) > 2 and np.ptp(x) > 0 and np.ptp(y) > 0 else np.nan
            out[key][p] = float(rho)
    return out


#: Units of the parameters a study varies most (the last part of the name).
UNITS = {'pocket_volume': 'm^3', 'throttle_area': 'm^2', 'clearance': 'm', 'length': 'm', 'radius': 'm',
         'axial_position': 'm', 'diameter': 'm', 'feed_length': 'm', 'supply_pressure': 'Pa',
         'ball_stiffness': 'N/m', 'ball_damping': 'N s/m', 'discharge_coefficient': '-', 'dead_volume': 'm^3'}


def _label(name: str) -> str:
    unit = UNITS.get(name.split('.')[-1])
    return f'{name} ({unit})' if unit else name


def _finish(fig, ax, axes, title: str, path: Path) -> str:
    """Label a map (x, y names, log scales), title it, save it as PNG."""
    import matplotlib.pyplot as plt
    px, py, logx, logy = axes
    ax.set_xlabel(_label(px))
    ax.set_ylabel(_label(py) if py else '')
    if logx:
        ax.set_xscale('log')
    if logy:
        ax.set_yscale('log')
    ax.set_title(title)
    ax.legend(fontsize=7, loc='best')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def write_plots(rows, parameters, strategies, folder) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    ok = [r for r in rows if r['status'] == 'ok']
    if not ok or not parameters:
        return files
    px = parameters[0]
    py = parameters[1] if len(parameters) > 1 else None
    cons = consistent(ok)
    x = np.array([r[px] for r in ok])
    y = np.array([r[py] for r in ok]) if py else np.zeros(len(ok))
    logx = np.ptp(np.log10(np.abs(x) + 1e-300)) > 1.5 if np.all(x > 0) else False
    logy = py is not None and np.all(y > 0) and np.ptp(np.log10(y)) > 1.5
    for s in strategies:
        z = np.array([r[f'threshold_{s}_rpm'] for r in ok], float)
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        sc = ax.scatter(x, y, c=np.where(np.isnan(z), np.nanmax(z) if np.isfinite(z).any() else 0, z), s=36,
                        cmap='viridis')
        ax.scatter(x[np.isnan(z)], y[np.isnan(z)], marker='^', facecolors='none', edgecolors='k', s=60,
                   label='stable in range')
        ax.scatter(x[cons], y[cons], facecolors='none', edgecolors='r', s=110, linewidths=1.5,
                   label='consistent with Tables 3-4')
        fig.colorbar(sc, ax=ax, label=f'threshold {s} (rpm)')
        files.append(_finish(fig, ax, (px, py, logx, logy), f'Strategy {s}: stability threshold over the study',
                             out / f'threshold_{s}.png'))
    for c in ('i', 'ii', 'iii'):
        v = [r.get(f'conclusion_{c}') for r in ok]
        if all(b is None for b in v):
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        holds = np.array([b is True for b in v])
        ax.scatter(x[holds], y[holds], c='tab:green', s=36, label='holds')
        ax.scatter(x[~holds], y[~holds], c='tab:red', marker='x', s=36, label='fails')
        ax.scatter(x[cons], y[cons], facecolors='none', edgecolors='k', s=110, label='consistent with Tables 3-4')
        files.append(_finish(fig, ax, (px, py, logx, logy), f'Conclusion {c} of the paper over the study',
                             out / f'conclusion_{c}.png'))
    sens = sensitivity(rows, parameters, strategies)
    fig, ax = plt.subplots(figsize=(max(6.4, 1.2 * len(parameters) * len(strategies) / 2), 4.8))
    width = 0.8 / max(len(strategies), 1)
    for j, s in enumerate(strategies):
        vals = [sens[f'threshold_{s}_rpm'][p] for p in parameters]
        ax.bar(np.arange(len(parameters)) + j * width, np.nan_to_num(vals), width, label=f'threshold {s}')
    ax.set_xticks(np.arange(len(parameters)) + 0.4 - width / 2)
    ax.set_xticklabels(parameters, rotation=20, ha='right', fontsize=8)
    ax.set_ylabel('Spearman rank correlation')
    ax.set_ylim(-1, 1)
    ax.axhline(0, color='k', lw=0.5)
    ax.set_title('Sensitivity of the thresholds to the study\'s parameters')
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = out / 'sensitivity.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(str(path))
    return files
