"""Run a task in a child process: crash isolation, a hard timeout, a fresh OMPL generator.

:func:`run_isolated` starts ``python -m experiments.batch.isolated TASK.json RESULT.json``,
waits at most the task's timeout, and turns whatever happened into a result row: the child's
row, ``status = "timeout"`` when it was killed at its timeout, ``status = "error"`` with the
exit status or signal and the tail of its output when it died. The child runs in its own
session (Ctrl-C in the terminal reaches the batch, which stops its children) and exits by
itself when its parent goes away (a killed batch process or Dask worker leaves nothing
running). The same function runs the local pool's tasks and, on Dask workers, the cluster's.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from .task import canonical_json, code_version

PARENT_POLL_S: float = 0.5
"""How often (s) a child checks that its parent is still alive."""

_LIVE: dict[subprocess.Popen, str | None] = {}
_LIVE_LOCK = threading.Lock()
_STOPPING = threading.Event()


class Stopped(RuntimeError):
    """:func:`kill_all` was called: no new task starts in this process."""


def _signal_name(code: int) -> str:
    try:
        return signal.Signals(-code).name
    except ValueError:  # pragma: no cover - unknown signal number
        return f"signal {-code}"


def _kill(proc: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)


def kill_all() -> int:
    """Kill every running child of this process and start no more (on interruption); how
    many there were."""
    with _LIVE_LOCK:
        _STOPPING.set()
        procs = list(_LIVE)
    for proc in procs:
        _kill(proc)
    return len(procs)


def kill_tagged(tag: str) -> int:
    """Kill the running children started for the batch ``tag`` (run on each Dask worker when
    a batch stops, since Dask cannot interrupt a running task); how many there were."""
    with _LIVE_LOCK:
        procs = [p for p, t in _LIVE.items() if t == tag]
    for proc in procs:
        _kill(proc)
    return len(procs)


TMP_PREFIX = "stanceplan-task-"
"""Task folders are ``TMP/stanceplan-task-PID-XXXX`` (PID: the process that runs the task)."""


def clean_stale_folders() -> int:
    """Remove the task folders left by batch processes that were killed (their PID is gone);
    how many."""
    import shutil

    removed = 0
    for folder in Path(tempfile.gettempdir()).glob(f"{TMP_PREFIX}*-*"):
        try:
            pid = int(folder.name[len(TMP_PREFIX):].split("-", 1)[0])
        except ValueError:
            continue
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
            continue  # alive
        except ProcessLookupError:
            pass
        except PermissionError:
            continue  # alive, someone else's
        shutil.rmtree(folder, ignore_errors=True)
        removed += 1
    return removed


def allow_new() -> None:
    """Undo :func:`kill_all`'s stop (a new batch starts in this process)."""
    _STOPPING.clear()


def error_row(status: str, message: str, detail: str | None = None, **extra: Any
              ) -> dict[str, Any]:
    """The row of a task that produced no result of its own (``error`` or ``timeout``)."""
    return {"status": status, "message": message, "error": detail or None,
            "code_version": code_version(), **extra}


def _tail(path: Path, lines: int = 25) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    return "\n".join(text.rstrip().splitlines()[-lines:])


def run_isolated(data: dict[str, Any], timeout: float, tag: str | None = None
                 ) -> dict[str, Any]:
    """Run the task ``data`` (:meth:`Task.to_dict`) in a child process; its result row.
    ``tag`` names the batch, for :func:`kill_tagged`."""
    started = time.perf_counter()
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")  # one core per task: tasks run side by side
    env["STANCEPLAN_PARENT_PID"] = str(os.getpid())
    with tempfile.TemporaryDirectory(prefix=f"{TMP_PREFIX}{os.getpid()}-") as tmp:
        task_file, result_file, log_file = (Path(tmp) / n for n in
                                            ("task.json", "result.json", "output.log"))
        task_file.write_text(canonical_json(data))
        with open(log_file, "wb") as log:
            with _LIVE_LOCK:
                if _STOPPING.is_set():
                    raise Stopped("the batch is stopping")
                proc = subprocess.Popen(
                    [sys.executable, "-m", "experiments.batch.isolated", str(task_file),
                     str(result_file)], stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                    env=env, start_new_session=True)
                _LIVE[proc] = tag
            try:
                code = proc.wait(timeout)
            except subprocess.TimeoutExpired:
                _kill(proc)
                proc.wait()
                code = None
            finally:
                with _LIVE_LOCK:
                    _LIVE.pop(proc, None)
        wall = time.perf_counter() - started
        if code is None:
            return error_row("timeout", f"killed at its timeout ({timeout:g} s)",
                             _tail(log_file), wall_s=wall)
        if code == 0 and result_file.exists():
            try:
                row = json.loads(result_file.read_text())
            except (OSError, json.JSONDecodeError) as exn:
                return error_row("error", f"unreadable result: {exn}", _tail(log_file),
                                 wall_s=wall)
            row["wall_s"] = wall
            return dict(row)
        how = f"killed by {_signal_name(code)}" if code < 0 else f"exit status {code}"
        return error_row("error", f"task process died ({how})", _tail(log_file), wall_s=wall)


def run_on_worker(data: dict[str, Any], timeout: float, tag: str | None = None
                  ) -> dict[str, Any]:
    """:func:`run_isolated` on a Dask worker, with the worker's address in the row."""
    row = run_isolated(data, timeout, tag)
    try:
        from distributed import get_worker

        row["worker"] = get_worker().address
    except (ImportError, ValueError):  # pragma: no cover - not on a worker
        pass
    return row


def _watch_parent(parent: int) -> None:
    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(3)
            time.sleep(PARENT_POLL_S)

    threading.Thread(target=watch, daemon=True, name="parent-watchdog").start()


def main(argv: list[str]) -> int:
    """Child entry point: ``TASK.json RESULT.json``."""
    from planner.racing import die_with_parent_thread

    from .task import run_task

    # SIGKILL when the thread that started us ends (it waits on us for our whole life, so:
    # when the batch or worker process dies).
    die_with_parent_thread()
    _watch_parent(int(os.environ.get("STANCEPLAN_PARENT_PID", os.getppid())))
    task_file, result_file = (Path(a) for a in argv)
    row = run_task(json.loads(task_file.read_text()))
    tmp = result_file.with_name(result_file.name + ".tmp")
    tmp.write_text(json.dumps(row, allow_nan=True))
    tmp.replace(result_file)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
