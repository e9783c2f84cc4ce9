"""Where trials run: this process, local worker processes or a Dask cluster; and what an
interrupt does to them.

``make_executor`` returns a ``concurrent.futures.Executor`` for ``reproduce`` and the sweep
(use it in a ``with`` block); ``as_finished`` submits a list of calls to any executor and
yields each as it finishes, recording which calls were started and cancelling the others
when it is interrupted.

Interrupts (``handle_interrupts``, installed by the ``vfdrake`` command for its duration):
SIGTERM raises KeyboardInterrupt in the main process like Ctrl-C (SIGINT) does; the first
signal interrupts the command, which keeps what finished; a second one (either) exits at
once (``os._exit``, code 128 + the signal's number) after killing the worker processes.

Local worker processes (``WorkerPool``) never outlive their parent: they ignore SIGINT (the
parent alone handles Ctrl-C, which the terminal sends to the whole process group), leaving
the ``with`` block stops them (on an exception or interrupt: terminated, then killed after
``STOP_GRACE_S``), and each worker polls its parent's pid and exits when the parent is gone
(which also covers a SIGKILL of the parent).

A worker that dies (killed by a signal, e.g. SIGKILL from the out-of-memory killer, or
exiting) breaks its ``concurrent.futures.ProcessPoolExecutor``: every call in flight on it
fails with BrokenProcessPool, not only the dead worker's. ``as_finished`` then rebuilds the
pool (``WorkerPool.replace_broken_pool``) and runs those calls again, with this rule:

- the call that was running on the worker that died counts one death; at its second it is
  not run again but fails with ``WorkerDied`` ("worker process died: signal 9"). (Each call
  writes its worker's pid to a pipe as it starts, and the pool notes which workers were dead
  when it broke before the executor stops the others.);
- the other calls in flight (their workers alive when the pool broke, then stopped by it,
  or not yet started) are collateral: run again, their count unchanged;
- when the dead worker was running none of the calls in flight (it died between calls),
  every call in flight counts the death, so that a pool that keeps breaking ends.

Each death is one line on stderr naming the trial, and ``WorkerDeaths`` (given to
``as_finished``) records which calls were run again and why, and which failed, for the
command's results.json. A Dask cluster reschedules the calls of a dead worker itself.
"""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import dataclasses
import itertools
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures.process import BrokenProcessPool

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
STOP_GRACE_S = 3.0
"""Seconds a worker has to exit after SIGTERM when its pool is stopped, before SIGKILL."""
ORPHAN_POLL_S = 0.2
"""How often a worker checks that its parent is alive (s)."""
ORPHAN_EXIT_CODE = 70
"""A worker's exit code when it found its parent gone."""
DASK_CONNECT_TIMEOUT_S = 3.0
"""How long ``DaskExecutor`` tries to reach the scheduler before it gives up (s)."""
MAX_WORKER_DEATHS = 2
"""A call whose worker dies this many times fails (``WorkerDied``) instead of running again."""
TEST_KILL_ENV = "VFDRAKE_TEST_KILL_TRIAL"
TEST_KILL_DIR_ENV = "VFDRAKE_TEST_KILL_DIR"
"""TEST HOOK (``_test_kill_hook``): environment variables that make named calls' workers kill
themselves; inert when unset."""


class InProcessExecutor(concurrent.futures.Executor):
    """Runs each call in this process when it is submitted: ``submit`` returns a finished
    Future holding the call's result or whatever it raised (SystemExit included, as pydrake
    may raise it); only KeyboardInterrupt passes through."""

    capacity = 1

    def submit(self, fn, /, *args, **kwargs):
        future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except KeyboardInterrupt:
            raise
        except BaseException as error:  # noqa: BLE001 - the caller reads it from the future
            future.set_exception(error)
        return future


class _TrackingContext:
    """The fork multiprocessing context, recording every Process it makes (so that the pool
    can stop its own workers without reading ProcessPoolExecutor's private state)."""

    def __init__(self):
        self._context = multiprocessing.get_context("fork")
        self.processes = []

    def Process(self, *args, **kwargs):  # noqa: N802 - multiprocessing's context API
        process = self._context.Process(*args, **kwargs)
        self.processes.append(process)
        return process

    def started(self):
        """The workers that were started (a closed Process counts as gone)."""
        started = []
        for process in list(self.processes):
            with contextlib.suppress(ValueError):
                if process.pid:
                    started.append(process)
        return started

    def __getattr__(self, name):
        return getattr(self._context, name)


