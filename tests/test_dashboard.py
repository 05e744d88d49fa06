"""The dashboard in a real browser (headless Chromium through selenium) against the
graph on the twin: the twin's modes on the page as /hgb/model/prediction has them,
orbit and spectrum with data, a strategy switch on the injection panel, a stopped
probe stream marked STALE, and a server that listens on loopback only and loads
nothing from elsewhere.  Values are read from the page's Bokeh models
(``Bokeh.documents[0].get_model_by_name``: Bokeh 3 draws in a shadow DOM).

The tests wait for each event (up to ``EVENT_S``, for a loaded machine) and assert what
the page shows, not how fast: the page's latency is benchmarks/bench_dashboard.py's
figure (stamp to page, median and p95)."""
import json
import shutil
import signal
import subprocess
import time
import urllib.request

import pytest
from paths import INSTALL, LAUNCH, ROOT
from paths import TWIN_PARAMS as TWIN

from hgb_bringup.graph import Monitor, read_nodes, ros_env, start_node, stop_node
from hgb_bringup.launching import free_port
from hgb_core import interfaces as itf
from hgb_core.domains import claim

CHROMIUM, DRIVER = shutil.which('chromium'), shutil.which('chromedriver')
#: The longest wait for an event of the page (s): generous, since the suite runs under load.
EVENT_S = 90.0


