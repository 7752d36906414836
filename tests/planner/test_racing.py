"""Parallel restarts (planner.racing): forked searches race, the first plan wins."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from experiments.cli import main
from planner import (
    PlannerError,
    PlannerSettings,
    RaceError,
    StancePlanner,
    racing,
    verify_plan,
)
from planner.racing import ALTERNATED, racer_seed, racer_settings
from robots import find_start_configuration, load_scenario

ROOT = Path(__file__).resolve().parents[2]


def _children(pid: int) -> set[int]:
    """Processes whose parent is ``pid``, zombies (exited, not reaped) included."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(entry.name))
    return out


@pytest.fixture
def no_copies_left():
    """The test leaves no child process of this one behind, running or unreaped (other
    tests' servers, started before, are left alone)."""
    before = _children(os.getpid())
    yield
    assert _children(os.getpid()) <= before


@pytest.fixture(scope="module")
def slope():
    sc = load_scenario("hyq-slope")
    q0, _ = find_start_configuration(sc, seed=1)
    return sc, q0


def test_odd_searches_flip_the_strategy_and_every_search_is_one_search():
    base = PlannerSettings(seed=5, searches=4, time_limit=12.0)
    raced = [racer_settings(base, i) for i in range(4)]
    assert [s.seed for s in raced] == [racer_seed(5, i) for i in range(4)]
    assert [s.free_limbs_first for s in raced] == [True, False, True, False]
    assert all(s.searches == 1 and s.time_limit == 12.0 for s in raced)
    # Relative to the caller's choice: the other strategy, whichever that is.
    other = PlannerSettings(seed=5, free_limbs_first=False)
    assert [racer_settings(other, i).free_limbs_first for i in range(2)] == [False, True]
    assert set(ALTERNATED) <= {f.name for f in dataclasses.fields(PlannerSettings)}


def test_racer_seeds_are_the_seed_then_independent_nonzero_streams():
    assert racer_seed(7, 0) == 7
    seeds = [racer_seed(7, i) for i in range(1, 50)]
    assert len(set(seeds)) == 49 and all(0 < s < 2**31 for s in seeds)
    assert seeds == [racer_seed(7, i) for i in range(1, 50)]  # deterministic
    assert racer_seed(8, 1) not in seeds and racer_seed(-7, 1) != racer_seed(7, 1)


def test_a_race_returns_a_verified_plan_and_leaves_no_process_behind(slope, no_copies_left):
    sc, q0 = slope
    result = StancePlanner(sc, PlannerSettings(time_limit=60, seed=1, searches=2)).solve(q0)
    assert result.found, result.message
    race = result.stats["race"]
    assert race["searches"] == 2 and race["seeds"] == [1, racer_seed(1, 1)]
    assert race["strategies"] == [{"free_limbs_first": True}, {"free_limbs_first": False}]
    assert race["winner"] in (0, 1) and race["winner_seed"] == race["seeds"][race["winner"]]
    assert result.stats["seed"] == race["winner_seed"]  # the winner's own statistics
    assert result.plan.stats["race"] == race and race["failed"] == []
    assert np.allclose(result.plan.steps[0].path[0], q0)  # every search starts where asked
    assert verify_plan(result.plan).ok


class _Scripted(StancePlanner):
    """A planner whose searches do what the test says, per search index (the seed tells
    them apart: search 0 keeps the planner's seed)."""

    first_seed: int
    behaviour: dict[int, str]

    def _search(self, q_start, started):
        index = next(i for i in range(8) if racer_seed(self.first_seed, i) == self.settings.seed)
        what = self.behaviour.get(index, "search")
        if what == "wait":  # until the deadline: another search must win
            while time.perf_counter() < self._deadline:
                time.sleep(0.01)
            return self._result(None, started, "waited")
        if what == "raise":
            raise RuntimeError("this search fails")
        if what == "exit":
            os._exit(7)  # dies without a word
        if what == "hang":  # ignores SIGTERM and never ends: only SIGKILL stops it
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            while True:
                time.sleep(1)
        return super()._search(q_start, started)


def _scripted(sc, behaviour, **settings):
    planner = _Scripted(sc, PlannerSettings(seed=3, **settings))
    planner.first_seed, planner.behaviour = 3, behaviour
    return planner


def test_a_copys_plan_comes_back_whole_and_verifies(slope, no_copies_left):
    sc, q0 = slope
    result = _scripted(sc, {0: "wait"}, time_limit=60, searches=2).solve(q0)
    assert result.found
    race = result.stats["race"]
    assert race["winner"] == 1 and race["winner_seed"] == racer_seed(3, 1)
    assert race["stopped"] == [0] and race["failed"] == []
    assert result.stats["seed"] == racer_seed(3, 1)
    assert result.stats["search"]["nodes_expanded"] >= 1
    assert np.allclose(result.plan.steps[0].path[0], q0)
    assert verify_plan(result.plan).ok


