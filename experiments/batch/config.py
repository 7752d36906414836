"""Batch files: a grid of planning tasks, read from TOML.

Format (only ``[grid]`` is required; every other table and key is optional)::

    [batch]
    name = "planning"                   # default: the file's stem
    description = "..."

    [grid]                              # the task grid: the product of these lists
    scenarios = ["climber-wall", "my/scenario.toml"]   # shipped names or files (relative
                                        # paths: from the batch file's folder)
    seeds = [1, 2, 3]                   # or {first = 1, count = 10}; 1 ≤ seed < 2**32
    equilibrium = ["test-sample", "socp", "project", "polygon", "linear"]
    planners = ["KPIECE1", "RRTConnect"]   # OMPL planners of the one-step motions
                                        # (default "RRTConnect+KPIECE1")
    time_limit = 60                     # s per search; a list makes it a grid dimension

    [settings]                          # planner.PlannerSettings fields; a list sweeps them
    resolution = 0.05
    step_time_limit = 0.6
    guided = [true, false]
    torque_limits = [false, true]       # bool settings take true/false (robots.torques)

    [run]
    verify = true                       # re-check every found plan (stanceplan verify)
    timeout = 300                       # s per task before it is killed
                                        # (default 2 × time_limit + 120)

Unknown tables and keys are errors naming the file and the key. Every scenario is loaded
when the file is read (so a typo fails at once, not at 3 a.m.), and its parsed content — not
its path — goes into the task, so a task runs the same on any machine of a cluster and a
changed scenario file gives new tasks.
"""

from __future__ import annotations

import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .errors import BatchError
from .task import Task

MAX_TASKS: int = 100_000
"""Largest grid a batch file may name (a typo such as ``count = 10000000000`` is an error, not
an hour of building a task list)."""

MAX_SEED: int = 2**32 - 1
"""OMPL's seeds are 32-bit unsigned (``planner.search.MAX_SEED``), and OMPL replaces 0 by 1: a
batch's seeds are 1…MAX_SEED, so that no two tasks share OMPL's stream."""

QUICK_TIME_LIMIT: float = 5.0
"""Time limit (s) of a ``--quick`` run's tasks."""

_TOP = {"batch", "grid", "settings", "run"}
_BATCH = {"name", "description"}
_GRID = {"scenarios", "seeds", "equilibrium", "planners", "time_limit"}
_GRID_REQUIRED = ("scenarios", "seeds", "equilibrium", "time_limit")
_RUN = {"verify", "timeout"}
_SETTINGS_EXCLUDED = {"time_limit", "seed", "equilibrium", "planner"}  # grid dimensions


@dataclass(frozen=True)
class BatchConfig:
    """A parsed batch file: its grid and the tasks it expands to."""

    path: str
    name: str
    description: str
    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    equilibrium: tuple[str, ...]
    planners: tuple[str, ...]
    time_limits: tuple[float, ...]
    settings: dict[str, tuple[Any, ...]]
    verify: bool
    timeout: float | None
    text: str = field(repr=False, default="")
    scenario_data: dict[str, dict[str, Any]] = field(repr=False, default_factory=dict)

    def quick(self, time_limit: float = QUICK_TIME_LIMIT) -> BatchConfig:
        """A smoke run of this batch: its first scenario, seed and planner, the first value of
        each settings sweep, every backend, time limits capped at ``time_limit`` s."""
        import dataclasses

        return dataclasses.replace(
            self, name=f"{self.name} (quick)", scenarios=self.scenarios[:1],
            seeds=self.seeds[:1], planners=self.planners[:1],
            time_limits=(min(self.time_limits[0], time_limit),),
            settings={k: v[:1] for k, v in self.settings.items()})

    def tasks(self) -> list[Task]:
        """The grid's tasks, in a stable order (scenario, seed, backend, planner, ...)."""
        names = sorted(self.settings)
        sweeps = [self.settings[n] for n in names]
        # Tasks and reports name a scenario by its `name`, unless two grid entries share one.
        given = {s: str(self.scenario_data[s].get("name", s)) for s in self.scenarios}
        shared = {n for n in given.values() if list(given.values()).count(n) > 1}
        label = {s: (s if n in shared else n) for s, n in given.items()}
        out = []
        for scen, seed, limit, backend, planner, *values in itertools.product(
                self.scenarios, self.seeds, self.time_limits, self.equilibrium, self.planners,
                *sweeps):
            timeout = self.timeout if self.timeout is not None else 2.0 * limit + 120.0
            out.append(Task(scenario=label[scen], scenario_data=self.scenario_data[scen],
                            seed=seed,
                            equilibrium=backend, planner=planner, time_limit=limit,
                            settings=dict(zip(names, values, strict=True)),
                            verify=self.verify, timeout=timeout))
        return out