def browser():
    if not (CHROMIUM and DRIVER):
        pytest.fail('chromium and chromedriver are missing: `make setup` installs them (Debian chromium, '
                    'chromium-driver)')
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    o = webdriver.ChromeOptions()
    for a in ('--headless=new', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--window-size=1700,1300'):
        o.add_argument(a)
    o.binary_location = CHROMIUM
    return webdriver.Chrome(service=Service(DRIVER), options=o)


def model(driver, name: str, attr: str = 'data'):
    """A property of a named model of the page (None until the document is there)."""
    return driver.execute_script(
        'const d = window.Bokeh && Bokeh.documents[0]; if (!d) return null;'
        'const m = d.get_model_by_name(arguments[0]); if (!m) return null;'
        'const v = m[arguments[1]]; if (v instanceof Map) { const o = {};'
        'for (const [k, x] of v) o[k] = Array.from(x); return o; } return v;', name, attr)


def wait(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    last = None
    while time.monotonic() < end:
        last = predicate()
        if last:
            return last
        time.sleep(0.2)
    raise AssertionError(f'{what} not within {timeout} s (last: {last!r})')


#: JavaScript: every element of the page, into its shadow roots (Bokeh 3 draws in them)
DEEP = """
const all = [];
const walk = (root) => { for (const el of root.querySelectorAll('*')) { all.push(el);
  if (el.shadowRoot) walk(el.shadowRoot); } };
walk(document);
"""


def page_text(driver) -> str:
    """The page's text in its HTML (its Divs, tables, widgets), shadow roots included; the
    plots' own text (titles, axes, legends) is drawn on their canvases."""
    return driver.execute_script(DEEP + """
        return all.filter(e => !['STYLE', 'SCRIPT', 'TITLE'].includes(e.tagName) && e.childNodes.length
                               && [...e.childNodes].some(n => n.nodeType === 3))
          .map(e => [...e.childNodes].filter(n => n.nodeType === 3).map(n => n.textContent).join(' ')).join('\\n');""")


def overflow_px(driver) -> float:
    """How far the page reaches past the window's right edge (px; <= 0: no sideways scroll):
    the document's scroll width and every plot's canvas against the window's client width."""
    return driver.execute_script(DEEP + """
        let right = document.documentElement.scrollWidth;
        for (const e of all) { if (e.tagName === 'CANVAS') right = Math.max(right, e.getBoundingClientRect().right); }
        return right - document.documentElement.clientWidth;""")


def click(driver, label: str) -> bool:
    """Click the page's button labelled ``label``, as a person would (False: no such button)."""
    return driver.execute_script(DEEP + """
        const b = all.find(e => e.tagName === 'BUTTON' && e.textContent.trim() === arguments[0]);
        if (!b || b.disabled) return false; b.click(); return true;""", label)


def set_value(driver, name: str, value) -> None:
    """Set a widget's value in the browser (synchronised to the server as a person's input is)."""
    driver.execute_script('Bokeh.documents[0].get_model_by_name(arguments[0]).value = arguments[1];', name, value)


def viewport(driver, width: int, height: int) -> None:
    driver.execute_cdp_cmd('Emulation.setDeviceMetricsOverride',
                           {'width': width, 'height': height, 'deviceScaleFactor': 1, 'mobile': False})


def ws_upgrade(host: str, port: int, origin: str, host_header: str | None = None) -> int:
    """The HTTP status of a WebSocket upgrade to the session endpoint from a page of ``origin``
    (``host_header``: the Host the request names, default ``host:port``)."""
    return http_status(host, port, '/ws', host_header, {
        'Origin': origin, 'Upgrade': 'websocket', 'Connection': 'Upgrade', 'Sec-WebSocket-Version': '13',
        'Sec-WebSocket-Key': 'dGhlIHNhbXBsZSBub25jZQ=='})


def http_status(host: str, port: int, path: str, host_header: str | None = None, headers=None) -> int:
    """The status of a GET of ``path`` with the given Host header."""
    import http.client
    c = http.client.HTTPConnection(host, port, timeout=3)
    c.request('GET', path, headers={**(headers or {}), **({'Host': host_header} if host_header else {})})
    code = c.getresponse().status
    c.close()
    return code


def state(port: int) -> dict:
    with urllib.request.urlopen(f'http://127.0.0.1:{port}/state.json', timeout=2) as r:
        return json.load(r)


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    """The graph on the twin (make demo's) with the dashboard, in a domain of its own; the
    dashboard given the clearance hgb-graph gives it (the rig bearing's)."""
    from hgb_bringup.graph import rig_clearance
    lease = claim()
    domain = lease.domain
    env = ros_env(INSTALL, domain)
    port = free_port()
    logs = tmp_path_factory.mktemp('logs')
    procs = {exe: start_node(INSTALL, pkg, exe, env, [TWIN], open(logs / f'{exe}.log', 'wb'))
             for pkg, exe, _ in read_nodes(LAUNCH)}
    procs['dashboard_node'] = start_node(INSTALL, 'hgb_dashboard', 'dashboard_node', env, [TWIN],
                                         open(logs / 'dashboard_node.log', 'wb'),
                                         ['-p', f'port:={port}', '-p', f'clearance:={rig_clearance()!r}'])
    mon = Monitor(domain)
    driver = None
    try:
        driver = browser()
        yield {'port': port, 'procs': procs, 'monitor': mon, 'driver': driver, 'logs': logs, 'env': env}
    finally:
        if driver is not None:
            driver.quit()
        for p in procs.values():
            stop_node(p)
        mon.close()
        lease.release()


def test_page_shows_the_twins_modes_as_the_model_predicts_them(rig, tmp_path):
    mon, driver, port = rig['monitor'], rig['driver'], rig['port']
    # the page is opened once the graph is up: a prediction out and the identification's
    # window full (its estimates settle then; how fast they settle is the identification's
    # business, tested with it), so what follows is the page's
    def identification_full():
        st = next((v for k, v in mon.status.items() if k.endswith('identification_node')), None)
        return st is not None and 'window full' in st[1]
    end = time.monotonic() + 2 * EVENT_S
    while not (itf.MODEL_PREDICTION.name in mon.tables and identification_full()) and time.monotonic() < end:
        mon.spin(0.2)
    wait(lambda: _state_or_none(port), EVENT_S, 'the dashboard answering')
    driver.get(f'http://127.0.0.1:{port}/')
    seen = {}

    def both_within_1_percent():
        mon.spin(0.05)                     # the model's prediction now (it follows the setpoints as they come)
        truth = sorted(mon.tables[itf.MODEL_PREDICTION.name]['frequency_hz'])[:2]
        got = model(driver, 'identified') or {}
        f = got.get('frequency_hz') or []
        seen.update(truth=truth, page=f)
        return f if len(f) >= 2 and all(min(abs(x - ft) / ft for x in f) < 0.01 for ft in truth) else None
    found = wait(both_within_1_percent, EVENT_S, 'the model\'s first two modes on the page')
    assert found, seen
    truth = seen['truth']
    orbit, spec = model(driver, 'orbit'), model(driver, 'spectrum')
    assert len(orbit['x_um']) >= 900 and len(spec['db']) == 501
    assert sum(1 for v in spec['db'] if v is not None and v == v) > 400       # finite PSD over 0-1 kHz
    # the clearance circle is the rig bearing's radial clearance (its YAML, read here)
    import yaml
    c_um = yaml.safe_load((ROOT / 'src' / 'hgb_model' / 'hgb_model' / 'data' / 'rig_bearing.yaml').read_text())[
        'clearance'] * 1e6
    circle = model(driver, 'clearance')
    assert circle and max(circle['x']) == pytest.approx(c_um, rel=1e-9) and len(circle['x']) > 100
    # the spectrum peaks within a bin or two of the identified modes (the twin's response is modal)
    import numpy as np
    f_ax, db = np.array(spec['f']), np.array(spec['db'], float)
    band = (f_ax > 80) & (f_ax < 200)
    assert min(abs(f_ax[band][np.nanargmax(db[band])] - ft) for ft in truth) < 6.0
    png = tmp_path / 'dashboard.png'
    assert driver.save_screenshot(str(png)) and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    # nothing was loaded from anywhere but this server
    urls = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert urls and all(u.startswith(f'http://127.0.0.1:{port}/') or u.startswith(f'ws://127.0.0.1:{port}/')
                        for u in urls), urls
    # the 1X panel at the twin's speed against the model's steady unbalance response there (the twin's
    # 2 g mm at the disc, angle 0, strategy b: RotorModel.unbalance_response, a frequency-domain solution)
    def points():
        d = model(driver, 'order_1x') or {}
        return d if len(d.get('x_um') or []) >= 16 else None
    o = wait(points, EVENT_S, 'the 1X panel\'s points')
    assert all(abs(v - 4000.0) < 40 for v in o['speed_rpm'])
    from hgb_model.rotor import rig_system
    rotor, _ = rig_system(None, strategy='b', reduction=12)
    node = rotor.rotor.discs[0].node
    Xm = rotor.unbalance_response(4000.0, node, 2e-6)[4 * (node - 1):4 * (node - 1) + 2] * 1e6      # um pk
    for q, truth in zip('xy', Xm):
        pts = np.array(o[f'{q}_um']) * np.exp(-1j * np.radians(o[f'{q}_lag_deg']))
        got = pts.mean()
        # the points' mean within 4 of its standard errors (the twin's random response: about 0.15 um a
        # window at 4000 rpm, so 0.04 um on 16 points) or 10 %, whichever is wider
        err = np.std(pts) / np.sqrt(pts.size)
        assert abs(got - truth) < max(4 * err, 0.1 * abs(truth)), (q, got, truth, err)
    full = model(driver, 'full_spectrum')
    assert len(full['db']) == 1001 and sum(1 for v in full['db'] if v is not None and v == v) > 900
    # /state.json says the same as the page
    s = state(port)
    assert s['order_1x']['speed_rpm'] == pytest.approx(4000.0, abs=40)
    assert s['stale'] is False and abs(s['speed_rpm'] - 4000.0) < 1.0
    assert {k: v['level'] for k, v in s['health'].items()}['model_node'] == 'OK'


def opened(rig):
    """The rig's page in the browser (opened once; the tests after the first reuse it)."""
    driver = rig['driver']
    if not driver.current_url.startswith(f'http://127.0.0.1:{rig["port"]}/'):
        wait(lambda: _state_or_none(rig['port']), EVENT_S, 'the dashboard answering')
        driver.get(f'http://127.0.0.1:{rig["port"]}/')
    return driver


#: Where the screenshots of docs/dashboard.md go when HGB_DOCS_SCREENSHOTS is set (else only tmp_path)
DOC_SHOTS = ROOT / 'docs' / 'img'


@pytest.mark.parametrize('width', [1280, 1920])
def test_page_fits_the_window_without_a_sideways_scroll_or_none(rig, tmp_path, width):
    """At 1280 and 1920 px the page reaches no further than the window (no horizontal
    scroll bar) and says no ``None``; its screenshot (the whole page) is docs/dashboard.md's."""
    import os
    driver = opened(rig)
    wait(lambda: len((model(driver, 'identified') or {}).get('frequency_hz') or []) >= 2, EVENT_S,
         'identified modes on the page')
    viewport(driver, width, 900)
    # the layout follows the window: wait until it has (Bokeh lays out on resize)
    wait(lambda: overflow_px(driver) <= 0.5, EVENT_S, f'the page within {width} px')
    text = page_text(driver)
    assert 'probe live' in text and 'Health' in text and 'least identified damping' in text, text[:300]
    assert 'None' not in text, [line for line in text.splitlines() if 'None' in line]
    height = driver.execute_script('return document.documentElement.scrollHeight')
    viewport(driver, width, height)
    wait(lambda: overflow_px(driver) <= 0.5, EVENT_S, 'the page laid out at full height')
    png = tmp_path / f'dashboard_{width}.png'
    assert driver.save_screenshot(str(png))
    head = png.read_bytes()[:24]                               # PNG signature, then IHDR: width, height
    assert head[:8] == b'\x89PNG\r\n\x1a\n' and int.from_bytes(head[16:20], 'big') == width
    if os.environ.get('HGB_DOCS_SCREENSHOTS'):
        shutil.copy(png, DOC_SHOTS / png.name)
    viewport(driver, 1700, 1300)


def test_strategy_switch_reaches_the_injection_panel(rig):
    mon, driver = rig['monitor'], opened(rig)
    wait(lambda: 'strategy <b>b</b>' in (model(driver, 'injection', 'text') or ''), EVENT_S, 'strategy b shown')
    mon.send_command('e')

    def shown():
        mon.spin(0.05)
        return 'strategy <b>e</b>' in (text := model(driver, 'injection', 'text') or '') and \
            'last command e: accepted' in text
    wait(shown, EVENT_S, 'strategy e, accepted, on the injection panel')
    assert state(rig['port'])['injection']['strategy'] == 'e'
    # the setpoints reach e's (hgb_core.strategy) on the panel's table, at the actuators' slew rate
    from hgb_core.strategy import resolve
    want = [round(v / 1e3, 1) for v in resolve('e').pressures]
    wait(lambda: model(driver, 'injection_table')['setpoint_kpa'] == want, EVENT_S, f'setpoints {want} kPa')
    assert f'<td style="padding:2px 10px">{want[1]}</td>' in model(driver, 'injection_html', 'text')


def test_server_listens_on_loopback_only(rig):
    port = rig['port']
    wait(lambda: _state_or_none(port), EVENT_S, 'the dashboard answering')
    rows = []
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        with open(table) as f:
            for line in f.read().splitlines()[1:]:
                local, state_ = line.split()[1], line.split()[3]
                if state_ == '0A' and int(local.rsplit(':', 1)[1], 16) == port:
                    rows.append((table, local.rsplit(':', 1)[0]))
    assert rows == [('/proc/net/tcp', '0100007F')], rows                   # 127.0.0.1, no IPv6, no 0.0.0.0
    # a page of another origin may not open the session's WebSocket (this origin gets past that check)
    assert ws_upgrade('127.0.0.1', port, 'http://lab-pc.example:5006') == 403
    assert ws_upgrade('127.0.0.1', port, f'http://127.0.0.1:{port}') != 403
    # DNS rebinding: another site's name pointed at this address; its page's requests name that Host
    # (and an Origin equal to it, which Tornado's origin check lets through): refused before any handler
    evil = f'rebind.attacker.example:{port}'
    for path in ('/state.json', '/', '/static/js/bokeh.min.js'):
        assert http_status('127.0.0.1', port, path, evil) == 403, path
    assert ws_upgrade('127.0.0.1', port, f'http://{evil}', evil) == 403
    for name in ('127.0.0.1', 'localhost'):
        assert http_status('127.0.0.1', port, '/state.json', f'{name}:{port}') == 200, name


def _dashboard(env, port: int, args, log):
    """dashboard_node as a person starts it (the installed executable), its output in ``log``."""
    exe = INSTALL / 'hgb_dashboard' / 'lib' / 'hgb_dashboard' / 'dashboard_node'
    with open(log, 'wb') as f:
        return subprocess.Popen([str(exe), '--port', str(port), *args], env=env, stdout=f, stderr=subprocess.STDOUT)


def test_operator_controls_only_under_the_operator_enclave_and_they_drive_the_twin(rig):
    """``--operator`` without the enclave: controls off, saying why; with ``--ros-args --enclave
    /hgb/operator`` the page's strategy reaches injection_node (its audit names it) and the
    page's speed the twin (the joint state's speed on the read-only page); each logged."""
    mon, logs, driver = rig['monitor'], rig['logs'], rig['driver']
    env = rig['env']
    # not on another address: refused before anything is served
    bad = subprocess.run([str(INSTALL / 'hgb_dashboard' / 'lib' / 'hgb_dashboard' / 'dashboard_node'), '--operator',
                          '--host', '127.0.0.2'], env=env, capture_output=True, text=True, timeout=EVENT_S)
    assert bad.returncode == 2 and 'SSH tunnel' in bad.stderr, bad.stderr
    port = free_port()
    proc = _dashboard(env, port, ['--operator'], logs / 'operator_off.log')
    try:
        s = wait(lambda: _state_or_none(port), EVENT_S, 'the dashboard answering')
        assert s['operator']['enabled'] is False and '/hgb/operator' in s['operator']['refusal']
        assert 'the controls stay off' in (logs / 'operator_off.log').read_text()
    finally:
        code = stop_node(proc, EVENT_S, signal.SIGHUP)[0]     # its terminal closed: it stops as on Ctrl-C, cleaned up
    assert code == 0 and 'Traceback' not in (logs / 'operator_off.log').read_text(), code
    port = free_port()
    log = logs / 'operator.log'
    # the page at 2 updates a second (its controls' status every 2 s): this test is of the controls, and
    # a page redrawn 10 times a second starves the browser's main thread under load (each script call
    # then waited 10-20 s: 180 s in the suite; beside 3 busy processes 104 s at 10 Hz, 42 s at 2 Hz)
    proc = _dashboard(env, port, ['--operator', '--ros-args', '--enclave', '/hgb/operator', '-p', 'update_rate:=2.0'],
                      log)
    try:
        wait(lambda: (_state_or_none(port) or {}).get('operator', {}).get('enabled'), EVENT_S, 'controls enabled')
        driver.get(f'http://127.0.0.1:{port}/')
        wait(lambda: model(driver, 'strategy_select', 'options'), EVENT_S, 'the controls on the page')
        def press_until(label: str, shown: str) -> None:
            """Press ``label`` until the status says ``shown``: the node refuses (and says why) until it
            has discovered its peers (injection_node's subscription, sensor_node's readiness)."""
            def done():
                return shown in (model(driver, 'operator_status', 'text') or '') or (click(driver, label) and False)
            wait(done, EVENT_S, f'{shown!r} after pressing {label!r}')
        set_value(driver, 'strategy_select', 'c')
        press_until('send strategy', 'strategy c: sent')

        def injected(name):
            mon.spin(0.05)
            st = state(rig['port'])['injection']
            return st['strategy'] == name and st['last_command'] == name and st['last_result'] == 'accepted'
        wait(lambda: injected('c'), EVENT_S, 'strategy c in force')
        wait(lambda: "'c'" in log.read_text() and 'sent' in log.read_text(), EVENT_S, 'the page\'s log line')
        inj_log = (logs / 'injection_node.log').read_text()
        assert "command 'c'" in inj_log and 'operator_dashboard' in inj_log.split("command 'c'")[-1].splitlines()[0]
        set_value(driver, 'speed_input', 4600)
        press_until('set twin speed', 'twin speed (rpm) 4600: accepted')
        wait(lambda: abs((state(rig['port'])['speed_rpm'] or 0) - 4600) < 5, EVENT_S, 'the twin at 4600 rpm')
        summary = state(port)['operator']
        import itertools
        done = [(e['what'], e['value']) for e in summary['log'] if e['result'] in ('sent', 'accepted')]
        # a press repeated before the page's status caught up is the same command again
        assert [k for k, _ in itertools.groupby(done)] == [('strategy', 'c'), ('twin speed (rpm)', 4600)], done
        assert all(e['reason'] for e in summary['log'] if e['result'] == 'refused')
        # back to the graph's own operating point for the tests after this one
        set_value(driver, 'speed_input', 4000)
        press_until('set twin speed', 'twin speed (rpm) 4000: accepted')
        wait(lambda: abs((state(rig['port'])['speed_rpm'] or 0) - 4000) < 5, EVENT_S, 'the twin back at 4000 rpm')
    finally:
        stop_node(proc)


def test_stopped_probe_stream_is_marked_stale(rig):
    driver, procs = opened(rig), rig['procs']
    wait(lambda: 'probe live' in (model(driver, 'probe_status', 'text') or ''), EVENT_S, 'a live probe')
    stop_node(procs['sensor_node'])
    wait(lambda: 'STALE' in (model(driver, 'probe_status', 'text') or ''), EVENT_S, 'STALE on the page')
    assert state(rig['port'])['stale'] is True
    # and the sensor node itself, silent on /diagnostics, is STALE in the health table the page draws
    wait(lambda: '>sensor_node</td><td style="padding:2px 10px"><b style="color:#7f7f7f">STALE' in
         (model(driver, 'health_table', 'text') or ''), EVENT_S, 'sensor_node STALE in the health table')


def test_graph_starts_the_dashboard_and_prints_its_address(tmp_path, domain_id):
    """``hgb-graph --dashboard PORT``: the address is printed and the page answers while the graph runs."""
    port = free_port()
    domain = domain_id
    exe = ROOT / '.venv' / 'bin' / 'hgb-graph'
    proc = subprocess.Popen([str(exe), '--params', str(TWIN), '--duration', '600', '--domain-id', str(domain),
                             '--dashboard', str(port)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = proc.stdout.readline()
        while line and 'dashboard at' not in line:
            line = proc.stdout.readline()
        assert f'dashboard at http://127.0.0.1:{port}/' in line
        s = wait(lambda: _state_or_none(port), EVENT_S, 'the dashboard answering')
        assert 'stale' in s and 'health' in s
    finally:
        proc.send_signal(signal.SIGINT)              # the graph stops (its nodes, the dashboard) as on Ctrl-C
        proc.communicate(timeout=120)


def _state_or_none(port):
    try:
        return state(port)
    except OSError:
        return None


def test_page_against_a_replayed_bag_has_the_bags_modes_on_the_campbell_diagram(tmp_path, capsys, domain_id):
    """The replay test's bag (the twin at 4000 rpm, strategy d, 30 s) played back through
    sensor_node's replay backend: the page's Campbell points sit at the bag's speed and
    at the modes hgb-identify finds in the bag offline (within 3 sigma of both)."""
    import numpy as np
    from replay_bag import twin_bag
    _, offline, params = twin_bag(tmp_path, capsys)
    env = ros_env(INSTALL, domain_id)
    port = free_port()
    procs = [start_node(INSTALL, 'hgb_sensors', 'sensor_node', env, [params]),
             start_node(INSTALL, 'hgb_identification', 'identification_node', env, [params]),
             start_node(INSTALL, 'hgb_dashboard', 'dashboard_node', env, [], None, ['-p', f'port:={port}'])]
    driver = None
    try:
        wait(lambda: _state_or_none(port), EVENT_S, 'the dashboard answering')
        driver = browser()
        driver.get(f'http://127.0.0.1:{port}/')
        pts = wait(lambda: (lambda c: c if c and len(c.get('f') or []) >= 4 else None)(model(driver, 'campbell_identified')),
                   EVENT_S, 'Campbell points from the replay')
    finally:
        if driver is not None:
            driver.quit()
        for p in procs:
            stop_node(p)
    speeds, f = np.array(pts['speed_rpm'], float), np.array(pts['f'], float)
    sigma = (np.array(pts['hi'], float) - np.array(pts['lo'], float)) / 2
    assert np.allclose(speeds, 4000.0, atol=5.0), speeds
    for fi, si in zip(f, sigma):
        ref = min(offline, key=lambda m: abs(m['frequency_hz'] - fi))
        assert abs(fi - ref['frequency_hz']) < 3 * np.hypot(si, ref['frequency_std_hz']), (fi, si, ref)


def test_host_opens_the_page_on_that_address_only_with_a_warning(tmp_path, domain_id):
    """``--host 127.0.0.2`` (an address of this machine, not 127.0.0.1): the server listens
    there and nowhere else, the log warns that the page is open, and only pages served
    from that address may open the session's WebSocket."""
    port = free_port()
    env = ros_env(INSTALL, domain_id)
    log = tmp_path / 'dash.log'
    exe = INSTALL / 'hgb_dashboard' / 'lib' / 'hgb_dashboard' / 'hgb-dashboard'
    with open(log, 'wb') as f:
        proc = subprocess.Popen([str(exe), '--host', '127.0.0.2', '--port', str(port)], env=env, stdout=f,
                                stderr=subprocess.STDOUT)
    try:
        wait(lambda: 'dashboard at' in log.read_text(), EVENT_S, 'the dashboard started')
        rows = [line.split()[1] for line in open('/proc/net/tcp').read().splitlines()[1:]
                if line.split()[3] == '0A' and int(line.split()[1].rsplit(':', 1)[1], 16) == port]
        assert rows == [f'0200007F:{port:04X}'], rows
        assert 'open to the network at http://127.0.0.2' in log.read_text()

        assert ws_upgrade('127.0.0.2', port, f'http://127.0.0.1:{port}') == 403
        assert ws_upgrade('127.0.0.2', port, f'http://127.0.0.2:{port}') != 403
    finally:
        stop_node(proc)
