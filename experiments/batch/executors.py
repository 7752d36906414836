"""Where tasks run: a local pool of processes, or a Dask distributed cluster.

Both run each task with :func:`experiments.batch.isolated.run_isolated` (a child process with
a hard timeout) and yield ``(task, row)`` as tasks end, in completion order. Neither schedules
anything itself beyond "at most N at a time": the local pool is a thread per worker slot, each
waiting on its child process; on a cluster, Dask's scheduler places tasks, and re-runs on
another worker the tasks of a worker that is lost (a task is given up, and recorded as an
error, once more workers than Dask's ``distributed.scheduler.allowed-failures`` — 3 by
default — died while running it).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Generator
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from typing import Any

from .errors import BatchError
from .isolated import (
    Stopped,
    allow_new,
    clean_stale_folders,
    error_row,
    kill_all,
    kill_tagged,
    run_isolated,
    run_on_worker,
)
from .task import Task, code_version


class SchedulerLost(BatchError):
    """The connection to the Dask scheduler was lost: nothing more is recorded."""


def available_cores() -> int:
    """Cores this process may use: its CPU affinity, capped by a cgroup v2 ``cpu.max`` quota
    (containers, Slurm, taskset)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        n = os.cpu_count() or 1
    try:
        with open("/sys/fs/cgroup/cpu.max") as f:
            quota, period = f.read().split()[:2]
        if quota != "max":
            n = min(n, max(1, int(int(quota) // int(period))))
    except (OSError, ValueError):
        pass
    return max(1, n)


class LocalPool:
    """``workers`` tasks at a time on this machine (default: :func:`available_cores`)."""

    def __init__(self, workers: int | None = None):
        n = workers if workers is not None else available_cores()
        if n < 1:
            raise BatchError(f"--workers must be at least 1, not {n}")
        self.workers = n
        self.name = f"local pool ({n} worker{'s' if n > 1 else ''})"

    def run(self, tasks: list[Task]) -> Generator[tuple[Task, dict[str, Any]], None, None]:
        """Run the tasks; yields each as it ends."""
        allow_new()
        clean_stale_folders()
        pool = ThreadPoolExecutor(self.workers, thread_name_prefix="stanceplan-task")
        pending: dict[Future, Task] = {}
        queue = list(reversed(tasks))
        try:
            while queue or pending:
                while queue and len(pending) < self.workers:
                    task = queue.pop()
                    pending[pool.submit(run_isolated, task.to_dict(), task.timeout)] = task
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for f in done:
                    task = pending.pop(f)
                    exn = f.exception()
                    if exn is None:
                        yield task, f.result()
                    elif not isinstance(exn, Stopped):  # pragma: no cover - a bug of ours
                        yield task, error_row("error", f"{type(exn).__name__}: {exn}")
        finally:
            kill_all()
            pool.shutdown(wait=True, cancel_futures=True)
            allow_new()

    def close(self) -> None:
        """Nothing to release (the pool ends with :meth:`run`)."""


def _worker_version() -> str:
    return code_version()


class DaskCluster:
    """Tasks on a Dask distributed cluster whose scheduler listens at ``address``."""

    def __init__(self, address: str, connect_timeout: float = 20.0):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a dependency
            raise BatchError("--scheduler needs the 'distributed' package") from None
        self._probe(address, connect_timeout)
        try:
            self.client = Client(address, timeout=f"{connect_timeout}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exn:
            raise BatchError(f"cannot reach the Dask scheduler at {address}: {exn}") from None
        self.address = address
        self.name = f"dask scheduler {address}"
        try:
            self.workers = self.check_workers()
        except BaseException:
            self.client.close()
            raise

    @staticmethod
    def _probe(address: str, timeout: float) -> None:
        """Connect once to the scheduler, without a Client (a Client that fails to connect
        hangs at exit): a bad or unreachable address is a :class:`BatchError`."""
        import asyncio

        from distributed.comm import connect, resolve_address
        from distributed.security import Security

        async def probe() -> None:
            args = Security().get_connection_args("client")
            comm = await connect(resolve_address(address), timeout=timeout, **args)
            await comm.close()

        try:
            asyncio.run(probe())
        except (OSError, TimeoutError, ValueError, TypeError) as exn:
            raise BatchError(f"cannot reach the Dask scheduler at {address}: "
                             f"{exn or type(exn).__name__}") from None

    def check_workers(self) -> int:
        """Refuse workers that run other code than ours; how many workers there are."""
        mine = code_version()
        try:
            versions = self.client.run(_worker_version)
        except Exception as exn:
            raise BatchError(f"Dask workers at {self.address} cannot run stanceplan tasks "
                             f"({type(exn).__name__}: {exn}); install this checkout on every "
                             "worker machine") from None
        wrong = {w: v for w, v in versions.items() if v != mine}
        if wrong:
            w, v = next(iter(wrong.items()))
            raise BatchError(f"Dask worker {w} runs stanceplan code {v}, this batch {mine}: "
                             "install the same checkout on every machine")
        return len(versions)

    def run(self, tasks: list[Task]) -> Generator[tuple[Task, dict[str, Any]], None, None]:
        """Submit every task; yields each as it ends (wherever it ran). Raises
        :class:`SchedulerLost` if the scheduler goes away (its futures are then cancelled:
        they are not results)."""
        from distributed import as_completed

        tag = uuid.uuid4().hex[:8]
        futures = {self.client.submit(run_on_worker, t.to_dict(), t.timeout, tag,
                                      key=f"stanceplan-{t.key}-{tag}", pure=False): t
                   for t in tasks}
        try:
            for f in as_completed(list(futures), loop=self.client.loop):
                task = futures.pop(f)
                if f.status == "finished":
                    row = f.result()
                    f.release()
                    yield task, row
                    continue
                if f.status == "cancelled" or self.client.status != "running":
                    raise SchedulerLost(f"lost the Dask scheduler at {self.address} "
                                        f"({len(futures) + 1} tasks unfinished)")
                exn = f.exception()
                name = type(exn).__name__
                if name == "KilledWorker":
                    yield task, error_row("error", "the workers running this task died repeatedly "
                                           f"(Dask gave up: {exn})")
                else:
                    yield task, error_row("error", f"{name}: {exn}")
        finally:
            if futures:
                try:
                    self.client.cancel(list(futures))
                    # Dask cannot interrupt a running task: stop its process on the worker.
                    self.client.run(kill_tagged, tag)
                except Exception:  # the scheduler is gone: its workers' tasks time out
                    pass

    def close(self) -> None:
        """Disconnect from the scheduler."""
        self.client.close()
