"""Record quality and the sliding window's resynchronisation, against constructed
ground truths: clipped, stuck and flat signals are refused, clean ones (noise of any
scale, a pure whirl) pass; a restart, a far jump, an overlap and a gap give the
records and the counts they must."""
import numpy as np
import pytest

from hgb_core.probe_codec import ProbeBlock
from hgb_identification.quality import QualityLimits, check
from hgb_identification.window import SampleWindow

FS = 10000.0


def clean(n=40000, scale=2e-6, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    return (scale * np.cos(2 * np.pi * 130 * t) + 0.1 * scale * rng.standard_normal(n),
            scale * np.sin(2 * np.pi * 130 * t) + 0.1 * scale * rng.standard_normal(n))


@pytest.mark.parametrize('scale', [1e-8, 2e-6, 1e-4])
def test_clean_records_pass(scale):
    x, y = clean(scale=scale)
    assert check(x, y) == []


def test_clipping_at_an_unknown_rail_is_found():
    x, y = clean()
    r = 1.5e-6                        # below the 2 um peak: ~40% of each cycle sits at a rail
    problems = check(np.clip(x, -r, r), y)
    assert len(problems) == 1 and 'x probe clipped' in problems[0]
    # a rail hit only a few times (< 0.1% of samples) is tolerated
    x2 = x.copy()
    x2[np.argsort(x)[-20:]] = np.sort(x)[-20]
    assert check(x2, y) == []


def test_out_of_range_stuck_and_flat():
    x, y = clean()
    lim = QualityLimits(lo=-1e-5, hi=1e-5)
    assert 'out of range' in check(x + 2e-5, y, lim)[0]
    held = np.repeat(y[::10], 10)    # a driver repeating each value 10 times: 90% stuck
    assert 'y probe is stuck' in check(x, held)[0]
    assert check(x, np.full_like(y, 3e-6)) == ['y probe is flat (zero variance)']


def block(first, n=200, fs=FS):
    idx = np.arange(first, first + n, dtype=float)
    return ProbeBlock(stamp_ns=0, fs=fs, first_index=first, x=idx, y=-idx)


def test_window_resynchronises_and_counts_in_samples():
    w = SampleWindow(1.0, FS)
    for k in range(10):
        assert w.append(block(k * 200)) == 'ok'
    assert w.count == 2000
    # source restart: index back to 0 -> new record, not "repeated"
    assert w.append(block(0)) == 'restart'
    assert w.count == 200 and w.continuity.restarts == 1 and w.continuity.repeated_samples == 0
    # one far-off block, then the stream goes on: two restarts, the stream is followed
    assert w.append(block(200)) == 'ok'
    assert w.append(block(10**12)) == 'restart'
    assert w.append(block(400)) == 'restart'
    assert w.append(block(600)) == 'ok'
    assert w.continuity.restarts == 3 and w.continuity.repeated_samples == 0
    # overlap of 50 samples: those are repeated, the rest continue the record
    n_before = w.count
    assert w.append(block(750)) == 'overlap'
    assert w.continuity.repeated_samples == 50 and w.count == n_before + 150
    x, _, _ = w.samples()
    assert np.array_equal(x, np.arange(400, 950, dtype=float))      # contiguous, no sample twice
    # a whole block seen again: dropped, its samples counted
    assert w.append(block(750)) == 'repeat'
    assert w.continuity.repeated_samples == 250
    # a gap: lost samples counted, new record
    assert w.append(block(1200)) == 'gap'
    assert w.continuity.lost_samples == 250 and w.count == 200
