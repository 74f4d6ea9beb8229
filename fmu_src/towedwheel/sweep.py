"""Parameter sweeps on dask.distributed, with a progress bar and a resumable cache.

``run_tasks(tasks, ...)`` runs independent tasks ``(key, function, kwargs)``:

- on a ``LocalCluster`` of ``workers`` single-threaded worker processes on loopback by
  default, on a running cluster given by ``scheduler`` ("tcp://host:port"), or in this
  process with ``serial=True``;
- each result (a JSON-able dict) is written to ``cache_dir/<key>.json`` as soon as it
  arrives, and a later call with the same cache skips the keys already there, so an
  interrupted sweep resumes where it stopped;
- a tqdm progress bar counts finished tasks.

Functions must be importable module-level functions (dask pickles them by reference).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

from .errors import SchedulerError
from .params import ParameterError

__all__ = ["SweepOptions", "run_tasks", "task_key", "code_version", "dask_mapper"]


@dataclass(frozen=True)
class SweepOptions:
    workers: int = 2
    scheduler: str | None = None
    serial: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.workers, int) and 1 <= self.workers <= 256):
            raise ParameterError(f"option 'workers' = {self.workers!r} is out of range: "
                                 f"workers must be an integer in [1, 256]")
        if self.scheduler is not None:
            # an address dask can dial ('garbage' was a ValueError traceback, '' ran a
            # LocalCluster silently); with serial, which of the two was meant is unknown
            if not (isinstance(self.scheduler, str) and _ADDRESS.match(self.scheduler)):
                raise ParameterError(f"option 'scheduler' = {self.scheduler!r} is not "
                                     f"valid: the address of a running Dask scheduler, "
                                     f"[tcp://]HOST:PORT (PORT in [1, 65535])")
            if self.serial:
                raise ParameterError(f"option 'scheduler' = {self.scheduler!r} and "
                                     f"'serial': give one of them (serial runs in this "
                                     f"process)")


#: a Dask scheduler's address: [PROTOCOL://]HOST:PORT
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ws|wss|ucx)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)"
                      r":(?:[1-9][0-9]{0,3}|[1-5][0-9]{4}|6[0-4][0-9]{3}|65[0-4][0-9]{2}"
                      r"|655[0-2][0-9]|6553[0-5])$")

#: how long a client waits for the scheduler of ``--scheduler`` to answer, s
CONNECT_TIMEOUT_S = 10.0


def _client(address: str) -> Any:
    """A dask Client of the running scheduler at ``address``; a SchedulerError (one
    line, exit 1) when none answers in CONNECT_TIMEOUT_S (it was an OSError traceback
    after 30 s)."""
    from dask.distributed import Client
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"no Dask scheduler answered at --scheduler {address} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else 'no answer'})"
                             ) from None


_CODE_VERSION: list[str] = []


def code_version() -> str:
    """The package version and a hash of its Python sources and compiled libraries.

    Part of every cache key (``task_key``): a result cached by other code is never
    reused, so a sweep re-run after a code change recomputes instead of mixing old and
    new numbers.
    """
    if not _CODE_VERSION:
        from . import __version__
        root = Path(__file__).resolve().parent
        h = hashlib.sha1(__version__.encode())
        files = [f for f in root.rglob("*") if f.suffix in (".py", ".so", ".dll", ".dylib")
                 and "__pycache__" not in f.parts]
        for f in sorted(files):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
        _CODE_VERSION.append(f"{__version__}+{h.hexdigest()[:12]}")
    return _CODE_VERSION[0]


def task_key(prefix: str, **kw: Any) -> str:
    """A stable file-name key for a task from its arguments and ``code_version()``.

    Callers whose tasks run an FMU pass its GUID among ``kw`` (a rebuilt FMU is other
    code too)."""
    blob = json.dumps(dict(kw, _code=code_version()), sort_keys=True, default=str).encode()
    return f"{prefix}-{hashlib.sha1(blob).hexdigest()[:12]}"


def _load(cache: Path | None, key: str) -> Any:
    if cache is None:
        return None
    f = cache / f"{key}.json"
    if f.exists():
        try:
            return json.loads(f.read_text())
        except json.JSONDecodeError:
            return None
    return None


def _store(cache: Path | None, key: str, value: Any) -> None:
    if cache is None:
        return
    cache.mkdir(parents=True, exist_ok=True)
    tmp = cache / f".{key}.json.tmp"
    tmp.write_text(json.dumps(value))
    os.replace(tmp, cache / f"{key}.json")


def _worker_setup() -> None:  # pragma: no cover - runs in workers
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


def run_tasks(tasks: Iterable[tuple[str, Callable[..., Any], dict[str, Any]]], *,
              cache_dir: str | Path | None = None,
              options: SweepOptions | None = None, desc: str = "sweep") -> dict[str, Any]:
    """Run the tasks, return {key: result}; cached results are reused (resume)."""
    from tqdm.auto import tqdm

    opts = options or SweepOptions()
    cache = Path(cache_dir) if cache_dir is not None else None
    tasks = list(tasks)
    keys = [k for k, _, _ in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("task keys must be unique")
    results: dict[str, Any] = {}
    todo = []
    for key, fn, kw in tasks:
        got = _load(cache, key)
        if got is not None:
            results[key] = got
        else:
            todo.append((key, fn, kw))
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=desc,
               disable=not opts.progress, leave=False)
    try:
        if opts.serial or not todo:
            for key, fn, kw in todo:
                results[key] = fn(**kw)
                _store(cache, key, results[key])
                bar.update(1)
            return results
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = None
        if opts.scheduler:
            client = _client(opts.scheduler)
        else:
            cluster = LocalCluster(n_workers=opts.workers, threads_per_worker=1,
                                   processes=True, host="127.0.0.1", dashboard_address=None,
                                   silence_logs=40)
            client = Client(cluster)
        try:
            client.run(_worker_setup)
            futs = {client.submit(fn, **kw, key=key, pure=False): key for key, fn, kw in todo}
            for fut in as_completed(futs):
                key = futs[fut]
                results[key] = fut.result()
                _store(cache, key, results[key])
                bar.update(1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return results
    finally:
        bar.close()


def _apply_chunk(fn: Callable[[Any], Any], items: list[Any]) -> list[Any]:
    return [fn(x) for x in items]


class dask_mapper:
    """``with dask_mapper(options) as m: m(fn, items)``: a map over a Dask cluster.

    Items are sent in chunks (a few per worker) to keep the scheduler overhead small;
    results come back in order. ``serial=True`` gives the builtin map.
    """

    def __init__(self, options: SweepOptions | None = None, desc: str = "grid") -> None:
        self.opts = options or SweepOptions()
        self.desc = desc
        self.client: Any = None        # dask.distributed.Client
        self.cluster: Any = None       # dask.distributed.LocalCluster

    def __enter__(self) -> Callable[..., Any]:
        if self.opts.serial:
            return map
        from dask.distributed import Client, LocalCluster

        if self.opts.scheduler:
            self.client = _client(self.opts.scheduler)
        else:
            self.cluster = LocalCluster(n_workers=self.opts.workers, threads_per_worker=1,
                                        processes=True, host="127.0.0.1",
                                        dashboard_address=None, silence_logs=40)
            self.client = Client(self.cluster)
        self.client.run(_worker_setup)
        return self.map

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        from dask.distributed import as_completed
        from tqdm.auto import tqdm

        items = list(items)
        nw = max(1, len(self.client.scheduler_info().get("workers", {})) or self.opts.workers)
        size = max(1, len(items) // (8 * nw))
        chunks = [items[i:i + size] for i in range(0, len(items), size)]
        futs = [self.client.submit(_apply_chunk, fn, c, pure=False) for c in chunks]
        with tqdm(total=len(items), desc=self.desc, disable=not self.opts.progress,
                  leave=False) as bar:
            for f in as_completed(futs):
                bar.update(len(chunks[futs.index(f)]))
        out: list[Any] = []
        for f in futs:
            out.extend(f.result())
        return out

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
