"""Benchmark cases on a Dask LocalCluster (the project's rule for long computations):
each case's seed is its own, so the rows are the same for any number of workers."""
import argparse
import logging
import sys


def parser(doc: str, seeds: int) -> argparse.ArgumentParser:
    """A seeded benchmark's options: --seeds, --workers (Dask), --json."""
    ap = argparse.ArgumentParser(description=doc.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, default=seeds)
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--json', action='store_true')
    return ap


def run_cases(fn, cases: list[tuple], workers: int, progress: bool = True) -> list:
    """``fn(*case)`` for every case on ``workers`` single-threaded worker processes, the
    results in the cases' order; a count on stderr as they come when ``progress``."""
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        futures = client.map(lambda c: fn(*c), cases, pure=False)
        rows = []
        for k, fut in enumerate(futures):
            rows.append(fut.result())
            if progress:
                print(f'\r{k + 1}/{len(cases)} cases', end='', file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    return rows
