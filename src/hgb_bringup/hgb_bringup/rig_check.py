"""Check a rig PC (``ros2 run hgb_bringup rig_check``, ``make rig-check``): every
module of the installed packages imports, every executable's interpreter (its
shebang) imports what its package declares, every tool answers ``--help``, every
node starts with ``rig.yaml`` and reports on /diagnostics below ERROR, and the NI
hardware: ``nilsdev`` lists the configured device and the DAQ channels of
``rig.yaml`` open on it (on the simulated device of ``rig_daq.nce`` before the
real one is wired).

    rig_check [--install DIR] [--params rig.yaml] [--expect-error NODE ...] [--no-hardware] [--json]

It needs only the built workspace: the install tree is the one it runs from (or
``--install``), the parameters its installed ``rig.yaml``.  ``--no-hardware``
skips the two NI checks (a machine without NI-DAQmx, CI); ``--expect-error NODE``
lets that node be at ERROR (sensor_node without NI-DAQmx).  Exit code 0 when
every check passed (or was skipped), 1 when one failed, 2 for bad input.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from hgb_core.cli_common import json_text
from hgb_core.domains import claim as claim_domain

#: /diagnostics levels as words (diagnostic_msgs/DiagnosticStatus)
LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
ERROR = 2
#: rosdep keys whose Python module is not the key's name (python3-NAME[-pip] -> NAME otherwise)
MODULE_OF_KEY = {'python3-yaml': 'yaml', 'python3-pytest': 'pytest'}


def find_install() -> Path | None:
    """The install tree this tool runs from: the AMENT_PREFIX_PATH entry of hgb_bringup
    (``source install/setup.bash``, ``ros2 run``), else the one above this file."""
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        p = Path(entry)
        if p.name == 'hgb_bringup' and (p / 'share' / 'hgb_bringup' / 'package.xml').exists():
            return p.parent
    for parent in Path(__file__).resolve().parents:
        if (parent / 'hgb_bringup' / 'share' / 'hgb_bringup' / 'package.xml').exists():
            return parent
        if (parent / 'ros2_ws' / 'install' / 'hgb_bringup').exists():
            return parent / 'ros2_ws' / 'install'
    return None


def packages(install: Path) -> list[str]:
    """The project's packages in the install tree (hgb_*, with their package.xml)."""
    return sorted(p.name for p in install.glob('hgb_*') if (p / 'share' / p.name / 'package.xml').exists())


def declared_modules(install: Path, pkg: str) -> list[str]:
    """The Python modules a package's package.xml declares at run time (exec_depend and
    depend): ROS packages by their name, rosdep keys python3-NAME[-pip] as NAME."""
    root = ET.parse(install / pkg / 'share' / pkg / 'package.xml').getroot()
    out = []
    for e in root:
        if e.tag not in ('exec_depend', 'depend') or not e.text:
            continue
        key = e.text.strip()
        if key in ('launch', 'launch_ros'):                  # the apt ROS's, not on PyPI (checked statically)
            continue
        name = MODULE_OF_KEY.get(key) or (key[len('python3-'):].removesuffix('-pip') if key.startswith('python3-')
                                          else key)
        out.append(name.replace('-', '_'))
    return out


def check_imports(install: Path) -> dict:
    bad = {}
    n = 0
    for pkg in packages(install):
        spec = importlib.util.find_spec(pkg)
        if spec is None or not spec.submodule_search_locations:
            bad[pkg] = 'not importable'
            continue
        base = Path(list(spec.submodule_search_locations)[0])
        for f in sorted(base.rglob('*.py')):
            parts = (pkg,) + f.relative_to(base).with_suffix('').parts
            name = '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)
            n += 1
            try:
                importlib.import_module(name)
            except Exception as exc:  # noqa: BLE001 - report every failure
                bad[name] = f'{type(exc).__name__}: {exc}'
    return {'ok': not bad, 'modules': n, 'failed': bad}


def interpreter(exe: Path) -> str | None:
    """The interpreter an executable's shebang names (``#!/usr/bin/env python3`` as such)."""
    with open(exe, 'rb') as f:
        first = f.readline().decode(errors='replace').strip()
    return first[2:].strip() if first.startswith('#!') else None


