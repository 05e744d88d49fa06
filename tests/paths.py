"""Where the graph tests find the workspace."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'
LAUNCH = ROOT / 'ros2_ws' / 'launch' / 'rig.launch.py'
SIM_PARAMS = ROOT / 'ros2_ws' / 'config' / 'sim.yaml'
RIG_PARAMS = ROOT / 'ros2_ws' / 'config' / 'rig.yaml'
