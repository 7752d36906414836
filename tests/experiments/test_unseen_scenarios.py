"""The generality batch (experiments/batches/unseen.toml): scenarios written from the README,
not shipped. Each loads, lists in the batch, and has a start at the planner's margin."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.batch.config import load_batch
from planner.search import DEFAULT_MARGIN
from robots import available_scenarios, find_start_configuration, load_scenario

BATCHES = Path(__file__).resolve().parents[2] / "experiments" / "batches"
FILES = sorted((BATCHES / "unseen").glob("*.toml"))


def test_the_batch_lists_every_unseen_scenario_and_none_is_shipped():
    batch = load_batch(BATCHES / "unseen.toml")
    listed = {Path(s).name for s in batch.scenarios}
    assert listed == {f.name for f in FILES}
    assert len(FILES) >= 10
    assert not {load_scenario(f).name for f in FILES} & set(available_scenarios())


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_every_unseen_scenario_has_a_start_at_the_planners_margin(path):
    sc = load_scenario(path)
    assert sc.description
    _, report = find_start_configuration(sc, seed=1, margin=DEFAULT_MARGIN)
    assert report.feasible, report.reasons()


def test_a_batch_task_starts_at_the_planners_margin():
    """The 70° wall's start found at margin 0 has its CM 4 mm from the region's edge: a batch
    task that looked for its start without the margin had the search refuse it ("the start
    configuration is not valid") on every seed, where `stanceplan plan` found plans."""
    from experiments.batch.config import load_batch
    from experiments.batch.task import run_task

    batch = load_batch(BATCHES / "unseen.toml")
    task = next(t for t in batch.tasks() if t.scenario == "climber-wall70" and t.seed == 1)
    data = {**task.to_dict(), "time_limit": 30.0, "verify": False}
    row = run_task(data)
    assert row["status"] == "found", row["message"]
