"""``hgb-campaign analyse`` on campaign bags with bad items: one bad step event, a step
with another message type on the step topic, an unknown strategy, a step with too
little data, a bag with no steps at all.  Each bad item is one failed step with its
reason; every good step is still identified and written; nothing is reported as a
physical answer ("stable", "none") where nothing was computed (a coast-down's onset).
Ground truth: bags written here from the simulated rig, two modes of known frequency;
a coast-down through a one-mode rotor's critical in closed form (its 1X in the report
and the export)."""
import csv
import json

import pytest
from rosbags.typesys import Stores, get_typestore

from hgb_bringup.campaign import main as campaign_main
from hgb_bringup.campaign_report import analyse
from hgb_bringup.errors import CampaignError
from hgb_core import interfaces as itf
from hgb_core.bags import BagFiles
from hgb_core.probe_codec import ProbeBlock, encode_probe, rosbags_types
from hgb_sensors.simulator import Mode, RigSimulator

FS, BLOCK = 5000.0, 250
STORE = get_typestore(Stores.ROS2_JAZZY)
CLOUD, STRING = 'sensor_msgs/msg/PointCloud2', 'std_msgs/msg/String'
MODES = (Mode(120.0, 0.03, -1, 1e-6), Mode(130.0, 0.03, +1, 1e-6))


class CampaignBag:
    """A campaign bag: step events (any payload) and probe blocks on a running clock."""

    def __init__(self, path):
        self.bag = BagFiles(path)
        self.bag.add_topic(itf.PROBE.name, CLOUD)
        self.bag.add_topic(itf.CAMPAIGN_STEP.name, STRING)
        self.sim = RigSimulator(FS, list(MODES), noise_std=2e-8, speed_rpm=4000.0, seed=3)
        self.t_ns = 1_000_000_000
        self.types = rosbags_types(STORE)

    def event(self, payload) -> None:
        text = payload if isinstance(payload, str) else json.dumps(payload)
        msg = STORE.types[STRING](data=text)
        self.bag.write(itf.CAMPAIGN_STEP.name, self.t_ns, bytes(STORE.serialize_cdr(msg, STRING)))
        self.t_ns += 1000

    def probe(self, seconds: float, record=None) -> None:
        """``seconds`` of probe blocks: the simulated rig's, or ``record``'s (x, y, angle at FS)."""
        for k in range(int(round(seconds * FS / BLOCK))):
            first = self.sim.index
            if record is None:
                x, y, angle = self.sim.step(BLOCK)
            else:
                x, y, angle = (v[k * BLOCK:(k + 1) * BLOCK] for v in record)
                self.sim.index += BLOCK
            b = ProbeBlock(self.t_ns, FS, first, x, y, angle)
            self.bag.write(itf.PROBE.name, self.t_ns, bytes(STORE.serialize_cdr(encode_probe(b, self.types), CLOUD)))
            self.t_ns += int(BLOCK / FS * 1e9)

    def step(self, k, label, strategy='b', seconds=12.0, record=None, **extra) -> None:
        body = {'step': k, 'label': label, 'strategy': strategy, 'settle_s': 0.0, 'dwell_s': seconds,
                'impacts': 0.0, **extra}
        if 'ramp' not in extra:
            body['speed_rpm'] = 4000.0
        self.event({**body, 'event': 'settling'})
        self.event({**body, 'event': 'dwell', 'dwell_s': seconds})
        self.probe(seconds, record)
        self.event({**body, 'event': 'done'})

    def close(self):
        self.bag.close()


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope='module')
def bad_campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp('camp')
    c = CampaignBag(out / 'bag')
    c.step(1, 'good b@4000')
    c.event('[1, 2, 3]')                                         # a JSON list, not an event
    c.event('not json at all')
    c.step(3, 'spiral', strategy='spiral')                      # an unknown strategy
    c.step(4, 'a blink', seconds=0.1)                           # 0.1 s of data
    c.step(5, 'coast-down', strategy='a', seconds=3.0, ramp={'from': 12500.0, 'to': 8000.0, 'rpm_per_s': 1500.0})
    c.step(6, 'good e@4000', strategy='e')
    c.close()
    return out, analyse(out)


