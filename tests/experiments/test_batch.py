"""Batch files, task keys, the results store and the report (no task processes here)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sqlite3
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiments.batch import BatchError, ResultsStore, StoreError, Task, load_batch, task_key
from experiments.batch.report import (
    PROFILE_STAGES,
    stage_profile_summary,
    summarise,
    write_report,
)
from experiments.batch.store import SCHEMA_VERSION
from experiments.batch.task import code_version
from robots import available_scenarios

from .batch_helpers import write_batch, write_scenarios

SHIPPED = Path(__file__).resolve().parents[2] / "experiments" / "batches" / "planning.toml"

MINIMAL = """[grid]
scenarios = ["climber-wall"]
seeds = [1, 2]
equilibrium = ["test-sample", "polygon"]
planners = ["RRTConnect"]
time_limit = 60
"""


def _batch(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "b.toml"
    p.write_text(text)
    return p


def test_minimal_form_expands_to_the_product(tmp_path):
    cfg = load_batch(_batch(tmp_path, MINIMAL))
    tasks = cfg.tasks()
    assert len(tasks) == 4
    assert {(t.seed, t.equilibrium) for t in tasks} == {(1, "test-sample"), (1, "polygon"),
                                                      (2, "test-sample"), (2, "polygon")}
    assert all(t.planner == "RRTConnect" and t.time_limit == 60.0 and t.verify for t in tasks)
    assert all(t.timeout == 2 * 60 + 120 for t in tasks)
    assert len({t.key for t in tasks}) == 4
    assert cfg.name == "b"


def test_shipped_planning_benchmark():
    cfg = load_batch(SHIPPED)
    tasks = cfg.tasks()
    assert len(tasks) == 3 * 10 * 5
    assert set(cfg.equilibrium) == {"test-sample", "socp", "project", "polygon", "linear"}
    assert set(cfg.scenarios) == {"climber-wall", "hyq-slope", "talos-wall-lean"}
    assert cfg.seeds == tuple(range(1, 11)) and cfg.verify


@pytest.mark.parametrize("path", sorted(SHIPPED.parent.glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_batch_file_loads_with_shipped_scenarios(path):
    cfg = load_batch(path)
    assert cfg.tasks()
    shipped = set(available_scenarios())
    assert all(s in shipped or Path(s).exists() or (path.parent / s).exists()
               for s in cfg.scenarios)


def test_the_suites_cover_every_shipped_scenario():
    for name in ("suite.toml", "suite-race.toml", "suite-3.toml"):
        cfg = load_batch(SHIPPED.parent / name)
        # every scenario but the torque-limited one (planned with torque limits in its batch)
        assert set(cfg.scenarios) >= set(available_scenarios()) - {"climber-wall-torques"}


def test_quick_keeps_every_backend_of_one_small_cell(tmp_path):
    text = MINIMAL.replace('["climber-wall"]', '["climber-wall", "hyq-slope"]') + (
        "[settings]\nguided = [true, false]\n")
    quick = load_batch(_batch(tmp_path, text)).quick()
    tasks = quick.tasks()
    assert [(t.scenario, t.seed, t.equilibrium, t.time_limit, t.settings) for t in tasks] == [
        ("climber-wall", 1, "test-sample", 5.0, {"guided": True}),
        ("climber-wall", 1, "polygon", 5.0, {"guided": True})]


def test_settings_lists_and_time_limits_are_grid_dimensions(tmp_path):
    text = MINIMAL.replace("time_limit = 60", "time_limit = [10, 20.5]") + (
        "[settings]\nguided = [true, false]\nresolution = 0.04\n"
        "[run]\ntimeout = 99\nverify = false\n")
    tasks = load_batch(_batch(tmp_path, text)).tasks()
    assert len(tasks) == 4 * 2 * 2
    assert {t.time_limit for t in tasks} == {10.0, 20.5}
    assert {t.settings["guided"] for t in tasks} == {True, False}
    assert all(t.settings["resolution"] == 0.04 and t.timeout == 99 and not t.verify
               for t in tasks)


@pytest.mark.parametrize("text, key", [
    (MINIMAL + "[gird]\n", "gird"),
    (MINIMAL.replace("seeds", "sedes"), "grid.sedes"),
    (MINIMAL + "[settings]\nresolutoin = 1\n", "settings.resolutoin"),
    (MINIMAL + "[run]\nverfy = true\n", "run.verfy"),
    (MINIMAL + "[batch]\nnmae = 'x'\n", "batch.nmae"),
])
def test_unknown_keys_name_file_and_key(tmp_path, text, key):
    p = _batch(tmp_path, text)
    with pytest.raises(BatchError) as exc:
        load_batch(p)
    assert str(p) in str(exc.value) and key in str(exc.value)


@pytest.mark.parametrize("old, new, words", [
    ('"test-sample", "polygon"', '"test-sampel"', "unknown equilibrium backend"),
    ('"RRTConnect"', '"RRTConect"', "unknown planner"),
    ("[1, 2]", "[1, -2]", "integers from 1"),
    ("[1, 2]", "[0]", "integers from 1"),
    ("[1, 2]", "[4294967296]", "integers from 1"),
    ("[1, 2]", "{first = -5, count = 3}", "integers from 1"),
    ("[1, 2]", "{first = 1, count = 10000000000}", "more than 100000"),
    ("[1, 2]", "{first = 1, count = 60000}", "the grid has 120000 tasks"),
    ('"test-sample", "polygon"', '["socp"]', "unknown equilibrium backend"),
    ('"test-sample", "polygon"', "{}", "unknown equilibrium backend"),
    ('"RRTConnect"', "3", "unknown planner"),
    ("time_limit = 60", "time_limit = [60, 60.0]", "repeated"),
    ('["climber-wall"]', '["' + "x" * 5000 + '"]', "grid.scenarios"),
    ("[1, 2]", "[1, 1]", "repeated"),
    ("[1, 2]", "[]", "must not be empty"),
    ("time_limit = 60", "time_limit = 0", "positive number"),
    ("time_limit = 60", "time_limit = 'a'", "positive number"),
    ('["climber-wall"]', '["no-such-scenario"]', "no scenario"),
    ("time_limit = 60", "", "grid.time_limit: missing key"),
])
def test_bad_values_are_batch_errors(tmp_path, old, new, words):
    with pytest.raises(BatchError, match=words):
        load_batch(_batch(tmp_path, MINIMAL.replace(old, new)))


def test_bad_files(tmp_path):
    with pytest.raises(BatchError, match="no such batch file"):
        load_batch(tmp_path / "missing.toml")
    with pytest.raises(BatchError, match="malformed TOML"):
        load_batch(_batch(tmp_path, "[grid\n"))
    with pytest.raises(BatchError, match=r"missing table \[grid\]"):
        load_batch(_batch(tmp_path, "[batch]\nname = 'x'\n"))
    with pytest.raises(BatchError, match=r"settings\.guided: expects bool"):
        load_batch(_batch(tmp_path, MINIMAL + "[settings]\nguided = 1\n"))


def test_scenario_paths_are_relative_to_the_batch_file(tmp_path, monkeypatch):
    sub = tmp_path / "batches"
    sub.mkdir()
    write_scenarios(sub)
    p = write_batch(sub, ["easy", "stuck"])
    monkeypatch.chdir(tmp_path)
    tasks = load_batch(p).tasks()
    # Read from their files, named by their `name` fields in tasks and reports.
    assert [t.scenario for t in tasks] == [t.scenario_data["name"] for t in tasks]
    assert all(not t.scenario.endswith(".json") for t in tasks)
    assert tasks[0].scenario_data["goal"] == {"cm_min": [-10.0, -10.0, -10.0]}


def test_task_keys_depend_on_every_parameter_and_the_code(tmp_path):
    write_scenarios(tmp_path)
    base = load_batch(write_batch(tmp_path, ["easy"])).tasks()[0]
    again = load_batch(write_batch(tmp_path, ["easy"])).tasks()[0]
    assert base.key == again.key  # stable across reads
    variants = [
        Task(**{**base.__dict__, "seed": 2}), Task(**{**base.__dict__, "equilibrium": "socp"}),
        Task(**{**base.__dict__, "planner": "PRM"}), Task(**{**base.__dict__, "time_limit": 2.0}),
        Task(**{**base.__dict__, "settings": {"guided": False}}),
        Task(**{**base.__dict__, "verify": False}),
        Task(**{**base.__dict__, "scenario_data": {**base.scenario_data, "description": "x"}}),
    ]
    assert len({base.key, *(v.key for v in variants)}) == len(variants) + 1
    assert Task(**{**base.__dict__, "timeout": 5.0}).key == base.key  # a bound, not a parameter
    assert task_key(base.params(), code="other") != base.key
    assert base.key == task_key(base.params(), code=code_version())


def test_task_folders_of_dead_batch_processes_are_removed(tmp_path, monkeypatch):
    import tempfile

    from experiments.batch.isolated import TMP_PREFIX, clean_stale_folders

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f"{TMP_PREFIX}{dead.pid}-abc"
    alive = tmp_path / f"{TMP_PREFIX}{os.getppid()}-def"
    for d in (stale, alive):
        d.mkdir()
        (d / "task.json").write_text("{}")
    assert clean_stale_folders() == 1
    assert not stale.exists() and alive.exists()


def test_code_version_names_the_package_and_a_hash():
    version = code_version()
    head, _, digest = version.partition("+")
    assert head and len(digest) == 12 and int(digest, 16) >= 0


# -- the store ---------------------------------------------------------------------------------


def _task(seed: int = 1, backend: str = "test-sample") -> Task:
    return Task(scenario="s", scenario_data={"name": "s"}, seed=seed, equilibrium=backend,
                planner="KPIECE1", time_limit=10.0)


def _row(status: str = "not_found", **kw) -> dict:
    return {"status": status, "message": "m", "time_s": 1.0, "code_version": code_version(),
            "cm_queries": 10, "socps": 1, "hits": 9, "hit_rate": 0.9, "validity_checks": 12,
            "validity_time_s": 0.5, "equilibrium_time_s": 0.1, **kw}


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_store_round_trip_and_no_duplicates(tmp_path):
    with ResultsStore(tmp_path) as store:
        run = store.begin_run(batch_path="b", batch_name="b", batch_text="", code_version="c",
                              executor="x", keys=[_task(1).key, _task(2).key], skipped=0)
        store.record(_task(1), _row("found", plan_json='{"a": 1}', verified=True,
                                    stance_changes=3), run)
        store.record(_task(2), _row("error", error="Traceback ..."), run)
        store.record(_task(2), _row("timeout"), run)  # the same task again: replaces
        store.end_run(run, "complete")
    with ResultsStore(tmp_path, writer=False) as store:
        rows = store.rows()
        assert [r["status"] for r in rows] == ["found", "timeout"]
        assert rows[0]["verified"] is True and rows[0]["stance_changes"] == 3
        assert json.loads((tmp_path / rows[0]["plan_path"]).read_text()) == {"a": 1}
        assert store.runs()[0]["state"] == "complete"
    assert (tmp_path / "results.sqlite").read_bytes()[:16] == b"SQLite format 3\x00"


@settings(max_examples=30)
@given(st.lists(st.tuples(st.integers(0, 5), st.sampled_from(["found", "not_found", "error",
                                                                  "timeout"])), max_size=25),
       st.lists(st.integers(0, 5), max_size=4))
def test_store_matches_a_dictionary_model(events, forgotten):
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        model: dict[str, str] = {}
        for i, (seed, status) in enumerate(events):
            with ResultsStore(tmp) as store:  # reopened between writes, as a resumed batch
                plan = '{"p": 1}' if status == "found" else None
                store.record(_task(seed), _row(status, plan_json=plan), 1)
                model[_task(seed).key] = status
                if i == len(events) // 2:
                    store.forget(_task(s).key for s in forgotten)
                    for s in forgotten:
                        model.pop(_task(s).key, None)
        with ResultsStore(tmp) as store:
            assert store.statuses() == model


def test_store_refuses_a_file_that_is_not_a_database(tmp_path):
    bad = tmp_path / "results.sqlite"
    bad.write_bytes(b"these are not the results you are looking for" * 10)
    before = _digest(bad)
    with pytest.raises(StoreError, match="not an SQLite database"):
        ResultsStore(tmp_path)
    assert _digest(bad) == before


def test_store_refuses_another_sqlite_database(tmp_path):
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute("CREATE TABLE t (x)")
    db.commit()
    db.close()
    before = _digest(tmp_path / "results.sqlite")
    with pytest.raises(StoreError, match="not a stanceplan results store"):
        ResultsStore(tmp_path)
    assert _digest(tmp_path / "results.sqlite") == before


def _filled_store(folder: Path, n: int = 300) -> None:
    with ResultsStore(folder) as store:
        for seed in range(n):
            store.record(_task(seed), _row(error="x" * 500), 1)


def test_store_refuses_a_truncated_database(tmp_path):
    _filled_store(tmp_path)
    path = tmp_path / "results.sqlite"
    data = path.read_bytes()
    assert len(data) > 8192
    path.write_bytes(data[: len(data) // 2])  # a half-written copy
    before = _digest(path)
    with pytest.raises(StoreError, match="corrupt results store"):
        ResultsStore(tmp_path)
    assert _digest(path) == before


def test_store_refuses_damaged_pages(tmp_path):
    _filled_store(tmp_path)
    path = tmp_path / "results.sqlite"
    data = bytearray(path.read_bytes())
    for page in range(2, len(data) // 4096):  # scribble over every page's header but the first
        data[page * 4096: page * 4096 + 12] = b"\xff" * 12
    path.write_bytes(bytes(data))
    with pytest.raises(StoreError, match="corrupt results store"):
        ResultsStore(tmp_path)


def test_torn_write_ahead_log_is_recovered_up_to_the_last_commit(tmp_path):
    """A crash mid-write leaves the database plus its WAL with a torn tail: SQLite replays the
    complete commits and drops the tail."""
    live, crashed = tmp_path / "live", tmp_path / "crashed"
    store = ResultsStore(live)
    for seed in range(5):
        store.record(_task(seed), _row(), 1)
    crashed.mkdir()
    for name in ("results.sqlite", "results.sqlite-wal"):  # what kill -9 leaves on disk
        shutil.copy(live / name, crashed / name)
    store.close()
    with open(crashed / "results.sqlite-wal", "ab") as f:
        f.write(b"\x37\x7f\x06\x82" + b"\x00" * 100)  # half a frame of a next commit
    with ResultsStore(crashed) as again:
        assert len(again.statuses()) == 5


def test_a_store_killed_before_its_first_commit_is_initialised(tmp_path):
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute("PRAGMA journal_mode = WAL")  # what creation does before its transaction
    db.close()
    assert (tmp_path / "results.sqlite").stat().st_size > 0
    with ResultsStore(tmp_path) as store:
        store.record(_task(1), _row(), 1)
        assert len(store.statuses()) == 1


def test_missing_plan_files_are_repaired_by_running_again(tmp_path):
    with ResultsStore(tmp_path) as store:
        store.record(_task(1), _row("found", plan_json="{}"), 1)
        store.record(_task(2), _row("found", plan_json="{}"), 1)
    (tmp_path / "plans" / f"{_task(1).key}.json").unlink()
    (tmp_path / "plans" / "leftover.json.tmp").write_text("{")
    with ResultsStore(tmp_path) as store:
        assert store.statuses() == {_task(2).key: "found"}
        assert store.repairs and "run again" in store.repairs[0]
    assert not (tmp_path / "plans" / "leftover.json.tmp").exists()


def test_one_writer_at_a_time(tmp_path):
    with ResultsStore(tmp_path), pytest.raises(StoreError, match="another batch process"):
        ResultsStore(tmp_path)
    with ResultsStore(tmp_path):  # released
        pass


def test_reader_needs_a_store(tmp_path):
    with pytest.raises(StoreError, match="no results store"):
        ResultsStore(tmp_path, writer=False)


# -- the report --------------------------------------------------------------------------------


def test_summary_against_hand_computation(tmp_path):
    with ResultsStore(tmp_path) as store:
        for seed, t in enumerate([2.0, 4.0, 6.0], start=1):
            store.record(_task(seed), _row("found", time_s=t, plan_json="{}", verified=seed != 3,
                                           stance_changes=seed), 1)
        store.record(_task(4), _row("not_found", time_s=10.0, cm_queries=30, hit_rate=0.5), 1)
        store.record(_task(5), _row("timeout", cm_queries=None, socps=None, hits=None,
                                    time_s=None, validity_time_s=None), 1)
        store.record(_task(1, "polygon"), _row("not_found", time_s=10.0, socps=0, hits=10,
                                               hit_rate=1.0), 1)
        store.begin_run(batch_path="b", batch_name="hand", batch_text="", code_version="c",
                        executor="x", keys=[_task(s).key for s in range(1, 6)]
                        + [_task(1, "polygon").key], skipped=0)
    result = write_report(tmp_path)
    ts, poly = result["summary"]
    assert (ts["equilibrium"], poly["equilibrium"]) == ("test-sample", "polygon")
    assert ts["tasks"] == 5 and ts["found"] == 3 and ts["timeouts"] == 1
    assert ts["success_rate"] == pytest.approx(3 / 5)
    assert ts["time_median_s"] == pytest.approx(4.0)
    assert ts["time_p90_s"] == pytest.approx(5.6)
    assert ts["socps_per_query"] == pytest.approx(4 / 60)   # the 4 tasks that ran
    assert ts["cache_hit_rate"] == pytest.approx((3 * 10 * 0.9 + 30 * 0.5) / 60)
    assert ts["validity_us_per_check"] == pytest.approx(1e6 * 2.0 / 48)
    assert ts["plans_failing_verify"] == 1 and ts["verify_fail_fraction"] == pytest.approx(1 / 3)
    assert ts["stance_changes_median"] == 2
    assert poly["success_rate"] == 0 and poly["cache_hit_rate"] == 1.0
    out = tmp_path / "report"
    for name in ("tasks.csv", "summary.csv", "summary.md", "report.md",
                 "success_vs_time_limit.png", "time_distribution.png", "tasks.parquet"):
        assert (out / name).stat().st_size > 0, name
    import pyarrow.parquet as pq

    assert pq.read_table(out / "tasks.parquet").num_rows == 6
    (pooled_ts, pooled_poly) = result["by_backend"]
    assert pooled_ts["scenario"] == "all" and pooled_ts["tasks"] == 5
    assert (out / "summary_by_backend.md").exists()
    assert "| test-sample |" in (out / "summary.md").read_text()
    assert "timeout" in (out / "report.md").read_text()


def test_summary_of_rows_is_grouped_per_settings():
    rows = [{"scenario": "s", "equilibrium": "socp", "planner": "P", "time_limit": 1.0,
             "settings": {"guided": g}, "status": "found", "time_s": 1.0, "cm_queries": 1,
             "socps": 1, "hits": 0, "hit_rate": 0.0, "validity_checks": 1, "validity_time_s": 0.1,
             "equilibrium_time_s": 0.1, "verified": True, "stance_changes": 1}
            for g in (True, False)]
    assert [r["settings"] for r in summarise(rows)] == ["guided=False", "guided=True"]


def test_report_of_an_empty_store(tmp_path):
    ResultsStore(tmp_path).close()
    with pytest.raises(StoreError, match="no finished tasks"):
        write_report(tmp_path)


def test_a_zero_margin_is_a_setting_but_a_negative_one_is_not(tmp_path):
    tasks = load_batch(_batch(tmp_path, MINIMAL + "[settings]\nmargin = [0.0, 0.01]\n")).tasks()
    assert sorted({t.settings["margin"] for t in tasks}) == [0.0, 0.01]
    with pytest.raises(BatchError, match=r"settings\.margin: expects float values \(≥ 0\)"):
        load_batch(_batch(tmp_path, MINIMAL + "[settings]\nmargin = -0.01\n"))
    with pytest.raises(BatchError, match=r"settings\.resolution: expects float values \(positive"):
        load_batch(_batch(tmp_path, MINIMAL + "[settings]\nresolution = 0.0\n"))


def test_searches_is_a_whole_number_of_at_least_one(tmp_path):
    tasks = load_batch(_batch(tmp_path, MINIMAL + "[settings]\nsearches = [1, 2]\n")).tasks()
    assert sorted({t.settings["searches"] for t in tasks}) == [1, 2]
    for bad in ("0", "1.5", "true"):
        with pytest.raises(BatchError, match=r"settings\.searches: expects int values \(≥ 1\)"):
            load_batch(_batch(tmp_path, MINIMAL + f"[settings]\nsearches = {bad}\n"))
    with pytest.raises(BatchError, match=r"settings\.random_samples: expects int values \(≥ 0\)"):
        load_batch(_batch(tmp_path, MINIMAL + "[settings]\nrandom_samples = -1\n"))


def test_plan_quality_is_stance_changes_per_metre_of_hold_progress():
    from experiments.batch.report import hold_progress

    holds = [{"position": p} for p in ([0, 0, 0], [0, 0.2, 0], [1.0, 0, 0], [1.0, 0.2, 0])]
    plan = {"holds": holds, "stances": [[{"limb": "a", "hold": 0}, {"limb": "b", "hold": 1}],
                                        [{"limb": "a", "hold": 2}, {"limb": "b", "hold": 3}]],
            "steps": [{"stance": 0, "path": []}, {"stance": 1, "path": []}]}
    assert hold_progress(plan) == pytest.approx(1.0)
    assert hold_progress({**plan, "steps": []}) is None
    base = {"scenario": "s", "equilibrium": "test-sample", "planner": "KPIECE1",
            "time_limit": 60.0, "settings": {}, "status": "found", "time_s": 1.0,
            "validity_time_s": 0.1, "validity_checks": 10, "cm_queries": 10,
            "equilibrium_time_s": 0.01, "socps": 1, "hit_rate": 0.9, "verified": 1,
            "one_step_time_s": 0.5}
    rows = [{**base, "stance_changes": 10, "progress_m": 0.5},
            {**base, "stance_changes": 30, "progress_m": 1.0},
            {**base, "stance_changes": 5, "progress_m": 0.0}]  # no progress: not counted
    (row,) = summarise(rows)
    assert row["stance_changes_per_m_median"] == pytest.approx(25.0)


def _profile(**seconds: float) -> str:
    return json.dumps({k: seconds.get(k, 0.0) for k in PROFILE_STAGES})


def test_stage_profile_shares_are_pooled_over_the_tasks_that_ran(tmp_path):
    with ResultsStore(tmp_path) as store:
        store.record(_task(1), _row("found", plan_json="{}", profile=_profile(
            ompl=3.0, validity_collisions=1.0)), 1)
        store.record(_task(2), _row("not_found", profile=_profile(ompl=1.0, ik=3.0)), 1)
        store.record(_task(3), _row("error", profile=_profile(search=100.0)), 1)  # did not run
        store.begin_run(batch_path="b", batch_name="p", batch_text="", code_version="c",
                        executor="x", keys=[_task(s).key for s in (1, 2, 3)], skipped=0)
    write_report(tmp_path)
    out = tmp_path / "report"
    with ResultsStore(tmp_path, writer=False) as store:
        (row,) = stage_profile_summary(store.rows())
    assert row["tasks"] == 2 and row["seconds_per_task"] == pytest.approx(4.0)
    assert row["ompl"] == pytest.approx(0.5) and row["ik"] == pytest.approx(3 / 8)
    assert row["validity_collisions"] == pytest.approx(1 / 8) and row["search"] == 0
    assert sum(row[k] for k in PROFILE_STAGES) == pytest.approx(1.0)
    assert "## Where the time goes" in (out / "report.md").read_text()
    for name in ("stage_profile.csv", "stage_profile.md", "stage_profile.png"):
        assert (out / name).stat().st_size > 0, name


def test_a_schema_1_store_gains_the_profile_column(tmp_path):
    with ResultsStore(tmp_path) as store:
        store.record(_task(1), _row("not_found", profile=_profile(ompl=1.0)), 1)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute("ALTER TABLE tasks DROP COLUMN profile")
    db.execute("PRAGMA user_version = 1")
    db.commit()
    db.close()
    with ResultsStore(tmp_path, writer=False) as store:  # a reader changes nothing
        assert store.rows()[0]["profile"] is None
    with ResultsStore(tmp_path) as store:  # a writer adds the column
        store.record(_task(2), _row("not_found", profile=_profile(ik=2.0)), 1)
        rows = store.rows()
    assert rows[0]["profile"] is None and json.loads(rows[1]["profile"])["ik"] == 2.0
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    db.close()
