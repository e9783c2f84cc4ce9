"""Where trials run: this process, local worker processes or a Dask cluster.

``make_executor`` returns a ``concurrent.futures.Executor`` for ``reproduce`` and the sweep
(use it in a ``with`` block); ``as_finished`` submits a list of calls to any executor and
yields each as it finishes, cancelling the calls not started when it is interrupted.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from collections.abc import Callable, Iterable, Iterator


class InProcessExecutor(concurrent.futures.Executor):
    """Runs each call in this process when it is submitted: ``submit`` returns a finished
    Future (holding the call's exception if it raised one; an interrupt passes through)."""

    def submit(self, fn, /, *args, **kwargs):
        future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as error:  # noqa: BLE001 - the caller reads it from the future
            future.set_exception(error)
        return future


class DaskExecutor:
    """A Dask client's executor that closes the client when the executor is shut down.

    Args:
        address: the dask.distributed scheduler's address, e.g. ``"tcp://host:8786"``.
    """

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

    def __exit__(self, *exc):
        self._executor.shutdown()
        self._client.close()


def make_executor(dask_address: str | None = None, workers: int | None = None):
    """Returns the executor to run trials on, to use in a ``with`` block.

    Args:
        dask_address: a Dask scheduler's address (``"tcp://host:8786"``): run on that
            cluster (its size is set where it is started, so ``workers`` must be None).
        workers: local worker processes (forked); 1 runs each call in this process;
            None: one per CPU.

    Raises:
        ValueError: ``workers`` < 1, or given with ``dask_address``; dask not installed.
    """
    if dask_address:
        if workers is not None:
            raise ValueError("--workers: applies to local processes only; "
                             "a Dask cluster's size is set where the cluster is started")
        return DaskExecutor(dask_address)
    if workers is not None and workers < 1:
        raise ValueError(f"--workers: expected an integer >= 1, got {workers}")
    if workers == 1:
        return InProcessExecutor()
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("fork"))


def as_finished(executor, fn: Callable,
                arguments: Iterable[tuple]) -> Iterator[tuple[int, concurrent.futures.Future]]:
    """Submits ``fn(*args)`` for each tuple of ``arguments`` and yields ``(index, future)``
    as each call finishes (an ``InProcessExecutor``'s before the next one starts).

    When the iteration stops early (an interrupt, or the generator closed) the calls not yet
    started are cancelled; close it before shutting ``executor`` down
    (``contextlib.closing``), or the shutdown waits for them.
    """
    pending = {}
    try:
        for index, args in enumerate(arguments):
            pending[executor.submit(fn, *args)] = index
            for future in [future for future in pending if future.done()]:
                yield pending.pop(future), future
        for future in concurrent.futures.as_completed(list(pending)):
            yield pending.pop(future), future
    finally:
        for future in pending:
            future.cancel()
