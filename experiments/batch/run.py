"""``stanceplan experiment run``: run a batch's tasks that the store does not hold yet.

Re-running the same command resumes: tasks are keyed by their parameters and the code
version (:func:`experiments.batch.task.task_key`), finished ones are skipped; ``rerun`` runs
every task again (each old row is replaced when its task ends again, so an interrupted rerun
loses nothing), ``retry_failed`` forgets only errors and timeouts first. Each row is committed
as its task ends, so an interrupted batch (Ctrl-C, kill -9, a reboot) loses at most the tasks
that were running.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any, TextIO

from .config import BatchConfig
from .errors import BatchError
from .executors import DaskCluster, LocalPool, SchedulerLost, available_cores
from .store import ResultsStore
from .task import code_version

FAILED = ("error", "timeout")


class BatchInterrupted(BatchError):
    """The batch was stopped (Ctrl-C, SIGTERM); what was finished is stored."""


@dataclass
class BatchSummary:
    """What a call of :func:`run_batch` did."""

    total: int
    skipped: int
    counts: Counter = field(default_factory=Counter)
    elapsed_s: float = 0.0
    run_id: int = 0
    executor: str = ""

    @property
    def ran(self) -> int:
        """Tasks run by this call."""
        return sum(self.counts.values())

    def line(self) -> str:
        """One-line account."""
        parts = [f"{self.counts.get(s, 0)} {s.replace('_', ' ')}"
                 for s in ("found", "not_found", "error", "timeout")]
        return (f"{self.total} tasks: {self.skipped} already stored, {self.ran} run "
                f"({', '.join(parts)}) in {self.elapsed_s:.1f} s on {self.executor}")


class _Progress:
    """A progress bar (tqdm) on a terminal, a line per task otherwise; both with
    done/failed/remaining and an ETA."""

    def __init__(self, total: int, stream: TextIO, enabled: bool):
        from tqdm import tqdm

        self.total, self.stream, self.enabled = total, stream, enabled
        self.done = self.failed = 0
        self.started = time.monotonic()
        self.tty = enabled and stream.isatty()
        self.bar = tqdm(total=total, file=stream, unit="task", dynamic_ncols=True,
                        desc="batch", disable=not self.tty) if self.tty else None
        self._tqdm = tqdm

    def update(self, label: str, row: dict[str, Any]) -> None:
        status = row.get("status", "error")
        if status in FAILED:
            self.failed += 1
        else:
            self.done += 1
        remaining = self.total - self.done - self.failed
        counts = f"done {self.done}, failed {self.failed}, remaining {remaining}"
        if not self.enabled:
            return
        what = f"{status.replace('_', ' ')}: {label}"
        if status in FAILED and row.get("message"):
            what += f": {row['message']}"
        elif row.get("time_s") is not None:
            what += f" ({row['time_s']:.1f} s)"
        if self.bar is not None:
            self.bar.set_postfix_str(counts, refresh=False)
            self.bar.update(1)
            if status in FAILED:
                self.bar.write(what, file=self.stream)
        else:
            meter = self._tqdm.format_meter(self.done + self.failed, self.total,
                                            time.monotonic() - self.started, unit="task")
            print(f"{meter} | {counts} | {what}", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def run_batch(config: BatchConfig, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, rerun: bool = False, retry_failed: bool = False,
              progress: bool = True, stream: TextIO | None = None) -> BatchSummary:
    """Run the batch ``config`` into the folder ``out``; what it did.

    Raises:
        BatchError: the batch cannot start (bad --workers, unreachable scheduler, ...).
        StoreError: the folder's store is corrupt or in use.
        BatchInterrupted: stopped by Ctrl-C or SIGTERM (finished tasks are stored).
    """
    stream = stream or sys.stderr
    if scheduler is not None and not scheduler.strip():
        raise BatchError("--scheduler needs an address, e.g. tcp://10.0.0.5:8786")
    if scheduler is not None and workers is not None:
        raise BatchError("--workers applies to the local pool; Dask workers run as many tasks "
                         "as their threads (dask worker --nthreads N)")
    tasks = config.tasks()
    by_key = {t.key: t for t in tasks}
    if len(by_key) != len(tasks):  # pragma: no cover - the grid's lists have no repeats
        raise BatchError("two tasks of the grid are identical", path=config.path)
    store = ResultsStore(out)
    try:
        executor: LocalPool | DaskCluster = (DaskCluster(scheduler) if scheduler is not None
                                             else LocalPool(workers))
    except BaseException:
        store.close()
        raise
    summary = BatchSummary(total=len(tasks), skipped=0, executor=executor.name)
    started = time.perf_counter()
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_interrupt) if main_thread else None
    run_id = 0

    def stored_now() -> int:
        return len(set(store.statuses()) & set(by_key))

    try:
        for message in store.repairs:
            print(f"repaired: {message}", file=stream)
        if retry_failed:
            store.forget(k for k, s in store.statuses().items() if s in FAILED and k in by_key)
        stored = {} if rerun else store.statuses()
        todo = [t for t in tasks if t.key not in stored]
        summary.skipped = len(tasks) - len(todo)
        run_id = store.begin_run(batch_path=config.path, batch_name=config.name,
                                 batch_text=config.text, code_version=code_version(),
                                 executor=executor.name, keys=list(by_key),
                                 skipped=summary.skipped)
        summary.run_id = run_id
        if progress:
            print(f"{config.name}: {len(tasks)} tasks, {summary.skipped} already stored, "
                  f"{len(todo)} to run on {executor.name}; results in {store.path}",
                  file=stream, flush=True)
            searches = max((int(t.settings.get("searches", 1)) for t in todo), default=1)
            if isinstance(executor, LocalPool) and searches > 1 \
                    and executor.workers * searches > available_cores():
                print(f"note: {executor.workers} worker(s) x {searches} racing searches per "
                      f"task is more processes than this machine's {available_cores()} cores: "
                      "every search runs slower, and planning times are not comparable with "
                      "a run that has a core per search", file=stream, flush=True)
            if isinstance(executor, DaskCluster) and not executor.workers:
                print("no Dask workers connected yet: the tasks wait for them", file=stream,
                      flush=True)
        bar = _Progress(len(todo), stream, progress)
        mine = code_version()
        results = executor.run(todo)
        try:
            for task, row in results:
                if row.get("code_version") != mine:
                    where = row.get("worker") or row.get("host") or "this machine"
                    raise BatchError(
                        f"a task ran with stanceplan code {row.get('code_version')} on {where}, "
                        f"but this batch started with {mine} (the checkout changed, or a "
                        f"worker runs another one): {stored_now()} of {len(tasks)} tasks are "
                        "stored; run the command again to continue with one code version")
                store.record(task, row, run_id)
                summary.counts[row["status"]] += 1
                bar.update(task.label(), row)
        finally:
            results.close()  # stops the tasks still running when the loop ends early
            bar.close()
        store.end_run(run_id, "complete")
    except KeyboardInterrupt:
        if run_id:
            store.end_run(run_id, "interrupted")
        again = ("run it again without --rerun to run only the tasks not re-run yet" if rerun
                 else "run the same command again to resume")
        raise BatchInterrupted(f"interrupted: {stored_now()} of {len(tasks)} tasks are stored; "
                               f"{again}") from None
    except SchedulerLost as exn:
        store.end_run(run_id, "scheduler lost")
        raise BatchError(f"{exn}: {stored_now()} of {len(tasks)} tasks are stored; run the "
                         "command again to resume") from None
    except BatchError:
        if run_id:
            store.end_run(run_id, "stopped")
        raise
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
        summary.elapsed_s = time.perf_counter() - started
        executor.close()
        store.close()
    return summary
