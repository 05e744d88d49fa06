"""The probes' decimation for plotting (hgb_sensors.decimate): block by block it equals
one pass of the same filter over the whole record (scipy's lfilter, every q-th sample);
a tone in the pass band comes out at its amplitude and, with the group delay taken off
the stamps, in phase; a tone above the output's Nyquist is attenuated; a gap in the
running index restarts it."""
import numpy as np
import pytest
from scipy.signal import lfilter, lfilter_zi

from hgb_sensors.decimate import Decimator

FS, RATE = 10000.0, 500.0


def _blocks(signal, size=200):
    for k in range(0, signal.size, size):
        yield k, signal[k:k + size]


def test_blockwise_equals_one_pass_over_the_record():
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=20000), rng.normal(size=20000)
    d = Decimator(FS, RATE)
    assert d.q == 20 and d.rate == 500.0
    got = [d(k / FS, k, x[k:k + 200], y[k:k + 200]) for k, _ in _blocks(x)]
    t = np.concatenate([g[0] for g in got])
    xd = np.concatenate([g[1] for g in got])
    ref = lfilter(d.taps, 1.0, x, zi=lfilter_zi(d.taps, 1.0) * x[0])[0][::20]
    assert np.allclose(xd, ref, atol=1e-12)
    assert np.allclose(np.diff(t), 1 / 500.0)
    assert t[0] == pytest.approx(-d.delay)


def test_a_pass_band_tone_in_phase_and_an_aliasing_tone_attenuated():
    t = np.arange(40000) / FS
    d = Decimator(FS, RATE)
    for f, _lo, _hi in ((114.0, 0.99, 1.01), (137.0, 0.99, 1.01)):
        x = 1e-5 * np.sin(2 * np.pi * f * t)
        out = [d(k / FS, k, x[k:k + 250], x[k:k + 250]) for k in range(0, x.size, 250)]
        td, xd = np.concatenate([o[0] for o in out]), np.concatenate([o[1] for o in out])
        steady = td > 0.1
        # in phase: the output at its stamps is the input tone there (delay taken off)
        err = xd[steady] - 1e-5 * np.sin(2 * np.pi * f * td[steady])
        assert np.max(np.abs(err)) < 0.002 * 1e-5         # 0.1 % ripple, no phase error
    d2 = Decimator(FS, RATE)
    x = np.sin(2 * np.pi * 900.0 * t)                # would alias to 400 Hz at 500 Hz
    xd = np.concatenate([d2(k / FS, k, x[k:k + 200], x[k:k + 200])[1] for k in range(0, x.size, 200)])
    assert np.max(np.abs(xd[50:])) < 1e-3           # -60 dB


def test_a_gap_in_the_index_restarts_the_filter():
    d = Decimator(FS, RATE)
    ones = np.ones(200)
    d(0.0, 0, 5 * ones, 5 * ones)
    t, x, _ = d(1.0, 10000, ones, ones)              # not 200: a gap
    assert np.allclose(x, 1.0)                        # restarted on the new level, no transient from the old
    assert t[0] == pytest.approx(1.0 - d.delay)       # index 10000 is a multiple of q: its first sample kept
    with pytest.raises(ValueError):
        Decimator(FS, 0.0)
