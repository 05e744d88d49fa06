"""Check a rig PC (``make rig-check``): every module of the packages imports, every
tool answers ``--help``, every node starts with ``rig.yaml`` and reports on
/diagnostics, and the NI hardware: ``nilsdev`` lists the configured device and the
DAQ channels of ``rig.yaml`` open on it (on the simulated device of
``rig_daq.nce`` before the real one is wired).

    python3 ros2_ws/rig_check.py [--install ros2_ws/install] [--params src/hgb_bringup/config/rig.yaml]
                                 [--no-hardware] [--json]

``--no-hardware`` skips the two NI checks (a machine without NI-DAQmx, CI); without
it they fail there.  Exit code 0 when every check passed (or was skipped).
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def check_imports() -> dict:
    bad = {}
    n = 0
    for pkg in sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml')):
        for f in sorted((ROOT / 'src' / pkg / pkg).rglob('*.py')):
            parts = f.relative_to(ROOT / 'src' / pkg).with_suffix('').parts
            name = '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)
            n += 1
            try:
                importlib.import_module(name)
            except Exception as exc:  # noqa: BLE001 - report every failure
                bad[name] = f'{type(exc).__name__}: {exc}'
    return {'ok': not bad, 'modules': n, 'failed': bad}


def executables(install: Path) -> list[tuple[str, Path]]:
    return sorted((p.parent.name, p) for p in install.glob('*/lib/*/*') if p.is_file() and os.access(p, os.X_OK))


def check_help(install: Path, env: dict) -> dict:
    out = {}
    for pkg, exe in executables(install):
        if exe.name.endswith('_node'):
            continue
        r = subprocess.run([str(exe), '--help'], env=env, capture_output=True, text=True, timeout=120)
        out[f'{pkg}/{exe.name}'] = 'ok' if r.returncode == 0 and 'usage' in r.stdout.lower() else \
            f'exit {r.returncode}: {(r.stderr or r.stdout).strip()[-200:]}'
    return {'ok': all(v == 'ok' for v in out.values()), 'tools': out}


def check_nodes(install: Path, params: Path, domain: int) -> dict:
    from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node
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
            out[exe] = {'started': alive and st is not None, 'level': None if st is None else st[0],
                        'message': None if st is None else st[1]}
    finally:
        for p in procs.values():
            stop_node(p)
        mon.close()
        shutil.rmtree(tmp, ignore_errors=True)
    return {'ok': all(v['started'] for v in out.values()), 'nodes': out}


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
    ap.add_argument('--install', default=str(ROOT / 'ros2_ws' / 'install'))
    ap.add_argument('--params', default=str(ROOT / 'src' / 'hgb_bringup' / 'config' / 'rig.yaml'))
    ap.add_argument('--no-hardware', action='store_true', help='skip the NI checks (no NI-DAQmx here)')
    ap.add_argument('--domain-id', type=int, default=200 + os.getpid() % 30)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    install, params = Path(a.install), Path(a.params)
    if not (install / 'hgb_sensors').exists() or not params.exists():
        print(f'rig_check: error: no install tree at {install} or no {params} (colcon build first)', file=sys.stderr)
        return 2
    from hgb_bringup.graph import ros_env
    env = ros_env(install, a.domain_id)
    res = {}
    for name, fn in (('imports', check_imports), ('help', lambda: check_help(install, env)),
                     ('nodes', lambda: check_nodes(install, params, a.domain_id))):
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
        print(json.dumps(res, indent=2, default=str))
    else:
        for k in ('nilsdev', 'daq_channels'):
            print(f'{k}: ' + ('skipped (--no-hardware)' if res[k].get('skipped') else
                              'ok' if res[k]['ok'] else f'FAILED: {res[k].get("why", "")}'))
        for k in ('imports', 'help', 'nodes'):
            for name, why in (res[k].get('failed') or {}).items():
                print(f'  {name}: {why}')
        for name, why in res['help']['tools'].items():
            if why != 'ok':
                print(f'  {name}: {why}')
        for name, v in res['nodes']['nodes'].items():
            print(f'  {name}: ' + (f'up, /diagnostics level {v["level"]}: {v["message"]}' if v['started']
                                  else 'did NOT start'))
        print('rig check ' + ('passed' if res['ok'] else 'FAILED'))
    return 0 if res['ok'] else 1


if __name__ == '__main__':
    sys.exit(main())
