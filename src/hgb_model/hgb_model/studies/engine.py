"""Running a study on Dask distributed (ROS-free): a LocalCluster of single-threaded
worker processes by default, or a running cluster by its scheduler's address.

Each point is one task (:func:`~hgb_model.studies.study.evaluate`, deterministic:
the same row whatever the worker or their number).  Each finished row is written
at once to ``DIR/parts/NNNNNN.parquet`` (atomically: a killed study loses no row
it had), and ``DIR/results.parquet`` gathers the parts, sorted by point, as points
finish.  A restart with the same study file computes only the points without a
part; ``DIR/study.json`` records which study the folder holds, and another one is
refused.
"""
from __future__ import annotations

import json
import logging
import math
import os
import time
from pathlib import Path
from typing import Callable

from .study import CATEGORICAL, Study, StudyError, columns, evaluate, is_flag

#: BLAS pinned to one thread in each worker process: the cluster's parallelism is its workers.
ONE_THREAD = {'OMP_NUM_THREADS': '1', 'OPENBLAS_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}
#: results.parquet's metadata that ties it to the study that made it: the study's digest
#: (:attr:`Study.digest`, of its file's content) and its number of points
IDENTITY = (b'hgb.study_digest', b'hgb.study_points')


def _schema(study: Study):
    import pyarrow as pa
    types = {'point': pa.int64(), 'status': pa.string(), **{name: pa.string() for name in CATEGORICAL}}
    return pa.schema([(c, types.get(c, pa.bool_() if is_flag(c) else pa.float64())) for c in columns(study)])


def _write(table, path: Path) -> None:
    import pyarrow.parquet as pq
    tmp = path.with_name('.' + path.name + '.tmp')
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def _row_table(study: Study, row: dict):
    import pyarrow as pa
    schema = _schema(study)
    return pa.Table.from_pylist([{c: row.get(c) for c in schema.names}], schema=schema)


def gather(study: Study, out: Path) -> int:
    """Write DIR/results.parquet from the parts; returns its row count."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    parts = sorted((out / 'parts').glob('*.parquet'))
    tables = [pq.read_table(p, schema=_schema(study)) for p in parts]
    table = pa.concat_tables(tables) if tables else _schema(study).empty_table()
    table = table.sort_by('point').replace_schema_metadata({IDENTITY[0]: study.digest.encode(),
                                                           IDENTITY[1]: str(len(study.points)).encode()})
    _write(table, out / 'results.parquet')
    return table.num_rows


def _client(workers: int | None, scheduler: str | None):
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler, timeout='20s'), None, None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR, env=dict(ONE_THREAD))
    return Client(cluster), cluster, n


def run_study(study: Study, out, workers: int | None = None, scheduler: str | None = None,
              progress: Callable[[str], None] | None = None) -> dict:
    """Compute the study's missing points into ``out``; returns ``{points, done,
    failed, skipped, seconds, workers, results}``."""
    t0 = time.perf_counter()
    out = Path(out)
    parts = out / 'parts'
    parts.mkdir(parents=True, exist_ok=True)
    meta = out / 'study.json'
    if meta.exists():
        held = json.loads(meta.read_text()).get('digest')
        if held != study.digest:
            raise StudyError(f'{out} holds the results of another study (digest {held}, this one {study.digest}): '
                             'give another --out')
    else:
        meta.write_text(json.dumps({'digest': study.digest, 'spec': study.spec}, indent=1, default=str) + '\n')
    have = {int(p.stem) for p in parts.glob('*.parquet') if p.stem.isdigit()}
    todo = [i for i in range(len(study.points)) if i not in have]
    skipped = len(study.points) - len(todo)
    done = failed = 0
    n_workers = None
    if todo:
        from distributed import as_completed
        client, cluster, n_workers = _client(workers, scheduler)
        try:
            if n_workers is None:                          # a running cluster: a worker, at least
                try:
                    client.wait_for_workers(1, timeout=60)
                except TimeoutError:
                    raise StudyError(f'the scheduler at {scheduler} has had no worker for 60 s '
                                     '(start one: dask worker ADDRESS)') from None
            shared = client.scatter(study, broadcast=True)
            futures = [client.submit(evaluate, shared, i, key=f'hgb-study-{study.digest}-{i}') for i in todo]
            last_gather = time.monotonic()
            for fut in as_completed(futures):
                row = fut.result()
                _write(_row_table(study, row), parts / f'{row["point"]:06d}.parquet')
                done += 1
                failed += row['status'] != 'ok'
                fut.release()
                if time.monotonic() - last_gather > 2.0:
                    gather(study, out)
                    last_gather = time.monotonic()
                if progress:
                    rate = (time.perf_counter() - t0) / done
                    progress(f'  points {done + skipped}/{len(study.points)}: {failed} failed, '
                             f'ETA {rate * (len(todo) - done):.0f} s')
        finally:
            if scheduler:                                  # a running cluster's workers, as it ended
                n_workers = len(client.scheduler_info().get('workers', {}))
            client.close()
            if cluster is not None:
                cluster.close()
    rows = gather(study, out)
    if rows != len(study.points):
        raise StudyError(f'{out}: {rows} rows for {len(study.points)} points')
    return {'points': len(study.points), 'done': done, 'failed': failed, 'skipped': skipped,
            'seconds': time.perf_counter() - t0, 'workers': n_workers, 'results': str(out / 'results.parquet')}


def results_identity(path) -> tuple[str | None, int | None]:
    """(study digest, points) a results.parquet was stamped with by :func:`gather`;
    (None, None) for a file written before results were stamped, or not by a study."""
    import pyarrow.parquet as pq
    meta = pq.read_schema(path).metadata or {}
    digest, points = meta.get(IDENTITY[0]), meta.get(IDENTITY[1])
    return (digest.decode() if digest else None), (int(points) if points and points.isdigit() else None)


def read_results(path) -> list[dict]:
    """The rows of a results.parquet, NaN for missing numbers."""
    import pyarrow.parquet as pq
    rows = pq.read_table(path).to_pylist()
    for r in rows:
        for k, v in r.items():
            if v is None and not (is_flag(k) or k == 'status' or k in CATEGORICAL):
                r[k] = math.nan
    return rows
