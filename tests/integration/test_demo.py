"""The main job end to end: the CLI demo on the simulation, and the job on the mock backend."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mantagrid.control.passing import PassingSchedule
from mantagrid.layout import Layout
from mantagrid.logs import object_track, read_events, read_metadata, read_trajectory
from mantagrid.objects import get_object
from mantagrid.platform.mock import MockPlatform
from mantagrid.runtime.demo_job import DemoOptions, run_demo_job


@pytest.mark.sim
def test_cli_demo_passes_the_sphere_m0_m1_m3(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mantagrid.cli", "demo", "--json", "--runs-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["success"] is True
    assert report["modules_visited"] == [0, 1, 3]
    x, y, _ = report["final_position_m"]
    assert Layout(2, 2).module_at(x, y) == 3
    run_dir = Path(report["run_dir"])
    for name in ("config.yaml", "metadata.json", "events.jsonl", "summary.json"):
        assert (run_dir / name).is_file(), name
    for name in ("trajectory.png", "actuators.png"):
        assert (run_dir / name).stat().st_size > 10_000, name
    table = read_trajectory(run_dir)
    track = object_track(table, "sphere")
    # the logged trajectory starts in M0 and ends where the report says
    assert Layout(2, 2).module_at(*track[0]) == 0
    np.testing.assert_allclose(track[-1], [x, y], atol=1e-9)
    assert read_metadata(run_dir)["status"] == "completed"
    hops = [e for e in read_events(run_dir) if e["kind"] == "hop_end"]
    assert [h["reached"] for h in hops] == [True, True]


def test_demo_job_on_the_mock_writes_a_complete_run_folder(tmp_path: Path) -> None:
    layout = Layout(2, 2)
    options = DemoOptions(
        layout=layout,
        obj=get_object("puck"),
        schedule=PassingSchedule(h_raise_m=0.05, t_raise_s=0.6, t_settle_s=1.0),
        runs_dir=tmp_path,
        show_progress=False,
    )
    with MockPlatform(layout) as platform:
        result, run_dir = run_demo_job(platform, options)
    assert run_dir.parent == tmp_path
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["route"] == [0, 1, 3]
    assert summary["success"] == result.success
    table = read_trajectory(run_dir)
    # one row at reset plus one per control step of every hop tried (a failed hop ends it)
    hops = summary["hops"]
    assert 1 <= len(hops) <= 2
    assert len(hops) == 2 or not hops[0]["reached"]
    assert table.num_rows == 1 + len(hops) * (6 + 10)
    commanded = table.column("cmd.a0").to_numpy()
    assert commanded.max() == pytest.approx(0.05)  # A0 is raised while passing M0 -> M1
    config = (run_dir / "config.yaml").read_text()
    assert "MockPlatform" in config and "h_raise_m" in config
