"""Map-like executors for parameter grids (one BLAS thread per worker process).

On a 2-core machine BLAS threads inside each process fight each other; the grids here
are many small independent evaluations, so processes with one thread each are faster.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["process_mapper"]


def _init_worker() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    try:
        from threadpoolctl import threadpool_limits
        threadpool_limits(1)
    except Exception:  # pragma: no cover - threadpoolctl is optional
        pass


@contextmanager
def process_mapper(workers: int | None) -> Iterator[Callable[..., Iterator[Any]]]:
    """``with process_mapper(n) as m: m(fn, items)``; n <= 1 gives the builtin map."""
    if not workers or workers <= 1:
        yield map
        return
    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as ex:
        def m(fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
            items = list(items)
            chunk = max(1, len(items) // (8 * workers))
            return ex.map(fn, items, chunksize=chunk)
        yield m
