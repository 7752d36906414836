"""Parallel restarts: independent searches race on the machine's cores; the first plan wins.

The stance-graph search is randomised (the limbs' tie order, transition samples, OMPL), and
its time to a plan is heavy-tailed: talos-stairs seeds 1–10 took 6–60 s in one run, most of
the spread a trap a seed falls into early and escapes late (docs/NOTES.md, sessions 15–18).
A portfolio of k independent runs of a Las Vegas algorithm, stopped at the first success,
takes the minimum of k draws of that time (Luby, Sinclair and Zuckerman, *Optimal speedup of
Las Vegas algorithms*, 1993; Gomes and Selman, *Algorithm portfolios*, AI 2001): on k cores
it cuts the tail most, where one search's luck is worst.

``PlannerSettings(searches=k)`` makes :meth:`planner.StancePlanner.solve` find the start
configuration once (with the given seed), then fork k copies of the planner (``os.fork``:
the robot, the terrain and the collision checker are shared copy-on-write, nothing is rebuilt
or re-imported) and wait for them, using no CPU itself. Search 0 keeps the seed (and the
planner's progress messages), search i runs with :func:`racer_seed` (seed, i); every search
has the same deadline. The odd-numbered searches also flip the order in which an expansion
moves the limbs (:func:`racer_settings`): a portfolio of two strategies, since the free
limbs' placement first is much the faster on some scenarios and much the slower on others
(``PlannerSettings.free_limbs_first``). The first plan found is returned at once, with its search's
statistics and a ``race`` record (the searches' seeds, the winner, copies that failed); the
other searches are stopped. If none finds a plan, search 0's result is returned. A copy sends
its result back as JSON on a pipe (a plan file's form, :meth:`planner.Plan.to_dict`), never as
a pickle. Copies die with the thread that forked them (``PR_SET_PDEATHSIG`` on Linux) and
ignore Ctrl-C, which the waiting process handles: it stops and reaps every copy whatever
ends the wait.

Which search wins depends on timing, as the one-step motions' time budgets already make a
single search's plan do.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import select
import signal
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .exceptions import RaceError
from .plan import Plan

if TYPE_CHECKING:  # pragma: no cover
    from .search import PlannerSettings, PlanResult, StancePlanner

log = logging.getLogger(__name__)

RESULT_GRACE_S: float = 30.0
"""Seconds past the common deadline that the race waits for results (a search that reached
the goal just before the deadline still merges its moves and assembles its plan) before it
stops the copies still running."""

STOP_WAIT_S: float = 2.0
"""Seconds a stopped copy is given to exit after SIGTERM, before SIGKILL."""

REAP_POLL_S: float = 0.01
"""Seconds between checks that a stopped copy has exited."""

READ_CHUNK_BYTES: int = 1 << 20
"""Bytes read from a copy's pipe per call."""

PR_SET_PDEATHSIG: int = 1
"""prctl(2) option: the signal a process gets when the thread that forked it exits."""


def racer_seed(seed: int, index: int) -> int:
    """The seed of search ``index`` of a race started with ``seed``: ``seed`` itself for
    search 0, else a 31-bit seed drawn from ``SeedSequence([|seed|, seed < 0, index])``
    (independent streams, not neighbouring seeds; never 0, which OMPL replaces by 1)."""
    if index == 0:
        return int(seed)
    state = np.random.SeedSequence([abs(int(seed)), int(seed) < 0, index]).generate_state(1)
    return int(state[0]) % (2**31 - 2) + 1


ALTERNATED: tuple[str, ...] = ("free_limbs_first",)
"""The strategy switches (``PlannerSettings`` booleans) that the odd-numbered searches of a
race flip. Side by side, one process per core, seeds 1-10, 60 s, every plan verified
(docs/NOTES.md, session 20): with free limbs placed last, talos-stairs took 114 s summed
(median 9.7 s) against 175-236 s (11.9-19.2 s) first; talos-wall-lean took 8.5-51 s on
seeds 1-4 (one not found) against 0.4-1.0 s. The faster of the two per seed, as the race
takes it: talos-stairs 89-102 s summed (median 8.2-9.7 s), against 153-172 s (11.3-13.0 s)
for the faster of two runs of the default order."""


