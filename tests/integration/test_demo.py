"""The main job end to end: ``mantagrid demo`` on the simulation, and the reach job on the mock."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import ActuatorLimits
from mantagrid.platform.mock import MockConfig, MockPlatform
from mantagrid.recording import (
    actuator_array,
    object_track,
    read_events,
    read_metadata,
    read_trajectory,
)
from mantagrid.recording.sheet import read_sheet
from mantagrid.runtime.reach import ReachConfig, ReachTask
from mantagrid.runtime.reach_job import ReachJobOptions, run_reach_job


@pytest.mark.sim
def test_cli_demo_reaches_the_target_in_m3(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mantagrid.cli", "demo", "--json", "--runs-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) == {
        "success",
        "final_error_m",
        "time_s",
        "modules_visited",
        "transfers",
        "retries",
        "outcome",
        "reason",
        "run_dir",
    }
    assert report["success"] is True and report["outcome"] == "reached"
    assert report["reason"] == ""  # why it failed, in words: nothing on success
    assert report["modules_visited"] == [0, 1, 3]
    assert report["transfers"] == 2
    assert report["final_error_m"] < 0.03
    run_dir = Path(report["run_dir"])
    for name in ("config.yaml", "metadata.json", "events.jsonl", "summary.json"):
        assert (run_dir / name).is_file(), name
    for name in ("trajectory.png", "actuators.png"):
        assert (run_dir / name).stat().st_size > 10_000, name
    table = read_trajectory(run_dir)
    track = object_track(table, "sphere")
    layout = Layout(2, 2)
    assert layout.module_at(*track[0][:2]) == 0
    summary = json.loads((run_dir / "summary.json").read_text())
    target = np.array(summary["target"])
    # the logged trajectory ends where the report says: within the threshold of the target
    assert np.hypot(*(track[-1][:2] - target)) == pytest.approx(report["final_error_m"], abs=0.01)
    assert read_metadata(run_dir)["status"] == "completed"
    kinds = [e["kind"] for e in read_events(run_dir)]
    assert kinds.count("pass_end") == 2 and "reached" in kinds
    lines = (run_dir / "events.jsonl").read_text().splitlines()
    assert len(lines) == len(set(lines))  # each event once
    # the fabric's mesh is recorded by default: every 2 periods and the last (the default
    # draped sheet at 8 cells per module: (2 * 8 + 1) ** 2 vertices)
    sheet = read_sheet(run_dir)
    assert sheet is not None and sheet.vertices.shape[1:] == (289, 3)
    times = table.column("time_s").to_numpy()
    np.testing.assert_allclose(sheet.time_s, np.unique(np.append(times[::2], times[-1])))


def test_reach_job_on_the_mock_writes_a_complete_run_folder(tmp_path: Path) -> None:
    layout = Layout(2, 2)
    task = ReachTask(get_object("puck"), layout.module_center(0), (0.3, -0.2))
    options = ReachJobOptions(
        task=task, config=ReachConfig(timeout_s=40), runs_dir=tmp_path, show_progress=False
    )
    # a rigid surface with enough drag that passes stop in the next module
    with MockPlatform(layout, MockConfig(drag_per_s=4.0, static_slope=0.02)) as platform:
        result, run_dir = run_reach_job(platform, options)
    assert run_dir.parent == tmp_path
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["outcome"] == result.outcome
    assert summary["success"] is result.success
    assert summary["modules_visited"] == result.modules_visited
    events = read_events(run_dir)
    kinds = [e["kind"] for e in events]
    assert kinds[0] == "route"
    assert kinds.count("pass_start") >= 1
    assert kinds[-1] in ("reached", "lost", "failed")
    table = read_trajectory(run_dir)
    track = object_track(table, "puck")
    # one row per control step plus the reset; the last tracked point is the reported one
    assert table.num_rows >= 10
    np.testing.assert_allclose(track[-1][:2], summary["final_position"], atol=1e-9)
    assert (run_dir / "trajectory.png").stat().st_size > 10_000
    config = (run_dir / "config.yaml").read_text()
    assert "MockPlatform" in config and "closed-loop" in config


def test_a_reach_job_records_clamped_commands_once_and_before_clamping(tmp_path: Path) -> None:
    """The run folder of a job whose timed passes exceed a short stroke: ``cmd.a*`` holds
    the commands before clamping and ``events.jsonl`` each ``command_clamped`` once (the
    jobs used to log the applied command as ``cmd`` and every platform event twice)."""
    layout = Layout(2, 2)
    task = ReachTask(get_object("puck"), layout.module_center(0), (0.3, 0.2))
    options = ReachJobOptions(
        task=task,
        config=ReachConfig(mode="timed", timeout_s=20),
        runs_dir=tmp_path,
        show_progress=False,
        figures=False,
    )
    short = ActuatorLimits(lower_m=-0.05, upper_m=0.05)  # the puck's timed pass raises 0.1 m
    with MockPlatform(layout, MockConfig(drag_per_s=4.0), limits=short) as platform:
        _, run_dir = run_reach_job(platform, options)
    table = read_trajectory(run_dir)
    cmd, applied = actuator_array(table, "cmd"), actuator_array(table, "applied")
    clamped_rows = int(np.any(cmd != applied, axis=1).sum())
    assert clamped_rows > 0 and np.max(np.abs(cmd)) == pytest.approx(0.1)
    assert np.max(np.abs(applied)) <= 0.05 + 1e-12
    lines = (run_dir / "events.jsonl").read_text().splitlines()
    assert len(lines) == len(set(lines))  # no event written twice
    clamped_events = [e for e in read_events(run_dir) if e["kind"] == "command_clamped"]
    assert len(clamped_events) == clamped_rows
