"""What produced a result (ROS-free): the tool, its version and its inputs, with a
content hash of each input file, so a JSON output or a report says where it came
from (and a stale one can be told from a current one)."""
from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path


def sha256_text(text: str) -> str:
    """The hex SHA-256 of a text as UTF-8."""
    return hashlib.sha256(text.encode()).hexdigest()


def version(package: str) -> str:
    """The installed version of a package of the toolkit ('unknown' when not installed)."""
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return 'unknown'


def provenance(tool: str, package: str, **inputs) -> dict:
    """``{tool, version, inputs}`` for a result's ``inputs`` field."""
    return {'tool': tool, 'version': version(package), **inputs}


def path_record(path: str | Path) -> dict:
    """``{path, sha256}`` of an input file, or of a directory (a bag): the hash over its
    files' names and contents, in name order."""
    p = Path(path)
    h = hashlib.sha256()
    files = sorted(f for f in p.rglob('*') if f.is_file()) if p.is_dir() else [p]
    for f in files:
        if p.is_dir():
            h.update(str(f.relative_to(p)).encode() + b'\0')
        with open(f, 'rb') as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b''):
                h.update(chunk)
    return {'path': str(path), 'sha256': h.hexdigest()}
