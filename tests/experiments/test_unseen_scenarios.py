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