def check_interpreters(install: Path, env: dict) -> dict:
    """Each executable's interpreter imports every module its package declares: the
    shebang colcon wrote is the Python that ran it (``python3 -m colcon build`` from
    the venv gives the venv's; apt's ``/usr/bin/colcon`` gives /usr/bin/python3,
    which cannot see the venv's packages).  One probe per interpreter, of every module
    the packages it runs declare; each executable is told its own package's failures."""
    shebangs = {f'{pkg}/{exe.name}': (pkg, interpreter(exe)) for pkg, exe in executables(install)}
    declared = {pkg: declared_modules(install, pkg) for pkg, _ in shebangs.values()}     # each package.xml once
    wanted: dict[str, set] = {}
    for pkg, interp in shebangs.values():
        if interp is not None:
            wanted.setdefault(interp, set()).update(declared[pkg])
    failed = {interp: _probe(interp, sorted(mods), env) for interp, mods in wanted.items()}
    out = {}
    for name, (pkg, interp) in shebangs.items():
        if interp is None:
            out[name] = 'no shebang'
            continue
        bad = failed[interp]
        if isinstance(bad, str):                        # the interpreter itself did not run
            out[name] = f'{interp} cannot import ' + bad
            continue
        mine = [f'{m} ({bad[m]})' for m in declared[pkg] if m in bad]
        out[name] = 'ok' if not mine else f'{interp} cannot import ' + ', '.join(mine)
    return {'ok': all(v == 'ok' for v in out.values()), 'executables': out}


