"""What a soak's run left, checked and summed up: each run folder against its control
periods (:func:`check_run_folder`), and the figures of ``soak.json`` / ``soak.md``
(:func:`summarise`, :func:`soak_markdown`). Pure reading: nothing here runs a task."""

from __future__ import annotations

import json
import signal
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mantagrid.errors import RunFolderError
from mantagrid.recording import read_metadata
from mantagrid.recording.trajectory import PART_PATTERN, TRAJECTORY_DIR
from mantagrid.testing.soak_plan import (
    FAULT_KINDS,
    REACH_OUTCOMES,
    TaskPlan,
    documented_events,
    documented_outcomes,
)

if TYPE_CHECKING:
    from mantagrid.testing.soak import SoakConfig, _Lives


@dataclass
class FolderCheck:
    """What :func:`check_run_folder` found."""

    path: str
    status: str | None = None
    outcome: str | None = None
    periods: int | None = None
    rows: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return not self.problems

    @property
    def rows_lost(self) -> int:
        return max(0, (self.periods or 0) - self.rows)


def check_run_folder(path: Path) -> FolderCheck:
    """Is the folder complete and readable: a final status, every trajectory part, a
    summary whose outcome agrees with the status, one row per control period it ran."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    check = FolderCheck(str(path))
    try:
        check.status = str(read_metadata(path).get("status"))
    except RunFolderError as exc:
        check.problems.append(str(exc))
    if check.status in (None, "None", "running"):
        check.problems.append(f"status {check.status!r} is not final")
    for part in sorted((path / TRAJECTORY_DIR).glob(PART_PATTERN)):
        try:
            check.rows += pq.read_table(part).num_rows
        except (OSError, pa.ArrowException) as exc:
            check.problems.append(f"unreadable {part.name}: {exc}")
    try:
        summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        check.problems.append(f"summary.json: {exc}")
        return check
    check.outcome = summary.get("outcome")
    check.periods = summary.get("periods")
    if check.periods != check.rows:
        check.problems.append(f"{check.periods} control periods but {check.rows} rows")
    status = check.status or ""
    if check.outcome in REACH_OUTCOMES:
        agrees = status == "completed"
    elif check.outcome == "interrupted":
        agrees = status.startswith("interrupted")
    else:
        agrees = status.startswith("failed")
    if not agrees:
        check.problems.append(f"outcome {check.outcome!r} but status {status!r}")
    return check


# ---------------------------------------------------------------------- the supervisor


def summarise(
    config: SoakConfig,
    plans: Sequence[TaskPlan],
    ledger: Sequence[Mapping[str, Any]],
    checks: Sequence[FolderCheck],
    lives: _Lives,
    wall_s: float,
) -> dict[str, Any]:
    """The soak's figures (what ``soak.json`` holds)."""
    final = {r["task"]: r for r in ledger if r.get("finished")}
    faults, unexpected = _tally_faults(plans, final, ledger, checks, lives)
    outcomes = Counter(r["outcome"] for r in final.values())
    samples = [s for s in ledger if "rss_kb" in s]
    ready = [s for s in lives.samples if s["at"] == "ready"]
    # start: the first worker with its rig up, before any task; end: after the last task
    first = ready[0] if ready else samples[0] if samples else {}
    last = samples[-1] if samples else {}
    finished = len(final)
    return {
        "config": {"tasks": config.tasks, "seed": config.seed, "fault_rate": config.fault_rate},
        "tasks_planned": len(plans),
        "tasks_finished": finished,
        "attempts": len(ledger),
        "outcomes": dict(sorted(outcomes.items())),
        "faults": faults,
        "unexpected_outcomes": unexpected,
        "run_folders": len(checks),
        "run_folders_complete": sum(c.complete for c in checks),
        "incomplete_folders": [
            {"path": c.path, "problems": c.problems} for c in checks if not c.complete
        ],
        "control_periods": sum(c.periods or 0 for c in checks),
        "rows": sum(c.rows for c in checks),
        "rows_lost": sum(c.rows_lost for c in checks),
        "hangs": len(lives.hangs),
        "hang_details": lives.hangs,
        "worker_starts": lives.restarts,
        "worker_exits": lives.exits,
        "memory_kb": _resource(first, last, samples, "rss_kb"),
        "fds": _resource(first, last, samples, "fds"),
        "per_worker": _per_worker(samples),
        "wall_s": round(wall_s, 1),
        "tasks_per_min": round(finished / (wall_s / 60.0), 2) if wall_s > 0 else None,
    }


def _tally_faults(
    plans: Sequence[TaskPlan],
    final: Mapping[int, Mapping[str, Any]],
    ledger: Sequence[Mapping[str, Any]],
    checks: Sequence[FolderCheck],
    lives: _Lives,
) -> tuple[dict[str, dict[str, int]], list[dict[str, Any]]]:
    """Per fault kind: planned, injected, with the documented outcome and events, survived;
    and the tasks whose outcome was not one their plan allows."""
    by_dir = {c.path: c for c in checks}
    faults: dict[str, dict[str, int]] = {
        k: {
            "planned": 0,
            "injected": 0,
            "documented_outcome": 0,
            "documented_events": 0,
            "survived": 0,
        }
        for k in FAULT_KINDS
    }
    unexpected: list[dict[str, Any]] = []
    for plan in plans:
        record = final.get(plan.index)
        if plan.fault is None or record is None:
            if record is not None and record["outcome"] not in record.get("expected", ()):
                unexpected.append({"task": plan.index, "outcome": record["outcome"]})
            continue
        tally = faults[plan.fault.kind]
        tally["planned"] += 1
        if plan.fault.kind == "sigterm":
            _tally_sigterm(plan, tally, ledger, lives, by_dir, record)
            continue
        if not record.get("injected"):
            continue
        tally["injected"] += 1
        outcome_ok = record["outcome"] in documented_outcomes(plan.fault)
        events_ok = documented_events(plan.fault) <= set(record.get("events", {}))
        tally["documented_outcome"] += outcome_ok
        tally["documented_events"] += events_ok
        folder = by_dir.get(record["run_dir"])
        nxt = final.get(plan.index + 1)
        went_on = nxt is None or nxt["outcome"] in REACH_OUTCOMES or bool(nxt.get("fault"))
        if outcome_ok and events_ok and folder is not None and folder.complete and went_on:
            tally["survived"] += 1
        elif not outcome_ok:
            unexpected.append(
                {"task": plan.index, "fault": plan.fault.kind, "outcome": record["outcome"]}
            )
    return faults, unexpected


