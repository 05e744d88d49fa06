"""Write ros2_ws/security/policy.xml, the SROS2 access-control policy of the graph,
from the interface table (hgb_core.interfaces: who publishes and subscribes
what), and from it one DDS-Security permissions document per enclave,
ros2_ws/security/permissions/NAME.xml, as ``ros2 security create_permission``
writes it (unsigned).  The injection's commanders alone may publish the command
topic and call injection_node's parameter and lifecycle services; every node
publishes only its own topics.  tests/test_security.py checks the files against
this generator and against the DDS-Security schemas.

    python ros2_ws/security/gen_policy.py

SROS2's mapping of ROS names onto DDS topics (its permissions.xsl): a topic T is
``rt/T``; a service S that a node serves (``reply``) is ``rq/SRequest`` read and
``rr/SReply`` written, one it calls (``request``) the other way round; ``~/S`` is
the node's own ``/NODE/S``; a relative name is under the profile's namespace.
Rules are sorted and deduplicated; the default is DENY; fastrtps (the graph's RMW)
also gets ``ros_discovery_info`` both ways.
"""
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from hgb_core import interfaces as itf

HERE = Path(__file__).resolve().parent
#: Who may drive the injection: a person's CLI, the campaign runner, the supervisor.
COMMANDERS = ('operator', 'campaign', 'supervisor_node')
#: Lifecycle nodes (their lifecycle services and transition events).
LIFECYCLE = ('injection_node',)
PARAMETER_SERVICES = ('describe_parameters', 'get_parameters', 'get_parameter_types', 'list_parameters',
                      'set_parameters', 'set_parameters_atomically', 'get_type_description')
LIFECYCLE_SERVICES = ('change_state', 'get_state', 'get_available_states', 'get_available_transitions',
                      'get_transition_graph')
#: Extra service requests beyond the injection's: the campaign runner sets the simulated
#: rig's speed; the operator may set any parameter of the sensors and the model.
EXTRA_REQUESTS = {'campaign': ('sensor_node/set_parameters',),
                  'operator': tuple(f'{n}/{s}' for n in ('sensor_node', 'model_node', 'identification_node',
                                                         'supervisor_node') for s in PARAMETER_SERVICES)
                  + ('supervisor_node/reset',)}
#: What hgb_bringup.graph.Monitor (hgb-graph's and the campaign runner's view of the
#: graph) and hgb-piezo-map subscribe to: granted to the operator and the campaign enclaves.
MONITOR_TOPICS = tuple(s.name for s in (itf.DIAGNOSTICS, itf.PROBE, itf.JOINT_STATE, itf.INJECTION_SETPOINT,
                                        itf.MODEL_PREDICTION, itf.BEARING_COEFFICIENTS, itf.IDENTIFIED_MODES,
                                        itf.COMPARISON, itf.INJECTION_VOLTAGE, itf.INJECTION_STATE, itf.SENSOR_READINESS,
                                        *itf.ORIFICE_PRESSURE))
#: Services a node offers besides its parameter services.
OWN_SERVICES = {'supervisor_node': ('reset',)}


def participants() -> list[str]:
    names = set()
    for s in itf.STREAMS:
        names.update(s.publishers)
        names.update(s.subscribers)
    return sorted(names | set(COMMANDERS))


def rel(topic: str) -> str:
    return topic.lstrip('/')


#: Nodes in another's enclave, with the node whose topics they have: the dashboard with
#: its operator controls (``hgb-dashboard --operator --ros-args --enclave /hgb/operator``,
#: node ``operator_dashboard``) is a profile of the operator's enclave, which may command
#: the injection and set the simulated rig's speed.
GUESTS = {'operator': {'operator_dashboard': 'dashboard_node'}}
GUEST_REQUESTS = {'operator_dashboard': ('sensor_node/set_parameters',)}


def _profile(enc: ET.Element, name: str, commander: bool, requests: list[str], node: str | None = None) -> None:
    """The profile of the node ``node`` (default ``name``) in the enclave ``enc``: the topics
    of ``name`` as the interface table has them (a commander's with the command), its
    services, the requests it makes."""
    profiles = enc.find('profiles')
    prof = ET.SubElement(ET.SubElement(enc, 'profiles') if profiles is None else profiles, 'profile', ns='/',
                         node=node or name)
    pub = sorted(rel(s.name) for s in itf.STREAMS if name in s.publishers)
    sub = sorted({rel(s.name) for s in itf.STREAMS if name in s.subscribers} |
                 ({rel(t) for t in MONITOR_TOPICS} if name in ('operator', 'campaign') else set()))
    if commander and rel(itf.INJECTION_COMMAND.name) not in pub:
        pub.append(rel(itf.INJECTION_COMMAND.name))
    if name in LIFECYCLE:
        pub.append(f'{name}/transition_event')
    for kind, topics in (('publish', pub + ['rosout', 'parameter_events']), ('subscribe', sub +
                                                                            ['parameter_events'])):
        el = ET.SubElement(prof, 'topics', **{kind: 'ALLOW'})
        for t in topics:
            ET.SubElement(el, 'topic').text = t
    reply = ET.SubElement(prof, 'services', reply='ALLOW')
    for srv in PARAMETER_SERVICES + (LIFECYCLE_SERVICES if name in LIFECYCLE else ()) + OWN_SERVICES.get(name, ()):
        ET.SubElement(reply, 'service').text = f'~/{srv}'
    if requests:
        req = ET.SubElement(prof, 'services', request='ALLOW')
        for srv in requests:
            ET.SubElement(req, 'service').text = srv


