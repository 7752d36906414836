"""Batches that really run: local pool against a Dask LocalCluster, a killed batch process
resumed, a killed Dask worker, a task that raises, a task killed at its timeout or by a
signal, and the command line's errors. Tasks are small real planning problems
(:mod:`tests.experiments.batch_helpers`)."""

from __future__ import annotations

import hashlib
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

from experiments.batch import BatchError, load_batch, run_batch, write_report
from experiments.batch.isolated import run_isolated
from experiments.cli import main
from planner import Plan, verify_plan

from .batch_helpers import stored_rows, wait_for, write_batch, write_scenarios

STANCEPLAN = [sys.executable, "-m", "experiments.cli"]
SHIPPED = Path(__file__).resolve().parents[2] / "experiments" / "batches" / "planning.toml"


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("scenarios")
    write_scenarios(folder)
    return folder


def _outcomes(folder: Path) -> dict[str, tuple]:
    return {r["key"]: (r["status"], r["stance_changes"], r["verified"],
                       (r["message"] or "").split(":")[0] if r["status"] == "error" else None)
            for r in stored_rows(folder)}


@pytest.fixture(scope="module")
def local_run(scenarios, tmp_path_factory):
    """easy / stuck / broken × two backends on the local pool (2 workers)."""
    batch = write_batch(scenarios, ["easy", "stuck", "broken"],
                        equilibrium=("test-sample", "polygon"), time_limit=1.0,
                        name="mixed.toml")
    out = tmp_path_factory.mktemp("local")
    summary = run_batch(load_batch(batch), out, workers=2, progress=False)
    return batch, out, summary


def test_local_pool_records_every_outcome(local_run):
    batch, out, summary = local_run
    assert summary.total == 6 and summary.ran == 6
    rows = {(Path(r["scenario"]).stem, r["equilibrium"]): r for r in stored_rows(out)}
    assert len(rows) == 6
    for backend in ("test-sample", "polygon"):
        easy, stuck, broken = (rows[(s, backend)] for s in ("easy", "stuck", "broken"))
        assert easy["status"] == "found" and easy["verified"] == 1
        assert easy["stance_changes"] == 0 and easy["validity_checks"] >= 0
        plan = Plan.load(out / easy["plan_path"])
        assert verify_plan(plan).ok  # the stored plan is the real thing
        assert stuck["status"] == "not_found" and stuck["plan_path"] is None
        assert stuck["validity_checks"] > 0 and stuck["cm_queries"] > 0
        assert stuck["time_s"] == pytest.approx(1.0, abs=1.5)
        # A task that raises is recorded with its error; the batch went on.
        assert broken["status"] == "error"
        assert broken["message"].startswith("NoFeasibleConfiguration")
        assert "Traceback" in broken["error"]


def test_rerunning_skips_finished_tasks_and_rerun_forces_them(local_run):
    batch, out, _ = local_run
    before = {r["key"]: r["finished_at"] for r in stored_rows(out)}
    again = run_batch(load_batch(batch), out, workers=2, progress=False)
    assert again.skipped == 6 and again.ran == 0
    assert {r["key"]: r["finished_at"] for r in stored_rows(out)} == before
    # --retry-failed runs the error tasks only.
    retried = run_batch(load_batch(batch), out, workers=2, progress=False, retry_failed=True)
    assert retried.ran == 2 and retried.counts["error"] == 2
    report = write_report(out)
    assert report["rows"] == 6 and report["expected"] == 6


def test_dask_local_cluster_gives_the_same_results(local_run, tmp_path):
    from distributed import LocalCluster

    batch, out, _ = local_run
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        summary = run_batch(load_batch(batch), tmp_path, scheduler=cluster.scheduler_address,
                            progress=False)
    assert summary.ran == 6 and summary.executor.startswith("dask")
    assert _outcomes(tmp_path) == _outcomes(out)
    assert all(r["worker"].startswith("tcp://127.0.0.1") for r in stored_rows(tmp_path))


def _task_processes(parent: int) -> list[psutil.Process]:
    found = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if "experiments.batch.isolated" in " ".join(p.info["cmdline"] or []) and \
                    p.environ().get("STANCEPLAN_PARENT_PID") == str(parent):
                found.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def test_killed_batch_resumes_with_no_task_lost_or_duplicated(scenarios, tmp_path):
    batch = write_batch(scenarios, ["stuck"], seeds=[1, 2, 3, 4, 5], time_limit=1.0,
                        name="five.toml")
    cmd = [*STANCEPLAN, "experiment", "run", str(batch), "--out", str(tmp_path),
           "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        assert wait_for(lambda: len(stored_rows(tmp_path)) >= 2, 120)
        children = _task_processes(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)  # no clean-up of any kind
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    first = {r["key"]: r["finished_at"] for r in stored_rows(tmp_path)}
    assert 2 <= len(first) < 5
    # The running task's process noticed its parent was gone and exited.
    assert wait_for(lambda: not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE
                                    for c in children), 10)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert f"{len(first)} already stored" in done.stdout
    rows = stored_rows(tmp_path)
    assert len(rows) == 5 and len({r["key"] for r in rows}) == 5
    assert {r["seed"] for r in rows} == {1, 2, 3, 4, 5}
    assert all(r["status"] == "not_found" for r in rows)
    kept = {r["key"]: r["finished_at"] for r in rows if r["key"] in first}
    assert kept == first  # finished tasks were not run again
    assert {r["run_id"] for r in rows if r["key"] not in first} == {2}


