"""Starting and stopping the graph's executables as ``ros2 run`` would (ROS-free: plain
processes): the node list of the launch file read statically, the environment that
``source install/setup.bash`` gives (with DDS isolation), each node in its own session
holding the run's domain claim."""
from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from hgb_core.domains import lock_fd
from hgb_core.errors import BringupError


def free_port(host: str = '127.0.0.1') -> int:
    """A TCP port free on ``host`` now (the kernel's pick for port 0)."""
    import socket
    with socket.socket() as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def read_nodes(launch_file: Path) -> list[tuple[str, str, bool]]:
    """The ``NODES`` tuple of a launch file, read without executing it."""
    tree = ast.parse(Path(launch_file).read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, 'id', None) == 'NODES' for t in node.targets):
            return [tuple(x) for x in ast.literal_eval(node.value)]
    raise BringupError(f'{launch_file}: no NODES tuple')


def ros_env(install: Path, domain_id: int, base: dict | None = None, discovery_range: str = 'LOCALHOST',
            static_peers=()) -> dict:
    """The environment ``source install/setup.bash`` gives, plus DDS isolation
    (LOCALHOST unless a wider range is passed: the caller's environment never widens it)."""
    env = dict(os.environ if base is None else base)
    install = Path(install).resolve()
    pkgs = sorted(p for p in install.iterdir() if (p / 'share' / 'ament_index').exists() or
                  (p / 'share' / p.name / 'package.xml').exists())
    py = f'python{sys.version_info.major}.{sys.version_info.minor}'
    sites = [str(p / 'lib' / py / 'site-packages') for p in pkgs]
    env['PYTHONPATH'] = os.pathsep.join(sites + [env['PYTHONPATH']] if env.get('PYTHONPATH') else sites)
    prefixes = [str(p) for p in pkgs]
    if env.get('AMENT_PREFIX_PATH'):
        prefixes.append(env['AMENT_PREFIX_PATH'])
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(prefixes)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery_range
    if static_peers:
        env['ROS_STATIC_PEERS'] = ';'.join(static_peers)
    else:
        env.pop('ROS_STATIC_PEERS', None)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def executable(install: Path, package: str, exe: str) -> Path:
    """Where ``ros2 run <package> <exe>`` finds the executable."""
    return Path(install) / package / 'lib' / package / exe


def start_node(install: Path, package: str, exe: str, env: dict, params_files=(), log=None,
               extra_args=()) -> subprocess.Popen:
    """Start one installed executable with its package defaults and the given parameter files."""
    files = [Path(install) / package / 'share' / package / 'config' / f'{exe}.yaml', *map(Path, params_files)]
    args = [str(executable(install, package, exe)), '--ros-args']
    for f in files:
        if f.exists():
            args += ['--params-file', str(f)]
    args += list(extra_args)
    # a domain this process claimed (hgb_core.domains) stays claimed while the node lives
    fd = lock_fd(int(env.get('ROS_DOMAIN_ID', '0')))
    return subprocess.Popen(args, env=env, stdout=log or subprocess.DEVNULL, stderr=subprocess.STDOUT,
                            start_new_session=True, pass_fds=() if fd is None else (fd,),
                            preexec_fn=_die_with(os.getpid()))


#: Linux prctl option: the signal a process gets when its parent dies.
PR_SET_PDEATHSIG = 1


def _die_with(launcher: int):
    """What the child runs before its exec: SIGTERM to it when the launcher dies (a
    SIGKILLed runner leaves no node behind; SIGTERM makes a node safe its actuators
    and exit), and no start at all if the launcher is already gone."""
    def preexec() -> None:
        import ctypes
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM))
        except (OSError, AttributeError):       # not Linux: the launcher's own handlers stop the nodes
            return
        if os.getppid() != launcher:
            os._exit(1)
    return preexec


def stop_nodes(procs: dict, timeout: float = 10.0) -> dict:
    """Stop several nodes at once: one SIGINT to each, then wait for all, ``timeout`` s in
    all (a loaded machine took the sum of their stops, one after the other: 16 s for six);
    {name: (exit code or None if it had to be killed, seconds taken)}."""
    t = time.monotonic()
    for proc in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    return {name: (_wait(proc, max(timeout - (time.monotonic() - t), 0.1)), time.monotonic() - t)
            for name, proc in procs.items()}


def stop_node(proc: subprocess.Popen, timeout: float = 5.0, sig: int = signal.SIGINT) -> tuple[int | None, float]:
    """``sig`` (SIGINT: Ctrl-C), then wait; returns (exit code or None if it had to be killed,
    seconds taken)."""
    t = time.monotonic()
    if proc.poll() is None:
        proc.send_signal(sig)
    return _wait(proc, timeout), time.monotonic() - t


def _wait(proc: subprocess.Popen, timeout: float) -> int | None:
    """The exit code within ``timeout`` s, or None after a SIGKILL (never a second SIGINT:
    it would land in the node's teardown)."""
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return None
