"""Run folders: trajectory round trip, crash safety, events, schema checks, recorders."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

import mantagrid
from mantagrid import recording
from mantagrid.errors import RunFolderError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.platform.base import Observation, TrackedPose
from mantagrid.recording import (
    RunFolder,
    RunRecorder,
    StepRecord,
    actuator_array,
    object_names,
    object_track,
    read_events,
    read_metadata,
    read_trajectory,
)

LAYOUT = Layout(2, 2)
N_ACT = LAYOUT.n_actuators  # 9
NAMES = ("box", "puck")


def make_step(
    k: int, names: tuple[str, ...] = NAMES, n_act: int = N_ACT
) -> tuple[Observation, np.ndarray]:
    """A hand-made observation for step k, with values that differ per step and per field."""
    t = 0.1 * (k + 1)
    objects = {}
    for j, name in enumerate(names):
        angle = 0.05 * k + j
        objects[name] = TrackedPose(
            name=name,
            position=np.array([0.01 * k + j, -0.02 * k + 0.5 * j, 0.71 + 0.001 * j]),
            quaternion=np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)]),
            valid=(k + j) % 3 != 0,
            timestamp_s=t - 0.01 * j,
        )
    commanded = np.linspace(-0.3, 0.3, n_act) + 0.001 * k
    applied = np.clip(commanded, -0.2, 0.2)
    measured = applied * 0.9 + 1e-4 * k
    events: tuple[Event, ...] = ()
    if k % 4 == 0:
        events = (
            Event(
                time_s=t,
                kind="command_clamped",
                message="clamped",
                data={"actuators": [0, 8], "requested_m": np.array([-0.3, 0.3])},
            ),
        )
    obs = Observation(
        time_s=t,
        objects=objects,
        actuator_heights=measured,
        applied_commands=applied,
        events=events,
    )
    return obs, commanded


def test_trajectory_round_trip_exact_over_several_parts(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    steps = [make_step(k) for k in range(7)]
    with RunFolder(run_dir, config={"grid": "2x2"}, seed=3, flush_interval_s=0) as run:
        for obs, cmd in steps:
            run.trajectory.append(obs, cmd)
        assert run.trajectory.rows_written == 7
    parts = sorted((run_dir / "trajectory").glob("part-*.parquet"))
    assert [p.name for p in parts] == [f"part-{i:05d}.parquet" for i in range(7)]

    table = read_trajectory(run_dir)
    assert table.num_rows == 7
    assert object_names(table) == list(NAMES)
    expected_cols = ["time_s"]
    for name in NAMES:
        expected_cols += [f"{name}.{f}" for f in ("x", "y", "z", "qw", "qx", "qy", "qz")]
        expected_cols += [f"{name}.valid", f"{name}.stamp_s"]
    for prefix in ("cmd", "applied", "meas"):
        expected_cols += [f"{prefix}.a{i}" for i in range(N_ACT)]
    assert table.column_names == expected_cols

    col = {c: table.column(c).to_pylist() for c in table.column_names}
    assert col["time_s"] == [obs.time_s for obs, _ in steps]
    for name in NAMES:
        for axis, suffix in enumerate(("x", "y", "z")):
            assert col[f"{name}.{suffix}"] == [
                float(o.objects[name].position[axis]) for o, _ in steps
            ]
        for axis, suffix in enumerate(("qw", "qx", "qy", "qz")):
            assert col[f"{name}.{suffix}"] == [
                float(o.objects[name].quaternion[axis]) for o, _ in steps
            ]
        assert col[f"{name}.valid"] == [o.objects[name].valid for o, _ in steps]
        assert col[f"{name}.stamp_s"] == [o.objects[name].timestamp_s for o, _ in steps]
    np.testing.assert_array_equal(actuator_array(table, "cmd"), np.array([c for _, c in steps]))
    np.testing.assert_array_equal(
        actuator_array(table, "applied"), np.array([o.applied_commands for o, _ in steps])
    )
    np.testing.assert_array_equal(
        actuator_array(table, "meas"), np.array([o.actuator_heights for o, _ in steps])
    )
    track = object_track(table, "puck")
    assert track.shape == (7, 2)
    np.testing.assert_array_equal(
        track, np.array([o.objects["puck"].position[:2] for o, _ in steps])
    )
    with pytest.raises(RunFolderError, match="no object 'ghost'"):
        object_track(table, "ghost")


class FakeClock:
    """A clock the test moves by hand."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_buffered_rows_flush_on_interval_and_close(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    clock = FakeClock()
    with RunFolder(run_dir, flush_interval_s=1.0, clock=clock) as run:
        for k in range(3):
            run.trajectory.append(*make_step(k))
            clock.now += 0.25
        assert run.trajectory.parts_written == 0  # 0.75 s: still buffered
        clock.now += 0.25
        run.trajectory.append(*make_step(3))  # 1 s passed: all 4 rows go out
        assert run.trajectory.parts_written == 1
        run.trajectory.append(*make_step(4))
        assert run.trajectory.parts_written == 1
    assert run.trajectory.parts_written == 2  # the rest at close
    assert read_trajectory(run_dir).column("time_s").to_pylist() == pytest.approx(
        [0.1, 0.2, 0.3, 0.4, 0.5]
    )


