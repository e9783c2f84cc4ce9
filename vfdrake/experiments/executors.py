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
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
STOP_GRACE_S = 3.0
"""Seconds a worker has to exit after SIGTERM when its pool is stopped, before SIGKILL."""
ORPHAN_POLL_S = 0.2
"""How often a worker checks that its parent is alive (s)."""
ORPHAN_EXIT_CODE = 70
"""A worker's exit code when it found its parent gone."""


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

    def __getattr__(self, name):
        return getattr(self._context, name)


_LIVE_POOLS = weakref.WeakSet()
"""The WorkerPools not yet stopped: killed by a second interrupt before ``os._exit``."""


class WorkerPool(concurrent.futures.Executor):
    """Local worker processes (forked) that never outlive this process.

    A ``concurrent.futures.ProcessPoolExecutor`` whose workers ignore SIGINT, reset SIGTERM
    to its default and exit when their parent is gone; ``shutdown`` after an exception or
    interrupt (or ``stop``) cancels the calls not started and terminates the workers.

    Args:
        workers: number of processes; None: one per CPU.
    """

    def __init__(self, workers: int | None = None):
        self.capacity = workers or os.cpu_count() or 1
        self._context = _TrackingContext()
        self._executor = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.capacity, mp_context=self._context,
            initializer=_init_worker, initargs=(os.getpid(),))
        _LIVE_POOLS.add(self)

    def submit(self, fn, /, *args, **kwargs):
        # Workers are forked here: with SIGINT and SIGTERM blocked, so that a signal cannot
        # reach a worker before _init_worker has set its own handlers (it unblocks them).
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            return self._executor.submit(fn, *args, **kwargs)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def shutdown(self, wait=True, *, cancel_futures=False):
        self._executor.shutdown(wait=wait, cancel_futures=cancel_futures)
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
            self._executor.shutdown(wait=False, cancel_futures=True)
            started = self._started()
            for process in started:
                with contextlib.suppress(OSError):
                    process.terminate()
            _wait_for_exit(started, grace)
        finally:  # also when interrupted again: no worker is left behind
            self.kill()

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
        """The workers that were started (a closed Process counts as gone)."""
        started = []
        for process in list(self._context.processes):
            with contextlib.suppress(ValueError):
                if process.pid:
                    started.append(process)
        return started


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


def _init_worker(parent_pid):
    """A worker's start: Ctrl-C is the parent's to handle, SIGTERM ends the worker, and a
    thread exits the worker when its parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    threading.Thread(target=_exit_when_orphaned, args=(parent_pid,), daemon=True,
                     name="vfdrake-parent-check").start()


def _exit_when_orphaned(parent_pid):
    while os.getppid() == parent_pid:
        time.sleep(ORPHAN_POLL_S)
    os._exit(ORPHAN_EXIT_CODE)


class DaskExecutor:
    """A Dask client's executor that closes the client when the executor is shut down.

    Args:
        address: the dask.distributed scheduler's address, e.g. ``"tcp://host:8786"``.
    """

    capacity = None  # the cluster queues the calls itself

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise ValueError(
                "--dask: dask.distributed is not installed; pip install 'dask[distributed]'"
            ) from None
        self._client = Client(address)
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


def as_finished(executor, fn: Callable, arguments: Iterable[tuple],
                started: set[int] | None = None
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
    """
    started = set() if started is None else started
    limit = getattr(executor, "capacity", None)
    pending = {}
    try:
        for index, args in enumerate(arguments):
            while limit is not None and len(pending) >= limit:
                done, _ = concurrent.futures.wait(
                    list(pending), return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    yield pending.pop(future), future
            started.add(index)  # before submit: an InProcessExecutor runs the call in it
            pending[executor.submit(fn, *args)] = index
            for future in [future for future in pending if future.done()]:
                yield pending.pop(future), future
        for future in concurrent.futures.as_completed(list(pending)):
            yield pending.pop(future), future
    finally:
        for future, index in pending.items():
            if future.cancel():
                started.discard(index)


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