def _probe(interp: str, modules: list[str], env: dict) -> dict | str:
    """The modules ``interp`` cannot import, each with its exception's type; or why the
    interpreter did not run at all."""
    probe = ('import importlib, json\nbad = {}\n'
             f'for m in {modules!r}:\n'
             '    try:\n        importlib.import_module(m)\n'
             '    except Exception as e:\n        bad[m] = type(e).__name__\n'
             'print(json.dumps(bad))')
    try:
        r = subprocess.run(interp.split() + ['-c', probe], env=env, capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            return f'exit {r.returncode}: {r.stderr.strip()[-200:]}'
        return dict(json.loads(r.stdout.strip().splitlines()[-1]))
    except (OSError, ValueError, IndexError, subprocess.TimeoutExpired) as exc:
        return f'{interp}: {exc}'


def executables(install: Path) -> list[tuple[str, Path]]:
    return sorted((p.parent.name, p) for p in install.glob('*/lib/*/*') if p.is_file() and os.access(p, os.X_OK))


def check_help(install: Path, env: dict) -> dict:
    """Every tool (an executable not a node) answers ``--help`` with its usage: all
    started at once, each waited for up to 120 s."""
    tools = [(f'{pkg}/{exe.name}', exe) for pkg, exe in executables(install) if not exe.name.endswith('_node')]
    procs = {name: subprocess.Popen([str(exe), '--help'], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True) for name, exe in tools}
    out = {}
    for name, p in procs.items():
        try:
            stdout, stderr = p.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            out[name] = 'no answer to --help within 120 s'
            continue
        out[name] = 'ok' if p.returncode == 0 and 'usage' in stdout.lower() else \
            f'exit {p.returncode}: {(stderr or stdout).strip()[-200:]}'
    return {'ok': all(v == 'ok' for v in out.values()), 'tools': out}


def check_nodes(install: Path, params: Path, domain: int, expect_error=()) -> dict:
    from .graph import Monitor, ros_env, start_node, stop_node
    env = ros_env(install, domain)
    mon = Monitor(domain)
    nodes = [(pkg, exe.name) for pkg, exe in executables(install) if exe.name.endswith('_node')]
    tmp = Path(tempfile.mkdtemp(prefix='rig_check_'))
    extra = {'recorder_node': ['-p', f'out:={tmp / "bag"}'],                 # a throw-away bag
             'dashboard_node': ['-p', f'port:={free_port()}']}
    procs = {exe: start_node(install, pkg, exe, env, [params], extra_args=extra.get(exe, ())) for pkg, exe in nodes}
    out = {}
    try:
        end = time.monotonic() + 30
        while time.monotonic() < end and not all(any(k.endswith(e) for k in mon.status) for e in procs):
            mon.spin(0.2)
        for exe, p in procs.items():
            st = next((v for k, v in mon.status.items() if k.endswith(exe)), None)
            alive = p.poll() is None
            level = None if st is None else int(st[0])
            out[exe] = {'started': alive and st is not None, 'level': None if level is None else LEVELS.get(level, level),
                        'message': None if st is None else st[1],
                        'ok': alive and st is not None and (level < ERROR or exe in expect_error)}
    finally:
        for p in procs.values():
            stop_node(p)
        mon.close()
        shutil.rmtree(tmp, ignore_errors=True)
    return {'ok': all(v['ok'] for v in out.values()), 'nodes': out}


def free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def rig_params(params: Path) -> tuple[dict, dict]:
    import yaml

    from hgb_injection.injection_node import PARAMS as INJ
    from hgb_sensors.sensor_node import PARAMS as SEN
    data = yaml.safe_load(params.read_text())
    return ({p.name: p.default for p in SEN} | data['sensor_node']['ros__parameters'],
            {p.name: p.default for p in INJ} | data['injection_node']['ros__parameters'])


def check_nilsdev(device: str) -> dict:
    exe = shutil.which('nilsdev')
    if exe is None:
        return {'ok': False, 'why': 'nilsdev not found: NI-DAQmx is not installed (docs/hardware.md, step 4)'}
    r = subprocess.run([exe, '--verbose'], capture_output=True, text=True, timeout=60)
    return {'ok': device in r.stdout, 'devices': r.stdout.strip()[:2000]}


def check_daq(sensor: dict, injection: dict) -> dict:
    try:
        importlib.import_module('nidaqmx')                 # NI's Python API, with the driver behind it
        from hgb_injection.daqmx_driver import DaqmxDriver
        from hgb_sensors.daqmx import DaqAcquisition, DaqConfig
        acq = DaqAcquisition(DaqConfig.from_params(sensor))
        acq.start()
        acq.stop()
        DaqmxDriver(injection['daqmx.ao_channels'], injection['daqmx.min_voltage'], injection['daqmx.max_voltage'],
                    injection['safe_voltage']).close()
    except Exception as exc:  # noqa: BLE001 - the check's answer
        return {'ok': False, 'why': f'{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else exc}'}
    return {'ok': True}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='rig_check', description=__doc__.split('\n\n')[0])
    ap.add_argument('--install', help='the colcon install tree (default: the one this tool runs from)')
    ap.add_argument('--params', help='the rig parameters (default: the install tree\'s hgb_bringup/config/rig.yaml)')
    ap.add_argument('--expect-error', action='append', default=[], metavar='NODE',
                    help='a node allowed to report ERROR (e.g. sensor_node without NI-DAQmx); repeatable')
    ap.add_argument('--no-hardware', action='store_true', help='skip the NI checks (no NI-DAQmx here)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain (default: a free one claimed under a lock, hgb_core.domains)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    install = Path(a.install) if a.install else find_install()
    if install is None or not (install / 'hgb_sensors').exists():
        print(f'rig_check: error: no install tree at {install or "(none found)"}: colcon build first, or --install DIR',
              file=sys.stderr)
        return 2
    params = Path(a.params) if a.params else install / 'hgb_bringup' / 'share' / 'hgb_bringup' / 'config' / 'rig.yaml'
    if not params.exists():
        print(f'rig_check: error: no parameter file {params}', file=sys.stderr)
        return 2
    nodes = {exe.name for _, exe in executables(install) if exe.name.endswith('_node')}
    unknown = sorted(set(a.expect_error) - nodes)
    if unknown:
        print(f'rig_check: error: --expect-error {", ".join(unknown)}: not a node of the install tree '
              f'({", ".join(sorted(nodes))})', file=sys.stderr)
        return 2
    from .launching import ros_env
    domain = a.domain_id if a.domain_id is not None else claim_domain().domain    # held until the nodes exit
    env = ros_env(install, domain)
    res = {}
    for name, fn in (('imports', lambda: check_imports(install)),
                     ('interpreters', lambda: check_interpreters(install, env)),
                     ('help', lambda: check_help(install, env)),
                     ('nodes', lambda: check_nodes(install, params, domain, a.expect_error))):
        if not a.json:
            print(f'{name} ...', end=' ', flush=True)
        res[name] = fn()
        if not a.json:
            print('ok' if res[name]['ok'] else 'FAILED', flush=True)
    sensor, injection = rig_params(params)
    if a.no_hardware:
        res['nilsdev'] = res['daq_channels'] = {'ok': True, 'skipped': '--no-hardware'}
    else:
        res['nilsdev'] = check_nilsdev(sensor['daqmx.device'])
        res['daq_channels'] = check_daq(sensor, injection)
    res['ok'] = all(v['ok'] for v in res.values())
    if a.json:
        print(json_text(res, indent=2, default=str))
    else:
        for k in ('nilsdev', 'daq_channels'):
            print(f'{k}: ' + ('skipped (--no-hardware)' if res[k].get('skipped') else
                              'ok' if res[k]['ok'] else f'FAILED: {res[k].get("why", "")}'))
        for name, why in (res['imports'].get('failed') or {}).items():
            print(f'  {name}: {why}')
        for k, sub in (('interpreters', 'executables'), ('help', 'tools')):
            for name, why in res[k][sub].items():
                if why != 'ok':
                    print(f'  {name}: {why}')
        for name, v in res['nodes']['nodes'].items():
            said = f'/diagnostics {v["level"]}: {v["message"]}'
            print(f'  {name}: ' + ('did NOT start' if not v['started'] else
                                  f'up, {said}' if v['ok'] and v['level'] != 'ERROR' else
                                  f'up, {said} (expected: --expect-error)' if v['ok'] else f'FAILED: {said}'))
        print('rig check ' + ('passed' if res['ok'] else 'FAILED'))
    return 0 if res['ok'] else 1


if __name__ == '__main__':
    sys.exit(main())