def test_sigterm_stops_the_batch_cleanly_and_it_resumes(scenarios, tmp_path):
    batch = write_batch(scenarios, ["stuck"], seeds=[1, 2, 3], time_limit=1.0,
                        name="three.toml")
    cmd = [*STANCEPLAN, "experiment", "run", str(batch), "--out", str(tmp_path),
           "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: len(stored_rows(tmp_path)) >= 1, 120)
        assert wait_for(lambda: _task_processes(proc.pid), 30)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1].startswith("error: interrupted: ")
    assert "run the same command again to resume" in err
    assert not _task_processes(proc.pid)  # its running task was stopped with it
    stored = len(stored_rows(tmp_path))
    assert 1 <= stored < 3  # stopped mid-run: its running task was not recorded
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert f"{stored} already stored, {3 - stored} run" in done.stdout
    assert len(stored_rows(tmp_path)) == 3


def test_a_killed_dask_worker_does_not_lose_its_tasks(scenarios, tmp_path):
    from distributed import Client, LocalCluster

    batch = write_batch(scenarios, ["stuck"], seeds=[1, 2, 3, 4], time_limit=3.0,
                        name="four.toml")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        result: dict = {}
        runner = threading.Thread(target=lambda: result.update(summary=run_batch(
            load_batch(batch), tmp_path, scheduler=cluster.scheduler_address,
            progress=False)))
        runner.start()
        assert wait_for(lambda: any(client.processing().values()), 60)
        time.sleep(1.0)  # the tasks are running in their processes
        busy = next(w for w, tasks in client.processing().items() if tasks)
        pid = client.run(os.getpid, workers=[busy])[busy]
        os.kill(pid, signal.SIGKILL)
        runner.join(240)
        assert not runner.is_alive()
    summary = result["summary"]
    rows = stored_rows(tmp_path)
    assert summary.ran == 4 and len(rows) == 4 and len({r["key"] for r in rows}) == 4
    assert all(r["status"] == "not_found" for r in rows), [r["message"] for r in rows]


def test_losing_the_scheduler_stops_the_batch_and_keeps_what_finished(scenarios, tmp_path):
    from distributed import LocalCluster

    batch = write_batch(scenarios, ["stuck"], seeds=[1, 2, 3, 4, 5, 6], time_limit=2.0,
                        name="six.toml")
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    result: dict = {}

    def run() -> None:
        try:
            run_batch(load_batch(batch), tmp_path, scheduler=cluster.scheduler_address,
                      progress=False)
        except BatchError as exn:
            result["error"] = exn

    runner = threading.Thread(target=run)
    runner.start()
    try:
        assert wait_for(lambda: len(stored_rows(tmp_path)) >= 1, 120)
    finally:
        cluster.close()
    runner.join(120)
    assert not runner.is_alive()
    assert "lost the Dask scheduler" in str(result["error"])
    rows = stored_rows(tmp_path)
    # What finished before the loss is kept; nothing cancelled became an error row.
    assert 1 <= len(rows) < 6 and all(r["status"] == "not_found" for r in rows)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("SELECT state FROM runs").fetchall() == [("scheduler lost",)]
    db.close()


def test_a_change_of_code_version_mid_batch_stops_it(scenarios, tmp_path, monkeypatch):
    import experiments.batch.run as run_module

    batch = write_batch(scenarios, ["easy"], name="one.toml")
    monkeypatch.setattr(run_module, "code_version", lambda: "0.0.0+edited")
    with pytest.raises(BatchError, match=r"this batch started with 0\.0\.0"):
        run_batch(load_batch(batch), tmp_path, workers=1, progress=False)
    assert stored_rows(tmp_path) == []  # nothing stored under the wrong version