def policy() -> ET.Element:
    root = ET.Element('policy', version='0.2.0')
    enclaves = ET.SubElement(root, 'enclaves')
    for name in participants():
        enc = ET.SubElement(enclaves, 'enclave', path=f'/hgb/{name}')
        commander = name in COMMANDERS
        requests = list(EXTRA_REQUESTS.get(name, ()))
        if commander:
            requests += [f'injection_node/{s}' for s in PARAMETER_SERVICES + LIFECYCLE_SERVICES]
        _profile(enc, name, commander, requests)
        for guest, like in GUESTS.get(name, {}).items():
            _profile(enc, like, commander, list(GUEST_REQUESTS.get(guest, ())), node=guest)
    return root


def text() -> str:
    raw = ET.tostring(policy(), encoding='unicode')
    body = minidom.parseString(raw).toprettyxml(indent='  ').split('\n', 1)[1]
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<!-- Generated by ros2_ws/security/gen_policy.py from hgb_core/interfaces.py: do not edit. -->\n'
            + body)


#: The permissions' validity (``ros2 security create_permission`` on the rig PC takes
#: the enclave certificate's dates instead) and DDS domain (the graph's default).
VALIDITY = ('2026-01-01T00:00:00', '2036-01-01T00:00:00')
DOMAIN_ID = 0
SCHEMA_LOCATION = 'http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd'
XSI = 'http://www.w3.org/2001/XMLSchema-instance'


def fully_qualified(name: str, ns: str, node: str) -> str:
    """A policy name as SROS2 expands it: absolute as is, ``~`` the node, else under ns."""
    ns = ns if ns.endswith('/') else ns + '/'
    if name.startswith('/'):
        return name
    if name.startswith('~'):
        return ns + node + name[1:]
    return ns + name


def dds_rules(profile: ET.Element) -> tuple[set, set]:
    """The DDS topics a policy profile may publish and subscribe (SROS2's mapping)."""
    ns, node = profile.get('ns'), profile.get('node')
    pub, sub = set(), set()
    for el in profile:
        names = [fully_qualified(c.text, ns, node) for c in el]
        if el.tag == 'topics':
            if el.get('publish') == 'ALLOW':
                pub |= {'rt' + n for n in names}
            if el.get('subscribe') == 'ALLOW':
                sub |= {'rt' + n for n in names}
        elif el.tag == 'services':
            if el.get('request') == 'ALLOW':
                pub |= {f'rq{n}Request' for n in names}
                sub |= {f'rr{n}Reply' for n in names}
            if el.get('reply') == 'ALLOW':
                pub |= {f'rr{n}Reply' for n in names}
                sub |= {f'rq{n}Request' for n in names}
    return pub, sub


def permissions(enclave: ET.Element) -> ET.Element:
    """The permissions document of one enclave of the policy."""
    path = enclave.get('path')
    dds = ET.Element('dds', {'xmlns:xsi': XSI, 'xsi:noNamespaceSchemaLocation': SCHEMA_LOCATION})
    grant = ET.SubElement(ET.SubElement(dds, 'permissions'), 'grant', name=path)
    ET.SubElement(grant, 'subject_name').text = f'CN={path}'
    validity = ET.SubElement(grant, 'validity')
    ET.SubElement(validity, 'not_before').text, ET.SubElement(validity, 'not_after').text = VALIDITY
    pub, sub = set(), set()
    for profile in enclave.iter('profile'):
        p, s = dds_rules(profile)
        pub |= p
        sub |= s
    for rule_pub, rule_sub in ((pub, sub), ({'ros_discovery_info'}, {'ros_discovery_info'})):
        rule = ET.SubElement(grant, 'allow_rule')
        ET.SubElement(ET.SubElement(rule, 'domains'), 'id').text = str(DOMAIN_ID)
        for kind, names in (('publish', rule_pub), ('subscribe', rule_sub)):
            topics = ET.SubElement(ET.SubElement(rule, kind), 'topics')
            for n in sorted(names):
                ET.SubElement(topics, 'topic').text = n
    ET.SubElement(grant, 'default').text = 'DENY'
    return dds


def _pretty(el: ET.Element, comment: str) -> str:
    body = minidom.parseString(ET.tostring(el, encoding='unicode')).toprettyxml(indent='  ').split('\n', 1)[1]
    return f'<?xml version="1.0" encoding="UTF-8"?>\n<!-- {comment} -->\n' + body


def permission_texts() -> dict[str, str]:
    """{file name: text} of every enclave's permissions document, from the policy."""
    out = {}
    for enclave in policy().iter('enclave'):
        name = enclave.get('path').rsplit('/', 1)[1]
        out[f'{name}.xml'] = _pretty(permissions(enclave), 'Generated by ros2_ws/security/gen_policy.py from '
                                     'policy.xml (SROS2\'s mapping): do not edit.')
    return out


if __name__ == '__main__':
    (HERE / 'policy.xml').write_text(text())
    folder = HERE / 'permissions'
    folder.mkdir(exist_ok=True)
    for old in folder.glob('*.xml'):
        old.unlink()
    for name, body in permission_texts().items():
        (folder / name).write_text(body)
    print(f'wrote {HERE / "policy.xml"} and {len(permission_texts())} permissions documents in {folder}')