def test_good_steps_survive_the_bad_ones(bad_campaign):
    out, res = bad_campaign
    good = [r for r in rows(out / 'report' / 'steps.csv') if r['mode'] != 'failed']
    assert {r['step'] for r in good} == {'1', '6'}
    for step in ('1', '6'):
        f = sorted(float(r['frequency_hz']) for r in good if r['step'] == step)
        assert f == pytest.approx([120.0, 130.0], rel=0.01)           # the simulated rig's modes
        assert {r['method'] for r in good if r['step'] == step} == {'ssi'}   # which method identified it


def test_each_bad_item_is_a_failure_with_its_reason(bad_campaign):
    _, res = bad_campaign
    reasons = ' | '.join(f['reason'] for f in res['failures'])
    assert 'JSON list' in reasons and 'not JSON text' in reasons
    by_step = {f['step']: f['reason'] for f in res['failures']}
    assert 'unknown strategy' in by_step[3]
    assert '0.1 s of probe data' in by_step[4] and 'too short' in by_step[4]
    assert 5 not in by_step                     # a coast-down is a step of its own kind, not a failure


def test_nothing_computed_is_never_a_physical_answer(bad_campaign):
    out, res = bad_campaign
    (t,) = res['thresholds']
    assert t['onset_speed_rpm'] is None and t['model_threshold_rpm'] is None
    assert 'coast-down' in t['note'] and 'onset analysed on run-ups only' in t['note']
    md = (out / 'report' / 'report.md').read_text()
    line = next(ln for ln in md.splitlines() if ln.startswith('| 5 |'))
    assert 'stable' not in line and 'not analysed' in line and 'not computed' in line


def test_a_bag_without_steps_says_so_and_exits_2(tmp_path, capsys):
    c = CampaignBag(tmp_path / 'camp' / 'bag')
    c.probe(2.0)
    c.close()
    with pytest.raises(CampaignError, match='no campaign step events'):
        analyse(tmp_path / 'camp')
    assert campaign_main(['analyse', str(tmp_path / 'camp')]) == 2
    assert 'no campaign step events' in capsys.readouterr().err


def test_impacts_at_e4000_pair_each_identified_mode_with_the_models_own(tmp_path, capsys):
    """The issue's e@4000 with impacts on the twin (its truth: the model's modes at the
    same point, `hgb-model modes --strategy e --speed 4000`: 115.8 Hz backward and 136.9 Hz
    forward): steps.csv has two modes, each
    beside the model's mode of its whirl (hgb_core.modal.measured_mode), within 1 %;
    the report once paired 113.04 forward with 136.93 and 136.72 backward with 114.13."""
    import numpy as np

    from hgb_model.twin.cli import main as twin_main
    rec = tmp_path / 'e.npz'
    assert twin_main(['--speed', '4000', '--strategy', 'e', '--duration', '15', '--impacts', '2.0', '--fs', str(FS),
                      '--seed', '5', '--out', str(rec), '--json']) == 0
    capsys.readouterr()
    d = np.load(rec)
    c = CampaignBag(tmp_path / 'camp' / 'bag')
    c.step(1, 'e@4000', strategy='e', seconds=15.0, record=(d['x'], d['y'], d['angle']), impacts=2.0)
    c.close()
    analyse(tmp_path / 'camp')
    got = sorted(rows(tmp_path / 'camp' / 'report' / 'steps.csv'), key=lambda r: float(r['frequency_hz']))
    assert [r['whirl'] for r in got] == ['backward', 'forward'], got
    for r, model in zip(got, (115.80, 136.92)):
        assert float(r['model_frequency_hz']) == pytest.approx(model, rel=2e-3)
        assert float(r['frequency_hz']) == pytest.approx(float(r['model_frequency_hz']), rel=0.01)
        assert int(r['impacts_found']) >= 5


FN, ZETA = 100.0, 0.05          # Hz, -: the one mode of the coast-down's rotor (critical 6000 rpm)


def sdof_coast_down(lo_rpm, hi_rpm, seconds, amp=20e-6, lag_y=90.0):
    """x, y, angle at FS of a circular one-mode rotor's 1X through its critical while the
    speed falls from hi to lo (mass unbalance at angle 0: x = Re(H e^{i phi}), y lags x by
    ``lag_y``), with the speeds and H per sample."""
    import numpy as np
    n = int(seconds * FS)
    rpm = hi_rpm + (lo_rpm - hi_rpm) * np.arange(n) / n
    phi = 2 * np.pi * np.cumsum(rpm / 60) / FS
    r = rpm / 60 / FN
    H = amp * r ** 2 / (1 - r ** 2 + 2j * ZETA * r)
    return ((H * np.exp(1j * phi)).real, (H * np.exp(1j * (phi - np.radians(lag_y)))).real,
            np.mod(phi, 2 * np.pi)), rpm, H