def test_task_killed_at_its_timeout_or_by_a_signal(scenarios, tmp_path):
    batch = write_batch(scenarios, ["stuck"], time_limit=60.0, extra="[run]\ntimeout = 3\n",
                        name="slow.toml")
    t0 = time.monotonic()
    summary = run_batch(load_batch(batch), tmp_path, workers=1, progress=False)
    assert time.monotonic() - t0 < 50
    (row,) = stored_rows(tmp_path)
    assert summary.counts["timeout"] == 1 and row["status"] == "timeout"
    assert "timeout (3 s)" in row["message"]
    # A task process that dies (the OOM killer, a segfault) is an error naming the signal.
    task = load_batch(batch).tasks()[0]
    out: dict = {}
    worker = threading.Thread(target=lambda: out.update(row=run_isolated(task.to_dict(), 60)))
    worker.start()
    assert wait_for(lambda: _task_processes(os.getpid()), 30)
    time.sleep(0.5)
    for p in _task_processes(os.getpid()):
        p.kill()
    worker.join(30)
    assert out["row"]["status"] == "error" and "SIGKILL" in out["row"]["message"]


def _one_error_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_command_line_errors(capsys, scenarios, tmp_path):
    batch = write_batch(scenarios, ["easy"], name="ok.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid]\nscenarios = ['climber-wall']\nseeds = [1]\nequilibrium = "
                   "['socp']\nplanners = ['PRM']\ntime_limit = 5\ntime_limt = 3\n")
    assert "grid.time_limt" in _one_error_line(capsys, ["experiment", "run", str(bad),
                                                        "--out", str(tmp_path / "o")])
    assert "--workers" in _one_error_line(capsys, ["experiment", "run", str(batch), "--out",
                                                   str(tmp_path / "o"), "--workers", "0"])
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "results.sqlite").write_bytes(b"\x00garbage" * 1000)
    digest = hashlib.sha256((corrupt / "results.sqlite").read_bytes()).hexdigest()
    assert "not an SQLite database" in _one_error_line(
        capsys, ["experiment", "run", str(batch), "--out", str(corrupt)])
    assert hashlib.sha256((corrupt / "results.sqlite").read_bytes()).hexdigest() == digest
    assert "no results store" in _one_error_line(capsys, ["experiment", "report",
                                                          str(tmp_path / "nothing")])


def test_unreachable_scheduler_is_a_batch_error(scenarios):
    from experiments.batch.executors import DaskCluster

    with pytest.raises(BatchError, match="cannot reach the Dask scheduler"):
        DaskCluster("tcp://127.0.0.1:9", connect_timeout=2)


def test_quick_run_of_the_shipped_planning_benchmark(tmp_path):
    """``--quick``: climber-wall, seed 1, every backend, 5 s: real searches, no errors."""
    done = subprocess.run([*STANCEPLAN, "experiment", "run", str(SHIPPED), "--quick", "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = stored_rows(tmp_path)
    assert sorted(r["equilibrium"] for r in rows) == sorted(
        ["test-sample", "socp", "project", "polygon", "linear"])
    assert all(r["scenario"] == "climber-wall" and r["time_limit"] == 5.0 for r in rows)
    assert all(r["status"] in ("found", "not_found") for r in rows), [r["message"] for r in rows]
    assert all(r["validity_checks"] > 0 for r in rows)
    by = {r["equilibrium"]: r for r in rows}
    # One SOCP (8) at the CM, and the 16-gon around the margin's disc when the CM passes.
    from equilibrium.baselines import MARGIN_POLYGON_SIDES
    assert 1.0 <= by["socp"]["socps_per_query"] <= 1.0 + MARGIN_POLYGON_SIDES
    assert by["test-sample"]["socps_per_query"] < 0.1
    assert by["polygon"]["socps"] == 0 and by["polygon"]["hit_rate"] == 1.0
    result = write_report(tmp_path)
    assert result["rows"] == 5 and len(result["by_backend"]) == 5


def test_command_line_run_and_report(scenarios, tmp_path):
    batch = write_batch(scenarios, ["easy", "broken"], name="cli.toml")
    done = subprocess.run([*STANCEPLAN, "experiment", "run", str(batch), "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert "1 found" in done.stdout and "1 error" in done.stdout
    assert "remaining 0" in done.stderr  # progress: done/failed/remaining and an ETA
    report = subprocess.run([*STANCEPLAN, "experiment", "report", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert report.returncode == 0, report.stderr
    assert "| easy | test-sample |" in report.stdout  # named by the scenario's name
    for name in ("summary.csv", "summary.md", "tasks.csv", "success_vs_time_limit.png"):
        assert (tmp_path / "report" / name).exists()
    again = subprocess.run([*STANCEPLAN, "experiment", "run", str(batch), "--out",
                            str(tmp_path), "--rerun", "--quiet"], capture_output=True,
                           text=True, timeout=180)
    assert again.returncode == 0, again.stderr
    assert "0 already stored, 2 run" in again.stdout
    assert len(stored_rows(tmp_path)) == 2
