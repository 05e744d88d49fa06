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
    assert st.probe.data.shape == (40000, 4) and st.campbell_identified.total == 4000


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


def test_a_command_seen_after_its_answer_leaves_the_answer_shown():
    """The command and the injection's state are two topics: the command (from its
    publisher) can reach the page after the state that answers it (through injection_node).
    A late copy must not turn "accepted" back into "sent"; a newer command shows "sent"
    until its own answer comes."""
    st = DashboardState()
    answer = '{"lifecycle": "active", "strategy": "c", "last_command": "c", "last_result": "accepted", '
    st.set_injection_state(decode(answer + '"last_command_time": 100.015}', InjectionState), 0.0)
    st.set_command('c', 0.0, sent_s=100.001)                     # the same command, arriving late
    assert (st.injection['last_command'], st.injection['last_result']) == ('c', 'accepted')
    st.set_command('e', 0.0, sent_s=105.0)                       # a newer one, not answered yet
    assert (st.injection['last_command'], st.injection['last_result']) == ('e', 'sent')
    st.set_injection_state(decode(answer.replace('"c"', '"e"') + '"last_command_time": 105.002}', InjectionState), 0.0)
    assert (st.injection['strategy'], st.injection['last_result']) == ('e', 'accepted')
    st.set_command('b', 0.0)                                     # no source time: shown as sent
    assert st.injection['last_result'] == 'sent'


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


def _runup_blocks(fs, seconds, lo_rpm, hi_rpm, H, block=0.05, angle=True, seed=0):
    """Probe blocks of a run-up: a 1X ``H(rpm)`` (x = Re(H e^{i phi}), y lagging x by 90
    deg), a 1 um 2X, a forward whirl of 3 um at 120 Hz and 0.2 um noise."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    t = np.arange(n) / fs
    rpm = lo_rpm + (hi_rpm - lo_rpm) * t / seconds
    phi = 2 * np.pi * np.cumsum(rpm / 60) / fs
    h = H(rpm)
    w = 2 * np.pi * 120.0 * t
    x = (h * np.exp(1j * phi)).real + 1e-6 * np.cos(2 * phi) + 3e-6 * np.cos(w) + 2e-7 * rng.standard_normal(n)
    y = (-1j * h * np.exp(1j * phi)).real + 1e-6 * np.sin(2 * phi) + 3e-6 * np.sin(w) + 2e-7 * rng.standard_normal(n)
    m = int(block * fs)
    for k in range(0, n, m):
        yield t[k], x[k:k + m], y[k:k + m], np.mod(phi[k:k + m], 2 * np.pi) if angle else None


def test_live_1x_follows_a_known_vector_through_a_run_up():
    """The 1X panel's points against the 1X the record was made with (a vector that grows
    and turns with speed), the 2X against its 1 um, with a forward whirl and noise beside."""
    fs = 10000.0
    H = lambda rpm: 10e-6 * (rpm / 6000) ** 2 * np.exp(-1j * np.radians(30 + 0.02 * (rpm - 3000)))   # noqa: E731
    st = DashboardState(fs_max=fs)
    for t0, x, y, a in _runup_blocks(fs, 8.0, 3000.0, 6000.0, H):
        st.add_probe(t0, fs, x, y, now=t0, angle=a)
        st.update_orders(now=t0)
    t, sp, X = st.order_vectors()
    assert 14 <= t.size <= 16                          # one point every 0.5 s of the 8 s
    assert np.all(np.diff(sp) > 0) and sp[0] > 3000 and sp[-1] < 6000
    truth = H(sp)
    assert np.max(np.abs(X[:, 0, 0] - truth)) < 0.01 * np.abs(truth).max()
    assert np.max(np.abs(X[:, 0, 1] + 1j * truth)) < 0.01 * np.abs(truth).max()
    # the 2X, where it is not on the 120 Hz whirl (2X = 120 Hz at 3600 rpm: a 16-revolution window resolves
    # about 4 Hz there, and a whirl on an order is in its vector, as on any analyser)
    apart = np.abs(sp / 30 - 120.0) > 15.0
    assert apart.sum() >= 10 and np.all(np.abs(np.abs(X[apart, 1, :]) - 1e-6) < 0.05e-6)
    v = st.order_1x(now=8.0)
    assert v['speed_rpm'] == pytest.approx(sp[-1])
    assert v['x']['amplitude_m'] == pytest.approx(abs(truth[-1]), rel=0.01)
    assert v['x']['lag_deg'] == pytest.approx(30 + 0.02 * (sp[-1] - 3000), abs=1.0)
    assert st.order_1x(now=10.0) is None              # the probes stale: no 1X shown as current


def test_live_1x_says_why_there_is_none():
    fs = 10000.0
    st = DashboardState(fs_max=fs)
    for t0, x, y, a in _runup_blocks(fs, 2.0, 3000.0, 3000.0, lambda r: 1e-6 + 0 * r, angle=False):
        st.add_probe(t0, fs, x, y, now=t0, angle=a)
        st.update_orders(now=t0)
    assert st.orders.total == 0 and 'no encoder angle' in st.orders_note and st.order_1x(2.0) is None
    st = DashboardState(fs_max=fs)                    # 300 rpm: 10 revolutions in the 2 s held
    for t0, x, y, a in _runup_blocks(fs, 3.0, 300.0, 300.0, lambda r: 1e-6 + 0 * r):
        st.add_probe(t0, fs, x, y, now=t0, angle=a)
        st.update_orders(now=t0)
    assert st.orders.total == 0 and 'fewer than 16 revolutions' in st.orders_note


@pytest.mark.parametrize('sense', [+1, -1])
def test_full_spectrum_puts_a_forward_whirl_at_plus_f_and_a_backward_at_minus_f(sense):
    fs, f0, a = 10000.0, 137.0, 1e-6
    st = DashboardState()
    t = np.arange(int(fs * 2)) / fs
    st.add_probe(0.0, fs, a * np.cos(2 * np.pi * f0 * t), sense * a * np.sin(2 * np.pi * f0 * t), now=0.0)
    f, p = st.full_spectrum(1.0)
    assert f[0] == -1000.0 and f[-1] == 1000.0
    assert abs(f[np.nanargmax(p)] - sense * f0) <= 2.0
    mirror = np.interp(-sense * f0, f, p)
    assert mirror < 1e-3 * np.nanmax(p)                 # the other sense holds nothing
    # Parseval: the PSD integrates to the mean square of x + i y (a^2)
    assert np.trapezoid(p, f) == pytest.approx(a ** 2, rel=0.05)


def test_the_page_streams_the_histories_and_keeps_their_last_points():
    """Identifications fed past the histories' capacity (50 points per kind), the page
    updated now and then: its Campbell and damping sources hold exactly the last 50 points
    fed, in order, each once, with its whirl's colour; the 1X and 2X lines span the fastest."""
    from bokeh.document import Document

    from hgb_dashboard.page import Page, Shared
    from hgb_dashboard.render import WHIRL_COLOUR
    clock = [0.0]
    st = DashboardState(fs_max=10000.0, limits=Limits(history_points=50))
    page = Page(Document(), st, Shared(st, lambda: clock[0]), 1e-5, clock=lambda: clock[0])
    fed = []
    for k in range(70):                                   # 140 points: two modes an identification
        clock[0] = float(k)
        st.set_speed(3000.0 + 10 * k, now=clock[0])
        f = np.array([100.0 + k, 200.0 + k])
        st.set_modes('identified', {'frequency_hz': f, 'damping_factor': np.array([0.01, 0.02]) * (1 + k),
                                    'whirl': np.array([1.0, -1.0])}, float(k), now=clock[0])
        fed += [(3000.0 + 10 * k, fv, w) for fv, w in zip(f, (1, -1))]
        if k % 3 == 0 or k == 69:
            for _ in range(4):                           # the tables every 4th update
                page.update()
    camp, damp = page.src['campbell_identified'].data, page.src['damping_identified'].data
    last = fed[-50:]
    assert list(camp['speed_rpm']) == [v for v, _, _ in last] and list(camp['f']) == [f for _, f, _ in last]
    assert list(camp['colour']) == [WHIRL_COLOUR[w] for _, _, w in last]
    assert len(damp['t_ms']) == 50 and np.all(np.diff(damp['t_ms']) >= 0)
    assert page.src['orders'].data['speed_rpm'][-1] == pytest.approx(1.1 * (3000.0 + 690))


