"""Where many independent simulations run: a Dask cluster.

By default a local cluster on this machine (one single-threaded worker process per
core) is started for the job and stopped after it, whatever happens; with
``scheduler`` the job runs on an existing Dask cluster (its address, e.g.
``tcp://10.0.0.5:8786``), which is left running.  Work is sent in chunks so that
the per-task overhead of Dask stays small against a few-millisecond simulation.
"""

from __future__ import annotations

import contextlib
import logging
import os


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A ``distributed.Client``: on ``scheduler``, or on a local cluster of ``workers``
    processes (default: the cores) that is closed with the block."""
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout=10)
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # no fixed port: another cluster may hold 8787
        silence_logs=logging.ERROR,
    )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def map_chunks(client, fn, chunks: list, progress=None) -> list:
    """``[fn(chunk) for chunk in chunks]`` on the cluster, in order; ``progress(done,
    total)`` after each chunk (the command line draws a bar)."""
    from distributed import as_completed

    futures = client.map(fn, chunks, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    out = [None] * len(chunks)
    for done, fut in enumerate(as_completed(futures), start=1):
        out[index[fut.key]] = fut.result()
        if progress:
            progress(done, len(chunks))
    return out
