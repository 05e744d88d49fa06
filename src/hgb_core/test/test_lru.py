"""The bounded caches' mapping: at most maxsize entries, the least recently used go."""
import pytest

from hgb_core.lru import LRU


def test_the_least_recently_used_entry_goes_first():
    c = LRU(3)
    for k in 'abc':
        c[k] = k.upper()
    assert c['a'] == 'A'                 # a is now the newest
    c['d'] = 'D'                         # b, the oldest, goes
    assert list(c) == ['c', 'a', 'd'] and 'b' not in c
    assert c.get('c') == 'C' and c.get('b', 0) == 0
    c['e'] = 'E'
    assert set(c) == {'c', 'd', 'e'} and len(c) == 3


def test_a_bound_below_one_is_refused():
    with pytest.raises(ValueError, match='maxsize'):
        LRU(0)
