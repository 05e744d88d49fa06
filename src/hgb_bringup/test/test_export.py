"""hgb-campaign export: one file per step of a campaign bag, its samples bit for bit."""
import json

import numpy as np
import pytest

from hgb_core import interfaces as itf

from twostep import two_step_bag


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
    from hgb_core.probe_codec import decode_probe
    from hgb_core.bags import BagReader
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