def test_the_histories_advance_with_no_page_open():
    """The server alone, no browser and no session: the waterfall and the 1X history gain
    their points on the server's own timer, and ``/state.json`` gives the 1X the record
    was made with (5 um lagging 45 deg in x, 135 deg in y), not ``null``."""
    import asyncio
    import socket
    import threading
    import time
    import urllib.request

    from tornado.ioloop import IOLoop

    from hgb_dashboard.server import make_server
    fs = 10000.0
    st = DashboardState(fs_max=fs)
    H = lambda rpm: 5e-6 * np.exp(-1j * np.radians(45.0)) + 0 * rpm          # noqa: E731
    for t0, x, y, a in _runup_blocks(fs, 4.0, 4000.0, 4000.0, H):
        st.add_probe(t0, fs, x, y, now=t0, angle=a)
        st.set_speed(4000.0, now=t0)
    assert st.orders.total == 0 and st.waterfall.total == 0
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    box, ready = {}, threading.Event()

    def serve():
        asyncio.set_event_loop(asyncio.new_event_loop())
        box['loop'] = IOLoop.current()
        box['server'] = make_server(st, port=port, io_loop=box['loop'], clock=lambda: t0)
        box['server'].start()
        ready.set()
        box['loop'].start()
    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    assert ready.wait(30)
    try:
        deadline = time.monotonic() + 120              # the timer's first calls, on a loaded machine
        while (st.orders.total == 0 or st.waterfall.total == 0) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert st.orders.total >= 1 and st.waterfall.total >= 1
        assert box['server'].get_sessions('/') == []
        with urllib.request.urlopen(f'http://127.0.0.1:{port}/state.json', timeout=30) as r:
            one = json.loads(r.read())['order_1x']
        assert one is not None and one['speed_rpm'] == pytest.approx(4000.0, rel=1e-3)
        assert one['x']['amplitude_m'] == pytest.approx(5e-6, rel=0.02)
        assert one['x']['lag_deg'] == pytest.approx(45.0, abs=1.0)
        assert one['y']['lag_deg'] == pytest.approx(135.0, abs=1.0)
        # stopped, the server stops its timer too (its loop may run on: a test's, a node's)
        assert box['server'].history.is_running()
        stopped = threading.Event()
        box['loop'].add_callback(lambda: (box['server'].stop(), stopped.set()))
        assert stopped.wait(30) and not box['server'].history.is_running()
    finally:
        box['loop'].add_callback(box['loop'].stop)
        thread.join(10)


