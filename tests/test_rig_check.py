"""The rig check, the installed ``rig_check`` (``ros2 run hgb_bringup rig_check``), on
this machine (no NI-DAQmx: --no-hardware): every module imports, every executable's
interpreter imports its package's declared dependencies, every tool answers --help,
every node starts with rig.yaml and reports on /diagnostics below ERROR unless named
(sensor_node at ERROR: no NI driver, and it says so); an interpreter that lacks a
declared module fails the check; the rig PC recipe's pip list is the pinned one of
the -pip rosdep keys."""
import json
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

from paths import INSTALL, ROOT

from hgb_bringup.graph import ros_env
from hgb_core.domains import claim

RIG_CHECK = INSTALL / 'hgb_bringup' / 'lib' / 'hgb_bringup' / 'rig_check'


def _rig_check(*args, timeout=600):
    claimed = claim()
    env = ros_env(INSTALL, claimed.domain)
    return subprocess.run([str(RIG_CHECK), '--domain-id', str(claimed.domain), *args], env=env,
                          capture_output=True, text=True, timeout=timeout, pass_fds=(claimed.fd,))


def test_rig_check_without_hardware_passes_with_the_sensor_expected_at_error():
    out = _rig_check('--no-hardware', '--expect-error', 'sensor_node', '--json')
    assert out.returncode == 0, out.stderr[-2000:] + out.stdout[-2000:]
    res = json.loads(out.stdout)
    assert res['imports']['modules'] > 90 and not res['imports']['failed']
    exes = res['interpreters']['executables']
    assert set(exes) >= {'hgb_model/hgb-model', 'hgb_bringup/rig_check', 'hgb_sensors/sensor_node'}
    assert all(v == 'ok' for v in exes.values()), exes
    assert set(res['help']['tools']) >= {'hgb_model/hgb-model', 'hgb_identification/hgb-identify',
                                         'hgb_bringup/hgb-campaign', 'hgb_bringup/hgb-graph', 'hgb_bringup/rig_check',
                                         'hgb_sensors/hgb-record', 'hgb_dashboard/hgb-dashboard'}
    nodes = res['nodes']['nodes']
    assert set(nodes) >= {'sensor_node', 'injection_node', 'model_node', 'identification_node', 'recorder_node',
                          'supervisor_node', 'dashboard_node'} and all(v['started'] for v in nodes.values())
    assert nodes['sensor_node']['level'] == 'ERROR' and 'NI-DAQmx' in nodes['sensor_node']['message']
    assert all(v['level'] in ('OK', 'WARN') for k, v in nodes.items() if k != 'sensor_node'), nodes
    assert res['nilsdev'] == {'ok': True, 'skipped': '--no-hardware'}


def test_rig_check_fails_on_a_node_at_error_and_says_it_in_words():
    out = _rig_check('--no-hardware')
    assert out.returncode == 1, out.stdout[-2000:]
    line = next(x for x in out.stdout.splitlines() if x.strip().startswith('sensor_node:'))
    assert 'FAILED' in line and 'ERROR' in line and 'NI-DAQmx' in line
    assert out.stdout.strip().endswith('rig check FAILED')
    assert '--expect-error' in _rig_check('--expect-error', 'no_such_node').stderr


def test_an_interpreter_that_lacks_a_declared_module_fails_the_check(tmp_path):
    """A copy of one package's install with a dependency its interpreter lacks (the
    apt colcon's /usr/bin/python3 beside a venv's packages): named, not passed."""
    from hgb_bringup.rig_check import check_interpreters
    pkg = tmp_path / 'hgb_fake'
    (pkg / 'share' / 'hgb_fake').mkdir(parents=True)
    (pkg / 'lib' / 'hgb_fake').mkdir(parents=True)
    (pkg / 'share' / 'hgb_fake' / 'package.xml').write_text(
        '<package format="3"><name>hgb_fake</name><exec_depend>python3-numpy</exec_depend>'
        '<exec_depend>python3-no-such-module-pip</exec_depend></package>')
    exe = pkg / 'lib' / 'hgb_fake' / 'tool'
    exe.write_text(f'#!{sys.executable}\n')
    exe.chmod(0o755)
    res = check_interpreters(tmp_path, {'PATH': '/usr/bin:/bin'})
    assert not res['ok'] and 'no_such_module' in res['executables']['hgb_fake/tool']
    assert 'numpy' not in res['executables']['hgb_fake/tool'].split('import ')[1]
    (pkg / 'share' / 'hgb_fake' / 'package.xml').write_text(
        '<package format="3"><name>hgb_fake</name><exec_depend>python3-numpy</exec_depend></package>')
    assert check_interpreters(tmp_path, {'PATH': '/usr/bin:/bin'})['ok']


def test_the_build_recipe_runs_colcon_with_the_venv_python():
    """colcon writes each executable's shebang from its own interpreter: the recipe
    runs it as ``python3 -m colcon`` from the venv, here and on the rig PC."""
    make = (ROOT / 'Makefile').read_text()
    assert 'python -m colcon build' in make
    assert 'python3 -m colcon build' in (ROOT / 'docs' / 'hardware.md').read_text()
    shebang = (INSTALL / 'hgb_model' / 'lib' / 'hgb_model' / 'hgb-model').read_text().splitlines()[0]
    assert shutil.which(shebang[2:]) and '.venv' in shebang


def test_rig_pip_list_is_the_pinned_packages_of_the_pip_rosdep_keys():
    keys = set()
    for p in (ROOT / 'src').glob('*/package.xml'):
        keys |= {e.text.strip() for e in ET.parse(p).getroot() if e.tag == 'exec_depend' and e.text.strip().endswith('-pip')}
    out = subprocess.run([sys.executable, str(ROOT / 'ros2_ws' / 'rig_requirements.py'), '--keys'],
                         capture_output=True, text=True, check=True)
    assert set(out.stdout.split()) == keys
    reqs = subprocess.run([sys.executable, str(ROOT / 'ros2_ws' / 'rig_requirements.py')], capture_output=True,
                          text=True, check=True).stdout.split()
    pins = dict(re.findall(r'^([a-z0-9_.-]+)==(\S+)', (ROOT / 'requirements.txt').read_text(), re.M))
    assert {r.split('==')[0] for r in reqs} >= {k[len('python3-'):-len('-pip')] for k in keys}
    assert all(pins[r.split('==')[0]] == r.split('==')[1] for r in reqs)
    # every -pip key is defined by ros2_ws/rosdep.yaml or is rosdistro's (python3-rosbags-pip, python3-bokeh-pip)
    import yaml
    own = set(yaml.safe_load((ROOT / 'ros2_ws' / 'rosdep.yaml').read_text()))
    assert keys - own <= {'python3-rosbags-pip', 'python3-bokeh-pip'}
    # the recipe in docs/hardware.md uses the script, not a hand-copied list
    doc = (ROOT / 'docs' / 'hardware.md').read_text()
    assert 'rig_requirements.py --keys' in doc and 'rig_requirements.py >' in doc
