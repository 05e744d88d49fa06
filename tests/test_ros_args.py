"""Every tool that joins the graph takes ``--ros-args`` (an enclave, remaps, parameters)
as rclpy reads it: the tool's own options before it (or after a lone ``--``)."""
import json
import subprocess
import time

import pytest
from paths import INSTALL, ROOT, SIM_PARAMS

from hgb_bringup.graph import Monitor, ros_env
from hgb_core.cli_common import split_ros_args

BIN = ROOT / '.venv' / 'bin'


@pytest.mark.parametrize('argv, own, ros', [
    (['run', 'p.yaml'], ['run', 'p.yaml'], []),
    (['run', '--attach', '--ros-args', '--enclave', '/hgb/campaign'], ['run', '--attach'],
     ['--ros-args', '--enclave', '/hgb/campaign']),
    (['--ros-args', '-r', '__node:=x', '--', '--json'], ['--json'], ['--ros-args', '-r', '__node:=x']),
])
def test_split_ros_args_as_rclpy_reads_them(argv, own, ros):
    assert split_ros_args(argv) == (own, ros)


def test_hgb_record_joins_under_the_remapped_name_and_its_own_options_still_apply(tmp_path, domain_id):
    env = ros_env(INSTALL, domain_id)
    mon = Monitor(domain_id)
    proc = subprocess.Popen([str(BIN / 'hgb-record'), '--out', str(tmp_path / 'rec'), '--duration', '6', '--json',
                             '--ros-args', '-r', '__node:=rig_recorder', '--enclave', '/hgb/recorder_node'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        names = set()
        end = time.monotonic() + 6
        while 'rig_recorder' not in names and time.monotonic() < end:
            mon.spin(0.3)
            names = set(mon.node.get_node_names())
    finally:
        out, err = proc.communicate(timeout=30)
        mon.close()
    assert proc.returncode == 0, err
    assert 'rig_recorder' in names and json.loads(out)['bag'].endswith('rec')


def test_hgb_graph_and_hgb_campaign_take_ros_args(tmp_path, domain_id):
    env = ros_env(INSTALL, domain_id)
    out = subprocess.run([str(BIN / 'hgb-graph'), '--params', str(SIM_PARAMS), '--duration', '8', '--json',
                          '--domain-id', str(domain_id), '--ros-args', '--enclave', '/hgb/operator'],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode in (0, 1) and json.loads(out.stdout)['probe']['blocks'] > 0, out.stderr[-500:]
    out = subprocess.run([str(BIN / 'hgb-campaign'), 'run', '--help', '--ros-args', '--enclave', '/hgb/campaign'],
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and '--attach' in out.stdout
    out = subprocess.run([str(BIN / 'hgb-campaign'), 'run', 'nope.yaml', '--out', str(tmp_path / 'c'),
                          '--ros-args', '--enclave', '/hgb/campaign'], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and 'unrecognized' not in out.stderr and 'nope.yaml' in out.stderr
