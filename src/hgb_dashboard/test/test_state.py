"""The dashboard's state, ROS-free: bounded buffers, staleness, the spectrum against a
known sine, the /state.json contract and the page's document built headless."""
import json
import math

import numpy as np
import pytest

from hgb_core.state import InjectionState, decode
from hgb_dashboard.state import DashboardState, Limits, Ring, modes_of


def test_ring_keeps_the_last_rows_in_order_and_counts_all():
    r = Ring(5, 1)
    r.append(np.arange(3)[:, None])
    r.append(np.arange(3, 11)[:, None])          # more than the capacity in one block
    assert r.total == 11 and r.last(10)[:, 0].tolist() == [6, 7, 8, 9, 10]
    rows, cursor = r.since(9, 100)
    assert rows[:, 0].tolist() == [9, 10] and cursor == 11


def test_memory_is_bounded_over_a_long_session():
    """An 8-hour session at 20 kHz in blocks, fed quickly: the buffers never grow."""
    st = DashboardState(fs_max=20000.0, limits=Limits(history_points=100))
    sizes = None
    x = np.zeros(2000)
    for k in range(2000):                       # 2000 blocks of 0.1 s = 200 s; the ring is 2 s
        st.add_probe(k * 0.1, 20000.0, x, x, now=k * 0.1)
        st.set_speed(4000.0, now=k * 0.1)
        st.set_modes('identified', {'frequency_hz': np.array([100.0, 140.0]), 'damping_factor': np.array([.02, .03]),
                                    'whirl': np.array([1.0, -1.0])}, k * 0.1, now=k * 0.1)
        if k == 10:
            sizes = (st.probe.data.nbytes, st.campbell_identified.data.nbytes)
    assert (st.probe.data.nbytes, st.campbell_identified.data.nbytes) == sizes
    assert st.probe.data.shape == (40000, 3) and st.campbell_identified.total == 4000


def test_spectrum_peaks_at_a_known_sine_and_staleness_follows_the_clock():
    fs, f0 = 10000.0, 137.0
    st = DashboardState(limits=Limits(probe_stale_s=1.0))
    t = np.arange(int(fs * 2)) / fs
    st.add_probe(0.0, fs, 1e-6 * np.sin(2 * np.pi * f0 * t), 1e-6 * np.cos(2 * np.pi * f0 * t), now=100.0)
    f, p = st.spectrum(1.0)
    assert f[-1] == 1000.0 and abs(f[np.nanargmax(p)] - f0) <= 2.0
    # Parseval: the PSD integrates to the signals' mean square (x and y each 1e-12 / 2)
    assert np.trapezoid(p, f) == pytest.approx(1e-12, rel=0.05)
    assert not st.stale('probe', 100.5) and st.stale('probe', 101.5)
    assert st.snapshot(101.5, 0.0)['stale'] is True


def test_snapshot_contract_levels_and_stale_nodes():
    st = DashboardState()
    st.set_speed(4000.0, 0.0)
    st.set_setpoints([4e5] * 4, 0.0)
    st.set_modes('predicted', {'frequency_hz': np.array([101.0]), 'damping_factor': np.array([0.05]),
                               'whirl': np.array([-1.0])}, 1.0, 0.0)
    st.set_modes('identified', {'frequency_hz': np.array([100.0, np.nan]), 'damping_factor': np.array([0.04, 1.0]),
                                'whirl': np.array([-1.0, 1.0]), 'frequency_std_hz': np.array([0.2, 0.0]),
                                'damping_std': np.array([0.001, 0.0])}, 1.0, 0.0)
    st.set_diagnostics('hgb_injection: injection_node', 0, 'active', {}, 0.0)
    st.set_injection_state(decode('{"lifecycle": "active", "strategy": "b", "last_command": "e", '
                                  '"last_result": "accepted"}', InjectionState), 0.0)
    st.set_diagnostics('hgb_model: model_node', 1, 'slow', {}, -10.0)
    snap = json.loads(json.dumps(st.snapshot(1.0, 123.0)))
    assert set(snap) >= {'stamp', 'speed_rpm', 'stale', 'identified', 'predicted', 'injection', 'health'}
    assert snap['identified'] == [{'frequency_hz': 100.0, 'damping_factor': 0.04, 'whirl': 'backward',
                                   'frequency_std_hz': 0.2, 'damping_std': 0.001}]
    assert snap['predicted'] == [{'frequency_hz': 101.0, 'damping_factor': 0.05, 'whirl': 'backward'}]
    assert snap['injection'] == {'strategy': 'b', 'setpoints_pa': [4e5] * 4, 'held_by': '-', 'lifecycle': 'active',
                                 'safe': False, 'last_command': 'e', 'last_result': 'accepted'}
    assert snap['health'] == {'injection_node': {'level': 'OK', 'message': 'active'},
                              'model_node': {'level': 'STALE', 'message': 'slow'}}
    assert snap['stale'] is True and snap['speed_rpm'] == 4000.0          # no probe block ever
    assert st.snapshot(10.0, 0.0)['speed_rpm'] is None                     # speed silent for 10 s
    assert st.margin() == pytest.approx(0.04 - 0.02)


def test_modes_of_drops_rows_without_numbers():
    assert [m.frequency_hz for m in modes_of({'frequency_hz': np.array([1.0, math.inf]),
                                              'damping_factor': np.array([0.1, 0.1])})] == [1.0]


def test_the_page_builds_and_streams_only_new_samples():
    """The Bokeh document of one session, without a browser: after two updates the
    trace holds each sample once (decimated to the page's rate), the orbit 0.2 s."""
    from bokeh.document import Document
    from hgb_dashboard.page import Page, Shared
    clock = [0.0]
    st = DashboardState(fs_max=10000.0)
    page = Page(Document(), st, Shared(st, lambda: clock[0]), 1e-5, clock=lambda: clock[0])
    fs = 10000.0
    for k in range(5):
        st.add_probe(k * 0.02, fs, np.full(200, 1e-6), np.full(200, -1e-6), now=0.0)
    page.update()
    for k in range(5, 10):
        st.add_probe(k * 0.02, fs, np.full(200, 1e-6), np.full(200, -1e-6), now=0.0)
    page.update()
    t = np.asarray(page.src['trace'].data['t_ms'])
    assert np.all(np.diff(t) > 0) and t.size == 2000 // 4                  # every 4th of 2000 samples
    assert len(page.src['orbit'].data['x_um']) == 1000                     # 0.2 s at 10 kHz, every 2nd
    assert page.src['orbit'].data['x_um'][0] == pytest.approx(1.0)
    assert 'probe live' in page.status.text
    clock[0] = 5.0
    page.update()
    assert 'STALE' in page.status.text
