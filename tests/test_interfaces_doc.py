"""docs/interfaces.md, the constants module, the node parameter tables, the
launch file and the parameter YAML files agree (the launch file is checked
statically: the PyPI ROS has no launch package)."""
import ast
import importlib
import re
from pathlib import Path

import pytest
import yaml
from paths import LAUNCH, RIG_PARAMS, ROOT, SIM_PARAMS

from hgb_bringup.graph import read_nodes
from hgb_core import interfaces as itf

DOC = (ROOT / 'docs' / 'interfaces.md').read_text()
NODES = read_nodes(LAUNCH)
QOS_WORDS = {'reliable': 'reliable, volatile', 'best_effort': 'best effort, volatile',
             'latched': 'reliable, transient local', 'diagnostics': 'reliable, volatile'}


def table_rows(first_header: str):
    """Rows (as cell lists) of every markdown table whose first header cell is given."""
    rows, inside = [], False
    for line in DOC.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')] if line.startswith('|') else None
        if cells is None:
            inside = False
        elif cells[0] == first_header:
            inside = True
        elif inside and not set(cells[0]) <= set('-:'):
            rows.append(cells)
    return rows


def test_every_stream_documented_with_type_qos_and_units():
    rows = {r[0].strip('`'): r for r in table_rows('topic')}
    assert set(rows) == {s.name for s in itf.STREAMS}
    for s in itf.STREAMS:
        r = rows[s.name]
        assert r[1].strip('`') == s.msg_type, s.name
        assert r[2] == s.units, s.name
        assert r[4] == f'{QOS_WORDS[s.qos]}, depth {s.depth}', s.name
        assert set(r[6].split(', ')) == set(s.publishers) and set(r[7].split(', ')) == set(s.subscribers)


def test_types_are_common_interfaces():
    for s in itf.STREAMS:
        pkg, _, name = s.msg_type.split('/')
        mod = importlib.import_module(f'{pkg}.msg')
        assert hasattr(mod, name), s.msg_type
        assert pkg in {'sensor_msgs', 'std_msgs', 'diagnostic_msgs', 'geometry_msgs'}


def test_probe_layout_table_matches_codec():
    from hgb_core.probe_codec import PROBE_FIELDS
    rows = table_rows('field')
    assert [r[0].strip('`') for r in rows] == list(PROBE_FIELDS)
    assert [int(r[1]) for r in rows] == [8 * k for k in range(len(PROBE_FIELDS))]


EXTRA_NODES = [('hgb_sensors', 'recorder_node', False), ('hgb_injection', 'supervisor_node', False),
               ('hgb_dashboard', 'dashboard_node', False)]


@pytest.mark.parametrize('package, exe, lifecycle', NODES + EXTRA_NODES, ids=[n[1] for n in NODES + EXTRA_NODES])
def test_every_parameter_documented(package, exe, lifecycle):
    params = importlib.import_module(f'{package}.{exe}').PARAMS
    section = DOC.split(f'### `{exe}`', 1)[1].split('\n### ', 1)[0]
    documented = {m.group(1): m.group(2) for m in re.finditer(r'^\| `([^`]+)` \| [^|]+ \| ([^|]+) \|', section, re.M)}
    assert set(documented) == {p.name for p in params}
    for p in params:
        rng = '-' if p.lo is None else f'[{p.lo:g}, {p.hi:g}]'
        assert documented[p.name].strip() == rng, p.name


def _node_params(path):
    data = yaml.safe_load(Path(path).read_text())
    return {node: body['ros__parameters'] for node, body in data.items()}


@pytest.mark.parametrize('path', sorted(ROOT.glob('src/*/config/*.yaml')),
                         ids=lambda p: str(Path(p).relative_to(ROOT)))
def test_parameter_files_name_declared_parameters_with_valid_values(path):
    from types import SimpleNamespace

    from hgb_bringup.graph import GRAPH_PARAMS
    modules = {exe: importlib.import_module(f'{pkg}.{exe}') for pkg, exe, _ in NODES + EXTRA_NODES}
    modules['hgb_graph'] = SimpleNamespace(PARAMS=GRAPH_PARAMS)      # hgb-graph's and the launch file's own
    for node, values in _node_params(path).items():
        assert node in modules, f'{path}: unknown node {node}'
        specs = {p.name: p for p in modules[node].PARAMS}
        for key, value in values.items():
            assert key in specs, f'{path}: {node} declares no parameter {key}'
            p = specs[key]
            assert type(value) is type(p.default), f'{path}: {node}.{key} is {type(value).__name__}, ' \
                                                   f'declared {type(p.default).__name__}'
            if p.lo is not None:
                assert p.lo <= value <= p.hi, f'{path}: {node}.{key}={value} outside [{p.lo}, {p.hi}]'


def test_launch_file_statically():
    tree = ast.parse(LAUNCH.read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert 'generate_launch_description' in {f.name for f in tree.body if isinstance(f, ast.FunctionDef)}
    assert {'Node', 'LifecycleNode', 'LaunchDescription'} <= names
    for package, exe, lifecycle in NODES:
        setup = (ROOT / 'src' / package / 'setup.py').read_text()
        assert f"'{exe} = {package}.{exe}:main'" in setup, f'{package} does not install {exe}'
        cls = importlib.import_module(f'{package}.{exe}')
        from rclpy.lifecycle import LifecycleNode
        is_lc = any(isinstance(v, type) and issubclass(v, LifecycleNode) and v is not LifecycleNode
                    for v in vars(cls).values())
        assert is_lc == lifecycle, f'{exe}: launch file says lifecycle={lifecycle}'
        assert (ROOT / 'src' / package / 'config' / f'{exe}.yaml').exists()
    assert set(_node_params(SIM_PARAMS)) == {exe for _, exe, _ in NODES} | {'hgb_graph'}
    assert set(_node_params(RIG_PARAMS)) == {exe for _, exe, _ in NODES} | {'hgb_graph'}
    # fail closed: the launch file sets the discovery range from the parameter file, LOCALHOST by default,
    # and starts each node in its SROS2 enclave when security is enabled
    text = LAUNCH.read_text()
    assert "'ROS_AUTOMATIC_DISCOVERY_RANGE'" in text and "'LOCALHOST'" in text and '--enclave' in text
