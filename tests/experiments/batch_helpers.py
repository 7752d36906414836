"""Small, deterministic planning tasks for the batch tests (real planner, real scenarios).

* ``easy``: climber-wall whose goal holds at the start: found, 0 stance changes, verified.
* ``stuck``: climber-wall whose goal (CM 3.6 m up, above the wall's top holds at 2.94 m but
  within the robot's loose reach bound, so that the file loads) cannot be reached: not found
  at the limit.
* ``broken``: climber-wall whose start stance puts a foot 2 m away: the task raises
  ``NoFeasibleConfiguration``.
"""

from __future__ import annotations

import json
import sqlite3
import time
import tomllib
from pathlib import Path

from robots.scenario import SCENARIO_DIR


def write_scenarios(folder: Path) -> dict[str, Path]:
    """The three scenario files (JSON) in ``folder``."""
    base = tomllib.loads((SCENARIO_DIR / "climber-wall.toml").read_text())
    easy = json.loads(json.dumps(base))
    easy["name"], easy["goal"] = "easy", {"cm_min": [-10.0, -10.0, -10.0]}
    stuck = json.loads(json.dumps(base))
    stuck["name"], stuck["goal"] = "stuck", {"cm_min": [-10.0, -10.0, 3.6]}
    broken = json.loads(json.dumps(base))
    broken["name"] = "broken"
    broken["start"]["stance"]["hl"] = "h11_4"
    paths = {}
    for d in (easy, stuck, broken):
        p = folder / f"{d['name']}.json"
        p.write_text(json.dumps(d))
        paths[d["name"]] = p
    return paths


def write_batch(folder: Path, scenarios: list[str], *, seeds: list[int] | None = None,
                equilibrium: tuple[str, ...] = ("test-sample",), time_limit: float = 1.0,
                extra: str = "", name: str = "batch.toml") -> Path:
    """A batch file over scenario files of :func:`write_scenarios` (paths relative to it)."""
    seeds = seeds or [1]
    text = (f"[grid]\nscenarios = {json.dumps([f'{s}.json' for s in scenarios])}\n"
            f"seeds = {json.dumps(seeds)}\nequilibrium = {json.dumps(list(equilibrium))}\n"
            f"planners = [\"KPIECE1\"]\ntime_limit = {time_limit}\n{extra}")
    p = folder / name
    p.write_text(text)
    return p


def stored_rows(folder: Path) -> list[dict]:
    """The store's rows, read with plain sqlite3 (independently of ResultsStore)."""
    db = sqlite3.connect(folder / "results.sqlite")
    db.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in db.execute("SELECT * FROM tasks")]
    finally:
        db.close()


def wait_for(predicate, timeout: float, interval: float = 0.2) -> bool:
    """Poll until ``predicate()`` is true; whether it became true in time."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if predicate():
                return True
        except sqlite3.Error:
            pass
        time.sleep(interval)
    return False