class WorkerDied(RuntimeError):
    """A call's worker process died ``MAX_WORKER_DEATHS`` times (it was run again in
    between); the message names how: ``worker process died: signal 9``."""

    def __init__(self, exitcode: int | None):
        super().__init__(f"worker process died: {describe_exit(exitcode)}")
        self.exitcode = exitcode


def describe_exit(exitcode: int | None, signal_name: bool = False) -> str:
    """A worker's ``Process.exitcode`` in words: ``signal 9`` (``signal 9, SIGKILL`` with
    ``signal_name``) for a negative one, ``exit code 3`` otherwise; None: unknown."""
    if exitcode is None:
        return "unknown cause"
    if exitcode >= 0:
        return f"exit code {exitcode}"
    name = ""
    if signal_name:
        with contextlib.suppress(ValueError):
            name = f", {signal.Signals(-exitcode).name}"
    return f"signal {-exitcode}{name}"


class _Pool:
    """One ProcessPoolExecutor of a ``WorkerPool`` and which of its workers runs which call:
    each call (``_logged_call``) writes ``"<token> <pid>"`` to a pipe as it starts, and the
    pool notes which workers were dead when it broke (in the done callback of the first call
    failed with BrokenProcessPool, which the executor runs before it stops the others)."""

    def __init__(self, workers: int, parent_pid: int):
        self.context = _TrackingContext()
        self._read_fd, self._write_fd = os.pipe()
        os.set_blocking(self._read_fd, False)
        self._lock = threading.Lock()
        self._unread = b""
        self.calls = {}  # Future -> token
        self.pids = {}  # token -> pid of the worker that started the call
        self.dead_at_break = None  # pids of the workers dead when the pool broke
        self.broke = threading.Event()  # set once dead_at_break is
        self.executor = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=self.context,
            initializer=_init_worker, initargs=(parent_pid, self._write_fd))

    def submit(self, token, name, fn, args, kwargs):
        future = self.executor.submit(_logged_call, token, name, fn, *args, **kwargs)
        self.calls[future] = token
        future.add_done_callback(self._on_done)
        return future

    def _on_done(self, future):
        broke = _broke(future)
        if broke and self.dead_at_break is None:
            self.dead_at_break = {p.pid for p in self.context.started() if _exited(p)}
            self.broke.set()
        self.read_log()
        if not broke:
            self.calls.pop(future, None)

    def read_log(self):
        """Reads the pids the calls that started wrote (without blocking)."""
        with self._lock:
            while self._read_fd is not None:
                try:
                    chunk = os.read(self._read_fd, 65536)
                except (BlockingIOError, OSError):
                    break
                if not chunk:
                    break
                self._unread += chunk
            *lines, self._unread = self._unread.split(b"\n")
            for line in lines:
                token, pid = line.split()
                self.pids[int(token)] = int(pid)

    def broken_calls(self) -> dict:
        """Each call that failed with BrokenProcessPool -> the exit code of its worker if
        that worker was dead when the pool broke, else None (call once the workers are
        gone)."""
        self.read_log()
        exitcodes = self.exitcodes()
        dead = self.dead_at_break or set()
        broken = {}
        for future, token in list(self.calls.items()):
            if future.done() and _broke(future):
                pid = self.pids.get(token)
                broken[future] = exitcodes.get(pid) if pid in dead else None
        return broken

    def dead_exitcodes(self) -> list[int]:
        """The exit codes of the workers that were dead when the pool broke."""
        return [code for pid, code in self.exitcodes().items()
                if pid in (self.dead_at_break or ()) and code is not None]

    def exitcodes(self, timeout: float = 1.0) -> dict[int, int | None]:
        """pid -> exit code of each worker, once the workers are gone: waits (at most
        ``timeout``) for the executor's thread, which may be reaping them, to note them."""
        deadline = time.monotonic() + timeout
        while True:
            codes = {p.pid: p.exitcode for p in self.context.started()}
            if None not in codes.values() or time.monotonic() > deadline:
                return codes
            time.sleep(0.005)

    def close_log(self):
        with self._lock:
            for fd in (self._read_fd, self._write_fd):
                with contextlib.suppress(OSError, TypeError):
                    os.close(fd)
            self._read_fd = self._write_fd = None