def _settings_fields() -> dict[str, Any]:
    from planner import PlannerSettings

    return {f.name: f.default for f in fields(PlannerSettings)
            if f.name not in _SETTINGS_EXCLUDED}


def _check_keys(table: Any, allowed: set[str], where: str, path: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise BatchError("must be a table", path=path, key=where)
    for key in table:
        if key not in allowed:
            raise BatchError(f"unknown key (allowed: {', '.join(sorted(allowed))})", path=path,
                             key=f"{where}.{key}" if where else key)
    return table


def _list(value: Any, key: str, path: str) -> list[Any]:
    items = value if isinstance(value, list) else [value]
    if not items:
        raise BatchError("must not be empty", path=path, key=key)
    _no_repeats(items, key, path)
    return items


def _no_repeats(items: list[Any] | tuple[Any, ...], key: str, path: str) -> None:
    if len({json.dumps(v, sort_keys=True) for v in items}) != len(items):
        raise BatchError("has repeated values", path=path, key=key)


def _names(value: Any, key: str, path: str, available: Any, what: str) -> list[str]:
    names = _list(value, key, path)
    for n in names:
        if not isinstance(n, str) or n not in available:
            raise BatchError(f"unknown {what} {n!r}; available: {', '.join(available)}",
                             path=path, key=key)
    return names


def _seeds(value: Any, path: str) -> tuple[int, ...]:
    key = "grid.seeds"
    if isinstance(value, dict):
        _check_keys(value, {"first", "count"}, key, path)
        first, count = value.get("first", 1), value.get("count", 0)
        if not _is_int(first) or not _is_int(count) or count < 1:
            raise BatchError("needs an integer 'first' and a positive integer 'count'",
                             path=path, key=key)
        if count > MAX_TASKS:
            raise BatchError(f"count {count} is more than {MAX_TASKS} tasks", path=path, key=key)
        seeds = list(range(first, first + count))
    else:
        seeds = _list(value, key, path)
    for s in seeds:
        if not _is_int(s) or not 1 <= s <= MAX_SEED:
            raise BatchError(f"seeds are integers from 1 to {MAX_SEED}, not {s!r}", path=path,
                             key=key)
    return tuple(seeds)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _positive(value: Any, key: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value <= 0:
        raise BatchError(f"must be a positive number of seconds, not {value!r}", path=path,
                         key=key)
    return float(value)


_POSITIVE_INT_SETTINGS = {"searches"}
"""Whole-number settings that must be at least 1 (the others may be 0)."""

_NONNEGATIVE_SETTINGS = {"margin"}
"""Float settings for which 0 is meaningful (no equilibrium margin); the others must be > 0."""


def _setting_values(name: str, value: Any, default: Any, path: str) -> tuple[Any, ...]:
    key = f"settings.{name}"
    values = _list(value, key, path)
    kind = type(default)
    floor_ok = name in _NONNEGATIVE_SETTINGS
    out = []
    for v in values:
        if kind is bool:
            ok = isinstance(v, bool)
        elif kind is int:
            ok = isinstance(v, int) and not isinstance(v, bool) \
                and v >= (1 if name in _POSITIVE_INT_SETTINGS else 0)
        elif kind is float:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
                and (v > 0 or (floor_ok and v == 0))
            v = float(v) if ok else v
        else:  # pragma: no cover - every PlannerSettings field is bool, int or float
            ok = isinstance(v, kind)
        if not ok:
            bound = ((' (≥ 0)' if floor_ok else ' (positive)') if kind is float
                     else (' (≥ 1)' if name in _POSITIVE_INT_SETTINGS else ' (≥ 0)')
                     if kind is int else '')
            raise BatchError(f"expects {kind.__name__} values{bound}"
                             f", not {v!r}",
                             path=path, key=key)
        out.append(v)
    return tuple(out)


def load_batch(path: str | Path) -> BatchConfig:
    """Read and check a batch file (raises :class:`BatchError` naming the file and key)."""
    from planner.equilibrium_backends import BACKENDS
    from planner.one_step import PLANNERS, PORTFOLIO
    from robots import load_scenario
    from robots.exceptions import RobotError

    p = Path(path)
    spath = str(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise BatchError("no such batch file", path=spath) from None
    except (OSError, UnicodeDecodeError) as exn:
        raise BatchError(f"cannot read: {getattr(exn, 'strerror', None) or exn}",
                         path=spath) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exn:
        raise BatchError(f"malformed TOML: {exn}", path=spath) from None
    _check_keys(raw, _TOP, "", spath)
    if "grid" not in raw:
        raise BatchError("missing table [grid]", path=spath)
    batch = _check_keys(raw.get("batch", {}), _BATCH, "batch", spath)
    grid = _check_keys(raw["grid"], _GRID, "grid", spath)
    run = _check_keys(raw.get("run", {}), _RUN, "run", spath)
    defaults = _settings_fields()
    settings_raw = _check_keys(raw.get("settings", {}), set(defaults), "settings", spath)
    for key in _GRID_REQUIRED:
        if key not in grid:
            raise BatchError("missing key", path=spath, key=f"grid.{key}")

    scenarios = _list(grid["scenarios"], "grid.scenarios", spath)
    data: dict[str, dict[str, Any]] = {}
    for s in scenarios:
        if not isinstance(s, str) or not s:
            raise BatchError(f"scenarios are names or paths, not {s!r}", path=spath,
                             key="grid.scenarios")
        try:
            candidate = Path(s) if Path(s).is_absolute() else p.parent / s
            source = candidate if candidate.is_file() else Path(s)
            scenario = load_scenario(source if source.is_file() else s)
        except RobotError as exn:
            raise BatchError(str(exn), path=spath, key="grid.scenarios") from None
        except OSError as exn:
            raise BatchError(f"{s[:80]!r}: {exn.strerror or exn}", path=spath,
                             key="grid.scenarios") from None
        data[s] = scenario.source_data()
    backends = _names(grid["equilibrium"], "grid.equilibrium", spath, list(BACKENDS),
                      "equilibrium backend")
    planners = _names(grid.get("planners", [PORTFOLIO]), "grid.planners", spath, list(PLANNERS),
                      "planner")
    limits = tuple(_positive(v, "grid.time_limit", spath)
                   for v in _list(grid["time_limit"], "grid.time_limit", spath))
    _no_repeats(limits, "grid.time_limit", spath)
    settings = {name: _setting_values(name, v, defaults[name], spath)
                for name, v in settings_raw.items()}
    for name, values in settings.items():
        _no_repeats(values, f"settings.{name}", spath)
    verify = run.get("verify", True)
    if not isinstance(verify, bool):
        raise BatchError(f"must be true or false, not {verify!r}", path=spath, key="run.verify")
    timeout = _positive(run["timeout"], "run.timeout", spath) if "timeout" in run else None
    seeds = _seeds(grid["seeds"], spath)
    size = len(scenarios) * len(seeds) * len(backends) * len(planners) * len(limits)
    for values in settings.values():
        size *= len(values)
    if size > MAX_TASKS:
        raise BatchError(f"the grid has {size} tasks, more than {MAX_TASKS}", path=spath,
                         key="grid")
    name = batch.get("name", p.stem)
    description = batch.get("description", "")
    for key, v in (("batch.name", name), ("batch.description", description)):
        if not isinstance(v, str):
            raise BatchError("must be a string", path=spath, key=key)
    return BatchConfig(path=spath, name=name, description=description,
                       scenarios=tuple(scenarios), seeds=seeds,
                       equilibrium=tuple(backends), planners=tuple(planners),
                       time_limits=limits, settings=settings, verify=verify, timeout=timeout,
                       text=text, scenario_data=data)
