"""One task of a batch: plan a scenario with given settings, re-check the plan, return a row.

A task is plain data (:class:`Task`); :func:`run_task` executes it in the current process and
returns the result row as plain data, the plan file's text included, so that a worker on
another machine needs no shared file system. :func:`task_key` identifies a task by a hash of
its parameters and of :func:`code_version`, the hash of the code that decides a task's outcome.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
import traceback
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

STATUSES = ("found", "not_found", "error", "timeout")
"""Outcomes of a task: a plan found, the search ended without one, it raised or crashed, it
was killed at its timeout."""

LOOKUP_BACKENDS = ("project", "polygon", "linear")
"""Backends that answer every query from a precomputed polygon (every query is a hit)."""

_CODE_ROOTS = ("equilibrium", "robots", "planner")
_CODE_FILES = ("experiments/batch/task.py",)
_DEPENDENCIES = ("numpy", "scipy", "clarabel", "pin", "ompl", "example-robot-data", "coal")


@dataclass(frozen=True)
class Task:
    """A grid cell: what to plan and how."""

    scenario: str
    scenario_data: dict[str, Any] = field(repr=False)
    seed: int
    equilibrium: str
    planner: str
    time_limit: float
    settings: dict[str, Any] = field(default_factory=dict)
    verify: bool = True
    timeout: float = 300.0

    def params(self) -> dict[str, Any]:
        """The parameters that decide the outcome (the timeout only bounds it)."""
        return {"scenario": self.scenario, "scenario_data": self.scenario_data,
                "seed": self.seed, "equilibrium": self.equilibrium, "planner": self.planner,
                "time_limit": self.time_limit, "settings": dict(sorted(self.settings.items())),
                "verify": self.verify}

    @property
    def key(self) -> str:
        """Hash of :meth:`params` and :func:`code_version` (20 hex digits)."""
        return task_key(self.params())

    def label(self) -> str:
        """Short human-readable description."""
        extra = "".join(f" {k}={v}" for k, v in sorted(self.settings.items()))
        return (f"{self.scenario} seed {self.seed} {self.equilibrium} {self.planner} "
                f"{self.time_limit:g}s{extra}")

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (what a worker receives)."""
        return {**self.params(), "timeout": self.timeout}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Task:
        """Inverse of :meth:`to_dict`."""
        return cls(**data)


