"""Interrupting ``vfdrake sweep`` and ``vfdrake reproduce`` run as real processes: Ctrl-C
(SIGINT to the process group, as a terminal sends it) exits 130, SIGTERM 143, a second
Ctrl-C exits at once; the finished rows are kept in a valid results.json (the others listed
as interrupted or not started), and no process of the run outlives it, even when the parent
is killed with SIGKILL.

The sweeps run ``tests/slow_trials.py`` in two worker processes: seeds 0 and 1 finish at
once, the others sleep for a minute, so an interrupt finds two variants running and two not
started. Each run gets its own session (``start_new_session``), whose processes are then
looked up in /proc. Every wait polls for a condition, with generous timeouts.
"""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from vfdrake.experiments.executors import ORPHAN_POLL_S, STOP_GRACE_S

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not pathlib.Path("/proc/self/stat").exists(),
                                 reason="looks up the run's processes in /proc")]

TESTS = pathlib.Path(__file__).resolve().parent
TIMEOUT_S = 20.0
"""Generous limit of every wait (the runs take a few seconds on a loaded 2-core machine)."""


def _wait_for(condition, what, timeout=TIMEOUT_S):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.02)


def _session_processes(session):
    """(pid, state) of the live processes of ``session`` (zombies are dead: left out)."""
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:  # exited meanwhile
            continue
        state, _ppid, _pgrp, sid = text.rpartition(")")[2].split()[:4]
        if int(sid) == session and state not in ("Z", "X"):
            found.append((int(stat.parent.name), state))
    return found


