"""From plan to report on the graph: a two-step campaign on the simulated rig (the twin)
runs to a report; analysing its bag again gives the same steps.csv; the bag reads
with rosbags' AnyReader from the documented layout alone, its probe stream whole;
the identified modes are the twin's truth.  The recorder: hgb-record's contract,
and a recorder killed with SIGKILL leaves a bag read up to the damage.  Replay: the
graph run on a recorded bag identifies what hgb-identify finds in it."""
import csv
import json
import math
import signal
import time

import numpy as np
import pytest
from paths import INSTALL, ROOT, SIM_PARAMS
from rosbags.highlevel import AnyReader

from hgb_bringup.campaign import CampaignError, load_plan
from hgb_bringup.campaign import main as campaign_main
from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node
from hgb_core import interfaces as itf
from hgb_core.bags import BagReader, probe_continuity
from hgb_sensors.recorder_node import cli as record_main

PLAN = '''steps:
  - {label: d@4000, speed_rpm: 4000, strategy: d, settle_s: 2, dwell_s: 12}
  - {label: custom@4000, speed_rpm: 4000, pressures: [800500, 600000, 800500, 600000], settle_s: 2, dwell_s: 12}
'''


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_two_step_campaign_runs_to_a_report_and_the_bag_alone_gives_it_again(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    plan = tmp_path / 'plan.yaml'
    plan.write_text(PLAN)
    out = tmp_path / 'camp'
    assert campaign_main(['run', str(plan), '--out', str(out), '--json']) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res) >= {'bag', 'steps', 'thresholds', 'seconds'}
    first = read_csv(out / 'report' / 'steps.csv')
    assert list(first[0]) == ['step', 'label', 'speed_rpm', 'p1_pa', 'p2_pa', 'p3_pa', 'p4_pa', 'mode',
                              'frequency_hz', 'frequency_std_hz', 'damping_factor', 'damping_std', 'whirl',
                              'model_frequency_hz', 'model_damping_factor', 'method', 'impacts_found', 'impact_times_s',
                              'samples']
    assert {r['step'] for r in first} == {'1', '2'} and not res['failures']
    # identified beside the model; the twin's truth is the model, so they agree (lightly
    # damped pairs 4% apart: the calibrated model's b@4000 pair lies 0.1 Hz apart, which
    # 12 s cannot resolve, and e@4000's 109 Hz mode has a damping factor of 0.18)
    for r in first:
        assert abs(float(r['frequency_hz']) / float(r['model_frequency_hz']) - 1) < 0.02, r
    assert (out / 'report' / 'report.md').read_text().count('| 1 | d@4000 |') >= 1
    assert (out / 'report' / 'modes_vs_speed.png').stat().st_size > 10_000
    # the analysis again, from the bag alone
    (out / 'report' / 'steps.csv').unlink()
    assert campaign_main(['analyse', str(out), '--json']) == 0
    again = read_csv(out / 'report' / 'steps.csv')
    assert len(again) == len(first)
    for a, b in zip(first, again):
        for k in a:
            try:
                assert float(a[k]) == pytest.approx(float(b[k]), rel=1e-6, abs=1e-12), k
            except ValueError:
                assert a[k] == b[k]
    # the bag with AnyReader and the documented probe layout only (no project code)
    steps, blocks = [], []
    with AnyReader([out / 'bag']) as reader:
        for c, _t, raw in reader.messages():
            if c.topic == itf.CAMPAIGN_STEP.name:
                steps.append(json.loads(reader.deserialize(raw, c.msgtype).data))
            elif c.topic == itf.PROBE.name:
                m = reader.deserialize(raw, c.msgtype)
                assert [f.name for f in m.fields] == ['t', 'x', 'y', 'angle', 'index'] and m.point_step == 40
                d = np.frombuffer(m.data, dtype='<f8').reshape(-1, 5)
                blocks.append((int(d[0, 4]), d.shape[0]))
    assert [s['event'] for s in steps] == ['settling', 'dwell', 'done'] * 2
    blocks.sort()
    lost = sum(b[0] - (a[0] + a[1]) for a, b in zip(blocks, blocks[1:]))
    assert lost == 0 and len({b[0] for b in blocks}) == len(blocks)
    _plottable_in_the_bag(out / 'bag', [float(r['frequency_hz']) for r in first])


