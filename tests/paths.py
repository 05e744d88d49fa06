"""Where the graph tests find the workspace and the application's files (hgb_bringup)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'
BRINGUP = ROOT / 'src' / 'hgb_bringup'
LAUNCH = BRINGUP / 'launch' / 'rig.launch.py'
CONFIG = BRINGUP / 'config'
SIM_PARAMS = CONFIG / 'sim.yaml'
RIG_PARAMS = CONFIG / 'rig.yaml'
TWIN_PARAMS = CONFIG / 'twin.yaml'