def racer_settings(settings: PlannerSettings, index: int) -> PlannerSettings:
    """The settings of search ``index`` of a race: one search, :func:`racer_seed`'s seed,
    and for an odd ``index`` each of :data:`ALTERNATED` flipped."""
    flipped: dict[str, Any] = {name: not getattr(settings, name) for name in ALTERNATED} \
        if index % 2 else {}
    return replace(settings, seed=racer_seed(settings.seed, index), searches=1, **flipped)


@dataclass
class _Copy:
    """One forked search: its index and seed, process, the read end of its pipe, the bytes
    read so far, and its parsed result once the pipe has ended (``None``: it failed)."""

    index: int
    seed: int
    pid: int
    fd: int
    buffer: bytearray = field(default_factory=bytearray)
    done: bool = False
    result: dict[str, Any] | None = None
    error: str | None = None


def race(planner: StancePlanner, q_start: np.ndarray, searches: int,
         started: float) -> PlanResult:
    """Run ``searches`` independent searches of ``planner``'s scenario from ``q_start`` in
    forked copies, until ``planner``'s deadline; the first plan found (see the module
    docstring). Times are counted from ``started``.

    Raises:
        RaceError: no copy could be forked, or every search failed with an error.
    """
    if not hasattr(os, "fork"):  # pragma: no cover - not POSIX
        raise RaceError("parallel searches need os.fork (POSIX)")
    deadline = planner._deadline
    settings = [racer_settings(planner.settings, i) for i in range(searches)]
    seeds = [s.seed for s in settings]
    copies: list[_Copy] = []
    winner: _Copy | None = None
    stopped: list[int] = []
    try:
        for i in range(searches):
            copies.append(_fork(planner, q_start, i, settings[i], started))
        planner.progress(f"race: {searches} searches, seeds {seeds}")
        limit = deadline + RESULT_GRACE_S
        while winner is None and not all(c.done for c in copies):
            wait = limit - time.perf_counter()
            if wait <= 0:
                break
            _read(copies, wait)
            winner = next((c for c in copies if c.result is not None and c.result["found"]),
                          None)
    finally:
        stopped = [c.index for c in copies if not c.done]
        _stop(copies)
    failed = [c.index for c in copies if c.error is not None]
    for c in copies:
        if c.error is not None:
            log.warning("parallel search %d (seed %d) failed: %s", c.index, c.seed, c.error)
    chosen = winner or next((c for c in copies if c.result is not None), None)
    if chosen is None or chosen.result is None:
        raise RaceError("every parallel search failed: " + "; ".join(
            f"search {c.index}: {c.error}" for c in copies))
    record: dict[str, Any] = {
        "searches": searches, "seeds": seeds,
        "strategies": [{name: getattr(s, name) for name in ALTERNATED} for s in settings],
        "winner": None if winner is None else winner.index,
        "winner_seed": None if winner is None else winner.seed,
        "failed": failed, "stopped": stopped, "wall_s": time.perf_counter() - started}
    if winner is not None:
        planner.progress(f"race: search {winner.index} (seed {winner.seed}) found a plan "
                         "first")
    return _result(chosen.result, chosen.index, record)


def _result(doc: dict[str, Any], index: int, record: dict[str, Any]) -> PlanResult:
    """A copy's result document as a :class:`PlanResult`, with the race's record."""
    from .search import PlanResult

    stats = dict(doc["stats"])
    stats["race"] = record
    plan = None
    if doc["plan"] is not None:
        plan = Plan.from_dict(doc["plan"], f"search {index}")
        plan.stats["race"] = record
    return PlanResult(bool(doc["found"]), plan, stats, str(doc["message"]))