def test_the_page_draws_the_1x_panel_and_the_full_spectrum():
    """Headless: the page's 1X source holds the state's points (µm, lag), its status line
    the latest 1X, the full spectrum 1001 bins from -1 to 1 kHz."""
    from bokeh.document import Document

    from hgb_dashboard.page import Page, Shared
    fs = 10000.0
    clock = [0.0]
    st = DashboardState(fs_max=fs)
    page = Page(Document(), st, Shared(st, lambda: clock[0], period=0.0), 1e-5, clock=lambda: clock[0])
    H = lambda rpm: 5e-6 * np.exp(-1j * np.radians(45.0)) + 0 * rpm          # noqa: E731
    for t0, x, y, a in _runup_blocks(fs, 4.0, 4000.0, 4000.0, H):
        clock[0] = t0
        st.add_probe(t0, fs, x, y, now=t0, angle=a)
        st.set_speed(4000.0, now=t0)
        for _ in range(4):                             # the spectra every 4th update
            page.update()
    src = page.src['order_1x'].data
    assert len(src['x_um']) == st.orders.total >= 6
    assert np.allclose(src['x_um'], 5.0, rtol=0.02) and np.allclose(src['x_lag_deg'], 45.0, atol=1.0)
    assert np.allclose(src['y_lag_deg'], 135.0, atol=1.0)                  # y lags x by 90 deg
    assert '1X</b> at 4000 rpm: x 5.0' in page.orders_status.text
    full = page.src['full_spectrum'].data
    assert len(full['f']) == 1001 and full['f'][0] == -1000.0
    assert page.full_spans['1x'].location == pytest.approx(4000 / 60)


def test_the_page_says_no_none_draws_a_colour_bar_and_the_predicted_modes():
    """Headless: before any injection status the text is a dash and "no command yet", never
    Python's None; the waterfall's colour bar spans the 60 dB below the drawn image's top;
    the spectrum marks the predicted modes beside the identified ones; the traces' and the
    damping's time axes count seconds before their newest point."""
    from bokeh.document import Document
    from bokeh.models import ColorBar, Div

    from hgb_dashboard.page import Page, Shared
    fs = 10000.0
    clock = [0.0]
    st = DashboardState(fs_max=fs)
    doc = Document()
    page = Page(doc, st, Shared(st, lambda: clock[0], period=0.0), 1e-5, clock=lambda: clock[0])
    t = np.arange(int(0.05 * fs)) / fs
    for k in range(80):                                        # 4 s of a 120 Hz, 2 µm sine
        t0 = k * 0.05
        clock[0] = t0
        st.add_probe(t0, fs, 2e-6 * np.sin(2 * np.pi * 120.0 * (t + t0)), np.zeros(t.size), now=t0)
        page.update()
    texts = [m.text for m in doc.select({'type': Div})]
    assert texts and not any('None' in x for x in texts), texts
    assert 'no command yet' in page.injection.text and 'held by nobody' in page.injection.text
    fall = doc.select_one({'name': 'waterfall_plot'})
    (bar,) = [r for r in fall.right if isinstance(r, ColorBar)]
    image = np.asarray(page.src['waterfall'].data['image'][0])
    top = float(np.nanmax(image))
    assert bar.color_mapper.high == pytest.approx(top) and bar.color_mapper.low == pytest.approx(top - 60.0)
    spec = doc.select_one({'name': 'spectrum_plot'})
    sources = {r.data_source.name for r in spec.renderers if hasattr(r, 'data_source')}
    assert {'identified', 'predicted'} <= sources
    # the time axes in seconds before the newest point (a browser draws -2.0 ... 0.0), not clock times
    from bokeh.models import CustomJSTickFormatter
    for name, srcs in (('trace_plot', {'trace'}), ('damping_plot', {'damping_identified', 'damping_predicted'})):
        (axis,) = doc.select_one({'name': name}).xaxis
        assert isinstance(axis.formatter, CustomJSTickFormatter) and axis.axis_label.startswith('time (s')
        assert {s.name for s in axis.formatter.args['sources']} == srcs
