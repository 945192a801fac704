"""A short soak: reach tasks on the emulated rig with every kind of fault, nothing lost.

The full soak is ``benchmarks/soak.py`` (1000 tasks); this one runs ``TASKS`` tasks with a
fixed seed in which each of the seven fault kinds is planned at least once (a board
unplugged and plugged back, a stall, a lost encoder, damaged frames, a mocap dropout, a
rigid body lost, a SIGTERM to the worker), through the same supervisor and worker
processes, and checks what must show: every run folder complete, no row lost, no hang,
each fault's documented outcome, and the worker resumed after the SIGTERM. It takes about
1.5-2 minutes of wall time (real-time boards, 0.1 s per control period).

A SIGTERM used to lose a row when it landed between a control period's apply and the
recording of its row (the 1000-task soak met it once in 42 SIGTERMs); the episode loop now
defers a stop signal to the end of the period (``mantagrid.interrupts.deferred``).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("serial")
pytest.importorskip("pyarrow")

from mantagrid.platform.base import Observation, TrackedPose
from mantagrid.recording import RunFolder
from mantagrid.testing.firmware import build_target
from mantagrid.testing.soak import SoakConfig, check_run_folder, run_soak
from mantagrid.testing.soak_plan import (
    FAULT_KINDS,
    REACH_OUTCOMES,
    Fault,
    documented_outcomes,
    plan_soak,
)

pytestmark = [
    pytest.mark.skipif(os.name != "posix", reason="the emulator needs POSIX ptys"),
    pytest.mark.skipif(
        not any(shutil.which(c) for c in ("g++", "c++", "clang++")) and not os.environ.get("CXX"),
        reason="no C++ compiler to build the firmware emulator",
    ),
]

TASKS = 35
SEED = 9
FAULT_RATE = 0.4  # 13 faults: every kind twice, the SIGTERM once (see the module docstring)


def test_the_plan_covers_every_fault_kind_and_is_deterministic() -> None:
    plan = plan_soak(TASKS, SEED, FAULT_RATE)
    kinds = [p.fault.kind for p in plan if p.fault is not None]
    assert set(kinds) == set(FAULT_KINDS)
    assert plan == plan_soak(TASKS, SEED, FAULT_RATE)
    assert plan != plan_soak(TASKS, SEED + 1, FAULT_RATE)


def test_the_documented_outcomes() -> None:
    assert documented_outcomes(Fault("unplug", board="A3", step=2)) == {"board_disconnected"}
    assert documented_outcomes(Fault("stall", board="A0")) == {"actuator_stalled"}
    assert documented_outcomes(Fault("lost_encoder", board="A4")) == {"encoder_fault"}
    assert documented_outcomes(Fault("sigterm", delay_s=0.5)) == {"interrupted"}
    assert documented_outcomes(Fault("frames", board="A1")) == REACH_OUTCOMES
    # a tracking fault longer than stale_wait_s (1 s) ends the task; a short one does not
    assert documented_outcomes(Fault("rigid_body_lost", duration_s=2.0)) == {"stale_tracking"}
    assert "stale_tracking" not in documented_outcomes(Fault("mocap_dropout", duration_s=0.5))
    assert documented_outcomes(Fault("mocap_dropout", duration_s=1.2)) == REACH_OUTCOMES


def _observation(k: int) -> Observation:
    pose = TrackedPose("sphere", np.zeros(3), np.array([1.0, 0, 0, 0]), True, 0.1 * k)
    return Observation(
        time_s=0.1 * k,
        objects={"sphere": pose},
        actuator_heights=np.zeros(9),
        applied_commands=np.zeros(9),
    )


def _folder(path: Path, rows: int, summary: dict[str, Any], close: str | None) -> None:
    folder = RunFolder(path)
    for k in range(rows):
        folder.trajectory.append(_observation(k + 1), np.zeros(9))
    folder.write_summary(summary)
    folder.trajectory.flush()
    if close is not None:
        folder.close(close)


def test_the_folder_check_finds_what_is_missing(tmp_path: Path) -> None:
    _folder(tmp_path / "ok", 3, {"outcome": "reached", "periods": 3}, "completed")
    assert check_run_folder(tmp_path / "ok").complete
    _folder(tmp_path / "short", 2, {"outcome": "timeout", "periods": 3}, "completed")
    short = check_run_folder(tmp_path / "short")
    assert short.rows_lost == 1 and not short.complete
    _folder(tmp_path / "open", 1, {"outcome": "reached", "periods": 1}, None)
    assert any("not final" in p for p in check_run_folder(tmp_path / "open").problems)
    _folder(tmp_path / "fault", 1, {"outcome": "board_disconnected", "periods": 1}, "completed")
    assert any("status" in p for p in check_run_folder(tmp_path / "fault").problems)
    (tmp_path / "ok" / "summary.json").unlink()
    assert not check_run_folder(tmp_path / "ok").complete


def test_the_watchdog_counts_a_hang_and_kills_the_worker(tmp_path: Path) -> None:
    fake = tmp_path / "python"  # a worker that starts task 0 and never ends it
    fake.write_text(
        "#!/bin/sh\n"
        """echo '{"event": "ready", "pid": 1, "rss_kb": 1, "fds": 1}'\n"""
        """echo '{"event": "start", "task": 0, "attempt": 0}'\n"""
        "exec sleep 120\n"
    )
    fake.chmod(0o755)
    out = tmp_path / "soak"
    config = SoakConfig(tasks=1, fault_rate=0.0, out=out, python=str(fake), watchdog_slack_s=0.5)
    figures = run_soak(config)
    assert figures["hangs"] == 1 and figures["hang_details"][0]["task"] == 0
    assert figures["outcomes"] == {"hang": 1} and figures["worker_exits"] == [-9]


@pytest.mark.timeout(420)
def test_a_short_soak_loses_nothing(tmp_path: Path) -> None:
    build_target("emulator")
    out = tmp_path / "soak"
    lines: list[str] = []
    figures = run_soak(
        SoakConfig(tasks=TASKS, seed=SEED, fault_rate=FAULT_RATE, out=out, progress=lines.append)
    )
    report = json.dumps(figures, indent=1)
    print("\n".join(lines))
    print((out / "soak.md").read_text())
    assert figures["tasks_finished"] == TASKS, report
    assert figures["hangs"] == 0, report
    assert figures["run_folders_complete"] == figures["run_folders"], report
    assert figures["run_folders"] > TASKS  # the interrupted attempt left its own folder
    assert figures["rows_lost"] == 0 and figures["rows"] > 0, report
    assert figures["unexpected_outcomes"] == [], report
    for kind, tally in figures["faults"].items():
        assert tally["injected"] >= 1, (kind, report)
        assert tally["documented_outcome"] == tally["injected"], (kind, report)
        assert tally["documented_events"] == tally["injected"], (kind, report)
        assert tally["survived"] == tally["injected"], (kind, report)
    # the SIGTERM: the worker exited 143, a new one resumed at the interrupted task
    assert 143 in figures["worker_exits"] and figures["worker_exits"][-1] == 0, report
    interrupted = [
        json.loads(line)
        for line in (out / "ledger.jsonl").read_text().splitlines()
        if '"interrupted"' in line
    ]
    assert interrupted
    for record in interrupted:
        name = f"task-{record['task']:05d}-a{record['attempt']}"
        status = json.loads((out / "runs" / name / "metadata.json").read_text())["status"]
        assert status == "interrupted: SIGTERM"
        assert (out / "runs" / f"task-{record['task']:05d}-a{record['attempt'] + 1}").is_dir()
