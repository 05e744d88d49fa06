"""The graph fails closed: localhost discovery unless a parameter file opts into a wider
range, whatever the caller's environment says (checked through hgb-graph and in the
environment of a started node); the SROS2 policy names every node and topic of the
interface table, grants the injection command and the injection node's services only
to its commanders, and lets each node publish only its own topics; the governance
enforces authentication, access control and encryption."""
import importlib.util
import json
from pathlib import Path
from xml.etree import ElementTree as ET

from paths import INSTALL, ROOT, SIM_PARAMS

from hgb_bringup.graph import discovery, ros_env, start_node, stop_node
from hgb_bringup.graph import main as graph_main
from hgb_core import interfaces as itf

SEC = ROOT / 'ros2_ws' / 'security'
COMMANDERS = {'operator', 'campaign', 'supervisor_node'}


def _gen():
    spec = importlib.util.spec_from_file_location('gen_policy', SEC / 'gen_policy.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def grants():
    """{enclave name: {('publish'|'subscribe'|'reply'|'request'): set of names}} from policy.xml."""
    root = ET.parse(SEC / 'policy.xml').getroot()
    assert root.tag == 'policy' and root.get('version') == '0.2.0'
    out = {}
    for enc in root.iter('enclave'):
        name = enc.get('path').rsplit('/', 1)[1]
        g = out.setdefault(name, {k: set() for k in ('publish', 'subscribe', 'reply', 'request')})
        for prof in enc.iter('profile'):
            assert prof.get('ns') == '/' and prof.get('node') in (name, *_gen().GUESTS.get(name, ())), prof.get('node')
            for el in prof:
                kind = next(k for k in g if el.get(k) == 'ALLOW')
                g[kind] |= {'/' + c.text if not c.text.startswith('~') else c.text for c in el}
    return out


def test_policy_is_generated_from_the_interface_table():
    assert (SEC / 'policy.xml').read_text() == _gen().text(), 'run python ros2_ws/security/gen_policy.py'


def test_policy_names_every_node_and_topic_and_grants_the_command_only_to_commanders():
    g = grants()
    nodes = {n for s in itf.STREAMS for n in (*s.publishers, *s.subscribers)}
    assert nodes | COMMANDERS <= set(g), set(nodes | COMMANDERS) - set(g)
    granted = set().union(*(v['publish'] | v['subscribe'] for v in g.values()))
    assert {s.name for s in itf.STREAMS} <= granted
    cmd = itf.INJECTION_COMMAND.name
    assert {n for n, v in g.items() if cmd in v['publish']} == COMMANDERS
    assert 'injection_node' in {n for n, v in g.items() if cmd in v['subscribe']}
    for srv in ('/injection_node/set_parameters', '/injection_node/change_state'):
        assert {n for n, v in g.items() if srv in v['request']} == COMMANDERS, srv
    # the sensors publish only their own topics (and the ROS infrastructure topics)
    own = {s.name for s in itf.STREAMS if 'sensor_node' in s.publishers} | {'/rosout', '/parameter_events'}
    assert g['sensor_node']['publish'] == own
    for name, v in g.items():
        nodes = {name, *_gen().GUESTS.get(name, {}).values()}     # the nodes whose topics the enclave has
        mine = {s.name for s in itf.STREAMS if nodes & set(s.publishers)}
        extra = v['publish'] - mine - {'/rosout', '/parameter_events', f'/{name}/transition_event'}
        assert extra <= ({cmd} if name in COMMANDERS else set()), (name, extra)


def test_governance_enforces_authentication_access_control_and_encryption():
    root = ET.parse(SEC / 'governance.xml').getroot()
    rule = root.find('domain_access_rules/domain_rule')
    assert rule.findtext('allow_unauthenticated_participants') == 'false'
    assert rule.findtext('enable_join_access_control') == 'true'
    assert rule.findtext('discovery_protection_kind') == 'ENCRYPT'
    assert int(rule.findtext('domains/id_range/max')) >= 232
    t = rule.find('topic_access_rules/topic_rule')
    assert t.findtext('topic_expression') == '*'
    for k in ('enable_read_access_control', 'enable_write_access_control', 'enable_discovery_protection'):
        assert t.findtext(k) == 'true', k
    assert t.findtext('data_protection_kind') == 'ENCRYPT' and t.findtext('metadata_protection_kind') == 'ENCRYPT'


def test_discovery_defaults_to_localhost_and_widens_only_by_opt_in(tmp_path):
    assert discovery([SIM_PARAMS])[0] == 'LOCALHOST'
    wide = tmp_path / 'lab.yaml'
    wide.write_text('hgb_graph:\n  ros__parameters:\n    discovery_range: SUBNET\n    static_peers: [rig-pc]\n')
    rng, peers, msg = discovery([SIM_PARAMS, wide])
    assert (rng, peers) == ('SUBNET', ['rig-pc']) and 'opted in' in msg
    bad = tmp_path / 'bad.yaml'
    bad.write_text('hgb_graph:\n  ros__parameters:\n    discovery_range: EVERYWHERE\n')
    assert discovery([bad])[0] == 'LOCALHOST'
    # the caller's environment does not widen it
    env = ros_env(INSTALL, 1, base={'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': 'x'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST' and 'ROS_STATIC_PEERS' not in env


def test_hgb_graph_runs_the_graph_on_localhost(domain_id, capsys):
    code = graph_main(['--duration', '8', '--domain-id', str(domain_id), '--tolerance', '0.2', '--json'])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report['discovery']['range'] == 'LOCALHOST'
    assert 'only this machine' in report['discovery']['message']


def test_a_started_node_runs_with_localhost_discovery(domain_id):
    import os
    env = ros_env(INSTALL, domain_id, base=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET'))
    proc = start_node(INSTALL, 'hgb_identification', 'identification_node', env, [SIM_PARAMS])
    try:
        environ = _environ(proc)
    finally:
        stop_node(proc)
    assert b'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in environ


def _environ(proc, timeout=10.0):
    """The started process's environment. Popen returns once the exec is past its point of
    no return, which is before the kernel has laid out the new environment: /proc/PID/environ
    reads empty for that instant, so it is read again until it is not (or the process ended)."""
    import time
    deadline = time.monotonic() + timeout
    while True:
        raw = Path(f'/proc/{proc.pid}/environ').read_bytes()
        if raw or proc.poll() is not None or time.monotonic() > deadline:
            return raw.split(b'\0')
        time.sleep(0.01)


# --- the documents against the DDS-Security and SROS2 schemas ----------------------------
def schema_dir():
    """The schemas of an installed sros2 (the rig PC), else the reference copy beside the
    project (shared/reference/dds-security); None when neither exists."""
    spec = importlib.util.find_spec('sros2')
    if spec is not None and spec.origin:
        base = Path(spec.origin).parent / 'policy' / 'schemas'
        if (base / 'policy.xsd').exists():
            xml = next(Path(spec.origin).parents[1].rglob('xml.xsd'), None)
            return {'policy': base / 'policy.xsd', 'governance': base / 'dds' / 'governance.xsd',
                    'permissions': base / 'dds' / 'permissions.xsd', 'xml': xml}
    ref = ROOT.parent / 'shared' / 'reference' / 'dds-security'
    if (ref / 'policy.xsd').exists():
        return {k: ref / f'{k}.xsd' for k in ('policy', 'governance', 'permissions', 'xml')}
    return None


def schema(kind):
    import pytest
    import xmlschema
    d = schema_dir()
    if d is None:
        pytest.fail('no DDS-Security schemas to check against: install sros2, or put the reference copy at '
                    f'{ROOT.parent / "shared" / "reference" / "dds-security"} (its ORIGIN.md says where it comes from)')
    locations = [('http://www.w3.org/XML/1998/namespace', str(d['xml']))] if d.get('xml') else None
    return xmlschema.XMLSchema(str(d[kind]), locations=locations, allow='local')


def test_policy_and_governance_are_valid_against_their_schemas():
    schema('policy').validate(str(SEC / 'policy.xml'))
    schema('governance').validate(str(SEC / 'governance.xml'))


def test_every_permissions_document_is_current_and_valid():
    gen = _gen().permission_texts()
    folder = SEC / 'permissions'
    assert sorted(p.name for p in folder.glob('*.xml')) == sorted(gen), 'run python ros2_ws/security/gen_policy.py'
    s = schema('permissions')
    for name, text in gen.items():
        assert (folder / name).read_text() == text, f'{name}: run python ros2_ws/security/gen_policy.py'
        s.validate(str(folder / name))
    # the schema check can fail: a grant without its subject is refused
    import xmlschema
    broken = gen['operator.xml'].replace('<subject_name>CN=/hgb/operator</subject_name>', '')
    try:
        s.validate(broken)
    except xmlschema.XMLSchemaValidationError:
        pass
    else:
        raise AssertionError('a grant without subject_name passed the permissions schema')


def dds_grants():
    """{enclave: (published DDS topics, subscribed DDS topics)} from the permissions documents."""
    out = {}
    for p in (SEC / 'permissions').glob('*.xml'):
        grant = ET.parse(p).getroot().find('permissions/grant')
        pub = {t.text for t in grant.iterfind('allow_rule/publish/topics/topic')}
        sub = {t.text for t in grant.iterfind('allow_rule/subscribe/topics/topic')}
        out[grant.get('name').rsplit('/', 1)[1]] = (pub, sub)
        assert grant.findtext('default') == 'DENY' and grant.findtext('subject_name') == 'CN=' + grant.get('name')
    return out


def test_only_the_commanders_may_command_the_injection_in_dds_terms():
    g = dds_grants()
    assert {n for n, (pub, _) in g.items() if 'rt/hgb/injection/command' in pub} == COMMANDERS
    requests = {n for n, (pub, _) in g.items() if any(t.startswith('rq/injection_node/') for t in pub)}
    assert requests == COMMANDERS
    for srv in ('set_parameters', 'change_state', 'get_state'):
        assert {n for n, (pub, _) in g.items() if f'rq/injection_node/{srv}Request' in pub} == COMMANDERS, srv
        pub, sub = g['injection_node']
        assert f'rq/injection_node/{srv}Request' in sub and f'rr/injection_node/{srv}Reply' in pub
    # SROS2's mapping: ~ is the node's own name, topics under rt/
    assert 'rr/sensor_node/set_parametersReply' in g['sensor_node'][0]
    assert 'rt/hgb/probe' in g['sensor_node'][0] and 'rt/hgb/probe' in g['identification_node'][1]


def test_the_operator_enclave_holds_the_operator_dashboard_and_only_it_commands():
    """``hgb-dashboard --operator`` runs under /hgb/operator: that enclave may subscribe
    everything the dashboard subscribes to, answer the dashboard's parameter services and
    set the simulated rig's speed; the dashboard's own enclave commands nothing."""
    g = dds_grants()
    op_pub, op_sub = g['operator']
    dash_pub, dash_sub = g['dashboard_node']
    assert {t for t in dash_sub if t.startswith('rt/hgb/')} <= op_sub
    assert 'rt/hgb/sensor/readiness' in dash_sub
    assert 'rr/operator_dashboard/get_parametersReply' in op_pub and 'rq/sensor_node/set_parametersRequest' in op_pub
    assert 'rt/hgb/injection/command' in op_pub and 'rt/hgb/injection/command' not in dash_pub
    assert not any(t.startswith('rq/') for t in dash_pub)
