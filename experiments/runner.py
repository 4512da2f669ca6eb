"""Running an experiment's solves: a local process pool (or one process), a progress line with
the count and an ETA, every finished solve stored at once, ``resume`` skipping what is stored."""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TextIO

from .store import ResultStore
from .tasks import Task, run_task


def _progress(done: int, total: int, t0: float, out: TextIO) -> None:
    el = time.perf_counter() - t0
    eta = "-" if done == 0 else f"{el / done * (total - done):.0f} s"
    out.write(f"\r  {done}/{total} solves, {el:.0f} s, ETA {eta}   ")
    out.flush()


def run_tasks(tasks: Sequence[Task], store: ResultStore, *, jobs: int = 1,
              resume: bool = False, progress: TextIO | None = sys.stderr,
              solve: Callable[[Task], dict[str, Any]] = run_task,
              scheduler: str | Any | None = None) -> int:
    """Run ``tasks`` and store each row as it finishes; returns the number run now.

    Parameters
    ----------
    jobs
        Processes (1: in this process, in task order); ignored with ``scheduler``. With more
        than one, or a scheduler, the column generation solves run without their concurrent
        integer master (:attr:`Task.concurrent`).
    scheduler
        A Dask distributed scheduler (its address, e.g. ``tcp://host:8786``, or a
        ``distributed.Client``/``LocalCluster``): the solves go to its workers (the optional
        extra ``dask``).
    resume
        Skip tasks whose key is stored already.
    solve
        The function that runs one task (a module-level function for ``jobs > 1``).
    """
    todo = [t for t in tasks if not resume or t.key() not in store.done()]
    if scheduler is not None or jobs > 1:
        # solves side by side use the cores already: no second process per column generation
        todo = [dataclasses.replace(t, concurrent=False) for t in todo]
    t0 = time.perf_counter()
    n = 0
    if progress is not None:
        _progress(0, len(todo), t0, progress)
    if scheduler is not None:
        n = _run_dask(todo, store, scheduler, solve, progress, t0)
    elif jobs <= 1:
        for t in todo:
            store.append(solve(t))
            n += 1
            if progress is not None:
                _progress(n, len(todo), t0, progress)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            pending: set[Future[dict[str, Any]]] = {pool.submit(solve, t) for t in todo}
            try:
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in finished:
                        store.append(f.result())
                        n += 1
                        if progress is not None:
                            _progress(n, len(todo), t0, progress)
            except BaseException:
                for f in pending:
                    f.cancel()
                raise
    if progress is not None:
        progress.write("\n")
    return n


def _run_dask(todo: Sequence[Task], store: ResultStore, scheduler: Any,
              solve: Callable[[Task], dict[str, Any]], progress: TextIO | None,
              t0: float) -> int:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise RuntimeError("--scheduler needs Dask: pip install 'uavdecomp[dask]'") from None
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    n = 0
    try:
        futures = client.map(solve, list(todo), pure=False)
        try:
            for f in as_completed(futures):
                store.append(f.result())
                n += 1
                if progress is not None:
                    _progress(n, len(todo), t0, progress)
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()
    return n
