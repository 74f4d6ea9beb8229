"""Sweep machinery: Dask LocalCluster map, task cache and resume, options validation."""

import json

import pytest

from towedwheel.linear.charts import _count_one
from towedwheel.params import ParameterError
from towedwheel.sweep import SweepOptions, dask_mapper, run_tasks, task_key


def square(x):
    return {"x": x, "y": x * x}


def test_dask_mapper_matches_builtin_map():
    pts = [(0.3, 5.0, 2.0, 0.01, 0.0), (0.6, 5.0, 2.0, 0.01, 0.0), (0.16, 20.0, 0.0, 0.0, 0.0)]
    with dask_mapper(SweepOptions(workers=2, progress=False)) as m:
        got = list(m(_count_one, pts * 3))
    assert got == [_count_one(p) for p in pts] * 3 and got[0] == 2


def test_run_tasks_cache_and_resume(tmp_path):
    tasks = [(task_key("sq", x=x), square, {"x": x}) for x in range(5)]
    r1 = run_tasks(tasks, cache_dir=tmp_path, options=SweepOptions(serial=True, progress=False))
    assert [r1[k]["y"] for k, _, _ in tasks] == [0, 1, 4, 9, 16]
    # poison one cached result: a resumed run must reuse the cache, not recompute
    k0 = tasks[0][0]
    (tmp_path / f"{k0}.json").write_text(json.dumps({"x": 0, "y": -1}))
    (tmp_path / f"{tasks[1][0]}.json").unlink()          # as if interrupted here
    r2 = run_tasks(tasks, cache_dir=tmp_path, options=SweepOptions(serial=True, progress=False))
    assert r2[k0]["y"] == -1 and r2[tasks[1][0]]["y"] == 1


def test_task_keys_stable_and_distinct():
    assert task_key("a", v=0.5, h=1e-3) == task_key("a", h=1e-3, v=0.5)
    assert task_key("a", v=0.5) != task_key("a", v=0.6)


def test_options_validated():
    with pytest.raises(ParameterError, match="'workers'"):
        SweepOptions(workers=0)


def test_a_result_cached_by_other_code_is_recomputed(tmp_path, monkeypatch):
    """The cache key holds the code version (sweep.code_version): a sweep re-run after a
    code change recomputes instead of reusing the old code's numbers.  Here the code
    version is set to two values in turn; the same task gets two keys, and a result
    cached under the old key (poisoned, y = -1) is not what the new run returns."""
    from towedwheel import sweep
    opts = SweepOptions(serial=True, progress=False)
    monkeypatch.setattr(sweep, "_CODE_VERSION", ["0.0+old"])
    k_old = task_key("sq", x=3)
    run_tasks([(k_old, square, {"x": 3})], cache_dir=tmp_path, options=opts)
    (tmp_path / f"{k_old}.json").write_text(json.dumps({"x": 3, "y": -1}))
    monkeypatch.setattr(sweep, "_CODE_VERSION", ["0.0+new"])
    k_new = task_key("sq", x=3)
    assert k_new != k_old
    assert run_tasks([(k_new, square, {"x": 3})], cache_dir=tmp_path,
                     options=opts)[k_new]["y"] == 9
