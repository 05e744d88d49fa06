"""Where the application's files are (ROS-free): its share directory (the launch file,
``launch/rig.launch.py``, and the graph parameter files, ``config/{rig,sim,twin}.yaml``),
the source tree's in a checkout or editable install and colcon's ``share/hgb_bringup``
once built; and the checkout's colcon install tree, which the runners start nodes from."""
from __future__ import annotations

from pathlib import Path

PACKAGE = 'hgb_bringup'
LAUNCH_FILE = 'rig.launch.py'


def share() -> Path:
    """The package's share directory: ``src/hgb_bringup`` beside this module's package, or
    ``<prefix>/share/hgb_bringup`` of the colcon install it was imported from, or the
    ament index's."""
    here = Path(__file__).resolve().parent
    source = here.parent
    if (source / 'launch' / LAUNCH_FILE).exists():
        return source
    for prefix in here.parents:                  # <prefix>/lib/pythonX.Y/site-packages/hgb_bringup
        cand = prefix / 'share' / PACKAGE
        if (cand / 'launch' / LAUNCH_FILE).exists():
            return cand
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except Exception:  # noqa: BLE001 - no index: the source layout's path, named in the caller's error
        return source


def config(name: str) -> Path:
    """A graph parameter file by name (``rig.yaml``, ``sim.yaml``, ``twin.yaml``)."""
    return share() / 'config' / name


def launch_file() -> Path:
    return share() / 'launch' / LAUNCH_FILE


def repo_root() -> Path:
    """The checkout this package was installed from (or the current directory): the
    directory holding ``ros2_ws/colcon_defaults.yaml``."""
    for p in [Path.cwd(), *Path(__file__).resolve().parents]:
        if (p / 'ros2_ws' / 'colcon_defaults.yaml').exists():
            return p
    return Path.cwd()


def install_tree() -> Path:
    """The colcon install tree ``ros2 run`` uses: ``ros2_ws/install`` of the checkout."""
    return repo_root() / 'ros2_ws' / 'install'
