"""The whole graph on the simulated rig, from the install tree: probe stream
continuity, injection commands reaching the simulated rig, bad commands refused
without harm, and a live recording to a rosbag2 MCAP bag read back intact."""
import json

import numpy as np
import pytest
from paths import INSTALL, LAUNCH, SIM_PARAMS
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hgb_bringup.graph import Monitor, read_nodes, ros_env, start_node, stop_node
from hgb_bringup.graph import main as graph_main
from hgb_core import interfaces as itf
from hgb_core.probe_codec import Continuity, decode_probe, encode_probe, rosbags_types


def test_graph_runs_and_follows_commands(domain_id, capsys):
    # the table simulator's backward mode is a fixed 4 % below the measured forward one; the
    # model's backward mode lies 12 % below it at 800.5 kPa: a known gap of the simulator,
    # so the model-vs-identified tolerance is widened to see the refused command alone
    code = graph_main(['--duration', '19', '--domain-id', str(domain_id), '--command', '5:e',
                       '--command', '6:vertical@2000000', '--tolerance', '0.2', '--json'])
    report = json.loads(capsys.readouterr().out)
    # the refused command (20 bar, above the node's supply; the grammar is checked before
    # the start) makes the run a failure, and is its only one
    assert code == 1 and report['failures'] == ['injection_node refused 1 command(s)'], report['failures']
    for exe, node in report['nodes'].items():
        assert node['exit_code'] == 0, (exe, node)                  # stopped by its own shutdown, not killed
    probe = report['probe']
    assert probe['sample_rate_hz'] == pytest.approx(10000.0, rel=1e-9)
    assert probe['lost_samples'] == 0 and probe['repeated_samples'] == 0
    assert probe['blocks'] > 100
    # strategy e (vertical pair at 800.5 kPa absolute) reached the actuators and the rig
    assert report['setpoint_pa'] == pytest.approx([101325.0, 800.5e3, 101325.0, 800.5e3])
    # and when the graph stops, the injection node's last word is its safe state
    assert report['setpoint_after_stop_pa'] == pytest.approx([101325.0] * 4)
    sensor = report['nodes']['sensor_node']['diagnostics']['values']
    forward = json.loads(sensor['mode_frequencies_hz'])[-1]
    assert forward == pytest.approx(137.5, abs=0.05)       # table: 800.5 kPa, 4000 rpm
    # the model node's K, D are the library's at the operating point it reports
    from hgb_model.film import BearingModel
    from hgb_model.rotor import gas_bearing_load, load_yaml
    coef = report['tables'][itf.BEARING_COEFFICIENTS.name]
    feed = [coef[f'feed_{k}'][0] for k in range(1, 5)]
    assert feed == pytest.approx([101325.0, 800.5e3, 101325.0, 800.5e3])     # the settled setpoints
    assert coef['speed_rpm'][0] == pytest.approx(4000.0)
    load = gas_bearing_load(*load_yaml(None, 'rig_rotor.yaml'))          # the film carries the rotor's reaction
    op = BearingModel.from_file().operating_point(coef['speed_rpm'][0], feed, coef['whirl_frequency_hz'], load)
    for i, c in enumerate(op.coefficients):
        assert [coef[k][i] for k in ('kxx', 'kxy', 'kyx', 'kyy')] == pytest.approx(c.K.ravel(), rel=1e-6)
        assert [coef[k][i] for k in ('dxx', 'dxy', 'dyx', 'dyy')] == pytest.approx(c.D.ravel(), rel=1e-6)
    # the identification node finds the simulated rig's modes (table: 131.3 Hz backward
    # = 137.5 Hz x (1 - 0.04), 137.5 Hz forward, damping 0.02) on the live stream
    modes = report['tables'][itf.IDENTIFIED_MODES.name]
    got = sorted(zip(modes['frequency_hz'], modes['whirl'], modes['damping_factor']))
    assert len(got) == 2
    for (f, w, z), (f_true, w_true) in zip(got, [(137.5 * 0.96, -1.0), (137.5, 1.0)]):
        assert abs(f / f_true - 1) < 0.01 and w == w_true and 0.01 < z < 0.04
    assert modes['window_s'][0] == pytest.approx(8.0, rel=0.01)
    # and the model node compares them with its prediction
    # (the last comparison may answer the identification update before the last one)
    cmp = report['tables'][itf.COMPARISON.name]
    assert sorted(cmp['frequency_measured_hz']) == pytest.approx([f for f, _, _ in got], rel=0.01)
    for fm, fi, err in zip(cmp['frequency_model_hz'], cmp['frequency_measured_hz'], cmp['frequency_error']):
        assert err == pytest.approx((fm - fi) / fi)
    assert len(report['tables'][itf.MODEL_PREDICTION.name]['frequency_hz']) == 4
    # every diagnostic key a node publishes is documented in docs/interfaces.md
    from paths import ROOT
    doc = (ROOT / 'docs' / 'interfaces.md').read_text()
    for exe, node in report['nodes'].items():
        row = next(line for line in doc.splitlines() if line.startswith(f'| {exe} |'))
        documented = {k.strip().split(' ')[0] for k in row.split('|')[2].split(',')}
        assert set(node['diagnostics']['values']) <= documented, (exe, set(node['diagnostics']['values']) - documented)
    inj = report['nodes']['injection_node']['diagnostics']
    assert inj['values']['refused_commands'] == '1'
    # its last status is the safe state it left the actuators in
    assert inj['values']['strategy'] == 'none' and inj['values']['state'] == 'stopped'
    assert inj['values']['voltages_v'] == '[0.0, 0.0, 0.0, 0.0]'


