"""``stanceplan experiment report DIR``: summary tables and plots of a batch's store.

Writes into ``DIR/report/`` (or ``out``): ``tasks.csv`` and ``tasks.parquet`` (every task row),
``summary.csv`` and ``summary.md`` (per scenario × backend × planner × time limit × settings:
success rate, planning-time median and percentiles of the found plans, validity-checking time,
SOCPs per query, cache hit rate, plans failing verification), ``summary_by_backend.csv/.md``
(the same with the scenarios pooled), ``success_vs_time_limit.png``,
``time_distribution.png`` and ``report.md`` tying them together. By default the tasks of the
store's latest ``experiment run`` are reported (``all_rows`` for every stored task).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from experiments.paper.table import markdown_table as table_markdown
from experiments.paper.table import write_csv

from .errors import StoreError
from .store import ResultsStore

GROUP = ("scenario", "equilibrium", "planner", "time_limit", "settings")
BACKEND_ORDER = ("test-sample", "socp", "project", "polygon", "linear")
TASK_COLUMNS = ("key", "scenario", "seed", "equilibrium", "planner", "time_limit", "settings",
                "status", "message", "time_s", "wall_s", "validity_checks", "validity_time_s",
                "cm_queries", "socps", "hits", "equilibrium_time_s", "socps_per_query",
                "hit_rate", "stance_changes", "configurations", "verified",
                "not_in_equilibrium", "collisions", "verify_time_s", "plan_path",
                "code_version", "host", "worker", "run_id", "finished_at", "profile")
PROFILE_STAGES = ("sampling", "ik", "projection", "ompl_closure", "ompl", "validity_limits",
                  "validity_equilibrium", "validity_collisions", "validity_torques",
                  "validity_other", "search")
"""The stages of a task's ``profile`` (:func:`experiments.batch.task.stage_profile`), in the
report's order."""


def _order(value: str, order: tuple[str, ...]) -> tuple[int, str]:
    return (order.index(value) if value in order else len(order), value)


def _settings_text(s: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in sorted(s.items())) or "-"


