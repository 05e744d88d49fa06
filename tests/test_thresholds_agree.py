"""One threshold per strategy: ``hgb-model stability``, ``hgb-model report`` and the
campaign report search the same range with the same modes, and give the same speed
on the shipped files (e was once "stable" to 30000 rpm in the report and 34504 rpm
in ``stability``)."""
import json

import pytest

from hgb_bringup.campaign_report import Models
from hgb_core.strategy import resolve
from hgb_model.cli import main as model_main
from hgb_model.film import DEFAULT_GRID, speed_range
from hgb_model.rotor import THRESHOLD_RANGE_RPM, THRESHOLD_SPEEDS, threshold_fast
from hgb_model.studies import base_inputs, build


def test_stability_report_and_the_campaign_report_agree_for_every_strategy(capsys):
    lo, hi = speed_range(THRESHOLD_SPEEDS)[[0, -1]]
    assert (lo, hi) == THRESHOLD_RANGE_RPM
    models = Models()
    bearing, rotor_data, source = base_inputs(None, None)
    found = {}
    for s in 'abcde':
        assert model_main(['stability', '--strategy', s, '--json']) == 0
        cli = json.loads(capsys.readouterr().out)['threshold_speed_rpm']
        campaign = models.threshold(resolve(s).pressures)
        # the report's model: its own build (its film table to 1.5 kHz) and its default range
        model, _ = build({}, bearing, rotor_data, source, DEFAULT_GRID, None, s, f_max=1500.0)
        report = threshold_fast(model, lo, hi).speed_rpm
        found[s] = (cli, campaign, report)
    for _s, (cli, campaign, report) in found.items():
        if cli is None:
            assert campaign is None and report is None, found
        else:
            assert campaign == pytest.approx(cli, abs=2.0) and report == pytest.approx(cli, abs=2.0), found
    assert found['e'][0] is not None and found['e'][0] > 30000.0     # beyond the report's old 30000 rpm end