def test_a_slow_part_stretches_the_interval_and_loses_no_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On a large grid one part takes long to write: the next comes no sooner than
    WRITE_TIME_FACTOR times that, so writing stays a small share of the run."""
    import pyarrow.parquet as pq

    from mantagrid.recording.trajectory import WRITE_TIME_FACTOR

    clock = FakeClock()
    real_write = pq.write_table

    def slow_write(*args: Any, **kwargs: Any) -> None:
        clock.now += 0.5  # this part takes 0.5 s to write
        real_write(*args, **kwargs)

    monkeypatch.setattr(pq, "write_table", slow_write)
    run_dir = tmp_path / "run"
    parts_at: list[float] = []
    with RunFolder(run_dir, flush_interval_s=1.0, clock=clock) as run:
        for k in range(100):
            clock.now += 0.1
            before = run.trajectory.parts_written
            run.trajectory.append(*make_step(k % 7))
            if run.trajectory.parts_written > before:
                parts_at.append(clock.now - 0.5)  # when writing started
        assert run.trajectory.current_interval_s == pytest.approx(WRITE_TIME_FACTOR * 0.5)
    gaps = np.diff(parts_at)
    assert parts_at[0] == pytest.approx(101.0, abs=0.11)  # the first after the usual 1 s
    assert gaps.min() >= WRITE_TIME_FACTOR * 0.5 - 1e-9  # then 5 s apart, not 1 s
    assert read_trajectory(run_dir).num_rows == 100  # every row is on disk after close


def test_crash_keeps_written_parts_and_marks_failed(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    with pytest.raises(ZeroDivisionError), RunFolder(run_dir, flush_interval_s=0) as run:
        for k in range(4):
            run.trajectory.append(*make_step(k))
        run.events.write("note", "about to crash")
        _ = 1 / 0
    meta = read_metadata(run_dir)
    assert meta["status"].startswith("failed: ")
    assert "ZeroDivisionError" in meta["status"]
    assert "division by zero" in meta["status"]
    assert "\n" not in meta["status"]
    assert meta["end_time"] is not None
    table = read_trajectory(run_dir)
    assert table.column("time_s").to_pylist() == [obs.time_s for obs, _ in map(make_step, range(4))]
    assert read_events(run_dir)[-1]["kind"] == "note"


def test_crash_flushes_buffered_rows(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    with (
        pytest.raises(RuntimeError, match="boom"),
        RunFolder(run_dir, flush_interval_s=3600) as run,
    ):
        run.trajectory.append(*make_step(0))
        run.trajectory.append(*make_step(1))
        raise RuntimeError("boom\nsecond line")
    assert read_metadata(run_dir)["status"] == "failed: RuntimeError: boom"
    assert read_trajectory(run_dir).num_rows == 2


def test_metadata_and_config(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    config = {
        "grid": "2x2",
        "pitch_m": np.float64(0.5),
        "objects": ("box", "puck"),
        "n": np.int64(3),
    }
    run = RunFolder(run_dir, config=config, seed=11)
    meta = read_metadata(run_dir)
    assert meta["status"] == "running"
    assert meta["end_time"] is None
    assert meta["seed"] == 11
    assert meta["mantagrid_version"] == mantagrid.__version__
    assert meta["argv"] == sys.argv
    assert meta["python_version"].count(".") == 2
    assert meta["packages"]["numpy"] == np.__version__
    assert "mujoco" in meta["packages"]
    sha = meta["git_sha"]
    assert sha is None or (len(sha) == 40 and all(c in "0123456789abcdef" for c in sha))
    assert meta["start_time"].endswith("+00:00")
    run.close()
    meta = read_metadata(run_dir)
    assert meta["status"] == "completed"
    start = datetime.fromisoformat(meta["start_time"])
    end = datetime.fromisoformat(meta["end_time"])
    assert start.utcoffset() == timedelta(0)
    assert timedelta(0) <= end - start < timedelta(minutes=1)
    loaded = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert loaded == {"grid": "2x2", "pitch_m": 0.5, "objects": ["box", "puck"], "n": 3}


def test_git_sha_none_outside_a_checkout(tmp_path: Path) -> None:
    assert recording.git_sha(tmp_path) is None


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")
def test_git_sha_of_a_checkout(tmp_path: Path) -> None:
    def git(*args: str) -> str:
        done = subprocess.run(
            ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            check=True,
        )
        return done.stdout.strip()

    git("init", "-q")
    (tmp_path / "f.txt").write_text("x")
    git("add", "f.txt")
    git("commit", "-q", "-m", "c")
    sha = git("rev-parse", "HEAD")
    assert len(sha) == 40
    assert recording.git_sha(tmp_path) == sha


def test_events_lines_parse(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    with RunFolder(run_dir, flush_interval_s=0) as run:
        run.events.write("start", "run started")
        run.events.write(
            "goal",
            "reached",
            time_s=1.5,
            data={
                "distance_m": np.float32(0.25),
                "path": np.array([[0.0, 1.0], [2.0, 3.0]]),
                "ok": np.bool_(True),
                "bad": float("nan"),
            },
        )
        # flushed after every line: readable while the run is open
        assert len(read_events(run_dir)) == 2
        obs, cmd = make_step(0)  # carries one command_clamped event
        RunRecorder(run).record_step(StepRecord(obs, cmd))
    lines = (run_dir / "events.jsonl").read_text().splitlines()
    assert len(lines) == 3
    parsed = [json.loads(line) for line in lines]
    assert parsed[0] == {"kind": "start", "message": "run started"}
    assert parsed[1] == {
        "time_s": 1.5,
        "kind": "goal",
        "message": "reached",
        "distance_m": 0.25,
        "path": [[0.0, 1.0], [2.0, 3.0]],
        "ok": True,
        "bad": None,
    }
    assert parsed[2] == {
        "time_s": pytest.approx(0.1),
        "kind": "command_clamped",
        "message": "clamped",
        "actuators": [0, 8],
        "requested_m": [-0.3, 0.3],
    }
    assert read_events(run_dir) == parsed


def test_unserialisable_event_data_refused(tmp_path: Path) -> None:
    with RunFolder(tmp_path / "run") as run, pytest.raises(RunFolderError, match="object"):
        run.events.write("x", "y", data={"thing": object()})


def test_truncated_last_event_line_is_skipped(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    with RunFolder(run_dir) as run:
        run.events.write("a", "one")
    with (run_dir / "events.jsonl").open("a") as fh:
        fh.write('{"kind": "b", "mess')
    assert [e["kind"] for e in read_events(run_dir)] == ["a"]


@pytest.mark.parametrize(
    ("names", "n_act"), [(("box",), N_ACT), (("box", "cup"), N_ACT), (NAMES, 4)]
)
def test_schema_change_raises(tmp_path: Path, names: tuple[str, ...], n_act: int) -> None:
    with RunFolder(tmp_path / "run", flush_interval_s=0) as run:
        run.trajectory.append(*make_step(0))
        with pytest.raises(RunFolderError, match="the run started with"):
            run.trajectory.append(*make_step(1, names=names, n_act=n_act))
        run.trajectory.append(*make_step(2))  # the writer still works afterwards
    assert read_trajectory(tmp_path / "run").num_rows == 2


def test_object_order_may_change(tmp_path: Path) -> None:
    swapped, cmd = make_step(1, names=("puck", "box"))
    with RunFolder(tmp_path / "run") as run:
        run.trajectory.append(*make_step(0))
        run.trajectory.append(swapped, cmd)
    table = read_trajectory(tmp_path / "run")
    assert object_names(table) == list(NAMES)
    np.testing.assert_array_equal(
        object_track(table, "box")[1], swapped.objects["box"].position[:2]
    )
    np.testing.assert_array_equal(object_track(table, "box")[1], [1.01, 0.48])


def test_mismatched_actuator_vectors_raise(tmp_path: Path) -> None:
    obs, cmd = make_step(0)
    with RunFolder(tmp_path / "run") as run, pytest.raises(RunFolderError, match="differ"):
        run.trajectory.append(obs, cmd[:5])


def test_existing_non_empty_folder_refused(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "keep.txt").write_text("precious")
    with pytest.raises(RunFolderError, match="not empty"):
        RunFolder(run_dir)
    assert sorted(p.name for p in run_dir.iterdir()) == ["keep.txt"]
    assert (run_dir / "keep.txt").read_text() == "precious"


def test_existing_empty_folder_used(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    with RunFolder(run_dir):
        pass
    assert (run_dir / "metadata.json").is_file()
    with pytest.raises(RunFolderError, match="not empty"):
        RunFolder(run_dir)


def test_timestamped_folder_under_root(tmp_path: Path) -> None:
    with RunFolder(root=tmp_path, name="push") as first:
        pass
    with RunFolder(root=tmp_path, name="push") as second:
        pass
    assert first.path.parent == tmp_path
    assert first.path.name.endswith("-push")
    assert first.path.name[:8].isdigit() and first.path.name[8] == "T"
    assert second.path != first.path
    assert read_metadata(first.path)["status"] == "completed"
    with pytest.raises(RunFolderError, match="bad run name"):
        RunFolder(root=tmp_path, name="a/b")


def test_summary_and_extra_files(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    with RunFolder(run_dir) as run:
        run.write_summary({"success": np.bool_(True), "error_m": np.float64(0.012)})
        extra = run.path_for("figures/top.png")
        assert extra == run_dir / "figures" / "top.png"
        assert extra.parent.is_dir()
        with pytest.raises(RunFolderError, match="bad file name"):
            run.path_for("../escape.txt")
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary == {"success": True, "error_m": 0.012}


def test_closed_writer_refuses_writes(tmp_path: Path) -> None:
    run = RunFolder(tmp_path / "run")
    run.close()
    run.close()  # twice is fine
    with pytest.raises(RunFolderError, match="closed"):
        run.trajectory.append(*make_step(0))
    with pytest.raises(RunFolderError, match="closed"):
        run.events.write("a", "b")
    with pytest.raises(RunFolderError, match="closed"):
        run.write_summary({})


def test_readers_refuse_bad_folders(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="does not exist"):
        read_trajectory(tmp_path / "missing")
    with RunFolder(tmp_path / "empty"):
        pass
    with pytest.raises(RunFolderError, match="no trajectory parts"):
        read_trajectory(tmp_path / "empty")
    assert read_events(tmp_path / "empty") == []


def test_bad_config_leaves_no_folder(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="config"):
        RunFolder(tmp_path / "run", config={"x": object()})
    assert not (tmp_path / "run").exists()


def test_import_loads_no_pyarrow() -> None:
    code = "import sys, mantagrid.recording; print(sorted({'pyarrow'} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