def _pct(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def _weighted(pairs: list[tuple[float | None, int | None]]) -> float | None:
    """Mean of per-task rates weighted by their tasks' query counts."""
    pairs = [(v, w) for v, w in pairs if v is not None and w]
    total = sum(w for _, w in pairs if w)
    return sum(v * w for v, w in pairs if v is not None and w) / total if total else None


def summarise(rows: list[dict[str, Any]], *, per_scenario: bool = True
              ) -> list[dict[str, Any]]:
    """One row per group (scenario, backend, planner, time limit, settings); with
    ``per_scenario=False`` the scenarios are pooled (scenario ``"all"``)."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        k = (r["scenario"] if per_scenario else "all", r["equilibrium"], r["planner"],
             r["time_limit"], _settings_text(r["settings"]))
        groups.setdefault(k, []).append(r)
    keys = sorted(groups, key=lambda k: (k[0], _order(k[1], BACKEND_ORDER), k[2], k[3], k[4]))
    out = []
    for k in keys:
        rs = groups[k]
        found = [r for r in rs if r["status"] == "found"]
        ran = [r for r in rs if r["status"] in ("found", "not_found")]
        times = [r["time_s"] for r in found]
        queries = sum(r["cm_queries"] or 0 for r in ran)
        checks = sum(r["validity_checks"] or 0 for r in ran)
        checked = [r for r in found if r["verified"] is not None]
        failing = sum(1 for r in checked if not r["verified"])
        changes = [r["stance_changes"] for r in found if r["stance_changes"] is not None]
        per_metre = [r["stance_changes"] / r["progress_m"] for r in found
                     if r["stance_changes"] is not None and (r.get("progress_m") or 0.0) > 0.01]
        out.append({
            "scenario": k[0], "equilibrium": k[1], "planner": k[2], "time_limit": k[3],
            "settings": k[4], "tasks": len(rs), "found": len(found),
            "not_found": sum(1 for r in rs if r["status"] == "not_found"),
            "errors": sum(1 for r in rs if r["status"] == "error"),
            "timeouts": sum(1 for r in rs if r["status"] == "timeout"),
            "success_rate": len(found) / len(rs),
            "time_median_s": _pct(times, 50), "time_p25_s": _pct(times, 25),
            "time_p75_s": _pct(times, 75), "time_p90_s": _pct(times, 90),
            "validity_time_median_s": _pct([r["validity_time_s"] for r in ran
                                            if r["validity_time_s"] is not None], 50),
            "validity_time_fraction": (sum(r["validity_time_s"] or 0.0 for r in ran)
                                       / max(1e-12, sum(r["time_s"] or 0.0 for r in ran))
                                       if ran else None),
            # Where the time goes: one-step planning (OMPL and its checks) against the rest
            # (transition sampling, the search); validity checks run inside both.
            "one_step_time_fraction": (sum(r.get("one_step_time_s") or 0.0 for r in ran)
                                       / max(1e-12, sum(r["time_s"] or 0.0 for r in ran))
                                       if ran else None),
            "validity_us_per_check": (1e6 * sum(r["validity_time_s"] or 0.0 for r in ran)
                                      / checks if checks else None),
            "equilibrium_us_per_query": (1e6 * sum(r["equilibrium_time_s"] or 0.0 for r in ran)
                                         / queries if queries else None),
            "socps_per_query": (sum(r["socps"] or 0 for r in ran) / queries
                                if queries else None),
            "cache_hit_rate": _weighted([(r["hit_rate"], r["cm_queries"]) for r in ran]),
            "stance_changes_median": _pct(changes, 50),
            # Plan quality: stance changes per metre the stance moved (its holds' centroid).
            "stance_changes_per_m_median": _pct(per_metre, 50),
            "plans_verified": len(checked),
            "plans_failing_verify": failing,
            "verify_fail_fraction": failing / len(checked) if checked else None,
        })
    return out


def _stage_seconds(row: dict[str, Any]) -> dict[str, float]:
    try:
        data = json.loads(row.get("profile") or "{}")
    except ValueError:
        return {}
    return {k: float(data.get(k, 0.0)) for k in PROFILE_STAGES} if data else {}


def stage_profile_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Where planning time goes, per scenario × backend: each stage's share of the planning
    time of the tasks that ran (pooled over their seeds), and the seconds per task."""
    groups: dict[tuple[str, str], list[dict[str, float]]] = {}
    for r in rows:
        if r["status"] not in ("found", "not_found"):
            continue
        stages = _stage_seconds(r)
        if stages:
            groups.setdefault((r["scenario"], r["equilibrium"]), []).append(stages)
    out = []
    for (scen, backend), profiles in sorted(groups.items(),
                                            key=lambda kv: (kv[0][0],
                                                            _order(kv[0][1], BACKEND_ORDER))):
        total = sum(sum(p.values()) for p in profiles)
        row: dict[str, Any] = {"scenario": scen, "equilibrium": backend, "tasks": len(profiles),
                               "seconds_per_task": total / len(profiles)}
        for k in PROFILE_STAGES:
            row[k] = sum(p[k] for p in profiles) / total if total > 0 else None
        out.append(row)
    return out


def _profile_plot(profile: list[dict[str, Any]], out: Path) -> Path | None:
    if not profile:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [r["scenario"] if len({x["equilibrium"] for x in profile}) == 1
              else f"{r['scenario']} ({r['equilibrium']})" for r in profile]
    fig, ax = plt.subplots(figsize=(9.0, 0.8 + 0.32 * len(profile)))
    left = np.zeros(len(profile))
    tab20 = plt.get_cmap("tab20")  # the dark shades, then a light one: distinct colours
    colours = [tab20(2 * i if 2 * i < 20 else 2 * i - 19) for i in range(len(PROFILE_STAGES))]
    for i, k in enumerate(PROFILE_STAGES):
        share = np.array([r[k] or 0.0 for r in profile])
        ax.barh(range(len(profile)), share, left=left, color=colours[i], label=k)
        left += share
    ax.set_yticks(range(len(profile)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("share of planning time")
    ax.legend(fontsize=7, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.08 - 1.2
                                                                        / len(profile)))
    p = out / "stage_profile.png"
    fig.savefig(p, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return p


MD_COLUMNS = ("scenario", "equilibrium", "planner", "time_limit", "settings", "tasks",
              "success_rate", "time_median_s", "time_p90_s", "validity_time_median_s",
              "validity_time_fraction", "one_step_time_fraction", "validity_us_per_check",
              "equilibrium_us_per_query", "socps_per_query", "cache_hit_rate",
              "stance_changes_median", "stance_changes_per_m_median", "errors", "timeouts",
              "verify_fail_fraction")


def markdown_table(summary: list[dict[str, Any]]) -> str:
    """The summary as a Markdown table (columns that are the same on every row omitted)."""
    cols = [c for c in MD_COLUMNS if c in ("scenario", "equilibrium")
            or len({str(r[c]) for r in summary}) > 1 or c not in GROUP]
    return table_markdown(summary, cols)


def _plots(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import ScalarFormatter

    scenarios = sorted({r["scenario"] for r in rows})
    backends = sorted({r["equilibrium"] for r in rows}, key=lambda b: _order(b, BACKEND_ORDER))
    if not scenarios:
        return []
    paths = []
    # Success vs time limit: the fraction of the tasks with the largest limit that found a
    # plan within T (a search with limit T runs the same seeded search up to T, up to timing
    # noise), with the success rate measured at each of the grid's limits as markers.
    fig, grid = _grid(plt, len(scenarios), 3.4)
    for ax, scen in zip(grid, scenarios, strict=False):
        for b in backends:
            rs = [r for r in rows if r["scenario"] == scen and r["equilibrium"] == b]
            if not rs:
                continue
            limit = max(r["time_limit"] for r in rs)
            longest = [r for r in rs if r["time_limit"] == limit]
            t = np.linspace(0.0, limit, 200)
            found = np.sort([r["time_s"] for r in longest if r["status"] == "found"])
            rate = np.searchsorted(found, t, side="right") / len(longest)
            (line,) = ax.plot(t, rate, label=b)
            for lim in sorted({r["time_limit"] for r in rs}):
                at = [r for r in rs if r["time_limit"] == lim]
                ax.plot([lim], [sum(r["status"] == "found" for r in at) / len(at)], "o",
                        color=line.get_color())
        ax.set_title(scen)
        ax.set_xlabel("time limit (s)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    for ax in grid[::PLOT_COLUMNS]:
        ax.set_ylabel("success rate")
    grid[min(len(scenarios), PLOT_COLUMNS) - 1].legend(fontsize=8, loc="best")
    fig.tight_layout()
    p = out / "success_vs_time_limit.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    # Planning-time distributions of the found plans, per backend.
    fig, grid = _grid(plt, len(scenarios), 3.6)
    for ax, scen in zip(grid, scenarios, strict=False):
        data, labels = [], []
        for b in backends:
            rs = [r for r in rows if r["scenario"] == scen and r["equilibrium"] == b]
            if not rs:
                continue
            times = [r["time_s"] for r in rs if r["status"] == "found"]
            data.append(times or [np.nan])
            labels.append(f"{b}\n{len(times)}/{len(rs)}")
        if all(np.isnan(d).all() for d in data):
            ax.text(0.5, 0.5, "no plan found", ha="center", va="center",
                    transform=ax.transAxes, color="0.4")
            ax.set_yticks([])
        ax.boxplot(data, showfliers=True)
        for i, d in enumerate(data, start=1):
            ax.plot(np.full(len(d), i) + np.linspace(-0.12, 0.12, len(d)), d, ".", alpha=0.6,
                    color="tab:blue")
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
        ax.set_title(scen)
        if any(not all(np.isnan(d)) for d in data):
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(ScalarFormatter())
            ax.yaxis.set_minor_formatter(ScalarFormatter())
            ax.tick_params(axis="y", which="minor", labelsize=7)
        ax.grid(alpha=0.3, axis="y")
    for ax in grid[::PLOT_COLUMNS]:
        ax.set_ylabel("planning time of found plans (s)")
    fig.tight_layout()
    p = out / "time_distribution.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


PLOT_COLUMNS: int = 4
"""Per-scenario subplots per row of the report's figures (a dozen scenarios: 3 rows)."""


def _grid(plt, count: int, height: float):
    """A figure with ``count`` subplots, PLOT_COLUMNS per row (unused cells hidden); the
    axes in reading order."""
    cols = min(count, PLOT_COLUMNS)
    rows = -(-count // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, height * rows), squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return fig, flat[:count]


def _parquet(rows: list[dict[str, Any]], path: Path) -> bool:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - a dependency
        return False
    cols = {c: [r.get(c) for r in rows] for c in TASK_COLUMNS}
    cols["settings"] = [json.dumps(s, sort_keys=True) for s in cols["settings"]]
    pq.write_table(pa.table(cols), path)
    return True


def write_report(folder: str | Path, out: str | Path | None = None, *, all_rows: bool = False,
                 run: int | None = None) -> dict[str, Any]:
    """Write the report of the store in ``folder``; the summary rows and written paths.

    Reports the tasks of the latest ``experiment run`` that has finished tasks (``run``: of
    that run id; ``all_rows``: every stored task)."""
    folder = Path(folder)
    dest = Path(out) if out is not None else folder / "report"
    with ResultsStore(folder, writer=False) as store:
        runs = store.runs()
        stored = store.rows()
    keys: list[str] | None = None
    chosen: dict[str, Any] | None = None
    if run is not None:
        chosen = next((r for r in runs if r["run_id"] == run), None)
        if chosen is None:
            raise StoreError(f"no run {run} (runs: {', '.join(str(r['run_id']) for r in runs)})",
                             path=str(folder))
    elif not all_rows:
        have = {r["key"] for r in stored}
        chosen = next((r for r in reversed(runs) if have & set(r["task_keys"])), None)
    if chosen is not None:
        keys = chosen["task_keys"]
        wanted = set(keys)
        rows = [r for r in stored if r["key"] in wanted]
    else:
        rows = stored
    if not rows:
        raise StoreError("no finished tasks to report yet", path=str(folder))
    try:
        dest.mkdir(parents=True, exist_ok=True)
        return _write(rows, keys, chosen, folder, dest)
    except OSError as exn:
        raise StoreError(f"cannot write the report: {exn.strerror or exn}",
                         path=str(getattr(exn, "filename", None) or dest)) from None


def hold_progress(plan: dict[str, Any]) -> float | None:
    """How far (m) a plan file's stances moved: the distance between the centroids of the holds
    of its first and its last stance (None for a plan without steps)."""
    steps, stances, holds = plan.get("steps") or [], plan["stances"], plan["holds"]
    if not steps:
        return None

    def centroid(stance: int) -> np.ndarray:
        return np.mean([holds[c["hold"]]["position"] for c in stances[stance]], axis=0)

    return float(np.linalg.norm(centroid(steps[-1]["stance"]) - centroid(steps[0]["stance"])))


def _with_progress(rows: list[dict[str, Any]], folder: Path) -> list[dict[str, Any]]:
    """Rows with ``progress_m`` (:func:`hold_progress` of their plan file, when it is there)."""
    out = []
    for r in rows:
        progress = None
        if r.get("plan_path"):
            try:
                progress = hold_progress(json.loads((folder / r["plan_path"]).read_text()))
            except (OSError, ValueError, KeyError, IndexError, TypeError):
                progress = None  # a missing or foreign plan file: no quality figure
        out.append({**r, "progress_m": progress})
    return out


def _write(rows: list[dict[str, Any]], keys: list[str] | None, chosen: dict[str, Any] | None,
           folder: Path, dest: Path) -> dict[str, Any]:
    rows = _with_progress(rows, folder)
    table_rows = [{c: (_settings_text(r[c]) if c == "settings" else r.get(c))
                   for c in TASK_COLUMNS} for r in rows]
    write_csv(dest / "tasks.csv", table_rows)
    _parquet(rows, dest / "tasks.parquet")
    summary = summarise(rows)
    write_csv(dest / "summary.csv", summary)
    md = markdown_table(summary)
    (dest / "summary.md").write_text(md)
    pooled = summarise(rows, per_scenario=False)
    write_csv(dest / "summary_by_backend.csv", pooled)
    md_pooled = markdown_table(pooled)
    (dest / "summary_by_backend.md").write_text(md_pooled)
    plots = _plots(rows, dest)
    profile = stage_profile_summary(rows)
    md_profile = ""
    if profile:
        write_csv(dest / "stage_profile.csv", profile)
        md_profile = table_markdown(profile, ["scenario", "equilibrium", "tasks",
                                              "seconds_per_task", *PROFILE_STAGES])
        (dest / "stage_profile.md").write_text(md_profile)
        plot = _profile_plot(profile, dest)
        if plot is not None:
            plots.append(plot)
    expected = len(keys) if keys is not None else len(rows)
    versions = sorted({r["code_version"] for r in rows if r["code_version"]})
    title = chosen["batch_name"] if chosen else folder.name
    lines = [f"# Batch report: {title}", "",
             f"{len(rows)} of {expected} tasks stored"
             + ("" if len(rows) == expected else " (the batch is unfinished: re-run it to "
                "resume)") + f"; code {', '.join(versions)}.", "",
             "Times in seconds; planning time over the found plans; validity time per task "
             "(joint limits, equilibrium and collisions); SOCPs per equilibrium query and "
             "cache hit rate (queries answered without an SOCP) over the tasks that ran; "
             "verify fail fraction: found plans that `stanceplan verify` rejects.", "",
             "## Per scenario", "", md, "## Per backend (scenarios pooled)", "", md_pooled]
    if md_profile:
        lines += ["## Where the time goes", "",
                  "Share of planning time per stage (exclusive: a validity check inside OMPL "
                  "counts as validity), pooled over each group's tasks: transition sampling, "
                  "inverse kinematics with a CM target, projections onto the stance manifold, "
                  "the closure function and Jacobian OMPL calls, OMPL, validity checks "
                  "(joint limits, equilibrium, collisions, torques, their overhead) and the "
                  "search itself.", "",
                  md_profile]
    lines += [f"![{p.stem}]({p.name})" for p in plots]
    bad = [r for r in rows if r["status"] in ("error", "timeout")]
    if bad:
        lines += ["", "## Failed tasks", ""]
        lines += [f"- {r['status']}: {r['scenario']} seed {r['seed']} {r['equilibrium']} "
                  f"{r['planner']}: {r['message']}" for r in bad[:50]]
    (dest / "report.md").write_text("\n".join(lines) + "\n")
    return {"summary": summary, "by_backend": pooled, "rows": len(rows), "expected": expected,
            "folder": dest, "plots": plots}
