"""ROS domains for runs that must not meet (ROS-free): each test and each tool run that
starts its own graph claims a free domain under a lock, never the rig's.

A claim is an exclusive ``flock`` on one file per domain in :data:`LOCK_DIR` (shared
by every user of the machine: DDS discovery on localhost is too).  It is held as long
as any process holds the open file: pass :attr:`DomainClaim.fd` to the processes the
run starts (``subprocess.Popen(..., pass_fds=(claim.fd,))``), and the domain stays
taken until the last of them has exited, a launcher killed with SIGKILL included.

Domains :data:`FIRST`..:data:`LAST` are claimed; the rig's (``ROS_DOMAIN_ID`` of the rig
PC's shell, 0 when unset) and any in ``HGB_RESERVED_DOMAINS`` (comma-separated) never.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

from .errors import CoreError

#: the domains runs claim (the rig's, 0 by default, is below them)
FIRST, LAST = 101, 232
#: where the locks live: one file per domain, shared by the machine's users
LOCK_DIR = Path(tempfile.gettempdir()) / 'hgb-ros-domains'
RESERVED_ENV = 'HGB_RESERVED_DOMAINS'


def reserved() -> set[int]:
    """The domains never claimed: ``HGB_RESERVED_DOMAINS``' and 0 (the default domain, the rig's)."""
    out = {0}
    for part in os.environ.get(RESERVED_ENV, '').split(','):
        part = part.strip()
        if part.isdigit():
            out.add(int(part))
    return out


#: this process's claims: domain -> its lock's file descriptor
_HELD: dict[int, int] = {}


def lock_fd(domain: int) -> int | None:
    """The lock's descriptor of a domain this process claimed (to pass to the processes
    it starts in that domain), or None."""
    return _HELD.get(int(domain))


class DomainClaim:
    """A claimed domain: ``domain`` (int), ``fd`` (the lock's file descriptor, to pass to
    the processes the run starts); ``release()`` or the holders' exit frees it."""

    def __init__(self, domain: int, fd: int, path: Path):
        self.domain, self.fd, self.path = domain, fd, path

    def release(self) -> None:
        if self.fd >= 0:
            _HELD.pop(self.domain, None)
            os.close(self.fd)
            self.fd = -1

    def __enter__(self) -> 'DomainClaim':
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def __repr__(self) -> str:
        return f'DomainClaim(domain={self.domain})'


def _lock_dir() -> Path:
    LOCK_DIR.mkdir(mode=0o1777, exist_ok=True)
    try:
        os.chmod(LOCK_DIR, 0o1777)
    except PermissionError:              # another user's folder: theirs to set
        pass
    return LOCK_DIR


def claim(first: int = FIRST, last: int = LAST, start: int | None = None) -> DomainClaim:
    """Claim a free domain in first..last (from ``start``, default by process id, so that
    concurrent runs rarely try the same one first); raises CoreError when all are taken."""
    folder = _lock_dir()
    skip = reserved()
    span = last - first + 1
    offset = (os.getpid() if start is None else start - first) % span
    for k in range(span):
        domain = first + (offset + k) % span
        if domain in skip:
            continue
        path = folder / f'domain-{domain}.lock'
        try:
            fd = _try_lock(path)
        except OSError:
            continue
        if fd is None:
            continue
        _HELD[domain] = fd
        return DomainClaim(domain, fd, path)
    raise CoreError(f'no free ROS domain in {first}..{last} (each is claimed by a running graph; locks in {folder})')


def _try_lock(path: Path) -> int | None:
    """The descriptor of ``path`` locked exclusively, or None when another holds it;
    OSError when the file cannot be opened."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def is_claimed(domain: int) -> bool:
    """Whether a run holds ``domain`` now."""
    try:
        fd = _try_lock(_lock_dir() / f'domain-{domain}.lock')
    except OSError:
        return False
    if fd is None:
        return True
    os.close(fd)
    return False
