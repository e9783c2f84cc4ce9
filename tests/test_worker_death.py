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
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from vfdrake.experiments import executors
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


@pytest.fixture(autouse=True)
def no_worker_left():
    """Asserts that the test leaves no child process of its own (earlier tests' may stay)."""
    before = set(_children())
    yield
    assert set(_children()) <= before


def _run(calls, workers=2, lines=None):
    deaths = WorkerDeaths(names=NAMES, say=(lines if lines is not None else []).append)
    results = {}
    with WorkerPool(workers) as pool:
        for index, future in as_finished(pool, square, calls, deaths=deaths):
            error = future.exception()
            results[index] = error if error is not None else future.result()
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


# --- the commands, run as real processes (each in its own session, looked up in /proc) ---

REPO = pathlib.Path(__file__).resolve().parents[1]
SMOKE = REPO / "models" / "sweeps" / "smoke.yaml"
REFERENCE = "translational_none_seed0"
"""The trial killed once in reproduce, sensitivity and hypotheses (--quick, 1 seed): the same
scenario in each, so that one undisturbed run of it, in this process, is their reference."""
REASON = "WorkerDied: worker process died: signal 9"
COMMAND_TIMEOUT_S = 240.0


def _session_alive(session):
    """The live processes (not zombies) of ``session``."""
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError):
            state, _ppid, _pgrp, sid = stat.read_text().rpartition(")")[2].split()[:4]
            if int(sid) == session and state not in ("Z", "X"):
                found.append(int(stat.parent.name))
    return found