def _resource(
    first: Mapping[str, Any],
    last: Mapping[str, Any],
    samples: Sequence[Mapping[str, Any]],
    key: str,
) -> dict[str, Any]:
    """A worker resource (``rss_kb``, ``fds``) at the start, the end, after the first task,
    and its largest value."""
    return {
        "start": first.get(key),
        "end": last.get(key),
        "after_first_task": samples[0][key] if samples else None,
        "max": max((s[key] for s in samples), default=None),
    }


def _tally_sigterm(
    plan: TaskPlan,
    tally: dict[str, int],
    ledger: Sequence[Mapping[str, Any]],
    lives: _Lives,
    folders: Mapping[str, FolderCheck],
    record: Mapping[str, Any],
) -> None:
    sent = [s for s in lives.sigterms if s["task"] == plan.index and s["sent"]]
    if not sent:
        return
    tally["injected"] += 1
    interrupted = [
        r for r in ledger if r["task"] == plan.index and r.get("outcome") == "interrupted"
    ]
    stopped = any(s.get("exit_status") == 128 + signal.SIGTERM for s in sent)
    checks = [c for p, c in folders.items() if Path(p).name == f"task-{plan.index:05d}-a0"]
    marked = bool(checks) and (checks[0].status or "").startswith("interrupted: SIGTERM")
    tally["documented_outcome"] += bool(interrupted) and stopped and marked
    tally["documented_events"] += bool(checks) and checks[0].outcome == "interrupted"
    resumed = record.get("attempt", 0) >= 1 and record["outcome"] != "hang"
    if interrupted and stopped and marked and resumed and checks[0].complete:
        tally["survived"] += 1


def _per_worker(samples: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    lives: dict[int, list[Mapping[str, Any]]] = {}
    for s in samples:
        lives.setdefault(int(s.get("worker", 0)), []).append(s)
    return [
        {
            "tasks": len(ss),
            "rss_kb": [ss[0]["rss_kb"], ss[-1]["rss_kb"]],
            "fds": [ss[0]["fds"], ss[-1]["fds"]],
        }
        for ss in lives.values()
    ]


def soak_markdown(f: Mapping[str, Any]) -> str:
    """``soak.md``: the figures as tables."""
    mem, fds = f["memory_kb"], f["fds"]

    def mib(kb: int | None) -> str:
        return "-" if kb is None else f"{kb / 1024:.1f} MiB"

    lines = [
        "# Soak: reach tasks on the emulated hardware with injected faults",
        "",
        f"Config: {f['config']['tasks']} tasks, seed {f['config']['seed']}, fault rate "
        f"{f['config']['fault_rate']}.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| tasks finished / planned | {f['tasks_finished']} / {f['tasks_planned']} |",
        f"| task attempts (an interrupted task runs again) | {f['attempts']} |",
        f"| run folders complete | {f['run_folders_complete']} / {f['run_folders']} |",
        f"| control periods / trajectory rows / rows lost | {f['control_periods']} / "
        f"{f['rows']} / {f['rows_lost']} |",
        f"| hangs | {f['hangs']} |",
        f"| worker starts (exit statuses) | {f['worker_starts']} ({f['worker_exits']}) |",
        "| worker memory (RSS): rig up / after the first task / after the last / max | "
        f"{mib(mem['start'])} / {mib(mem['after_first_task'])} / {mib(mem['end'])} / "
        f"{mib(mem['max'])} |",
        "| worker open fds: rig up / after the first task / after the last / max | "
        f"{fds['start']} / {fds['after_first_task']} / {fds['end']} / {fds['max']} |",
        f"| wall time | {f['wall_s'] / 60:.1f} min ({f['tasks_per_min']} tasks/min) |",
        "",
        "| outcome | tasks |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in f["outcomes"].items()],
        "",
        "| fault | planned | injected | documented outcome | documented events | survived |",
        "|---|---|---|---|---|---|",
        *[
            f"| {k} | {v['planned']} | {v['injected']} | {v['documented_outcome']} | "
            f"{v['documented_events']} | {v['survived']} |"
            for k, v in f["faults"].items()
        ],
        "",
    ]
    if f["unexpected_outcomes"]:
        lines += ["Unexpected outcomes:", ""]
        lines += [f"- {json.dumps(u)}" for u in f["unexpected_outcomes"]]
        lines.append("")
    if f["incomplete_folders"]:
        lines += ["Incomplete run folders:", ""]
        lines += [f"- {json.dumps(u)}" for u in f["incomplete_folders"]]
        lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------- command line
