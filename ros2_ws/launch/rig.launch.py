"""The whole hgb graph on the rig PC.

    source /opt/ros/jazzy/setup.bash && source ros2_ws/install/setup.bash
    ros2 launch ros2_ws/launch/rig.launch.py                       # the rig (hardware backends)
    ros2 launch ros2_ws/launch/rig.launch.py params_file:=ros2_ws/config/sim.yaml

Each node gets its package's parameter file (share/<pkg>/config/<exe>.yaml)
and then the graph's ``params_file`` (later files win).  ``NODES`` is the one list
of the graph's nodes: ``hgb-graph`` (make demo, the graph tests) reads it from
this file statically, since the PyPI ROS has no launch package.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node

HERE = os.path.dirname(os.path.abspath(__file__))

#: (package, executable, is a lifecycle node)
NODES = (
    ('hgb_sensors', 'sensor_node', False),
    ('hgb_injection', 'injection_node', True),
    ('hgb_model', 'model_node', False),
    ('hgb_identification', 'identification_node', False),
)


def generate_launch_description():
    params_file = LaunchConfiguration('params_file')
    actions = [DeclareLaunchArgument(
        'params_file', default_value=os.path.join(HERE, '..', 'config', 'rig.yaml'),
        description='graph parameter file (rig.yaml or sim.yaml)')]
    for package, executable, lifecycle in NODES:
        defaults = os.path.join(get_package_share_directory(package), 'config', executable + '.yaml')
        cls = LifecycleNode if lifecycle else Node
        extra = {'namespace': ''} if lifecycle else {}
        actions.append(cls(package=package, executable=executable, name=executable, output='screen',
                           parameters=[defaults, params_file], **extra))
    return LaunchDescription(actions)
