"""Campaign plans are checked against the limits the nodes enforce before anything
starts: times up to their stated bounds, ramp rates the twin can follow, pressures
up to the supply, booleans not taken as numbers, bounded input (no YAML alias
bomb, no huge file), and a malformed --params file is refused at once."""

import pytest

from hgb_bringup.campaign import LIMITS, CampaignError, load_plan, supply_of
from hgb_bringup.campaign import main as campaign_main

BOMB = '''a: &a ["x", "x", "x", "x", "x", "x", "x", "x", "x"]
b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
steps: [{label: *g, speed_rpm: 4000, strategy: b}]
'''


def plan(tmp_path, step: str):
    p = tmp_path / 'plan.yaml'
    p.write_text('steps:\n  - ' + step + '\n')
    return p


@pytest.mark.parametrize('step, message', [
    ('{speed_rpm: 4000, strategy: b, dwell_s: 1.0e9}', 'dwell_s 1e+09 is outside'),
    ('{speed_rpm: 4000, strategy: b, settle_s: 1.0e12}', 'settle_s 1e+12 is outside'),
    ('{ramp: {from: 8000, to: 9000, rpm_per_s: 1.0e-9}, strategy: a}', 'rpm_per_s 1e-09 is outside'),
    ('{ramp: {from: 8000, to: 9000, rpm_per_s: 1.0e9}, strategy: a}', 'rpm_per_s 1e+09 is outside'),
    ('{ramp: {from: 8000, to: 20000, rpm_per_s: 1.5}, strategy: a}', 'ramp duration'),
    ('{speed_rpm: 1e9, strategy: b}', 'speed_rpm 1e+09 is outside'),
    ('{ramp: {from: 8000, to: 8000, rpm_per_s: 100}, strategy: a}', 'not from 8000 to the same speed'),
    ('{speed_rpm: 4000, pressures: [101325, 900000, 101325, 900000]}', 'above the supply'),
    ('{speed_rpm: 4000, strategy: b, impacts: 1.0e6}', 'impacts 1e+06 is outside'),
    ('{speed_rpm: true, strategy: b}', 'speed_rpm must be a number, got True'),
    ('{speed_rpm: 4000, strategy: b, dwell_s: yes}', 'dwell_s must be a number'),
    ('{speed_rpm: 4000, strategy: [b]}', 'strategy must be a text'),
])
def test_a_plan_outside_the_limits_is_refused(tmp_path, step, message):
    with pytest.raises(CampaignError, match=message.replace('+', r'\+')):
        load_plan(plan(tmp_path, step), supply_pa=851325.0)


def test_the_shipped_plans_are_within_the_limits():
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    for f in sorted((root / 'campaigns').glob('*.yaml')):
        assert load_plan(f, supply_of(root / 'src' / 'hgb_bringup' / 'config' / 'twin.yaml'))
    assert LIMITS['rpm_per_s'][1] == 1e4              # sensor_node's twin.ramp_rpm_per_s range


def test_a_yaml_bomb_and_a_huge_file_are_refused_at_once(tmp_path, monkeypatch):
    """At once, held structurally (no clock): the bomb's aliases are never expanded (no
    YAML node is constructed), the huge file is never parsed."""
    import hgb_core.inputs as inputs

    def reached(*args, **kwargs):
        raise AssertionError('refused, but only after the YAML was constructed')
    monkeypatch.setattr(inputs._NoAliases, 'construct_document', reached)
    p = tmp_path / 'bomb.yaml'
    p.write_text(BOMB)
    with pytest.raises(CampaignError, match='alias'):
        load_plan(p)
    monkeypatch.setattr(inputs, 'parse_yaml', reached)
    big = tmp_path / 'big.yaml'
    big.write_text('steps:\n' + '  - {speed_rpm: 4000, strategy: b}\n' * 40000)
    with pytest.raises(CampaignError, match='more than the limit'):
        load_plan(big)


def test_a_malformed_params_file_is_refused_before_the_graph_starts(tmp_path, capsys, monkeypatch):
    import hgb_bringup.graph as graph

    def reached(*args, **kwargs):
        raise AssertionError('refused, but only after a node was started')
    monkeypatch.setattr(graph, 'start_node', reached)
    params = tmp_path / 'params.yaml'
    params.write_text('sensor_node: [not, a, mapping\n')
    code = campaign_main(['run', str(plan(tmp_path, '{speed_rpm: 4000, strategy: b}')), '--out',
                          str(tmp_path / 'out'), '--params', str(params)])
    assert code == 2
    assert 'not valid YAML' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()                  # nothing was started or written
