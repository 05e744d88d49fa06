"""Identification against a truth this project did not make: records made with ROSS
(``benchmarks/ross_cases.py --decimate 5 --cases 4,5,8``, in ROSS's own venv; ROSS's
example rotors on damped, anisotropic, cross-coupled bearings, white forces, x and
y at a disc, 60 s, SNR 40 dB, decimated to 2 kHz).  The truth is ROSS's modal
analysis; the whirl sense at the probes comes from the eigenvectors of ROSS's state
matrix.  ``benchmarks/bench_identification_ross.py`` runs the ten full records beside
pyOMA2 and koma."""
from pathlib import Path

import numpy as np
import pytest

from hgb_core.modal import whirl_sense
from hgb_identification.identify import identify

DATA = Path(__file__).parent / 'data'
#: below the SSI's damping bound (|zeta| >= 0.001: an undamped line is a harmonic or pickup, not a mode)
ZETA_MIN = 0.001


@pytest.mark.parametrize('case', [4, 5, 8])
def test_every_strong_mode_once_and_nothing_else(case):
    d = np.load(DATA / f'ross_case_{case}.npz')
    lo, hi = (float(v) for v in d['band'])
    res = identify(d['x'].astype(float), d['y'].astype(float), float(d['fs']), speed_rpm=0.0, band=(lo, hi))
    tf, tz = d['truth_f_hz'], d['truth_zeta']
    assert not res.warnings
    matched = set()
    for m in res.modes:
        k = int(np.argmin(np.abs(tf - m.frequency_hz)))
        assert abs(m.frequency_hz / tf[k] - 1) < 0.01, (m.to_dict(), tf)          # no spurious mode
        assert k not in matched                                                # each mode once
        matched.add(k)
        assert abs(m.damping_factor - tz[k]) < max(0.25 * tz[k], 3 * m.damping_std), (m.to_dict(), tz[k])
        sense = whirl_sense(*d['truth_shape'][k])
        if abs(sense) > 0.3:                                                   # a whirl to tell (not planar)
            assert m.whirl == ('forward' if sense > 0 else 'backward')
            assert m.whirl_sense == pytest.approx(sense, abs=0.15)
    strong = {k for k in range(tf.size) if d['visibility_db'][k] >= 30 and tz[k] >= ZETA_MIN}
    assert strong <= matched, (sorted(tf[list(strong - matched)]), res.to_dict()['modes'])
