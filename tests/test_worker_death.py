"""A worker process that dies does not end the run (``executors.as_finished`` on a
``WorkerPool``): the pool is rebuilt, the calls it broke run again once, a call whose worker
dies twice fails with "worker process died: signal 9", and each death is one stderr line.

The workers are killed by the executors' test hook (``$VFDRAKE_TEST_KILL_TRIAL``: the worker
that starts the named call sends itself SIGKILL, the given number of times), or, for a
collateral trial, by SIGKILL sent from here to the worker found in /proc. The commands' tests
(slow) run each trial-running command with one trial killed once and one killed twice and
compare the retried trial's metrics with an undisturbed run's.
"""

import concurrent.futures
import contextlib
import os
import pathlib
import signal
import time

import pytest

from vfdrake.experiments.executors import (
    TEST_KILL_DIR_ENV,
    TEST_KILL_ENV,
    WorkerDeaths,
    WorkerDied,
    WorkerPool,
    as_finished,
)

pytestmark = pytest.mark.skipif(not pathlib.Path("/proc/self/stat").exists(),
                                reason="looks up worker processes in /proc")

NAMES = ["a", "b", "c", "d", "e"]


def square(x):
    return x * x


def _children(pid=None):
    """The pids of the live (not zombie) children of ``pid`` (this process by default)."""
    pid = os.getpid() if pid is None else pid
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError):
            state, ppid = stat.read_text().rpartition(")")[2].split()[:2]
            if int(ppid) == pid and state not in ("Z", "X"):
                found.append(int(stat.parent.name))
    return found


@pytest.fixture
def kill(monkeypatch, tmp_path):
    """Sets the test hook: ``kill("b=1,c=2")``."""
    def set_spec(spec):
        monkeypatch.setenv(TEST_KILL_ENV, spec)
        monkeypatch.setenv(TEST_KILL_DIR_ENV, str(tmp_path))
    return set_spec


def _run(calls, workers=2, lines=None):
    deaths = WorkerDeaths(names=NAMES, say=(lines if lines is not None else []).append)
    results = {}
    with WorkerPool(workers) as pool:
        for index, future in as_finished(pool, square, calls, deaths=deaths):
            error = future.exception()
            results[index] = error if error is not None else future.result()
    assert not _children()  # no worker left behind
    return results, deaths


def test_undisturbed_run_has_no_deaths():
    results, deaths = _run([(i,) for i in range(5)])
    assert results == {i: i * i for i in range(5)}
    assert deaths.record() == {"retried": {}, "failed": {}}


def test_a_trial_killed_once_is_run_again_and_the_others_kept(kill):
    kill("b=1")
    lines = []
    results, deaths = _run([(i,) for i in range(5)], lines=lines)
    assert results == {i: i * i for i in range(5)}
    assert deaths.retried["b"] == ["its worker process died: signal 9"]
    assert deaths.failed == {} and deaths.deaths == {1: 1}
    assert len(lines) == 1 and lines[0].startswith(
        "vfdrake: the worker process running trial b died (signal 9, SIGKILL); running b")
    # whatever else was in flight on the broken pool ran again without counting a death
    assert all(why == ["in flight when the worker process running b died"]
               for name, why in deaths.retried.items() if name != "b")


def test_a_trial_killed_twice_fails_with_the_signal_and_the_others_are_kept(kill):
    kill("c=2")
    lines = []
    results, deaths = _run([(i,) for i in range(5)], lines=lines)
    assert isinstance(results[2], WorkerDied)
    assert str(results[2]) == "worker process died: signal 9" and results[2].exitcode == -9
    assert {i: r for i, r in results.items() if i != 2} == {0: 0, 1: 1, 3: 9, 4: 16}
    assert deaths.failed == {"c": "worker process died: signal 9"}
    assert deaths.retried["c"] == ["its worker process died: signal 9"]
    assert len(lines) == 2 and "c failed (its worker died 2 times)" in lines[1]


def test_one_worker_killed_twice_in_a_row_with_a_single_worker(kill):
    kill("a=2,d=1")
    results, deaths = _run([(i,) for i in range(5)], workers=1)
    assert isinstance(results[0], WorkerDied)
    assert {i: r for i, r in results.items() if i} == {1: 1, 2: 4, 3: 9, 4: 16}
    assert deaths.deaths == {0: 2, 3: 1}
    assert deaths.record()["retried"] == {"a": ["its worker process died: signal 9"],
                                          "d": ["its worker process died: signal 9"]}


def test_the_collateral_trial_of_a_death_does_not_count_it(tmp_path):
    """Calls 0 and 1 sleep on their workers; call 1's worker is killed from here, twice
    (each time once both run): 1 fails, and 0, broken with it both times, runs again both
    times, counting no death."""
    lines = []
    deaths = WorkerDeaths(names=NAMES, say=lines.append)
    results = {}
    with WorkerPool(2) as pool, concurrent.futures.ThreadPoolExecutor(1) as thread:
        killer = thread.submit(_kill_the_worker_of_call_1, tmp_path, 2)
        for index, future in as_finished(pool, _sleep, [(0, str(tmp_path), 2.0),
                                                        (1, str(tmp_path), 60.0)],
                                         deaths=deaths):
            error = future.exception()
            results[index] = error if error is not None else future.result()
        killer.result(timeout=30)
    assert results[0] == 0 and isinstance(results[1], WorkerDied)
    assert deaths.deaths == {1: 2}
    assert deaths.retried == {"a": ["in flight when the worker process running b died"] * 2,
                              "b": ["its worker process died: signal 9"]}
    assert deaths.failed == {"b": "worker process died: signal 9"}
    assert not _children()


def _sleep(x, marker_dir, sleep_s):
    """Writes ``pid_<x>_<its worker's pid>`` and sleeps ``sleep_s``."""
    pathlib.Path(marker_dir, f"pid_{x}_{os.getpid()}").touch()
    time.sleep(sleep_s)
    return x * x


def _kill_the_worker_of_call_1(marker_dir, times):
    """SIGKILLs the worker running call 1, ``times`` times, each once calls 0 and 1 have
    both started as often as call 1's worker was killed, plus one."""
    def pids(x):
        return [int(p.name.split("_")[2]) for p in pathlib.Path(marker_dir).glob(f"pid_{x}_*")]

    killed = []
    for round_ in range(1, times + 1):
        deadline = time.monotonic() + 20
        while len(pids(0)) < round_ or len(pids(1)) < round_:
            assert time.monotonic() < deadline, "the calls did not start"
            time.sleep(0.02)
        pid = (set(pids(1)) - set(killed)).pop()
        killed.append(pid)
        os.kill(pid, signal.SIGKILL)
