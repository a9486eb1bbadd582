"""Where campaign tasks run: a local process pool or a Dask distributed cluster.

Both take a pure function ``fn(item, cfg_dict) -> dict`` and the pending items
(each with a ``task_id``) and yield ``(item, result)`` as tasks finish, so the
caller can store every result the moment it exists. The order of completion
varies; the results do not (each task is a pure function of its fields). An
executor keeps its pool or client between calls; :meth:`close` releases it.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from toolbox.errors import ConfigError

TaskFn = Callable[[Any, dict[str, Any]], dict[str, Any]]
Finished = Iterator[tuple[Any, dict[str, Any]]]


class Executor(Protocol):
    """What the campaign runner needs from a backend."""

    name: str

    def connect(self) -> None:
        """Reach the backend now (before the campaign folder is made); a one-line
        :class:`~toolbox.errors.ConfigError` when it cannot be reached."""
        ...

    def run(self, fn: TaskFn, items: Sequence[Any], cfg_dict: dict[str, Any]) -> Finished:
        """Yield ``(item, fn(item, cfg_dict))`` as each task finishes."""
        ...

    def close(self) -> None:
        """Release the workers or the connection."""
        ...


class LocalPool:
    """A ``concurrent.futures`` process pool (``spawn`` context: no inherited state).

    Parameters
    ----------
    workers : int
        Worker processes (each simulates on one thread).
    """

    name = "local"

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ConfigError(f"workers = {workers}: expected >= 1")
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def connect(self) -> None:
        """Nothing to reach: the pool starts with the first tasks."""

    def run(self, fn: TaskFn, items: Sequence[Any], cfg_dict: dict[str, Any]) -> Finished:
        """Yield ``(item, result)`` as each task finishes; cancels the rest on error."""
        if not items:
            return
        if self._pool is None:
            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(
                self.workers, mp_context=ctx, initializer=pool_worker_init, initargs=(os.getpid(),)
            )
        pending: dict[Future[dict[str, Any]], Any] = {
            self._pool.submit(fn, item, cfg_dict): item for item in items
        }
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield pending.pop(fut), fut.result()
        except BaseException:
            self.close(terminate=True)
            raise

    def close(self, terminate: bool = False) -> None:
        """Shut the pool down, cancelling tasks not yet started.

        Parameters
        ----------
        terminate : bool
            Also stop the running tasks (SIGTERM to the workers) instead of
            waiting for them: their results would not be stored anyway.
        """
        if self._pool is None:
            return
        if terminate:
            # ProcessPoolExecutor (before Python 3.14) has no public way to stop its workers.
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None


def pool_worker_init(parent: int) -> None:
    """Pool-worker initializer: ignore SIGINT and exit when ``parent`` is gone.

    Ctrl-C reaches every process of the terminal's process group; the campaign
    process alone decides what to do with it (it stops the workers).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent)


def exit_with_parent(parent: int, period_s: float = 1.0) -> None:
    """Pool-worker initializer: exit when the campaign process ``parent`` is gone.

    A killed campaign (SIGKILL) cannot shut its pool down; without this its
    workers would wait for work forever. Checks every ``period_s`` seconds.
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


class DaskCluster:
    """Tasks on a Dask distributed cluster through ``distributed.Client(address)``.

    Parameters
    ----------
    address : str or object
        Scheduler address (``tcp://host:8786``) or a cluster object such as a
        ``distributed.LocalCluster``.
    """

    name = "dask"

    def __init__(self, address: Any) -> None:
        self.address = address
        self._client: Any = None

    def connect(self) -> None:
        """Connect to the scheduler now (a one-line error when unreachable)."""
        self._connect()

    def _connect(self) -> Any:
        """The client, connected on first use (a one-line error when unreachable)."""
        if self._client is None:
            from distributed import Client
            from distributed.comm.addressing import get_address_host_port

            if isinstance(self.address, str):  # a malformed address, before a Client exists
                try:
                    get_address_host_port(self.address)
                except ValueError as exc:
                    raise ConfigError(f"--scheduler {self.address!r}: {exc}") from None
            try:
                self._client = Client(self.address, set_as_default=False, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(
                    f"cannot reach the Dask scheduler {self.address}: {exc}"
                ) from None
        return self._client

    def run(self, fn: TaskFn, items: Sequence[Any], cfg_dict: dict[str, Any]) -> Finished:
        """Yield ``(item, result)`` as each task finishes."""
        if not items:
            return
        from distributed import as_completed

        client = self._connect()
        by_key = {item.task_id: item for item in items}
        futures = [
            client.submit(fn, item, cfg_dict, key=item.task_id, pure=False) for item in items
        ]
        try:
            for fut in as_completed(futures, loop=client.loop):
                yield by_key[fut.key], fut.result()
        except BaseException:
            client.cancel(futures)
            raise

    def close(self) -> None:
        """Close the client (the cluster itself keeps running)."""
        if self._client is not None:
            self._client.close()
            self._client = None


def make_executor(workers: int, scheduler: str | None) -> Executor:
    """The Dask backend when ``scheduler`` is given, else a local pool of ``workers``."""
    return DaskCluster(scheduler) if scheduler else LocalPool(workers)
