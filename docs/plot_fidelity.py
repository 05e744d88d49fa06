"""docs/img/fidelity_feed.png: the gas bearing's direct damping and whirl frequency
ratio against the vertical pair's feed pressure, with and without the pocket
volume (the shipped model at 10000 rpm, coefficients at 130 Hz whirl).
Run: python docs/plot_fidelity.py  (about a minute on one core)."""
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from hgb_model.film import Bearing, BearingModel, feed_pressures  # noqa: E402

RPM, WHIRL_HZ = 10000.0, 130.0


def curves(bearing, pressures):
    m = BearingModel(bearing, (48, 16))
    omega = RPM * np.pi / 30
    D, wfr = [], []
    for p in pressures:
        c = m.operating_point(RPM, feed_pressures(bearing, f'vertical@{p}'), (WHIRL_HZ,)).coefficients[0]
        D.append(c.D[1, 1])
        # whirl frequency ratio of the cross-coupling: (k_xy - k_yx) / ((d_xx + d_yy) Omega)
        wfr.append((c.K[0, 1] - c.K[1, 0]) / ((c.D[0, 0] + c.D[1, 1]) * omega))
    return np.array(D), np.array(wfr)


def main():
    rig = Bearing.from_file()
    pressures = np.linspace(200e3, 800.5e3, 9)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for v, style in ((0.0, '--'), (rig.orifices[0].pocket_volume, '-'), (2 * rig.orifices[0].pocket_volume, ':')):
        D, wfr = curves(rig.with_orifices(pocket_volume=v), pressures)
        label = f'pocket {v * 1e9:.1f} mm$^3$'
        ax[0].plot(pressures / 1e3, D, style, label=label)
        ax[1].plot(pressures / 1e3, wfr, style, label=label)
    ax[0].set(xlabel='feed pressure of the vertical pair (kPa abs)', ylabel='direct damping D$_{yy}$ (N s/m)',
              title=f'{RPM:.0f} rpm, whirl {WHIRL_HZ:.0f} Hz')
    ax[1].set(xlabel='feed pressure of the vertical pair (kPa abs)', ylabel='whirl frequency ratio (-)')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend()
    out = Path(__file__).parent / 'img' / 'fidelity_feed.png'
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f'wrote {out}')


if __name__ == '__main__':
    main()