def canonical_json(data: Any) -> str:
    """Deterministic JSON (sorted keys, no spaces; infinities as ``Infinity``)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


def task_key(params: dict[str, Any], code: str | None = None) -> str:
    """The identity of a task: hash of its parameters and the code version."""
    text = canonical_json({"params": params, "code": code or code_version()})
    return hashlib.sha256(text.encode()).hexdigest()[:20]


@lru_cache(maxsize=1)
def code_version() -> str:
    """``VERSION+HASH``: the package version and a hash of the sources that decide a task's
    outcome (``equilibrium/``, ``robots/`` with its data and scenarios, ``planner/`` without
    its viewer, this module) and of the installed versions of the numerical dependencies.
    Editing the report or the command line does not change it; editing the planner does."""
    from importlib.metadata import PackageNotFoundError, version

    root = Path(__file__).resolve().parents[2]
    h = hashlib.sha256()
    files: list[Path] = []
    for name in _CODE_ROOTS:
        files += [p for p in (root / name).rglob("*") if p.is_file()
                  and p.suffix in (".py", ".urdf", ".srdf", ".toml")
                  and "__pycache__" not in p.parts and "view" not in p.relative_to(root).parts]
    files += [root / f for f in _CODE_FILES]
    for p in sorted(files):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    for dep in _DEPENDENCIES:
        try:
            h.update(f"{dep}=={version(dep)}\0".encode())
        except PackageNotFoundError:
            h.update(f"{dep} missing\0".encode())
    try:
        own = version("stanceplan")
    except PackageNotFoundError:  # pragma: no cover - run from a source tree
        own = "0"
    return f"{own}+{h.hexdigest()[:12]}"


def _counts(stats: dict[str, Any], backend: str) -> dict[str, Any]:
    eq = stats["equilibrium"]
    queries = int(eq["queries"])
    if backend in LOOKUP_BACKENDS:  # a precomputed polygon answers every query
        hits, hit_rate = queries, 1.0 if queries else None
    else:  # the testers' own counts: validity queries and the planner's CM-target look-ups
        hits = int(eq.get("hits", 0))
        lookups = int(eq.get("lookups", queries))
        hit_rate = hits / lookups if lookups else None
    search = stats["search"]
    return {
        "validity_checks": int(stats["validity"]["checks"]),
        "validity_time_s": float(stats["validity"].get("time", 0.0)),
        "cm_queries": queries, "socps": int(eq["socps"]), "hits": hits,
        "equilibrium_time_s": float(eq["time_s"]),
        "socps_per_query": eq["socps"] / queries if queries else None,
        "hit_rate": hit_rate,
        "nodes_expanded": int(search["nodes_expanded"]),
        "transitions_tried": int(search["transitions_tried"]),
        "one_step_time_s": float(search["time_one_step"]),
        "profile": json.dumps(stage_profile(stats), sort_keys=True),
    }


def stage_profile(stats: dict[str, Any]) -> dict[str, float]:
    """Seconds per planning stage of a search's ``stats`` (:mod:`planner.profile`), validity
    split into joint limits, equilibrium, collisions and torques (``validity_other``: the
    checks' own overhead); {} for a search that recorded no profile."""
    stages = dict(stats.get("profile") or {})
    if not stages:
        return {}
    v = stats["validity"]
    validity = float(stages.pop("validity", 0.0))
    parts = {"validity_limits": float(v.get("time_limits", 0.0)),
             "validity_equilibrium": float(v.get("time_equilibrium", 0.0)),
             "validity_collisions": float(v.get("time_collisions", 0.0)),
             "validity_torques": float(v.get("torque_time", 0.0))}
    parts["validity_other"] = max(0.0, validity - sum(parts.values()))
    return {**{k: float(t) for k, t in stages.items()}, **parts}


def run_task(data: dict[str, Any]) -> dict[str, Any]:
    """Execute a task in this process; the result row (never raises for a failing task: an
    exception becomes ``status = "error"`` with its message and traceback)."""
    started = time.perf_counter()
    row: dict[str, Any] = {"code_version": code_version(), "host": socket.gethostname(),
                           "pid": os.getpid(), "plan_json": None}
    try:
        row.update(_plan(Task.from_dict(data)))
    except Exception as exn:  # a failing task is a result, not the end of the batch
        row.update(status="error", message=f"{type(exn).__name__}: {exn}",
                   error="".join(traceback.format_exception(exn))[-4000:])
    row["wall_s"] = time.perf_counter() - started
    return row


def _plan(task: Task) -> dict[str, Any]:
    from planner import PlannerSettings, StancePlanner, scenario_world, verify_plan
    from robots import find_start_configuration
    from robots.scenario import scenario_from_dict

    scenario = scenario_from_dict(task.scenario_data, task.scenario)
    settings = PlannerSettings(time_limit=task.time_limit, seed=task.seed,
                               equilibrium=task.equilibrium, planner=task.planner,
                               **task.settings)
    # At the planner's margin, as `stanceplan plan` does: a start found at margin 0 may have
    # its CM within the margin of the region's edge, and the search then refuses it.
    q0, _ = find_start_configuration(scenario, seed=task.seed, margin=settings.margin)
    t0 = time.perf_counter()
    result = StancePlanner(scenario, settings).solve(q0)
    elapsed = time.perf_counter() - t0
    out: dict[str, Any] = {"status": "found" if result.found else "not_found",
                           "message": result.message, "error": None, "time_s": elapsed,
                           **_counts(result.stats, task.equilibrium)}
    if result.plan is None:
        return out
    plan = result.plan
    out["stance_changes"] = plan.stats.get("stance_changes")
    out["configurations"] = sum(len(s.path) for s in plan.steps)
    out["plan_json"] = json.dumps(plan.to_dict(), indent=1)
    if task.verify:
        t1 = time.perf_counter()
        report = verify_plan(plan, scenario_world(scenario))  # in the scenario's world too
        out.update(verified=bool(report.ok), not_in_equilibrium=report.not_in_equilibrium,
                   collisions=report.collisions, verify_time_s=time.perf_counter() - t1)
    return out
