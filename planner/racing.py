"""Parallel restarts: independent searches race on the machine's cores; the first plan wins.

The stance-graph search is randomised (the limbs' tie order, transition samples, OMPL), and
its time to a plan is heavy-tailed: talos-stairs seeds 1–10 took 6–60 s in one run, most of
the spread a trap a seed falls into early and escapes late (docs/NOTES.md, sessions 15–18).
A portfolio of k independent runs of a Las Vegas algorithm, stopped at the first success,
takes the minimum of k draws of that time (Luby, Sinclair and Zuckerman, *Optimal speedup of
Las Vegas algorithms*, 1993; Gomes and Selman, *Algorithm portfolios*, AI 2001): on k cores
it cuts the tail most, where one search's luck is worst.

``PlannerSettings(searches=k)`` makes :meth:`planner.StancePlanner.solve` find the start
configuration once, fork k − 1 copies of the planner (``os.fork``: the robot, the terrain and
the collision checker are shared copy-on-write, nothing is rebuilt or re-imported), and run
search 0 itself with the requested seed (so ``searches = 1`` is the plain search); search i
runs with :func:`racer_seed` (seed, i). Every search has the same deadline. The first plan
found is returned, with the winner's statistics and a ``race`` record (searches, the seeds,
the winner); the other searches are stopped. A copy sends its result back as JSON on a pipe
(a plan file's form, :meth:`planner.Plan.to_dict`), never as a pickle. Copies die with the
process that forked them (``PR_SET_PDEATHSIG`` on Linux) and ignore Ctrl-C, which the parent
handles.

Which search wins depends on timing, as the one-step motions' time budgets already make a
single search's plan do; ``race.winner_seed`` with ``searches = 1`` replays the winner's
search alone.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import select
import signal
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .exceptions import RaceError
from .plan import Plan

if TYPE_CHECKING:  # pragma: no cover
    from .search import PlanResult, StancePlanner

log = logging.getLogger(__name__)

RESULT_GRACE_S: float = 30.0
"""Seconds past the common deadline that the parent waits for the copies' results when its
own search found nothing (a copy that reached the goal just before the deadline still merges
its moves and assembles its plan), before it stops them."""

STOP_WAIT_S: float = 2.0
"""Seconds a stopped copy is given to exit after SIGTERM before SIGKILL."""


def racer_seed(seed: int, index: int) -> int:
    """The seed of search ``index`` of a race started with ``seed``: ``seed`` itself for
    search 0, else a 31-bit seed drawn from ``SeedSequence([seed, index])`` (independent
    streams, not neighbouring seeds; never 0, which OMPL reads as "seed from the clock")."""
    if index == 0:
        return int(seed)
    state = np.random.SeedSequence([abs(int(seed)), int(seed) < 0, index]).generate_state(1)
    return int(state[0]) % (2**31 - 2) + 1


@dataclass
class _Copy:
    index: int
    seed: int
    pid: int
    fd: int
    buffer: bytearray
    done: bool = False
    result: dict[str, Any] | None = None


def race(planner: StancePlanner, q_start: np.ndarray, searches: int,
         started: float) -> PlanResult:
    """Run ``searches`` independent searches of ``planner``'s scenario from ``q_start``, in
    this process and ``searches`` − 1 forked copies, until ``planner``'s deadline; the first
    plan found (see the module docstring). Times are counted from ``started``."""
    from .search import PlanResult

    if not hasattr(os, "fork"):  # pragma: no cover - not POSIX
        raise RaceError("parallel searches need os.fork (POSIX)")
    deadline = planner._deadline
    seeds = [racer_seed(planner.settings.seed, i) for i in range(searches)]
    copies: list[_Copy] = []
    try:
        for i in range(1, searches):
            copies.append(_fork(planner, q_start, i, seeds[i], deadline, started))
    except OSError as exn:
        _stop(copies)
        raise RaceError(f"cannot start parallel search: {exn}") from None
    planner.progress(f"race: {searches} searches, seeds {seeds}")

    def someone_found() -> bool:
        _read(copies, 0.0)
        return any(c.result is not None and c.result.get("found") for c in copies)

    try:
        planner._stop = someone_found
        own = planner._search(q_start, started)
        winner: int | None = 0 if own.found else None
        if winner is None:
            # Our search stopped (a copy found a plan) or ran out of time: collect the copies.
            limit = max(deadline, time.perf_counter()) + RESULT_GRACE_S
            while not all(c.done for c in copies) and time.perf_counter() < limit:
                _read(copies, 0.2)
                if any(c.result is not None and c.result.get("found") for c in copies):
                    break
            found = [c for c in copies if c.result is not None and c.result.get("found")]
            if found:
                winner = found[0].index
    finally:
        planner._stop = None
        # Copies that ended without a result (an error, a crash) before any was stopped.
        failed = [c.index for c in copies if c.done and c.result is None]
        _stop(copies)
    record: dict[str, Any] = {
        "searches": searches, "seeds": seeds, "winner": winner,
        "winner_seed": None if winner is None else seeds[winner],
        "failed_copies": failed, "wall_s": time.perf_counter() - started}
    if winner is None or winner == 0:
        own.stats["race"] = record
        if own.plan is not None:
            own.plan.stats["race"] = record
        return own
    copy = next(c for c in copies if c.index == winner)
    assert copy.result is not None
    planner.progress(f"race: search {winner} (seed {seeds[winner]}) found a plan first")
    stats = dict(copy.result["stats"])
    stats["race"] = record
    plan = Plan.from_dict(copy.result["plan"], f"search {winner}")
    plan.stats["race"] = record
    return PlanResult(True, plan, stats, copy.result["message"])


def _fork(planner: StancePlanner, q_start: np.ndarray, index: int, seed: int,
          deadline: float, started: float) -> _Copy:
    parent = os.getpid()
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the copy: search, write the result, exit without the parent's cleanup
        status = 0
        try:
            os.close(read_fd)
            _die_with_parent(parent)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            payload = _run_copy(planner, q_start, seed, deadline, started)
        except BaseException as exn:
            payload = {"found": False, "error": f"{type(exn).__name__}: {exn}"}
            status = 1
        try:
            data = json.dumps(payload).encode()
            view = memoryview(data)
            while view:
                view = view[os.write(write_fd, view):]
            os.close(write_fd)
        except BaseException:
            status = 1
        os._exit(status)
    os.close(write_fd)
    os.set_blocking(read_fd, False)
    return _Copy(index, seed, pid, read_fd, bytearray())


def _run_copy(planner: StancePlanner, q_start: np.ndarray, seed: int, deadline: float,
              started: float) -> dict[str, Any]:
    planner.settings = replace(planner.settings, seed=seed, searches=1)
    planner._deadline = deadline
    planner.rng = np.random.default_rng(seed)
    planner.progress = lambda message: None
    result = planner._search(q_start, started)
    return {"found": result.found, "message": result.message, "stats": result.stats,
            "plan": None if result.plan is None else result.plan.to_dict()}


def _die_with_parent(parent: int) -> None:
    """SIGKILL this copy when the process that forked it dies (Linux); exit now if it
    already has."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:
        os._exit(0)