def _plottable_in_the_bag(bag, identified_hz):
    """What Foxglove and PlotJuggler read: the bag with the mcap library's ROS 2 CDR decoder
    (mcap-ros2-support, no project code): per identified mode its frequency and damping factor
    as plain float fields over time (slot k, column j at data[k * columns + j]), the model's
    too, and the probes' x and y decimated to 500 Hz."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    series: dict[str, list] = {}
    for f in sorted(bag.glob('*.mcap')):
        with open(f, 'rb') as fh:
            for _, channel, message, decoded in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                if channel.topic in (*itf.PLOT_COLUMNS, itf.PROBE_DECIMATED.name):
                    series.setdefault(channel.topic, []).append((message.log_time, decoded))
    modes = series[itf.IDENTIFIED_MODES_PLOT.name]
    cols = itf.IDENTIFIED_PLOT_COLUMNS
    assert modes[0][1].layout.dim[1].label.split() == list(cols)
    f0 = [(t, m.data[cols.index('frequency_hz')], m.data[cols.index('damping_factor')]) for t, m in modes
          if not math.isnan(m.data[0])]
    assert len(f0) >= 10 and all(isinstance(v, float) for _, f, z in f0 for v in (f, z))
    assert [t for t, _, _ in f0] == sorted(t for t, _, _ in f0)
    # the first slot is the lowest mode the campaign's own analysis found, within its scatter
    assert min(abs(f - min(identified_hz)) for _, f, _ in f0) < 0.02 * min(identified_hz)
    assert all(0 < z < 0.5 for _, _, z in f0)
    pred = series[itf.MODEL_PREDICTION_PLOT.name]
    assert all(isinstance(m.data[0], float) and m.data[0] > 0 for _, m in pred)
    pts = series[itf.PROBE_DECIMATED.name]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in pts])
    assert np.median(np.diff(stamps)) == pytest.approx(1 / 500.0, rel=1e-3)
    xy = np.array([(m.point.x, m.point.y) for _, m in pts])
    assert np.all(np.isfinite(xy)) and 1e-7 < np.std(xy[:, 1]) < 1e-3          # m: the orbit's scale
    # every series the shipped Foxglove layout plots is a float field of the bag's messages, with numbers in it
    layout = json.loads((ROOT / 'docs' / 'foxglove' / 'hgb.json').read_text())
    for panel in layout['configById'].values():
        for p in panel['paths']:
            topic, _, fields = p['value'].partition('.')
            values = [_field(m, fields) for _, m in series[topic]]
            assert values and all(isinstance(v, float) for v in values), p['value']
            if p['label'].endswith(' 1') or topic == itf.PROBE_DECIMATED.name:
                assert any(math.isfinite(v) for v in values), p['value']       # the lowest slot is filled


def _field(msg, path: str):
    """A Foxglove message path's value ('data[3]', 'point.x') in a decoded message."""
    for part in path.split('.'):
        name, _, index = part.partition('[')
        msg = getattr(msg, name)
        if index:
            msg = msg[int(index.rstrip(']'))]
    return msg


def test_plan_errors_are_named(tmp_path):
    for text, msg in (('steps: []', 'non-empty'), ('steps: [{speed_rpm: 1000, ramp: {from: 1, to: 2, rpm_per_s: 1}}]',
                      'either speed_rpm or ramp'), ('steps: [{speed_rpm: 1000, strategy: spiral}]', 'unknown strategy'),
                      ('steps: [{speed_rpm: 1000, colour: red}]', 'unknown field'),
                      ('steps: [{speed_rpm: .nan}]', 'finite')):
        p = tmp_path / 'p.yaml'
        p.write_text(text)
        with pytest.raises(CampaignError, match=msg):
            load_plan(p)
    assert [s.label for s in load_plan(ROOT / 'campaigns' / 'paper_tables_3_4.yaml')][0] == '4 bar 2000 rpm'
    assert load_plan(ROOT / 'campaigns' / 'threshold_runup.yaml')[0].ramp == {'from': 7000.0, 'to': 12500.0,
                                                                               'rpm_per_s': 100.0}