def test_a_coast_down_gives_its_1x_critical_and_the_export_its_vectors(tmp_path, capsys):
    """A plan's coast-down (9000 to 3000 rpm): the report's ramps carry the 1X critical
    speed (closed form: 6000 / sqrt(1 - 2 zeta^2) = 6015 rpm, AF 1 / (2 zeta) = 10), no
    onset; the export's per-step vectors are the closed form's 1X (amplitude, lag)."""
    import numpy as np
    from scipy.io import loadmat
    rec, rpm, H = sdof_coast_down(3000.0, 9000.0, 60.0)
    c = CampaignBag(tmp_path / 'camp' / 'bag')
    c.step(1, 'coast-down b', strategy='b', seconds=60.0, record=rec,
           ramp={'from': 9000.0, 'to': 3000.0, 'rpm_per_s': 100.0})
    c.close()
    res = analyse(tmp_path / 'camp')
    assert res['failures'] == []
    (ramp,) = res['ramps']
    assert ramp['direction'] == 'coast-down' and len(ramp['critical_speeds']) == 1
    crit = ramp['critical_speeds'][0]
    assert crit['speed_rpm'] == pytest.approx(60 * FN / np.sqrt(1 - 2 * ZETA ** 2), abs=20)
    assert crit['amplification_factor'] == pytest.approx(1 / (2 * ZETA), rel=0.05)
    (t,) = res['thresholds']
    assert t['onset_speed_rpm'] is None and 'onset analysed on run-ups only' in t['note']
    md = (tmp_path / 'camp' / 'report' / 'report.md').read_text()
    assert '## Ramps: 1X critical speeds' in md and f'| {crit["speed_rpm"]:.0f} |' in md
    for fmt in ('csv', 'mat'):
        assert campaign_main(['export', str(tmp_path / 'camp'), '--format', fmt, '--out', str(tmp_path / fmt),
                              '--json']) == 0
        (f,) = json.loads(capsys.readouterr().out)['files']
        if fmt == 'csv':
            with open(f['orders_path']) as fh:
                table = list(csv.DictReader(ln for ln in fh if not ln.startswith('#')))
            cols = {k: np.array([float(r[k]) for r in table]) for k in table[0]}
        else:
            o = loadmat(f['path'], squeeze_me=True)['orders']
            cols = {k.removeprefix('order'): o[k].item() for k in o.dtype.names}
        assert f['order_windows'] == cols['speed_rpm'].size > 100
        # the truth at each window's speed (the closed form's H; a window spans about 0.2 s of the ramp)
        Ht = np.interp(cols['speed_rpm'], rpm[::-1], H.real[::-1]) + 1j * np.interp(cols['speed_rpm'], rpm[::-1],
                                                                                     H.imag[::-1])
        X = cols['1X_x_amplitude_m'] * np.exp(-1j * np.radians(cols['1X_x_lag_deg']))
        assert np.max(np.abs(X - Ht)) < 0.01 * np.abs(H).max()
        Y = cols['1X_y_amplitude_m'] * np.exp(-1j * np.radians(cols['1X_y_lag_deg']))
        assert np.max(np.abs(Y - Ht * np.exp(-1j * np.pi / 2))) < 0.01 * np.abs(H).max()
        assert np.all(cols['2X_x_amplitude_m'] < 1e-3 * np.abs(H).max())


