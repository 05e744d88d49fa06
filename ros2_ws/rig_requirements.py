"""The rig PC's pip-only dependencies, from the one pinned list: the packages behind
the ``python3-*-pip`` rosdep keys of the packages' package.xml, with their pins
from requirements.txt (stdlib only: it runs before any venv exists).

    python3 ros2_ws/rig_requirements.py          # one requirement per line, for pip install -r /dev/stdin
    python3 ros2_ws/rig_requirements.py --keys   # the -pip rosdep keys, for rosdep install --skip-keys
"""
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def pip_keys() -> list[str]:
    keys = set()
    for p in (ROOT / 'src').glob('*/package.xml'):
        for e in ET.parse(p).getroot():
            if e.tag in ('exec_depend', 'depend') and e.text and e.text.strip().endswith('-pip'):
                keys.add(e.text.strip())
    return sorted(keys)


def pins() -> dict[str, str]:
    out = {}
    for line in (ROOT / 'requirements.txt').read_text().splitlines():
        m = re.match(r'^([A-Za-z0-9_.-]+)==(\S+)', line.strip())
        if m:
            out[m.group(1).lower()] = m.group(2)
    return out


def requirements() -> list[str]:
    have = pins()
    out = []
    for key in pip_keys():
        name = key[len('python3-'):-len('-pip')]
        if name not in have:
            raise SystemExit(f'{key}: {name} has no pin in requirements.txt')
        out.append(f'{name}=={have[name]}')
        if name == 'distributed':                 # distributed's own engine, pinned beside it
            out.append(f'dask=={have["dask"]}')
    return out


if __name__ == '__main__':
    print(' '.join(pip_keys()) if '--keys' in sys.argv[1:] else '\n'.join(requirements()))