def test_hgb_record_contract(tmp_path, domain_id, capsys, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    env = ros_env(INSTALL, domain_id)
    sensor = start_node(INSTALL, 'hgb_sensors', 'sensor_node', env, [SIM_PARAMS])
    mon = Monitor(domain_id)
    try:
        end = time.monotonic() + 120                     # the stream is up (a loaded machine starts it late)
        while mon.probe_blocks == 0 and time.monotonic() < end:
            mon.spin(0.1)
        mon.close()
        code = record_main(['--out', str(tmp_path / 'rec'), '--topics', f'{itf.PROBE.name},{itf.JOINT_STATE.name}',
                            '--duration', '5', '--json'])
    finally:
        stop_node(sensor)
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and set(out) >= {'bag', 'messages', 'lost_probe_samples', 'seconds'}
    assert out['messages'][itf.PROBE.name] > 0 and out['lost_probe_samples'] == 0
    # its count is the bag's (how many depends on the machine's speed: 50 blocks/s when quiet)
    assert sum(1 for _ in BagReader(tmp_path / 'rec').messages([itf.PROBE.name])) == out['messages'][itf.PROBE.name]
    assert set(out['messages']) == {itf.PROBE.name, itf.JOINT_STATE.name}
    # the offered QoS is in the metadata: reliable probe blocks, best-effort joint state
    import yaml
    info = yaml.safe_load((tmp_path / 'rec' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    q = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
         for t in info['topics_with_message_count']}
    assert q[itf.PROBE.name]['reliability'] == 'reliable' and q[itf.JOINT_STATE.name]['reliability'] == 'best_effort'
    assert record_main(['--out', str(tmp_path / 'rec'), '--duration', '1']) == 2      # exists: refused
    assert record_main(['--out', str(tmp_path / 'x'), '--topics', '/nope']) == 2


def test_recorder_killed_mid_run_leaves_a_bag_read_up_to_the_damage(tmp_path, domain_id):
    env = ros_env(INSTALL, domain_id)
    mon = Monitor(domain_id)
    sensor = start_node(INSTALL, 'hgb_sensors', 'sensor_node', env, [SIM_PARAMS])
    rec = start_node(INSTALL, 'hgb_sensors', 'recorder_node', env, [], extra_args=['-p', f'out:={tmp_path / "k"}'])
    try:
        mon.spin(9.0)
        rec.send_signal(signal.SIGKILL)
        rec.wait(5)
    finally:
        stop_node(sensor)
        mon.close()
    cont, n, damage = probe_continuity(tmp_path / 'k')
    assert n > 100, 'nothing recovered'                  # chunks of 1 MiB: ~2.5 s of probe data each
    assert not damage.intact and damage.truncated, damage.summary()
    assert cont.lost_samples == 0 and cont.repeated_samples == 0    # what was read is whole, from the start
    assert 'cut short' in damage.summary()


def test_replayed_bag_identifies_as_hgb_identify(tmp_path, domain_id, capsys):
    from replay_bag import twin_bag
    bag, offline, params = twin_bag(tmp_path, capsys)
    env = ros_env(INSTALL, domain_id)
    mon = Monitor(domain_id)
    procs = [start_node(INSTALL, 'hgb_sensors', 'sensor_node', env, [params]),
             start_node(INSTALL, 'hgb_identification', 'identification_node', env, [params])]
    try:
        end = time.monotonic() + 120                     # a wait for the events below, long for a loaded machine
        online = None
        # the first identification published after 1000 blocks (the 8 s window full many times over); the
        # replay's 30 s are 1200 blocks, so the wait ends with that table, not at the deadline
        while time.monotonic() < end and online is None:
            mon.spin(0.2)
            t = mon.tables.get(itf.IDENTIFIED_MODES.name)
            if t is not None and len(t['frequency_hz']) and mon.probe_blocks > 1000:
                online = {k: v.copy() for k, v in t.items()}
    finally:
        for p in procs:
            stop_node(p)
        mon.close()
    assert online is not None, 'no modes identified online from the replay'
    assert mon.continuity.lost_samples == 0
    for f, s, z, zs, w in zip(online['frequency_hz'], online['frequency_std_hz'], online['damping_factor'],
                              online['damping_std'], online['whirl']):
        ref = min(offline, key=lambda m: abs(m['frequency_hz'] - f))
        assert ref['whirl'] == ('forward' if w > 0 else 'backward')
        assert abs(f - ref['frequency_hz']) < 3 * np.hypot(s, ref['frequency_std_hz']), (f, s, ref)
        assert abs(z - ref['damping_factor']) < 3 * np.hypot(zs, ref['damping_std']), (z, zs, ref)


def test_ramp_step_finds_the_onset_near_the_models_threshold(tmp_path, capsys, monkeypatch):
    """A run-up past the strategy-a threshold on the twin: thresholds.csv has the onset
    detected from the growth of the sub-synchronous response beside the model's threshold."""
    monkeypatch.chdir(ROOT)
    plan = tmp_path / 'ramp.yaml'
    plan.write_text('steps:\n  - {label: a run-up, ramp: {from: 9200, to: 11400, rpm_per_s: 150}, strategy: a, '
                    'settle_s: 1}\n')
    params = tmp_path / 'quiet.yaml'
    # ambient forcing under the probe noise: the level before the onset is the noise's
    # steady floor, not the lightly damped mode's own scattered response (at 0.005 the
    # growth out of that scatter lasted under the two fits the detector needs in 1 run of 3)
    params.write_text((ROOT / 'src' / 'hgb_bringup' / 'config' / 'twin.yaml').read_text().replace(
        'twin.forcing: 0.05', 'twin.forcing: 0.0005'))
    out = tmp_path / 'ramp'
    assert campaign_main(['run', str(plan), '--out', str(out), '--params', str(params), '--json']) == 0
    capsys.readouterr()
    rows = read_csv(out / 'report' / 'thresholds.csv')
    assert len(rows) == 1 and rows[0]['strategy'] == 'a'
    onset, model = float(rows[0]['onset_speed_rpm']), float(rows[0]['model_threshold_rpm'])
    assert abs(onset / model - 1) < 0.05, rows[0]
    assert (out / 'report' / 'runup_step_1.png').exists()
    assert 'onset of instability' in (out / 'report' / 'report.md').read_text()


def test_ctrl_c_leaves_the_injection_safe_the_bag_closed_and_a_report(tmp_path, domain_id):
    """SIGINT during step 2 of 2: exit 1, the bag closed (intact), step 1 in the report,
    step 2 said to be unfinished, and the injection's last setpoint ambient."""
    import os
    import subprocess
    import sys
    plan = tmp_path / 'plan.yaml'
    plan.write_text(PLAN)
    out = tmp_path / 'camp'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen([sys.executable, '-m', 'hgb_bringup.campaign', 'run', str(plan), '--out', str(out)],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = []
    try:
        for line in proc.stderr:                 # start-up, step 1 (settle + 12 s dwell): until step 2 starts
            seen.append(line)
            if 'step 2/2' in line:
                break
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    stderr = ''.join(seen) + stderr
    assert any('step 2/2' in line for line in seen), stderr[-2000:]
    assert proc.returncode == 130, stderr[-2000:]                # interrupted (hgb_core.cli_common's table)
    r = BagReader(out / 'bag')
    events = [json.loads(m.msg.data) for m in r.messages([itf.CAMPAIGN_STEP.name])]
    assert r.damage.intact, r.damage.summary()                   # closed, not cut
    assert events[-1]['event'] == 'aborted'
    rows = read_csv(out / 'report' / 'steps.csv')
    report = (out / 'report' / 'report.md').read_text()
    assert all(row['step'] in ('1', '2') for row in rows)
    assert 'Steps without a result' in report or {row['step'] for row in rows} == {'1', '2'}
    # the injection's last word in the bag: ambient on every orifice (its safe state)
    last = None
    for m in BagReader(out / 'bag').messages([itf.INJECTION_SETPOINT.name]):
        last = list(m.msg.data)
    assert last == pytest.approx([101325.0] * 4)