def test_live_recording_to_mcap_bag(domain_id, tmp_path):
    nodes = {exe: pkg for pkg, exe, _ in read_nodes(LAUNCH)}
    env = ros_env(INSTALL, domain_id)
    mon = Monitor(domain_id)
    mon.keep_samples = True
    proc = start_node(INSTALL, nodes['sensor_node'], 'sensor_node', env, [SIM_PARAMS])
    try:
        mon.spin(6.0)
    finally:
        code, _ = stop_node(proc)
        mon.close()
    assert code == 0
    blocks = mon.samples
    assert len(blocks) > 50
    store = get_typestore(Stores.ROS2_JAZZY)
    types = rosbags_types(store)
    with Writer(tmp_path / 'rec', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(itf.PROBE.name, 'sensor_msgs/msg/PointCloud2', typestore=store)
        for b in blocks:
            w.write(conn, b.stamp_ns, store.serialize_cdr(encode_probe(b, types), conn.msgtype))
    cont = Continuity()
    xs = []
    with AnyReader([tmp_path / 'rec']) as reader:
        for c, _, raw in reader.messages():
            b = decode_probe(reader.deserialize(raw, c.msgtype))
            cont.feed(b)
            xs.append(b.x.copy())
    assert cont.lost_samples == 0 and cont.repeated_samples == 0
    assert np.concatenate(xs).tobytes() == np.concatenate([b.x for b in blocks]).tobytes()
    # stamps are the first sample's time: consecutive blocks are block_size / fs apart
    stamps = np.array([b.stamp_ns for b in blocks])
    assert np.allclose(np.diff(stamps), 200 / 10000.0 * 1e9, atol=1)


def test_graph_on_the_twin_identifies_the_models_modes(domain_id, capsys, monkeypatch):
    """The README's hgb-graph example, as written there (make demo's graph): the twin (the
    model drives the probes), strategy b then d at 4000 rpm; the modes identified online
    are the model_node's predicted ones."""
    from paths import ROOT
    from test_readme import argv_of, readme_commands
    argv = next(argv_of(line, False) for line in readme_commands() if line.startswith('hgb-graph') and
                '--command' in line)
    assert argv[argv.index('--command') + 1] == '10:d', argv          # what the assertions below are about
    monkeypatch.chdir(ROOT)                                            # its paths are the README's, from the root
    code = graph_main([*argv[1:], '--domain-id', str(domain_id), '--json'])
    report = json.loads(capsys.readouterr().out)
    assert code == 0, report
    assert report['probe']['lost_samples'] == 0 and report['probe']['repeated_samples'] == 0
    sensor = report['nodes']['sensor_node']['diagnostics']
    assert sensor['level'] == 0 and sensor['values']['backend'] == 'twin'
    cmp = report['tables'][itf.COMPARISON.name]
    assert len(cmp['frequency_measured_hz']) >= 2
    for err, _fm in zip(cmp['frequency_error'], cmp['frequency_model_hz']):
        assert abs(err) < 0.01, cmp
    # the prediction is for strategy d: the first pair of hgb-model modes --strategy d --speed 4000
    from hgb_model.cli import main as model_main
    assert model_main(['modes', '--strategy', 'd', '--speed', '4000', '--count', '2', '--json']) == 0
    truth = [m['frequency_hz'] for m in json.loads(capsys.readouterr().out)['modes']]
    pred = report['tables'][itf.MODEL_PREDICTION.name]
    for f_model in truth:
        assert min(abs(f - f_model) for f in pred['frequency_hz']) < 0.5, (truth, pred)


def test_a_graph_whose_source_never_started_is_not_ok(domain_id, capsys, tmp_path):
    """sensor_node at ERROR (a backend that does not exist) publishes no probe block:
    the run is a failure that says so, and identification_node does not sit at OK
    "waiting" for blocks that will never come."""
    params = tmp_path / 'nosource.yaml'
    params.write_text(SIM_PARAMS.read_text().replace('backend: table', 'backend: nosuch'))
    code = graph_main(['--params', str(params), '--duration', '9', '--domain-id', str(domain_id), '--json'])
    report = json.loads(capsys.readouterr().out)
    assert code == 1 and not report['ok'] and report['probe']['blocks'] == 0
    text = ' | '.join(report['failures'])
    assert 'sensor_node was at ERROR' in text and 'nosuch' in text and 'no probe block flowed' in text
    ident = report['nodes']['identification_node']['diagnostics']
    assert ident['level'] == 1 and 'no probe block' in ident['message'], ident


def _graph_nodes(domain: int) -> list[int]:
    """The pids of the installed nodes running in ``domain`` (from /proc: their environment)."""
    import os
    out = []
    for d in os.listdir('/proc'):
        if not d.isdigit():
            continue
        try:
            cmd = open(f'/proc/{d}/cmdline', 'rb').read()
            env = open(f'/proc/{d}/environ', 'rb').read().split(b'\0')
            state = open(f'/proc/{d}/stat').read().rsplit(')', 1)[1].split()[0]
        except OSError:
            continue
        if str(INSTALL).encode() in cmd and f'ROS_DOMAIN_ID={domain}'.encode() in env and state != 'Z':
            out.append(int(d))
    return out


@pytest.mark.parametrize('sig', ['SIGTERM', 'SIGKILL'])
def test_a_killed_launcher_leaves_no_node_running(sig, domain_id):
    """hgb-graph sent SIGTERM stops its nodes as on Ctrl-C (exit 130); sent SIGKILL (no
    cleanup possible), its nodes get SIGTERM from the kernel (PR_SET_PDEATHSIG) and exit:
    none outlives its launcher."""
    import signal
    import subprocess
    import time
    proc = subprocess.Popen([str(INSTALL.parents[1] / '.venv' / 'bin' / 'hgb-graph'), '--params', str(SIM_PARAMS),
                             '--duration', '600', '--domain-id', str(domain_id)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        for line in proc.stdout:
            if 'the graph is up' in line:
                break
        nodes = _graph_nodes(domain_id)
        assert len(nodes) == len(read_nodes(LAUNCH)), nodes
        proc.send_signal(getattr(signal, sig))
        proc.communicate(timeout=120)
        if sig == 'SIGTERM':
            assert proc.returncode == 130
        end = time.monotonic() + 60
        while _graph_nodes(domain_id) and time.monotonic() < end:
            time.sleep(0.2)
        assert not _graph_nodes(domain_id), f'nodes left running after {sig}: {_graph_nodes(domain_id)}'
    finally:
        if proc.poll() is None:
            proc.kill()
