"""A bounded mapping that forgets its least recently used entries (ROS-free): the
per-operating-point caches of the model (bearing solutions, Reynolds problems, reduced
films, rotor models), so that a node following the rig's speed and measured pressures
for hours holds at most ``maxsize`` of each."""
from __future__ import annotations

from collections import OrderedDict
from typing import Generic, TypeVar

from .errors import CoreError

K = TypeVar('K')
V = TypeVar('V')


class LRU(OrderedDict, Generic[K, V]):
    """A dict of at most ``maxsize`` entries: a lookup or a store makes an entry the
    newest, a store past the bound drops the oldest."""

    def __init__(self, maxsize: int):
        if maxsize < 1:
            raise CoreError(f'an LRU needs maxsize >= 1, got {maxsize}')
        super().__init__()
        self.maxsize = int(maxsize)

    def __getitem__(self, key):
        value = super().__getitem__(key)
        self.move_to_end(key)
        return value

    def get(self, key, default=None):
        try:                        # one lookup: another thread may drop the entry between two
            return self[key]
        except KeyError:
            return default

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > self.maxsize:
            self.popitem(last=False)
