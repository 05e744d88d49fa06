"""hgb-campaign export: one file per step of a campaign bag, its samples bit for bit."""
import json

import numpy as np
import pytest
from twostep import two_step_bag

from hgb_core import interfaces as itf


@pytest.mark.parametrize('fmt', ['mat', 'csv'])
def test_campaign_export_writes_each_step_with_its_samples_and_metadata(fmt, tmp_path, capsys):
    """hgb-campaign export on the two-step bag: one file per step holding exactly that
    step's probe samples (bit for bit, against the bag's own blocks), the speed held at
    each sample, and the step's metadata."""
    from hgb_bringup.campaign import main as campaign_main
    two_step_bag(tmp_path / 'camp' / 'bag')
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', fmt, '--json']) == 0
    res = json.loads(capsys.readouterr().out)
    assert [f['step'] for f in res['files']] == [1, 2]
    from hgb_core.bags import BagReader
    from hgb_core.probe_codec import decode_probe
    blocks = [decode_probe(m.msg) for m in BagReader(tmp_path / 'camp' / 'bag').messages([itf.PROBE.name])]
    x_all = np.concatenate([b.x for b in blocks])
    for f, (rpm, strat) in zip(res['files'], ((4000.0, 'c'), (8000.0, 'e'))):
        if fmt == 'mat':
            from scipy.io import loadmat
            d = loadmat(f['path'], squeeze_me=True)
            x, speed = d['x'], d['speed_rpm']
            meta = {k: d['meta'][k].item() for k in d['meta'].dtype.names}
        else:
            lines = open(f['path']).read().splitlines()
            meta = dict(ln[2:].split(': ', 1) for ln in lines if ln.startswith('# '))
            rows = np.genfromtxt(f['path'], delimiter=',', names=True, skip_header=len(meta))
            x, speed = rows['x'], rows['speed_rpm']
        k = f['step'] - 1
        assert x.size == 200000 and np.array_equal(x, x_all[k * 200000:(k + 1) * 200000])
        assert np.allclose(speed, rpm) and str(meta['strategy']) == strat and int(meta['step']) == f['step']
    assert campaign_main(['export', str(tmp_path / 'nowhere'), '--format', 'csv']) == 2


def test_export_of_a_cut_bag_reports_the_damage_and_strict_refuses_it(tmp_path, capsys):
    """The two-step bag cut at 70 % of its bytes (a recorder killed in step 2): step 2 is
    exported as what the bag holds, with "the dwell cut short" in its damage and the
    bag's cut in bag_damage (it was exported as a shorter dwell with no word of it);
    --strict refuses it, exit 2, and writes nothing."""
    from hgb_bringup.campaign import main as campaign_main
    bag = tmp_path / 'camp' / 'bag'
    two_step_bag(bag)
    (mcap,) = bag.glob('*.mcap')
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(0.7 * len(data))])
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', 'csv', '--json']) == 0
    res = json.loads(capsys.readouterr().out)
    assert res['bag_damage']['intact'] is False
    by_step = {f['step']: f for f in res['files']}
    assert by_step[1]['damage'] == []
    (cut,) = by_step[2]['damage']
    assert 'the dwell cut short' in cut and f'of its {20.0:.1f} s' in cut
    assert by_step[2]['seconds'] < 0.9 * 20.0
    meta = dict(ln[2:].split(': ', 1) for ln in open(by_step[2]['path']) if ln.startswith('# '))
    assert 'the dwell cut short' in meta['damage']
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', 'csv']) == 0
    assert 'WARN: step 2: the dwell cut short' in capsys.readouterr().err
    out = tmp_path / 'strict'
    assert campaign_main(['export', str(tmp_path / 'camp'), '--format', 'mat', '--strict', '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'damaged (--strict)' in err and 'step 2: the dwell cut short' in err and not out.exists()
