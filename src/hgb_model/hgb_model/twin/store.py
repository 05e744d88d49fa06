"""The twin's modal points kept on disk between runs (ROS-free).

hgb-twin computes the same modal points (about 0.3 s each) on every run with the same
files.  A :class:`PointStore` keeps each one in a file named by the SHA-256 of all it
depends on: the code that computes it (the source of hgb_core and hgb_model, numpy's
and scipy's versions), the rotor and bearing files' contents, the model's settings
(grid, injection model, modes, reduction) and the operating point.  A change to any of
them is another name, so a stored point never outlives its inputs; it is never read
for others.  The folder holds at most :data:`MAX_ENTRIES` points (the oldest go).

Where: ``$HGB_CACHE_DIR`` (empty: no store), else ``$XDG_CACHE_HOME/hgb/twin``, else
``~/.cache/hgb/twin``.  A store that cannot be written is skipped without a word: it
only saves time.
"""
from __future__ import annotations

import hashlib
import importlib
import json
import os
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from hgb_core.modal import EigenvalueMode

#: the environment variable naming the store's parent folder (empty: no store)
CACHE_ENV = 'HGB_CACHE_DIR'
#: the most points kept; past it the least recently written go
MAX_ENTRIES = 2000
_ARRAYS = ('lam', 'disc', 'bearing', 'g_disc', 'g_bearing', 'unb_disc', 'unb_bearing', 'e0', 'g_planes', 'unb_planes')


def default_folder() -> Path | None:
    """The store's folder, or None when ``$HGB_CACHE_DIR`` is set empty."""
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return Path(env) / 'twin' if env else None
    base = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(base) / 'hgb' / 'twin'


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 over the source files of hgb_core and hgb_model (names and contents, in
    name order) and numpy's and scipy's versions: the code a point comes from."""
    import scipy
    h = hashlib.sha256()
    for pkg in ('hgb_core', 'hgb_model'):
        root = Path(importlib.import_module(pkg).__file__).parent
        for f in sorted(root.rglob('*.py')):
            h.update(f'{pkg}/{f.relative_to(root).as_posix()}'.encode() + b'\0' + f.read_bytes() + b'\0')
    h.update(f'numpy {np.__version__} scipy {scipy.__version__}'.encode())
    return h.hexdigest()


class PointStore:
    """Modal points in ``folder``, under the identity ``identity`` (a JSON-able mapping of
    everything but the operating point that a point depends on)."""

    #: the most points kept; past it the least recently written go
    max_entries = MAX_ENTRIES

    def __init__(self, folder: Path, identity: dict):
        self.folder = Path(folder)
        self.identity = {'code': code_fingerprint(), **identity}
        self.hits = self.misses = 0

    def key(self, speed_rpm: float, pressures: tuple) -> str:
        text = json.dumps({**self.identity, 'speed_rpm': float(speed_rpm),
                           'pressures': [float(p) for p in pressures]}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def load(self, speed_rpm: float, pressures: tuple, point_type, mode_type):
        """The stored point, or None (none stored, or a file that does not read)."""
        path = self.folder / f'{self.key(speed_rpm, pressures)}.npz'
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in _ARRAYS}
                modes = [mode_type(complex(l), s, str(w), int(i), left)
                         for l, s, w, i, left in zip(z['mode_eigenvalue'], z['mode_shape'], z['mode_whirl'],
                                                     z['mode_iterations'], z['mode_left'])]
        except Exception:            # noqa: BLE001 - none stored, or damaged in any way: computed anew
            self.misses += 1
            return None
        self.hits += 1
        return point_type(float(speed_rpm), tuple(pressures), **arrays, modes=modes)

    def save(self, point) -> None:
        modes: list[EigenvalueMode] = point.modes
        if any(getattr(m, 'left', None) is None for m in modes):
            return                                       # a point without left vectors: not stored
        data = {k: np.asarray(getattr(point, k)) for k in _ARRAYS}
        data.update(mode_eigenvalue=np.array([m.eigenvalue for m in modes], complex),
                    mode_shape=np.array([m.shape for m in modes]), mode_whirl=np.array([m.whirl for m in modes]),
                    mode_iterations=np.array([m.iterations for m in modes], int),
                    mode_left=np.array([m.left for m in modes]))
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=self.folder, suffix='.tmp')
            with os.fdopen(fd, 'wb') as f:
                np.savez(f, **data)
            os.replace(tmp, self.folder / f'{self.key(point.speed_rpm, point.pressures)}.npz')
            self._prune()
        except OSError:
            return

    def _prune(self) -> None:
        files = list(self.folder.glob('*.npz'))
        if len(files) <= self.max_entries:
            return
        files.sort(key=lambda f: f.stat().st_mtime)
        for f in files[:len(files) - self.max_entries]:
            f.unlink(missing_ok=True)