_LIVE_POOLS = weakref.WeakSet()
"""The WorkerPools not yet stopped: killed by a second interrupt before ``os._exit``."""


class WorkerPool(concurrent.futures.Executor):
    """Local worker processes (forked) that never outlive this process.

    A ``concurrent.futures.ProcessPoolExecutor`` whose workers ignore SIGINT, reset SIGTERM
    to its default and exit when their parent is gone; ``shutdown`` after an exception or
    interrupt (or ``stop``) cancels the calls not started and terminates the workers. When
    a worker dies, ``replace_broken_pool`` says which calls it broke and starts a new
    executor (``as_finished`` uses it; see the module docstring).

    Args:
        workers: number of processes; None: one per CPU.
    """

    def __init__(self, workers: int | None = None):
        self.capacity = workers or os.cpu_count() or 1
        self._tokens = itertools.count()
        self._pools = [_Pool(self.capacity, os.getpid())]
        _LIVE_POOLS.add(self)

    @property
    def _pool(self) -> _Pool:
        return self._pools[-1]

    def submit(self, fn, /, *args, **kwargs):
        return self.submit_named(None, fn, *args, **kwargs)

    def submit_named(self, name: str | None, fn, /, *args, **kwargs):
        """``submit``, naming the call (for ``_test_kill_hook``); raises BrokenProcessPool
        when a worker died since the last ``replace_broken_pool``."""
        # Workers are forked here: with SIGINT and SIGTERM blocked, so that a signal cannot
        # reach a worker before _init_worker has set its own handlers (it unblocks them).
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            return self._pool.submit(next(self._tokens), name, fn, args, kwargs)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def replace_broken_pool(self) -> tuple[dict, list[int]]:
        """After a worker died: stops the broken executor's workers, starts a new executor
        and returns (each call the break failed -> the exit code of its worker when that
        worker was dead at the break, None for the collateral ones; the exit codes of the
        workers dead at the break)."""
        old = self._pool
        # a future's waiters wake before its callbacks run: wait for _Pool._on_done's note
        if old.calls:
            old.broke.wait(STOP_GRACE_S)
        concurrent.futures.wait(list(old.calls), timeout=STOP_GRACE_S)
        old.executor.shutdown(wait=False, cancel_futures=True)
        self.kill()
        broken, dead = old.broken_calls(), old.dead_exitcodes()
        old.close_log()
        self._pools = [_Pool(self.capacity, os.getpid())]
        _LIVE_POOLS.add(self)
        return broken, dead

    def shutdown(self, wait=True, *, cancel_futures=False):
        self._pool.executor.shutdown(wait=wait, cancel_futures=cancel_futures)
        self._pool.close_log()
        _LIVE_POOLS.discard(self)

    def __exit__(self, exc_type, exc, traceback):
        if exc_type is not None:
            self.stop()
            return False
        try:
            self.shutdown(wait=True)
        except BaseException:  # an interrupt while waiting for the workers
            self.stop()
            raise
        return False

    def stop(self, grace: float = STOP_GRACE_S):
        """Cancels the calls not started and ends every worker: SIGTERM, then SIGKILL for
        those still alive after ``grace`` seconds; returns when they are gone."""
        try:
            self._pool.executor.shutdown(wait=False, cancel_futures=True)
            started = self._started()
            for process in started:
                with contextlib.suppress(OSError):
                    process.terminate()
            _wait_for_exit(started, grace)
        finally:  # also when interrupted again: no worker is left behind
            self.kill()
            self._pool.close_log()

    def kill(self):
        """Sends SIGKILL to every worker still alive and reaps them (at most about 1 s)."""
        started = self._started()
        alive = [process for process in started if not _exited(process)]
        for process in alive:
            with contextlib.suppress(OSError):
                os.kill(process.pid, signal.SIGKILL)
        _wait_for_exit(alive, 1.0)
        for process in started:
            with contextlib.suppress(OSError, ValueError, AssertionError):
                process.join(0)
        _LIVE_POOLS.discard(self)

    def _started(self):
        return [process for pool in list(self._pools) for process in pool.context.started()]


def _sentinel(process):
    """The process's sentinel (ready once it has exited); None once the Process is closed."""
    try:
        return process.sentinel
    except ValueError:
        return None


def _exited(process):
    sentinel = _sentinel(process)
    return sentinel is None or bool(multiprocessing.connection.wait([sentinel], 0))