def test_export_names_samples_lost_in_a_step_and_an_unwritable_folder(tmp_path, capsys):
    """Two blocks missing inside step 1's record (a dropped chunk): its damage says so
    (they were dropped silently); an --out that cannot be made: one line, exit 2."""
    c = CampaignBag(tmp_path / 'camp' / 'bag')
    body = {'step': 1, 'label': 'b@4000', 'strategy': 'b', 'speed_rpm': 4000.0, 'dwell_s': 4.0}
    c.event({**body, 'event': 'dwell'})
    c.probe(2.0)
    c.sim.step(2 * BLOCK)                      # two blocks generated, never written
    c.probe(2.0)
    c.event({**body, 'event': 'done'})
    c.close()
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', 'csv', '--json']) == 0
    (f,) = json.loads(capsys.readouterr().out)['files']
    assert f['damage'] == [f'{2 * BLOCK} samples lost in 1 gap(s) of the record']
    blocker = tmp_path / 'a_file'              # --out under a plain file: no folder can be made there, root or not
    blocker.write_text('')
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', 'mat', '--out', str(blocker / 'x')]) == 2
    err = capsys.readouterr().err
    assert 'a_file' in err and len(err.strip().splitlines()) == 1, err


def test_export_carries_the_reports_samples_modes_impacts_and_a_uniform_time(bad_campaign, tmp_path, capsys):
    """The export's step files: the report's samples (one selection for both), t from the
    step's first sample at exactly 1/fs (not epoch seconds, which jitter in float64),
    t0_epoch its time, a ramp as a struct (MAT) or JSON (CSV), the modes the report
    identified; impacts struck at known times come out at those times."""
    import numpy as np
    from scipy.io import loadmat
    out, _ = bad_campaign
    report = {r['step']: r for r in rows(out / 'report' / 'steps.csv') if r['mode'] not in ('', 'failed')}
    assert campaign_main(['export', str(out), '--format', 'mat', '--out', str(tmp_path / 'mat'), '--json']) == 0
    files = {f['step']: f for f in json.loads(capsys.readouterr().out)['files']}
    for step in (1, 6):
        assert files[step]['samples'] == int(report[str(step)]['samples']) == int(12.0 * FS)
        m = loadmat(files[step]['path'], squeeze_me=True)
        assert m['t'][0] == 0.0 and np.max(np.abs(np.diff(m['t']) - 1 / FS)) < 1e-12
        # the bag's clock starts at 1 s; step 6 follows 12 + 12 + 0.1 + 3 s of steps 1, 3, 4, 5
        assert float(m['meta']['t0_epoch'].item()) == pytest.approx(1.0 if step == 1 else 28.1, abs=1e-3)
        modes = m['modes']
        assert sorted(modes['frequency_hz'].item()) == pytest.approx([120.0, 130.0], rel=0.01)
        assert files[step]['modes'] == 2
    ramp = loadmat(files[5]['path'], squeeze_me=True)['meta']['ramp'].item()
    assert (float(ramp['from']), float(ramp['to']), float(ramp['rpm_per_s'])) == (12500.0, 8000.0, 1500.0)
    assert campaign_main(['export', str(out), '--format', 'csv', '--out', str(tmp_path / 'csv'), '--json']) == 0
    csv_files = {f['step']: f for f in json.loads(capsys.readouterr().out)['files']}
    head = [ln for ln in open(csv_files[5]['path']) if ln.startswith('# ramp:')]
    assert json.loads(head[0].split(':', 1)[1]) == {'from': 12500.0, 'to': 8000.0, 'rpm_per_s': 1500.0}
    # impacts at 2, 5 and 8 s of a step: the export's impacts_s (from the report's identification)
    c = CampaignBag(tmp_path / 'imp' / 'bag')
    body = {'step': 1, 'label': 'b@4000 impacts', 'strategy': 'b', 'speed_rpm': 4000.0, 'dwell_s': 12.0,
            'settle_s': 0.0, 'impacts': 3.0}
    c.event({**body, 'event': 'settling'})
    c.event({**body, 'event': 'dwell'})
    for t in (2.0, 3.0, 3.0, 4.0):                 # blocks up to 2 s, an impact, to 5 s, ... to 8 s, the rest
        c.probe(t)
        if c.sim.index / FS < 9.0:
            c.sim.impact(2e-5, 0.7)
    c.event({**body, 'event': 'done'})
    c.close()
    assert campaign_main(['export', str(tmp_path / 'imp'), '--format', 'mat', '--out', str(tmp_path / 'imp_mat'),
                          '--json']) == 0                # no report yet: the export makes it first
    (f,) = json.loads(capsys.readouterr().out)['files']
    got = np.atleast_1d(loadmat(f['path'], squeeze_me=True)['meta']['impacts_s'].item())
    assert f['impacts'] == 3 and got == pytest.approx([2.0, 5.0, 8.0], abs=0.01)