class Run:
    """A ``vfdrake`` command in its own session, stdout and stderr in files."""

    def __init__(self, tmp_path, argv, env=None):
        self.tmp_path = tmp_path
        self.stderr_path = tmp_path / "stderr.txt"
        environment = {**os.environ, **(env or {})}
        environment["PYTHONPATH"] = os.pathsep.join(
            [str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])])
        with open(tmp_path / "stdout.txt", "wb") as out, open(self.stderr_path, "wb") as err:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "vfdrake.cli", *argv], cwd=tmp_path, env=environment,
                stdout=out, stderr=err, start_new_session=True)
        self.pid = self.process.pid  # the session's id and its process group's

    def signal_group(self, number):
        os.killpg(self.pid, number)

    def wait(self, timeout=TIMEOUT_S):
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill_all()
            raise

    def stderr(self):
        return self.stderr_path.read_text()

    def kill_all(self):
        for pid, _ in _session_processes(self.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def assert_no_process_left(self, timeout=2.0):
        """Nothing of the run is alive (``timeout``: slack for the kernel to finish exits)."""
        try:
            _wait_for(lambda: not _session_processes(self.pid), "the run's processes to end",
                      timeout)
        finally:
            self.kill_all()


@pytest.fixture
def run_sweep(tmp_path):
    runs = []

    def start(env=None, seeds=(0, 1, 2, 3, 4, 5)):
        (tmp_path / "markers").mkdir()
        (tmp_path / "base.yaml").write_text("{}\n")
        (tmp_path / "sweep.yaml").write_text(
            f"scenario: base.yaml\nseeds: {list(seeds)}\ntrial: slow_trials:trial\n"
            "scenario_loader: slow_trials:load\nmetrics: [value]\n")
        run = Run(tmp_path, ["sweep", "sweep.yaml", "--out", "out", "--workers", "2"],
                  {"VFDRAKE_TEST_MARKERS": str(tmp_path / "markers"), **(env or {})})
        runs.append(run)
        _wait_for(lambda: all((tmp_path / "markers" / f"started_{seed}").exists()
                              for seed in (2, 3)), "the two slow variants to start")
        return run

    yield start
    for run in runs:  # whatever the test's outcome: leave nothing behind
        if run.process.poll() is None:
            run.process.kill()
            run.process.wait()
        run.kill_all()


def _statuses(tmp_path):
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    assert [row["value"] for row in saved["rows"][:2]] == [0.0, 1.0]  # the finished rows
    return [row["status"] for row in saved["rows"]]


INTERRUPTED = ["ok", "ok", "not_finished", "not_finished", "not_started", "not_started"]


def test_ctrl_c_exits_130_keeps_the_finished_rows_and_stops_the_workers(run_sweep, tmp_path):
    run = run_sweep()
    run.signal_group(signal.SIGINT)  # what the terminal does on Ctrl-C
    assert run.wait() == 130
    run.assert_no_process_left()
    assert run.stderr().strip().splitlines()[-1] == (
        "vfdrake sweep: interrupted; the variants that finished are in out/results.json")
    assert _statuses(tmp_path) == INTERRUPTED
    table = (tmp_path / "out" / "results.md").read_text()
    assert "2 of 6 variants were not started:" in table and "failed" not in table


def test_sigterm_behaves_like_ctrl_c_and_exits_143(run_sweep, tmp_path):
    run = run_sweep()
    os.kill(run.pid, signal.SIGTERM)  # to the parent alone: it must stop its workers
    assert run.wait() == 143
    run.assert_no_process_left()
    assert run.stderr().strip().splitlines()[-1] == (
        "vfdrake sweep: terminated (SIGTERM); the variants that finished are in "
        "out/results.json")
    assert _statuses(tmp_path) == INTERRUPTED


def test_a_second_ctrl_c_exits_at_once(run_sweep, tmp_path):
    """The workers ignore SIGTERM here, so that the first Ctrl-C's shutdown would wait
    STOP_GRACE_S for them before SIGKILL; the second Ctrl-C kills them and exits at once."""
    run = run_sweep(env={"VFDRAKE_TEST_IGNORE_SIGTERM": "1"})
    run.signal_group(signal.SIGINT)
    # the interrupted sweep saves its rows before it stops the workers
    _wait_for(lambda: (tmp_path / "out" / "results.json").exists(), "results.json")
    start = time.monotonic()
    run.signal_group(signal.SIGINT)
    assert run.wait() == 130
    assert time.monotonic() - start < STOP_GRACE_S
    run.assert_no_process_left()
    assert "vfdrake: SIGINT again: exiting at once" in run.stderr()
    assert _statuses(tmp_path) == INTERRUPTED


def test_one_ctrl_c_kills_workers_that_ignore_sigterm_after_the_grace_period(run_sweep,
                                                                              tmp_path):
    run = run_sweep(env={"VFDRAKE_TEST_IGNORE_SIGTERM": "1"})
    run.signal_group(signal.SIGINT)
    assert run.wait() == 130
    run.assert_no_process_left()
    assert _statuses(tmp_path) == INTERRUPTED


def test_the_workers_exit_when_their_parent_is_killed(run_sweep):
    run = run_sweep()
    os.kill(run.pid, signal.SIGKILL)  # no handler runs: the workers' parent check acts
    assert run.wait() == -signal.SIGKILL
    run.assert_no_process_left(timeout=10 * ORPHAN_POLL_S + 3.0)


def test_reproduce_sigterm_keeps_the_finished_trials(tmp_path):
    """The real quick reproduction, in two worker processes: SIGTERM once the first trial
    is written."""
    from vfdrake.experiments.protocols import GROUP_ROWS, seeded_trials

    names = [trial.scenario.name for trial in seeded_trials(quick=True)]
    run = Run(tmp_path, ["reproduce", "--quick", "--no-replay", "--workers", "2",
                         "--out", "out"])
    try:
        results = tmp_path / "out" / "results.json"
        _wait_for(results.exists, "the first trial's results")
        os.kill(run.pid, signal.SIGTERM)
        assert run.wait() == 143
        run.assert_no_process_left()
    finally:
        if run.process.poll() is None:
            run.process.kill()
        run.kill_all()
    assert run.stderr().strip().splitlines()[-1] == (
        "vfdrake reproduce: terminated (SIGTERM); the trials that finished are in "
        "out/results.json")
    saved = json.loads(results.read_text())
    meta = saved["meta"]
    rows = [(f"kd_sweep_kd{row['k_d']:g}", row) for row in saved["kd_sweep"]] + [
        (f"{group}_{label}", row) for group in GROUP_ROWS for label, row in saved[group].items()]
    finished = [f"{name}_seed{seed}" for name, row in rows for seed in row["seeds"]]
    assert finished and meta["failed"] == {} and meta["complete"] is False
    assert len(meta["not_finished"]) <= 2 and meta["not_started"]  # two workers
    assert sorted(finished + meta["not_finished"] + meta["not_started"]) == sorted(names)
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["results.json"]


def _children(pid):
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            state, ppid = stat.read_text().rpartition(")")[2].split()[:2]
        except OSError:
            continue
        if int(ppid) == pid and state not in ("Z", "X"):
            found.append(int(stat.parent.name))
    return found


def test_a_worker_killed_as_the_run_is_interrupted_does_not_end_it_in_a_traceback(run_sweep,
                                                                                   tmp_path):
    run = run_sweep()
    workers = _children(run.pid)
    assert workers  # the two slow variants' workers
    os.kill(workers[0], signal.SIGKILL)
    run.signal_group(signal.SIGINT)
    assert run.wait() == 130
    run.assert_no_process_left()
    assert "Traceback" not in run.stderr()
    assert run.stderr().strip().splitlines()[-1] == (
        "vfdrake sweep: interrupted; the variants that finished are in out/results.json")
    assert _statuses(tmp_path)[:2] == ["ok", "ok"]