def _fork(planner: StancePlanner, q_start: np.ndarray, index: int,
          settings: PlannerSettings, started: float) -> _Copy:
    """Fork the copy that runs search ``index`` with ``settings`` and writes its result (a JSON
    document: found, message, stats, plan; or an error) to a pipe, then exits."""
    parent = os.getpid()
    read_fd, write_fd = os.pipe()
    try:
        pid = os.fork()
    except OSError as exn:
        os.close(read_fd)
        os.close(write_fd)
        raise RaceError(f"cannot start parallel search {index}: {exn}") from None
    if pid == 0:  # the copy: search, write the result, exit without the parent's clean-up
        status = 0
        try:
            os.close(read_fd)
            _die_with_parent(parent)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            data = json.dumps(_run_copy(planner, q_start, index, settings, started),
                              default=_plain).encode()
        except BaseException as exn:  # reported to the parent, never raised here
            data = json.dumps({"error": f"{type(exn).__name__}: {exn}"}).encode()
            status = 1
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(write_fd, view):]
            os.close(write_fd)
        except BaseException:  # the parent sees a copy without a result
            status = 1
        os._exit(status)
    os.close(write_fd)
    os.set_blocking(read_fd, False)
    return _Copy(index, settings.seed, pid, read_fd)


def _run_copy(planner: StancePlanner, q_start: np.ndarray, index: int,
              settings: PlannerSettings, started: float) -> dict[str, Any]:
    """Search ``index`` in the copy with its ``settings`` (:func:`racer_settings`): the
    planner re-seeded (search 0 keeps its progress messages; the others are silent)."""
    planner.settings = settings
    planner.rng = np.random.default_rng(settings.seed)
    if index > 0:
        planner.progress = lambda message: None
    result = planner._search(q_start, started)
    return {"found": result.found, "message": result.message, "stats": result.stats,
            "plan": None if result.plan is None else result.plan.to_dict()}


def _plain(value: Any) -> Any:
    """JSON form of the NumPy values a search's statistics may hold."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON: {type(value).__name__}")


def die_with_parent_thread() -> None:
    """Ask the kernel for SIGKILL when the thread that started this process exits
    (``PR_SET_PDEATHSIG``; Linux only, a no-op elsewhere). Used by race copies and by batch
    task processes (:mod:`experiments.batch.isolated`)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _die_with_parent(parent: int) -> None:
    """SIGKILL this copy when the thread that forked it exits; exit now if the process that
    forked it already has (it died before the request took effect)."""
    die_with_parent_thread()
    if os.getppid() != parent:
        os._exit(0)


def _read(copies: list[_Copy], timeout: float) -> None:
    """Wait up to ``timeout`` s for a copy to write, and read what the copies have written;
    a copy whose pipe has ended is done, with its result parsed, or its error."""
    open_fds = [c.fd for c in copies if not c.done]
    if not open_fds:
        return
    ready, _, _ = select.select(open_fds, [], [], timeout)
    for c in copies:
        if c.done or c.fd not in ready:
            continue
        while True:
            try:
                chunk = os.read(c.fd, READ_CHUNK_BYTES)
            except BlockingIOError:
                break
            if chunk:
                c.buffer += chunk
                continue
            c.done = True
            os.close(c.fd)
            try:
                doc = json.loads(c.buffer)
            except (json.JSONDecodeError, UnicodeDecodeError):
                doc = None
            if not isinstance(doc, dict) or "error" in doc or "found" not in doc:
                c.error = str(doc["error"]) if isinstance(doc, dict) and "error" in doc \
                    else "it exited without a result"
            else:
                c.result = doc
            c.buffer = bytearray()
            break


def _stop(copies: list[_Copy]) -> None:
    """Stop every copy still running (SIGTERM, then SIGKILL after :data:`STOP_WAIT_S`), reap
    them all and close their pipes."""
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
                with contextlib.suppress(ChildProcessError):
                    os.waitpid(c.pid, 0)
                break
            time.sleep(REAP_POLL_S)
        if not c.done:
            c.done = True
            with contextlib.suppress(OSError):
                os.close(c.fd)
