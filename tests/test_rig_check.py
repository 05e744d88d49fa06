"""``make rig-check``'s script on this machine (no NI-DAQmx: --no-hardware): every
module imports, every tool answers --help, every node starts with rig.yaml and
reports on /diagnostics (sensor_node at ERROR: no NI driver, and it says so); and
the rig PC recipe's pip list is the pinned one of the -pip rosdep keys."""
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

from paths import ROOT


def test_rig_check_without_hardware_passes_and_names_the_missing_driver():
    out = subprocess.run([sys.executable, str(ROOT / 'ros2_ws' / 'rig_check.py'), '--no-hardware', '--json'],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res['imports']['modules'] > 90 and not res['imports']['failed']
    assert set(res['help']['tools']) >= {'hgb_model/hgb-model', 'hgb_identification/hgb-identify',
                                         'hgb_bringup/hgb-campaign', 'hgb_bringup/hgb-graph',
                                         'hgb_sensors/hgb-record', 'hgb_dashboard/hgb-dashboard'}
    nodes = res['nodes']['nodes']
    assert set(nodes) >= {'sensor_node', 'injection_node', 'model_node', 'identification_node', 'recorder_node',
                          'supervisor_node', 'dashboard_node'} and all(v['started'] for v in nodes.values())
    assert nodes['sensor_node']['level'] == 2 and 'NI-DAQmx' in nodes['sensor_node']['message']
    assert res['nilsdev'] == {'ok': True, 'skipped': '--no-hardware'}
    # and without --no-hardware the NI checks fail here, naming why
    out = subprocess.run([sys.executable, '-c', 'import sys; sys.path.insert(0, "ros2_ws"); import rig_check; '
                          'print(rig_check.check_nilsdev("Dev1"))'], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)
    assert 'NI-DAQmx is not installed' in out.stdout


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
