"""docs/img/posterior_predictive.png: the posterior predictive check of Tables 3-4 (the
shipped posterior's ``predictive``, hgb_model/data/posterior_summary.json): each measured
frequency and damping factor against speed, with its 90 % posterior predictive interval
and median (the model at the posterior's draws, its discrepancy, the measurement noise
and the surrogate's error), per supply pressure.
Run: python docs/plot_posterior_predictive.py  (a second; ``--summary FILE`` for another)."""
import argparse
import json
from importlib import resources
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

OUT = Path(__file__).parent / 'img' / 'posterior_predictive.png'
QUANTITIES = (('frequency_hz', 'natural frequency (Hz)'), ('damping_factor', 'damping factor'))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--summary', help='a summary.json of hgb-model posterior (default: the shipped one)')
    ap.add_argument('--out', default=str(OUT), help='the PNG (default %(default)s)')
    a = ap.parse_args(argv)
    text = Path(a.summary).read_text() if a.summary else \
        (resources.files('hgb_model') / 'data' / 'posterior_summary.json').read_text()
    check = json.loads(text)['predictive']
    pressures = sorted({p['pressure_pa'] for p in check['points']})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, (key, label) in zip(axes, QUANTITIES):
        for k, P in enumerate(pressures):
            pts = sorted((p for p in check['points'] if p['pressure_pa'] == P), key=lambda p: p['speed_rpm'])
            v = [p['speed_rpm'] + 60 * (k - 1) for p in pts]                  # side by side at each speed
            q = [p[key] for p in pts]
            colour = f'C{k}'
            ax.errorbar(v, [x['p50'] for x in q], yerr=[[x['p50'] - x['p05'] for x in q], [x['p95'] - x['p50'] for x in q]],
                        fmt='_', color=colour, capsize=4, alpha=0.7, label=f'{P / 1e3:.0f} kPa: 90 % predictive')
            ax.plot(v, [x['measured'] for x in q], 'o', color=colour, mfc='white' if key == 'damping_factor' else colour,
                    label=f'{P / 1e3:.0f} kPa: measured')
        ax.set(xlabel='speed (rpm)', ylabel=label, xticks=[2000, 4000, 6000])
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=6, fontsize=8, frameon=False)
    fig.suptitle(f'Posterior predictive check of Tables 3-4: {check["inside_90"]} of {check["of"]} measured numbers '
                 'inside their 90 % interval (bar: 5-95 %, tick: median)')
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(f'wrote {a.out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
