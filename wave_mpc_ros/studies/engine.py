"""The one execution layer of every multi-run command: Dask distributed.

``sweep``, ``noise-study``, ``off-oracle``, ``realism`` and ``campaign`` hand their runs to
:func:`run_jobs`: an embedded ``LocalCluster`` of single-threaded worker
processes by default (nothing to set up), or the running cluster at
``scheduler`` (``tcp://host:8786``, many machines). A worker that dies mid-run
is restarted by its nanny and its run is given to another worker by the
scheduler (Dask's ``allowed-failures``), so a run is lost only if it kills
workers repeatedly. Why Dask: ``campaign.py``'s docstring.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

R = TypeVar("R")


@contextmanager
def client(workers: int = 2, scheduler: str | None = None) -> Iterator[Any]:
    """A ``dask.distributed.Client``: on ``scheduler``, else on an embedded cluster of
    ``workers`` single-threaded processes (closed on exit)."""
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        c = Client(scheduler)
        try:
            yield c
        finally:
            c.close()
        return
    # Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536 (memory back to the
    # OS early); our runs allocate many small numpy temporaries, and that setting made
    # a run 5 % slower in a worker than in a plain process (2.10 s against 2.01,
    # measured). The workers' statistical profiler (the GIL every 10 ms) is off too.
    # Both for the embedded cluster only: a cluster of one's own keeps its settings.
    # Dask's own INFO lines would drown the progress bar; errors still show.
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ",
                                                {}).items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.nanny.pre-spawn-environ": environ}):
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                               processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        c = Client(cluster)
        try:
            yield c
        finally:
            c.close()
            cluster.close()


def dashboard_of(c: Any) -> str:
    """The dashboard's address, or '' when the engine has none (bokeh not installed)."""
    import importlib.util

    if importlib.util.find_spec("bokeh") is None:  # optional (requirements-dashboard.txt)
        return ""
    return c.dashboard_link or ""


def run_jobs(func: Callable[..., R], jobs: Sequence[tuple], *, workers: int = 2,
             scheduler: str | None = None, keys: Sequence[str] | None = None,
             on_result: Callable[[int, R], None] | None = None,
             on_done: Callable[[R, int, int], None] | None = None,
             on_start: Callable[[str], None] | None = None,
             warm: Callable[[], object] | None = None,
             cost: Sequence[float] | None = None) -> list[R]:
    """``func(*job)`` for every job on Dask (see the module docstring).

    ``on_result(index, result)`` is called in the driver as each run finishes
    (finishing order), ``on_done(result, finished, total)`` likewise (for progress);
    ``on_start(dashboard)`` once the engine is up and ``warm()`` (imports, compiled
    kernels: a worker's one-time cost, not a run's) has run on every worker. Returns the
    results in the jobs' order. ``keys``: the engine's task names (unique). ``cost``:
    each job's expected run time (any unit): the longest are submitted first, so the
    last runs are short and no worker idles long at the end.
    """
    from dask.distributed import as_completed

    results: dict[int, R] = {}
    if not jobs:
        return []
    with client(workers, scheduler) as c:
        if warm is not None:
            c.run(warm)
        if on_start is not None:
            on_start(dashboard_of(c))
        order = sorted(range(len(jobs)), key=lambda i: -cost[i]) if cost is not None \
            else range(len(jobs))  # stable: equal costs keep the jobs' order
        futures = [c.submit(func, *jobs[i], key=keys[i] if keys else None, pure=False)
                   for i in order]
        index = {f.key: i for i, f in zip(order, futures, strict=True)}
        for fut in as_completed(futures):
            i = index[fut.key]
            results[i] = fut.result()
            fut.release()  # the result is ours now; the worker may free it
            if on_result is not None:
                on_result(i, results[i])
            if on_done is not None:
                on_done(results[i], len(results), len(jobs))
    return [results[i] for i in range(len(jobs))]
