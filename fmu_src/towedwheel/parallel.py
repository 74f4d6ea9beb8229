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

__all__ = ["process_mapper", "MAX_WORKERS"]

#: the most worker processes of a grid (the Dask sweeps' SweepOptions has the same
#: bound); a fork pool starts them all at once
MAX_WORKERS = 256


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
    """``with process_mapper(n) as m: m(fn, items)``; n = 1 (or None) gives the builtin
    map; n an integer in [1, MAX_WORKERS], else a ParameterError (0 or -5 once ran in
    this process silently, 10**5 would have forked that many)."""
    from .errors import ParameterError
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_WORKERS):
        raise ParameterError(f"option 'workers' = {workers!r} is out of range: workers "
                             f"must be an integer in [1, {MAX_WORKERS}]")
    if not workers or workers <= 1:
        yield map
        return
    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as ex:
        def m(fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
            items = list(items)
            chunk = max(1, len(items) // (8 * workers))
            return ex.map(fn, items, chunksize=chunk)
        yield m
