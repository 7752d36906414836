"""Parallel restarts (planner.racing): forked searches race, the first plan wins."""

from __future__ import annotations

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
from planner import PlannerError, PlannerSettings, StancePlanner, verify_plan
from planner.racing import racer_seed
from robots import find_start_configuration, load_scenario

ROOT = Path(__file__).resolve().parents[2]


def _children(pid: int) -> list[int]:
    """Live (not zombie) processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


@pytest.fixture(scope="module")
def slope():
    sc = load_scenario("hyq-slope")
    q0, _ = find_start_configuration(sc, seed=1)
    return sc, q0


def test_racer_seeds_are_the_seed_then_independent_nonzero_streams():
    assert racer_seed(7, 0) == 7
    seeds = [racer_seed(7, i) for i in range(1, 50)]
    assert len(set(seeds)) == 49 and all(0 < s < 2**31 for s in seeds)
    assert seeds == [racer_seed(7, i) for i in range(1, 50)]  # deterministic
    assert racer_seed(8, 1) not in seeds and racer_seed(-7, 1) != racer_seed(7, 1)


def test_a_race_returns_a_verified_plan_and_leaves_no_process_behind(slope):
    sc, q0 = slope
    result = StancePlanner(sc, PlannerSettings(time_limit=60, seed=1, searches=2)).solve(q0)
    assert result.found, result.message
    race = result.stats["race"]
    assert race["searches"] == 2 and race["seeds"] == [1, racer_seed(1, 1)]
    assert race["winner"] in (0, 1) and race["winner_seed"] == race["seeds"][race["winner"]]
    assert result.plan.stats["race"] == race
    assert race["failed_copies"] == []  # the loser was stopped, not failed
    assert np.allclose(result.plan.steps[0].path[0], q0)  # every search starts where asked
    assert verify_plan(result.plan).ok
    assert _children(os.getpid()) == []


class _ParentWaits(StancePlanner):
    """The search in the process that started the race only waits for a copy's plan, so
    that a copy wins (the copies search as usual)."""

    def _search(self, q_start, started):
        if os.getpid() == self.origin:
            while not self._stop():
                time.sleep(0.01)
            return self._result(None, started, "stopped")
        return super()._search(q_start, started)


def test_a_copys_plan_comes_back_whole_and_verifies(slope):
    sc, q0 = slope
    planner = _ParentWaits(sc, PlannerSettings(time_limit=60, seed=3, searches=2))
    planner.origin = os.getpid()
    result = planner.solve(q0)
    assert result.found
    race = result.stats["race"]
    assert race["winner"] == 1 and race["winner_seed"] == racer_seed(3, 1)
    assert result.stats["seed"] == racer_seed(3, 1)  # the winner's own statistics
    assert result.stats["search"]["nodes_expanded"] >= 1
    assert np.allclose(result.plan.steps[0].path[0], q0)
    assert verify_plan(result.plan).ok
    assert _children(os.getpid()) == []


class _CopiesFail(StancePlanner):
    def _search(self, q_start, started):
        if os.getpid() != self.origin:
            raise RuntimeError("this copy fails")
        return super()._search(q_start, started)


def test_a_failing_copy_does_not_stop_the_race(slope):
    sc, q0 = slope
    planner = _CopiesFail(sc, PlannerSettings(time_limit=60, seed=1, searches=3))
    planner.origin = os.getpid()
    result = planner.solve(q0)
    assert result.found and result.stats["race"]["winner"] == 0
    assert result.stats["race"]["failed_copies"] == [1, 2]


def test_a_race_without_a_plan_ends_at_its_time_limit(slope):
    sc, q0 = slope
    planner = StancePlanner(sc, PlannerSettings(time_limit=2.0, seed=1, searches=2))
    planner._sample = lambda *args, **kwargs: None  # every transition fails, in every copy
    result = planner.solve(q0)
    assert not result.found and result.stats["race"]["winner"] is None
    assert result.stats["race"]["failed_copies"] == []  # the copy reported, empty-handed
    assert _children(os.getpid()) == []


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
        import os, sys, time
        from planner import PlannerSettings, StancePlanner
        from robots import load_scenario

        class Stalls(StancePlanner):
            def _search(self, q_start, started):
                if os.getpid() != ORIGIN:
                    time.sleep(120)  # a copy that would outlive its parent
                while True:
                    time.sleep(0.05)
                    self._stop()

        ORIGIN = os.getpid()
        planner = Stalls(load_scenario("hyq-slope"),
                         PlannerSettings(time_limit=120, seed=1, searches=2))
        planner.progress = lambda m: (print(m, flush=True))
        planner.solve()
    """))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                            env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith("race: 2 searches"), line
        deadline = time.monotonic() + 30
        while not (copies := _children(proc.pid)) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(copies) == 1
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while Path(f"/proc/{copies[0]}").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        # Reparented to init (or a subreaper) and killed: gone, or a zombie awaiting reaping.
        stat = Path(f"/proc/{copies[0]}/stat")
        assert not stat.exists() or stat.read_text().rsplit(")", 1)[1].split()[0] == "Z"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