def _wait_for_exit(processes, timeout):
    deadline = time.monotonic() + timeout
    sentinels = {_sentinel(process) for process in processes} - {None}
    while sentinels:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return
        sentinels -= set(multiprocessing.connection.wait(list(sentinels), remaining))


_CALL_LOG_FD = None
"""In a worker: the write end of its pool's pipe of started calls (``_logged_call``)."""


def _init_worker(parent_pid, call_log_fd):
    """A worker's start: Ctrl-C is the parent's to handle, SIGTERM ends the worker, and a
    thread exits the worker when its parent is gone."""
    global _CALL_LOG_FD
    _CALL_LOG_FD = call_log_fd
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    threading.Thread(target=_exit_when_orphaned, args=(parent_pid,), daemon=True,
                     name="vfdrake-parent-check").start()


def _exit_when_orphaned(parent_pid):
    while os.getppid() == parent_pid:
        time.sleep(ORPHAN_POLL_S)
    os._exit(ORPHAN_EXIT_CODE)


def _logged_call(token, name, fn, /, *args, **kwargs):
    """A WorkerPool's call in its worker: writes ``"<token> <pid>"`` to the pool's pipe
    (one write under PIPE_BUF bytes: atomic, and in the pipe before the call can die), then
    runs ``fn``."""
    os.write(_CALL_LOG_FD, f"{token} {os.getpid()}\n".encode())
    _test_kill_hook(name)
    return fn(*args, **kwargs)