def run_command(tmp_path, argv, kill_spec):
    """Runs ``vfdrake ARGV`` with the test hook killing ``kill_spec``'s trials; returns
    (exit code, stderr lines); asserts that nothing of the run outlives it."""
    (tmp_path / "kills").mkdir()
    env = {**os.environ, TEST_KILL_ENV: kill_spec, TEST_KILL_DIR_ENV: str(tmp_path / "kills"),
           "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [
               os.environ.get("PYTHONPATH")])])}
    process = subprocess.Popen([sys.executable, "-m", "vfdrake.cli", *argv], cwd=tmp_path,
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    try:
        _, stderr = process.communicate(timeout=COMMAND_TIMEOUT_S)
        deadline = time.monotonic() + 2.0
        while _session_alive(process.pid) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not _session_alive(process.pid), "a process of the run outlived it"
    finally:
        for pid in _session_alive(process.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        if process.poll() is None:
            process.kill()
            process.wait()
    lines = [line for part in stderr.split("\r") for line in part.splitlines()
             if line.startswith("vfdrake")]
    assert "Traceback" not in stderr
    return process.returncode, lines


def as_saved(metrics):
    """``metrics`` as results files hold them: a non-finite number as None."""
    return {key: None if isinstance(value, float) and not math.isfinite(value) else value
            for key, value in metrics.items()}


def death_lines(lines):
    return [line for line in lines if line.startswith("vfdrake: the worker process running")]


@pytest.fixture(scope="module")
def reference():
    """The undisturbed metrics of REFERENCE (--quick, seed 0), simulated here."""
    from vfdrake.experiments import runner
    from vfdrake.experiments.protocols import seeded_trials

    trial = next(t for t in seeded_trials(quick=True, seeds=1) if t.scenario.name == REFERENCE)
    return runner.simulate(trial.scenario).metrics


@pytest.mark.slow
def test_reproduce_survives_killed_workers(tmp_path, reference):
    twice = "kd_sweep_kd1_seed0"
    code, lines = run_command(
        tmp_path, ["reproduce", "--quick", "--seeds", "1", "--no-replay", "--workers", "2",
                   "--out", "out"], f"{REFERENCE}=1,{twice}=2")
    assert code == 1  # the failed trials' code
    assert lines[-1].startswith(f"vfdrake reproduce: error: 1 of 16 trials failed (first: "
                                f"{twice}: {REASON})")
    deaths = death_lines(lines)
    assert len(deaths) == 3  # in the order the trials start: the k_d sweep's first
    assert sum(f"trial {REFERENCE} died (signal 9, SIGKILL)" in line for line in deaths) == 1
    assert f"{twice} failed (its worker died 2 times)" in deaths[1]
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    meta = saved["meta"]
    assert meta["failed"] == {twice: REASON}
    assert meta["worker_deaths"]["failed"] == {twice: "worker process died: signal 9"}
    assert meta["worker_deaths"]["retried"][REFERENCE][0] == "its worker process died: signal 9"
    assert meta["not_finished"] == [] and meta["not_started"] == []
    per_seed = saved["translational"]["none"]["per_seed"]
    assert {key: per_seed[key][0] for key in reference if key in per_seed} == as_saved(
        {key: reference[key] for key in reference if key in per_seed})
    assert [row["k_d"] for row in saved["kd_sweep"] if row["n_seeds"]] == [0.0, 0.5, 0.9]


@pytest.mark.slow
def test_sweep_survives_killed_workers(tmp_path):
    from vfdrake.experiments import sweep

    once, twice = "compensation=autonomous seed=0", "compensation=none seed=1"
    code, lines = run_command(tmp_path, ["sweep", str(SMOKE), "--workers", "2", "--out", "out"],
                              f"{once}=1,{twice}=2")
    assert code == 1
    assert lines[-1].startswith(f"vfdrake sweep: error: 1 of 4 variants failed (first: "
                                f"{twice}: {REASON})")
    assert len(death_lines(lines)) == 3
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    rows = {row["variant"]: row for row in saved["rows"]}
    assert rows[twice]["status"] == "failed" and rows[twice]["error"] == REASON
    assert [rows[name]["status"] for name in rows if name != twice] == ["ok"] * 3
    assert saved["worker_deaths"]["failed"] == {twice: "worker process died: signal 9"}
    assert once in saved["worker_deaths"]["retried"]
    config = sweep.load_sweep(SMOKE)
    variant = next(v for v in sweep.prepare_variants(config) if v.name == once)
    undisturbed = sweep.run_variant(config.trial, variant.scenario)["metrics"]
    assert {key: rows[once][key] for key in undisturbed} == as_saved(undisturbed)


@pytest.mark.slow
def test_sensitivity_survives_killed_workers(tmp_path, reference):
    twice = "rotational_none_seed0_pivot_point_high"
    code, lines = run_command(
        tmp_path, ["sensitivity", "--quick", "--seeds", "1", "--only", "pivot_point",
                   "--workers", "2", "--out", "out"], f"{REFERENCE}=1,{twice}=2")
    assert code == 1
    assert lines[-1].startswith("vfdrake sensitivity: error: 1 of 16 trials failed (first: "
                                f"('{twice}', '{REASON}'))")
    assert len(death_lines(lines)) == 3
    report = json.loads((tmp_path / "out" / "sensitivity.json").read_text())
    assert report["meta"]["failed"] == {twice: REASON}
    assert REFERENCE in report["meta"]["worker_deaths"]["retried"]
    tables = report["variants"]["nominal"]["tables"]
    assert tables["translational none mean_position_error_mm"] == reference[
        "mean_position_error_mm"]


@pytest.mark.slow
def test_hypotheses_survive_a_killed_worker(tmp_path, reference, monkeypatch, capsys, kill):
    """In this process, under the first hypothesis only (its trials are REFERENCE's
    scenarios, renamed): the workers are forked from here."""
    from vfdrake.cli import main
    from vfdrake.experiments import hypotheses

    monkeypatch.setattr(hypotheses, "HYPOTHESES", hypotheses.HYPOTHESES[:1])
    killed = f"{REFERENCE}_a_servo_leak"
    kill(f"{killed}=1")
    code = main(["hypotheses", "--quick", "--seeds", "1", "--workers", "2",
                 "--out", str(tmp_path / "out")])
    assert code in (0, 3)  # 3: some trial ended latched, as undisturbed
    lines = death_lines(capsys.readouterr().err.replace("\r", "\n").splitlines())
    assert len(lines) == 1 and f"trial {killed} died (signal 9, SIGKILL)" in lines[0]
    report = json.loads((tmp_path / "out" / "hypotheses.json").read_text())
    assert report["meta"]["worker_deaths"]["retried"][killed] == [
        "its worker process died: signal 9"]
    figures = report["hypotheses"][0]["figures"]
    assert figures["translational none mean_position_error_mm"] == reference[
        "mean_position_error_mm"]


# --- what the command line makes of errors on executor paths (in this process) ---

@pytest.mark.parametrize("argv", [["sweep", str(SMOKE)], ["reproduce", "--quick"]])
def test_an_unreachable_scheduler_is_one_line_and_leaves_no_out_folder(tmp_path, capsys,
                                                                       monkeypatch, argv):
    pytest.importorskip("distributed")
    from vfdrake.cli import main

    monkeypatch.setattr(executors, "DASK_CONNECT_TIMEOUT_S", 0.5)
    out = tmp_path / "out"
    assert main([*argv, "--dask", "tcp://127.0.0.1:1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"vfdrake {argv[0]}: error: --dask: cannot reach the scheduler at "
                          "tcp://127.0.0.1:1: ") and err.count("\n") == 1
    assert not out.exists()


def test_an_interrupted_run_that_wrote_nothing_leaves_no_out_folder(tmp_path, capsys,
                                                                    monkeypatch):
    from vfdrake.cli import main
    from vfdrake.experiments import runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "simulate", interrupted)
    scenario = str(REPO / "models" / "scenarios" / "translational.yaml")
    assert main(["run", scenario, "--out", str(tmp_path / "new" / "out")]) == 130
    assert not (tmp_path / "new" / "out").exists() and (tmp_path / "new").exists()
    (tmp_path / "kept").mkdir()  # a folder that was there before is left alone
    assert main(["run", scenario, "--out", str(tmp_path / "kept")]) == 130
    assert (tmp_path / "kept").is_dir()
    assert capsys.readouterr().err.strip().splitlines()[-1] == "vfdrake run: interrupted"


def test_an_internal_error_is_one_line_naming_the_log_of_its_traceback(tmp_path, capsys,
                                                                       monkeypatch):
    from vfdrake.cli import main
    from vfdrake.experiments import sweep

    def broken(*args, **kwargs):
        raise RuntimeError("an executor bug")

    monkeypatch.setattr(sweep, "run_sweep", broken)
    out = tmp_path / "out"
    assert main(["sweep", str(SMOKE), "--workers", "1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        "vfdrake sweep: internal error: RuntimeError: an executor bug; the traceback is in ")
    log = pathlib.Path(err.strip().rpartition(" ")[2])
    try:
        assert "Traceback" in log.read_text() and "an executor bug" in log.read_text()
    finally:
        log.unlink()
    assert not out.exists()
