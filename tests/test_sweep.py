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


@pytest.mark.parametrize("address", ["garbage", "", "tcp://h:x", "tcp://h:0", "h:65536",
                                     "tcp://h:8786/x", 8786])
def test_a_scheduler_address_that_cannot_be_dialled_is_refused(address):
    """probe20d: 'garbage' was a ValueError traceback from dask ('missing port number'),
    '' ran a LocalCluster silently; a [PROTOCOL://]HOST:PORT is kept."""
    with pytest.raises(ParameterError, match="option 'scheduler' = .*HOST:PORT"):
        SweepOptions(scheduler=address)
    for ok in ("tcp://127.0.0.1:8786", "localhost:8786", "tcp://[::1]:8786"):
        assert SweepOptions(scheduler=ok).scheduler == ok


def test_a_scheduler_with_serial_is_refused():
    """probe20d: --scheduler ADDRESS --serial ran serially and ignored the address."""
    with pytest.raises(ParameterError, match="'scheduler' .* and 'serial': give one"):
        SweepOptions(scheduler="127.0.0.1:8786", serial=True)


def test_a_scheduler_that_does_not_answer_is_one_line_exit_1(tmp_path, monkeypatch, capsys):
    """probe20d: a scheduler address nobody listens on was an OSError traceback after
    30 s; now a SchedulerError, one line and exit 1 from the CLI, after
    CONNECT_TIMEOUT_S (1 s here)."""
    from towedwheel import sweep
    from towedwheel.cli import main
    from towedwheel.errors import SchedulerError
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT_S", 1.0)
    opts = SweepOptions(scheduler="tcp://127.0.0.1:1", progress=False)
    with pytest.raises(SchedulerError, match=r"no Dask scheduler answered at --scheduler "
                                             r"tcp://127.0.0.1:1 within 1 s"):
        run_tasks([("a", square, {"x": 2})], options=opts)
    with pytest.raises(SchedulerError):
        with dask_mapper(opts):
            pass
    rc = main(["fold-curve", "--params", "table2_rig", "--parameter", "l", "--from", "0.2",
               "--to", "0.3", "--points", "2", "--out", str(tmp_path / "o"),
               "--scheduler", "tcp://127.0.0.1:1", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1, err
    assert err[0].startswith("towedwheel: sweep error: no Dask scheduler answered")


def test_process_mapper_refuses_workers_out_of_range():
    """probe20d: process_mapper(0) and (-5) ran in this process silently; 10**5 would
    have forked that many processes at once."""
    from towedwheel.parallel import MAX_WORKERS, process_mapper
    for bad in (0, -5, MAX_WORKERS + 1, 2.0, True):
        with pytest.raises(ParameterError, match="option 'workers' = .* \\[1, 256\\]"):
            with process_mapper(bad):
                pass
    with process_mapper(1) as m:
        assert list(m(abs, [-1])) == [1]
