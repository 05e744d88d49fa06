"""The whole hgb graph on the rig PC.

    source /opt/ros/jazzy/setup.bash && source ros2_ws/install/setup.bash
    ros2 launch hgb_bringup rig.launch.py                          # the rig (hardware backends)
    ros2 launch hgb_bringup rig.launch.py params_file:=$(ros2 pkg prefix hgb_bringup)/share/hgb_bringup/config/sim.yaml

Each node gets its package's parameter file (share/<pkg>/config/<exe>.yaml)
and then the graph's ``params_file`` (later files win).

Fail closed: DDS discovery is LOCALHOST unless the parameter file's ``hgb_graph``
section opts into a wider range (``discovery_range``, ``static_peers``); the choice
is logged.  With ``ROS_SECURITY_ENABLE=true`` each node starts in its SROS2 enclave
``/hgb/<node>`` of ``ROS_SECURITY_KEYSTORE`` (docs/security.md).  ``NODES`` is the one list
of the graph's nodes: ``hgb-graph`` (make demo, the graph tests) reads it from
this file statically, since the PyPI ROS has no launch package.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node

#: (package, executable, is a lifecycle node)
NODES = (
    ('hgb_sensors', 'sensor_node', False),
    ('hgb_injection', 'injection_node', True),
    ('hgb_model', 'model_node', False),
    ('hgb_identification', 'identification_node', False),
)


def _discovery(params_path: str):
    """(range, static peers) from the hgb_graph section: LOCALHOST unless opted in."""
    import yaml
    with open(params_path) as f:
        data = yaml.safe_load(f) or {}
    sect = (data.get('hgb_graph') or {}).get('ros__parameters') or {}
    rng = str(sect.get('discovery_range', 'LOCALHOST')).upper()
    if rng not in ('LOCALHOST', 'SUBNET', 'OFF', 'SYSTEM_DEFAULT'):
        rng = 'LOCALHOST'
    return rng, [str(p) for p in sect.get('static_peers', []) if str(p)]


def _nodes(context):
    params_path = LaunchConfiguration('params_file').perform(context)
    rng, peers = _discovery(params_path)
    actions = [SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE', rng),
               LogInfo(msg=f'hgb: DDS discovery {rng}' + (' (default LOCALHOST: only this machine)'
                                                           if rng == 'LOCALHOST' else ' (opted in by ' +
                                                           params_path + ')'))]
    if peers:
        actions.append(SetEnvironmentVariable('ROS_STATIC_PEERS', ';'.join(peers)))
    secure = os.environ.get('ROS_SECURITY_ENABLE', '').lower() == 'true'
    if secure:
        actions.append(LogInfo(msg='hgb: SROS2 security enabled, strategy '
                                   + os.environ.get('ROS_SECURITY_STRATEGY', '(unset: permissive!)')))
    for package, executable, lifecycle in NODES:
        defaults = os.path.join(get_package_share_directory(package), 'config', executable + '.yaml')
        cls = LifecycleNode if lifecycle else Node
        extra = {'namespace': ''} if lifecycle else {}
        if secure:
            extra['ros_arguments'] = ['--enclave', f'/hgb/{executable}']
        actions.append(cls(package=package, executable=executable, name=executable, output='screen',
                           parameters=[defaults, params_path], **extra))
    return actions


def generate_launch_description():
    actions = [DeclareLaunchArgument(
        'params_file', default_value=os.path.join(get_package_share_directory('hgb_bringup'), 'config', 'rig.yaml'),
        description='graph parameter file (rig.yaml, sim.yaml or twin.yaml)'),
        OpaqueFunction(function=_nodes)]
    return LaunchDescription(actions)
