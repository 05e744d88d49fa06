"""The film's working memory between calls, released by the long-running processes that
move from operating point to operating point (the twin in sensor_node, model_node).

A Reynolds problem keeps the LU of its last complex solve (``_anchor``: iterative
refinement at a nearby s starts from it) and its first-order matrices about the last
equilibrium (``_first_order_of``); a :class:`~hgb_model.film.BearingModel` keeps up to
32 problems.  At 72x24 that LU is about 4.6 MB of SuperLU's own memory (which
tracemalloc does not see), so a twin that visited new feed pressures grew about 5 MB a
point, through the heap's fragmentation past the 32 problems too (80 points: 83 -> 436 MiB;
released after each point: 83 -> 132 MiB, benchmarks/bench_twin_memory.py).  Released, the next call about the same
problem factorises again; its result is the direct solve's to round-off either way
(:meth:`FilmDynamics._solve_near`), and a point computed twice is computed the same way.

The film's code fingerprints the shipped derived files (:mod:`hgb_model.derived`), so the
release lives here until a change that rebuilds them moves it into the film.
"""
from __future__ import annotations

#: the per-problem working state a finished point no longer needs
WORK = ('_anchor', '_first_order_of')


def release_film_work(bearing_model) -> int:
    """Drop the LU and first-order matrices kept on each of ``bearing_model``'s cached
    Reynolds problems; how many problems held some."""
    n = 0
    for problem in list(bearing_model._reynolds.values()):
        held = [k for k in WORK if problem.__dict__.pop(k, None) is not None]
        n += bool(held)
    return n