def _test_kill_hook(name):
    """TEST HOOK (tests/test_worker_death.py), inert unless ``$VFDRAKE_TEST_KILL_TRIAL`` is
    set: ``"NAME=N,OTHER=M"`` makes the worker that starts call NAME kill itself with
    SIGKILL, the first N times (counted by files in ``$VFDRAKE_TEST_KILL_DIR``)."""
    spec = os.environ.get(TEST_KILL_ENV)
    if not spec or name is None:
        return
    times = dict(item.rsplit("=", 1) for item in spec.split(","))
    for count in range(int(times.get(name, 0))):
        tally = os.path.join(os.environ[TEST_KILL_DIR_ENV], f"{name.encode().hex()}.{count}")
        try:
            os.close(os.open(tally, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            continue
        os.kill(os.getpid(), signal.SIGKILL)


class DaskExecutor:
    """A Dask client's executor that closes the client when the executor is shut down.

    Args:
        address: the dask.distributed scheduler's address, e.g. ``"tcp://host:8786"``.

    Raises:
        ValueError: dask.distributed is not installed, or the scheduler cannot be reached
            within ``DASK_CONNECT_TIMEOUT_S``.
    """

    capacity = None  # the cluster queues the calls itself

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise ValueError(
                "--dask: dask.distributed is not installed; pip install 'dask[distributed]'"
            ) from None
        try:
            self._client = Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as error:
            raise ValueError(f"--dask: cannot reach the scheduler at {address}: "
                             f"{error or type(error).__name__}") from None
        self._executor = self._client.get_executor()

    def submit(self, fn, *args, **kwargs):
        return self._executor.submit(fn, *args, **kwargs)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        try:
            self._executor.shutdown(wait=exc_type is None)
        finally:
            self._client.close()


def check_executor_options(dask_address: str | None = None, workers: int | None = None):
    """Raises ValueError (naming the option) when ``make_executor`` would: ``workers`` < 1,
    or given with ``dask_address``. Starts nothing."""
    if dask_address:
        if workers is not None:
            raise ValueError("--workers: applies to local processes only; "
                             "a Dask cluster's size is set where the cluster is started")
    elif workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                  or workers < 1):
        raise ValueError(f"--workers: expected an integer >= 1, got {workers}")


def make_executor(dask_address: str | None = None, workers: int | None = None):
    """Returns the executor to run trials on, to use in a ``with`` block.

    Args:
        dask_address: a Dask scheduler's address (``"tcp://host:8786"``): run on that
            cluster (its size is set where it is started, so ``workers`` must be None).
        workers: local worker processes (``WorkerPool``, forked); 1 runs each call in this
            process; None: one per CPU.

    Raises:
        ValueError: ``workers`` < 1, or given with ``dask_address``; dask not installed.
    """
    check_executor_options(dask_address, workers)
    if dask_address:
        return DaskExecutor(dask_address)
    if workers == 1:
        return InProcessExecutor()
    return WorkerPool(workers)


def _say(line: str):
    print(line, file=sys.stderr, flush=True)


@dataclasses.dataclass
class WorkerDeaths:
    """What the deaths of worker processes did to a run, filled by ``as_finished``.

    Args:
        names: each call's name, by index (the trial's), for the stderr line and the record.
        say: prints one line as a worker dies (None: to stderr).
        retried: name -> why each time the call was run again (its own worker died, or it
            was collateral of another's death).
        failed: name -> ``"worker process died: signal 9"`` for the calls failed so.
        deaths: index -> how many times the call's worker died.
    """

    names: Sequence[str] = ()
    say: Callable[[str], None] | None = None
    retried: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    failed: dict[str, str] = dataclasses.field(default_factory=dict)
    deaths: dict[int, int] = dataclasses.field(default_factory=dict)

    def name(self, index: int) -> str:
        return self.names[index] if index < len(self.names) else f"call {index}"

    def record(self) -> dict:
        """For a results file's meta: ``{"retried": name -> reasons, "failed": name ->
        reason}``."""
        return {"retried": {name: list(why) for name, why in self.retried.items()},
                "failed": dict(self.failed)}

    def pool_broke(self, victims: dict[int, int | None], collateral: list[int]) -> list[int]:
        """Counts a death against each of ``victims`` (index -> its worker's exit code),
        records the runs again, says one line; returns the victims that failed (their
        worker died ``MAX_WORKER_DEATHS`` times)."""
        failed = []
        for index, exitcode in victims.items():
            self.deaths[index] = self.deaths.get(index, 0) + 1
            if self.deaths[index] >= MAX_WORKER_DEATHS:
                failed.append(index)
                self.failed[self.name(index)] = str(WorkerDied(exitcode))
            else:
                self.retried.setdefault(self.name(index), []).append(
                    f"its worker process died: {describe_exit(exitcode)}")
        culprits = ", ".join(self.name(i) for i in victims)
        for index in collateral:
            self.retried.setdefault(self.name(index), []).append(
                f"in flight when the worker process running {culprits} died")
        (self.say or _say)(_death_line(victims, collateral, failed, self.name))
        return failed


def _death_line(victims, collateral, failed, name):
    """The stderr line of a pool's break."""
    codes = sorted({describe_exit(code, signal_name=True) for code in victims.values()})
    again = [i for i in victims if i not in failed] + list(collateral)
    line = (f"vfdrake: the worker process running trial "
            f"{', '.join(name(i) for i in victims)} died ({'; '.join(codes)})")
    if failed:
        line += (f"; {', '.join(name(i) for i in failed)} failed (its worker died "
                 f"{MAX_WORKER_DEATHS} times)")
    if again:
        line += f"; running {', '.join(name(i) for i in again)} again"
    return line


def as_finished(executor, fn: Callable, arguments: Iterable[tuple],
                started: set[int] | None = None, deaths: WorkerDeaths | None = None
                ) -> Iterator[tuple[int, concurrent.futures.Future]]:
    """Submits ``fn(*args)`` for each tuple of ``arguments`` and yields ``(index, future)``
    as each call finishes (an ``InProcessExecutor``'s before the next one starts).

    At most ``executor.capacity`` calls are submitted at a time when the executor has that
    attribute (a ``WorkerPool``: its number of workers), so that a submitted call is a
    started one. ``started``, if given, receives the index of every call handed to the
    executor; when the iteration stops early (an interrupt, or the generator closed) the
    calls not yet started are cancelled and their indices removed from it again. Close the
    generator before shutting ``executor`` down (``contextlib.closing``), or the shutdown
    waits for them.

    On a ``WorkerPool`` a worker's death does not end the run: the pool is rebuilt and the
    calls it broke run again (the rule is in the module docstring); a call whose worker
    died ``MAX_WORKER_DEATHS`` times is yielded with a future failed with ``WorkerDied``.
    ``deaths`` (a ``WorkerDeaths``, its ``names`` the calls') records this.
    """
    started = set() if started is None else started
    deaths = WorkerDeaths() if deaths is None else deaths
    calls = list(arguments)
    limit = getattr(executor, "capacity", None)
    recovers = hasattr(executor, "replace_broken_pool")
    queue = collections.deque(range(len(calls)))  # to submit: calls run again go first
    pending = {}  # Future -> index
    try:
        while queue or pending:
            while queue and (limit is None or len(pending) < limit):
                index = queue.popleft()
                started.add(index)  # before submit: an InProcessExecutor runs the call in it
                try:
                    pending[_submit(executor, deaths.name(index), fn, calls[index])] = index
                except BrokenProcessPool:  # a worker died since the last call finished
                    if not recovers:
                        raise
                    queue.appendleft(index)
                    yield from _recover(executor, pending, queue, deaths)
                    continue
                done = [future for future in pending if future.done()]
                yield from _finished(executor, pending, done, queue, deaths, recovers)
            if pending:
                done, _ = concurrent.futures.wait(
                    list(pending), return_when=concurrent.futures.FIRST_COMPLETED)
                yield from _finished(executor, pending, done, queue, deaths, recovers)
    finally:
        for future, index in pending.items():
            if future.cancel():
                started.discard(index)


def _submit(executor, name, fn, args):
    submit_named = getattr(executor, "submit_named", None)
    return submit_named(name, fn, *args) if submit_named else executor.submit(fn, *args)


def _broke(future):
    return not future.cancelled() and isinstance(future.exception(), BrokenProcessPool)


def _finished(executor, pending, done, queue, deaths, recovers):
    """Yields the ``done`` calls, or, if one of them found the pool broken, recovers."""
    if recovers and any(_broke(future) for future in done):
        yield from _recover(executor, pending, queue, deaths)
        return
    for future in list(done):
        yield pending.pop(future), future


def _recover(executor, pending, queue, deaths):
    """After ``executor``'s pool broke: replaces it, queues the calls it broke to run again
    (in index order, first) and yields those that failed (their worker died too often)."""
    broken, dead = executor.replace_broken_pool()
    indices = {pending.pop(future): exitcode for future, exitcode in broken.items()
               if future in pending}
    victims = {i: code for i, code in indices.items() if code is not None}
    if not victims:  # the dead worker ran none of them: each counts the death
        victims = dict.fromkeys(indices, dead[0] if dead else None)
    collateral = [i for i in indices if i not in victims]
    if not indices:
        (deaths.say or _say)(f"vfdrake: a worker process died between trials "
                   f"({'; '.join(describe_exit(c, signal_name=True) for c in dead)})")
    failed = deaths.pool_broke(victims, collateral) if indices else []
    queue.extendleft(sorted((i for i in indices if i not in failed), reverse=True))
    for index in failed:
        future = concurrent.futures.Future()
        future.set_exception(WorkerDied(victims[index]))
        yield index, future


class InterruptHandler:
    """SIGINT and SIGTERM while a command runs (``handle_interrupts``).

    The first signal raises KeyboardInterrupt in the main thread (the command then keeps
    what finished and stops its workers) and is recorded in ``signal``; a second one, while
    the command is still ending, kills the live ``WorkerPool``s' workers and exits the
    process at once with ``128 + signal number``. Outside the main thread it does nothing.
    """

    def __init__(self):
        self.signal: int | None = None
        self._previous = {}

    @property
    def exit_code(self) -> int:
        """130 (128 + SIGINT) after Ctrl-C or no signal, 143 (128 + SIGTERM) after SIGTERM."""
        return 128 + (self.signal or signal.SIGINT)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for number in STOP_SIGNALS:
                self._previous[number] = signal.signal(number, self._handle)
        return self

    def __exit__(self, *exc):
        for number, handler in self._previous.items():
            signal.signal(number, signal.SIG_DFL if handler is None else handler)
        self._previous.clear()
        return False

    def _handle(self, number, frame):
        if self.signal is not None:
            exit_at_once(number)
        self.signal = number
        raise KeyboardInterrupt


def handle_interrupts() -> InterruptHandler:
    """The ``InterruptHandler`` to use in a ``with`` block around a command."""
    return InterruptHandler()


def exit_at_once(number: int):
    """Kills every live WorkerPool's workers and exits with ``128 + number`` (os._exit: no
    clean-up, no waiting), after one line on stderr."""
    with contextlib.suppress(OSError):
        os.write(2, f"\nvfdrake: {signal.Signals(number).name} again: exiting at once\n"
                    .encode())
    for pool in list(_LIVE_POOLS):
        with contextlib.suppress(Exception):
            pool.kill()
    os._exit(128 + number)