def _read(copies: list[_Copy], timeout: float) -> None:
    """Read what the copies have written; a copy whose pipe reached its end is done (its
    result parsed, or None if it died without one)."""
    open_fds = [c.fd for c in copies if not c.done]
    if not open_fds:
        return
    ready, _, _ = select.select(open_fds, [], [], timeout)
    for c in copies:
        if c.done or c.fd not in ready:
            continue
        while True:
            try:
                chunk = os.read(c.fd, 1 << 20)
            except BlockingIOError:
                break
            if not chunk:
                c.done = True
                os.close(c.fd)
                try:
                    doc = json.loads(c.buffer)
                except (json.JSONDecodeError, UnicodeDecodeError):
                    doc = None
                if isinstance(doc, dict) and "error" in doc:
                    log.warning("parallel search %d failed: %s", c.index, doc["error"])
                    doc = None
                c.result = doc
                break
            c.buffer += chunk


def _stop(copies: list[_Copy]) -> None:
    """Stop every copy still running and reap them all."""
    for c in copies:
        with contextlib.suppress(ProcessLookupError):
            os.kill(c.pid, signal.SIGTERM)
    limit = time.perf_counter() + STOP_WAIT_S
    for c in copies:
        while True:
            try:
                pid, _ = os.waitpid(c.pid, os.WNOHANG)
            except ChildProcessError:
                break
            if pid:
                break
            if time.perf_counter() > limit:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(c.pid, signal.SIGKILL)
                os.waitpid(c.pid, 0)
                break
            time.sleep(0.01)
        if not c.done:
            c.done = True
            with contextlib.suppress(OSError):
                os.close(c.fd)