@pytest.mark.parametrize("how", ["raise", "exit"])
def test_a_failing_search_does_not_stop_the_race(slope, no_copies_left, how):
    sc, q0 = slope
    result = _scripted(sc, {1: how}, time_limit=60, searches=3).solve(q0)
    assert result.found
    race = result.stats["race"]
    assert race["failed"] == [1] and race["winner"] in (0, 2)


def test_every_search_failing_is_a_race_error(slope, no_copies_left):
    sc, q0 = slope
    with pytest.raises(RaceError, match="this search fails"):
        _scripted(sc, {0: "raise", 1: "raise"}, time_limit=60, searches=2).solve(q0)


def test_a_search_that_will_not_stop_is_killed(slope, no_copies_left, monkeypatch):
    """A copy that ignores SIGTERM and never reports: the race ends its grace period after
    the deadline, and the copy is killed (SIGKILL) and reaped."""
    monkeypatch.setattr(racing, "RESULT_GRACE_S", 0.5)
    monkeypatch.setattr(racing, "STOP_WAIT_S", 0.3)
    sc, q0 = slope
    result = _scripted(sc, {0: "hang", 1: "wait"}, time_limit=1.0, searches=2).solve(q0)
    race = result.stats["race"]
    assert not result.found and race["winner"] is None and race["stopped"] == [0]
    assert result.message == "waited"  # search 1's result: search 0 has none


def test_a_race_without_a_plan_ends_at_its_time_limit(slope, no_copies_left):
    sc, q0 = slope
    planner = StancePlanner(sc, PlannerSettings(time_limit=2.0, seed=1, searches=2))
    planner._sample = lambda *args, **kwargs: None  # every transition fails, in every copy
    result = planner.solve(q0)
    assert not result.found and result.stats["race"]["winner"] is None
    assert result.stats["race"]["failed"] == [] and result.stats["race"]["stopped"] == []
    assert result.stats["seed"] == 1  # search 0's result


def test_an_interrupted_race_stops_its_copies(slope, no_copies_left, monkeypatch):
    """Ctrl-C while the race waits: the interrupt propagates, every copy is stopped and
    reaped first."""
    sc, q0 = slope
    calls = []

    def interrupted(copies, timeout):
        calls.append(len(copies))
        raise KeyboardInterrupt

    monkeypatch.setattr(racing, "_read", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _scripted(sc, {0: "wait", 1: "wait"}, time_limit=60, searches=2).solve(q0)
    assert calls == [2]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_searches_must_be_a_positive_whole_number(slope, bad):
    sc, q0 = slope
    with pytest.raises(PlannerError, match="searches"):
        StancePlanner(sc, PlannerSettings(searches=bad)).solve(q0)


def test_the_command_line_takes_searches_and_rejects_nonsense(capsys, tmp_path):
    assert main(["plan", "hyq-slope", "--seed", "1", "--searches", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "--searches" in err[0]
    out = tmp_path / "plan.json"
    assert main(["plan", "hyq-slope", "--seed", "1", "--searches", "2", "--quiet",
                 "--out", str(out)]) == 0
    assert "race: search" in capsys.readouterr().out
    assert main(["verify", str(out)]) == 0


def test_copies_die_with_the_process_that_forked_them(tmp_path):
    """A race's process killed outright (SIGKILL: no clean-up runs) takes its copies with it."""
    script = tmp_path / "race.py"
    script.write_text(textwrap.dedent("""
        import time
        from planner import PlannerSettings, StancePlanner
        from robots import load_scenario

        class Stalls(StancePlanner):
            def _search(self, q_start, started):
                time.sleep(120)  # copies that would outlive their parent

        planner = Stalls(load_scenario("hyq-slope"),
                         PlannerSettings(time_limit=120, seed=1, searches=2))
        planner.progress = lambda m: (print(m, flush=True))
        planner.solve()
    """))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                            env=env)
    try:
        line = proc.stdout.readline()  # printed once both copies are forked
        assert line.startswith("race: 2 searches"), line
        copies = _children(proc.pid)
        assert len(copies) == 2
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)

        def alive(pid: int) -> bool:  # neither gone nor a zombie awaiting its new parent
            try:
                return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
            except OSError:
                return False

        deadline = time.monotonic() + 30
        while any(alive(p) for p in copies) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(alive(p) for p in copies)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
