"""A study's figures (DIR/plots/, PNG): threshold maps over two parameters with the
points consistent with Tables 3-4 outlined, each conclusion's region, and the
sensitivity of each threshold to each parameter (Spearman's rank correlation)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .verdicts import numeric, sensitivity


def consistent(rows) -> np.ndarray:
    """The rows consistent with Tables 3-4 (their ``consistent`` column:
    hgb_model.studies.consistency's chi-square)."""
    return np.array([r['status'] == 'ok' and r.get('consistent') is True for r in rows], bool)


#: Units of the parameters a study varies most (the last part of the name).
UNITS = {'pocket_volume': 'm^3', 'throttle_area': 'm^2', 'clearance': 'm', 'length': 'm', 'radius': 'm',
         'axial_position': 'm', 'diameter': 'm', 'feed_length': 'm', 'supply_pressure': 'Pa',
         'ball_stiffness': 'N/m', 'ball_damping': 'N s/m', 'discharge_coefficient': '-', 'dead_volume': 'm^3',
         'length_to_diameter': '-', 'axial_fraction': 'of L', 'pocket_polytropic_index': '-'}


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
    parameters = numeric(ok, parameters)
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
    sens = sensitivity(ok, parameters, strategies)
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


def verdict_maps(rows, summary: dict, folder) -> list[str]:
    """The thresholds a-e of the consistent points over the two most influential
    parameters (:func:`hgb_model.studies.verdicts.summarize`), the other computed
    points grey, and which of the conclusions hold there (PNG, one figure)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    params = summary.get('most_influential') or []
    if len(params) < 2:
        return []
    px, py = params
    ok = [r for r in rows if r['status'] == 'ok']
    cons = [r for r in ok if r.get('consistent') is True]
    top = max([r[f'threshold_{s}_rpm'] for r in ok for s in 'abcde' if np.isfinite(r[f'threshold_{s}_rpm'])],
              default=1.0)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.6))
    x_all, y_all = np.array([r[px] for r in ok]), np.array([r[py] for r in ok])
    x, y = np.array([r[px] for r in cons]), np.array([r[py] for r in cons])
    logx = np.all(x_all > 0) and np.ptp(np.log10(x_all)) > 1.0
    logy = np.all(y_all > 0) and np.ptp(np.log10(y_all)) > 1.0
    for ax, s in zip(axes.ravel(), 'abcde'):
        z = np.array([r[f'threshold_{s}_rpm'] for r in cons], float)
        ax.scatter(x_all, y_all, c='0.85', s=10, label='not consistent')
        sc = ax.scatter(x, y, c=np.where(np.isnan(z), top, z), s=30, cmap='viridis', vmin=0, vmax=top,
                        label='consistent')
        ax.scatter(x[np.isnan(z)], y[np.isnan(z)], marker='^', facecolors='none', edgecolors='r', s=46,
                   label='stable in range')
        fig.colorbar(sc, ax=ax, label=f'threshold {s} (rpm)')
        ax.set_title(f'strategy {s}')
    ax = axes.ravel()[5]
    n = np.array([sum(r[f'conclusion_{c}'] is True for c in ('i', 'ii', 'iii')) for r in cons])
    ii = np.array([r['conclusion_ii'] is True for r in cons])
    iii = np.array([r['conclusion_iii'] is True for r in cons])
    ax.scatter(x_all, y_all, c='0.85', s=10)
    ax.scatter(x, y, c=n, cmap='RdYlGn', vmin=0, vmax=3, s=30, label='colour: conclusions held (0-3)')
    ax.scatter(x[ii], y[ii], marker='s', facecolors='none', edgecolors='b', s=60, label='ii holds')
    ax.scatter(x[iii], y[iii], marker='D', facecolors='none', edgecolors='m', s=60, label='iii holds')
    ax.set_title('the paper\'s conclusions')
    for ax in axes.ravel():
        ax.set_xlabel(_label(px))
        ax.set_ylabel(_label(py))
        if logx:
            ax.set_xscale('log')
        if logy:
            ax.set_yscale('log')
        ax.legend(fontsize=6, loc='best')
    fig.suptitle('Thresholds over the study\'s two most influential parameters: points consistent with Tables 3-4')
    fig.tight_layout()
    path = out / 'conclusions_map.png'
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [str(path)]
