"""Replay of a run folder as viewer frames: frames equal the trajectory rows, events land on
the frame whose period holds them, interrupted folders show what is there, bad folders are
one line, the recorded sheet is read back and held, and the rebuilt sheet passes through
every actuator top."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mantagrid.errors import RunFolderError
from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import Observation, TrackedPose
from mantagrid.recording import RunFolder, RunRecorder, StepRecord
from mantagrid.recording.sheet import SheetRecorder, read_sheet
from mantagrid.surface.params import default_params
from mantagrid.viewer.live_frames import grid_faces
from mantagrid.viewer.replay_frames import load_replay
from mantagrid.viewer.sheet_rebuild import BILINEAR, SheetRebuild

LAYOUT = Layout(2, 2)
N = LAYOUT.n_actuators
BALL = get_object("sphere")


def reach_config(**extra: Any) -> dict[str, Any]:
    return {
        "job": "reach",
        "object": BALL.to_dict(),
        "target": [0.3, -0.3],
        "platform": {
            "backend": "FabricPlatform",
            "grid": "2x2",
            "pitch_m": 0.5,
            "limits": {"lower_m": -0.2, "upper_m": 0.2, "rest_height_m": 0.7},
        },
        **extra,
    }


def step(k: int) -> StepRecord:
    """Period k ends at 0.1 (k + 1); commanded, applied and measured all differ."""
    t = 0.1 * (k + 1)
    pose = TrackedPose(
        name="sphere",
        position=np.array([-0.25 + 0.01 * k, 0.25 - 0.02 * k, 0.72 + 0.001 * k]),
        quaternion=np.array([np.cos(0.1 * k), 0.0, 0.0, np.sin(0.1 * k)]),
        valid=k != 2,
        timestamp_s=t,
    )
    commanded = np.linspace(-0.3, 0.3, N) + 0.001 * k
    applied = np.clip(commanded, -0.2, 0.2)
    measured = 0.9 * applied + 1e-4 * k
    obs = Observation(t, {"sphere": pose}, measured, applied)
    return StepRecord(obs, commanded)


def write_run(
    path: Path,
    n_steps: int = 6,
    *,
    config: dict[str, Any] | None = None,
    flush_interval_s: float = 1.0,
    events: tuple[Event, ...] = (),
    sheet_every: int | None = None,
) -> Path:
    """A run folder written with the real recording classes."""
    with RunFolder(path, config=config or reach_config(), flush_interval_s=flush_interval_s) as f:
        recorder = RunRecorder(f)
        done = [0]
        sheet = None
        if sheet_every is not None:
            source = lambda: fake_vertices(done[0])  # noqa: E731 - the platform's callable
            sheet = SheetRecorder(f.path / "sheet", source, FACES, every=sheet_every)
        for event in events:
            if event.time_s <= 0.0:
                recorder.record_event(event, None)
        for k in range(n_steps):
            for event in events:
                if 0.1 * k < event.time_s <= 0.1 * (k + 1) + 1e-9:
                    recorder.record_event(event, None)
            record = step(k)
            recorder.record_step(record)
            if sheet is not None:
                sheet.record_step(record)
            done[0] += 1
        if sheet is not None:
            sheet.close()
        f.write_summary({"success": True, "outcome": "reached"})
    return path


FACES = grid_faces(3, 3)


def fake_vertices(k: int) -> np.ndarray:
    xs, ys = np.meshgrid([-0.5, 0.0, 0.5], [0.5, 0.0, -0.5])
    z = 0.7 + 0.01 * k + 0.001 * np.arange(9)
    return np.column_stack([xs.reshape(-1), ys.reshape(-1), z])


# ---------------------------------------------------------------------- frames
def test_frames_equal_the_trajectory_rows(tmp_path: Path) -> None:
    replay = load_replay(write_run(tmp_path / "run"))
    assert len(replay) == 6
    for k in range(6):
        frame = replay.frame(k)
        expected = step(k)
        obs = expected.observation
        assert frame.time_s == pytest.approx(obs.time_s, abs=1e-12)
        np.testing.assert_array_equal(frame.commanded, obs.applied_commands)  # applied, not cmd
        np.testing.assert_array_equal(frame.measured, obs.actuator_heights)
        pose = frame.objects["sphere"]
        np.testing.assert_array_equal(pose.position, obs.objects["sphere"].position)
        np.testing.assert_array_equal(pose.quaternion, obs.objects["sphere"].quaternion)
        assert pose.valid == (k != 2)
    assert not np.array_equal(replay.frame(0).commanded, step(0).commanded)  # cmd was clamped


def test_the_setup_comes_from_the_config_and_the_route_events(tmp_path: Path) -> None:
    route = Event(0.0, "route", "route M0 -> M1 -> M3", {"modules": [0, 1, 3]})
    replan = Event(0.3, "route", "route M1 -> M3", {"modules": [1, 3]})
    replay = load_replay(write_run(tmp_path / "run", events=(route, replan)))
    setup = replay.setup
    assert setup.layout == LAYOUT
    assert setup.rest_height_m == 0.7
    assert setup.backend == "FabricPlatform"
    assert setup.objects == (BALL,)
    assert setup.targets == {"sphere": (0.3, -0.3)}
    assert setup.routes == {"sphere": (0, 1, 3)}  # the first whole route; the replan is an event
    assert replay.status == "completed"
    assert replay.summary == {"success": True, "outcome": "reached"}


def test_events_are_on_the_frame_whose_period_holds_them(tmp_path: Path) -> None:
    events = (
        Event(0.0, "route", "at the start", {"modules": [0, 1]}),
        Event(0.2, "pass_start", "at the end of the second period"),
        Event(0.25, "handover", "inside the third period"),
        Event(0.6, "reached", "at the last frame"),
    )
    replay = load_replay(write_run(tmp_path / "run", events=events))
    where = {e.message: i for i in range(len(replay)) for e in replay.frame(i).events}
    assert where == {
        "at the start": 0,
        "at the end of the second period": 1,
        "inside the third period": 2,
        "at the last frame": 5,
    }
    assert [e.kind for e in replay.events] == ["route", "pass_start", "handover", "reached"]
    assert replay.index_at(0.25) == 2
    assert replay.index_at(0.2) == 1


def test_a_multi_object_run_and_an_experiment_trial_have_their_setups(tmp_path: Path) -> None:
    puck = get_object("puck")
    multi = {
        "job": "multi-object run",
        "platform": reach_config()["platform"],
        "tasks": [
            {"object": BALL.to_dict(), "start": [0, 0], "target": [0.25, -0.25], "parked": False},
            {"object": puck.to_dict(), "start": [0, 0], "target": [0.1, 0.1], "parked": True},
        ],
    }
    steps = [
        Event(
            0.1, "route", "sphere: plan step 0: M0 -> M1", {"object": "sphere", "modules": [0, 1]}
        ),
        Event(
            0.3, "route", "sphere: plan step 1: M1 -> M3", {"object": "sphere", "modules": [1, 3]}
        ),
    ]
    replay = load_replay(write_run(tmp_path / "multi", config=multi, events=tuple(steps)))
    assert replay.setup.routes == {"sphere": (0, 1, 3)}  # hops chained
    assert replay.setup.targets == {"sphere": (0.25, -0.25)}  # a parked object has none
    assert replay.setup.objects == (BALL,)  # only the trajectory's objects are drawn
    trial = {"grid": "2x2", "object": BALL.to_dict(), "targets": [[0.2, 0.2], [0.25, -0.25]]}
    trial_replay = load_replay(write_run(tmp_path / "trial", config=trial))
    assert trial_replay.setup.targets == {"sphere": (0.25, -0.25)}
    assert trial_replay.setup.rest_height_m == 0.7


def test_a_mock_reach_folder_replays(tmp_path: Path) -> None:
    """A real run folder: ``mantagrid reach`` on the mock backend."""
    from mantagrid.platform.registry import create_platform
    from mantagrid.runtime.reach import ReachTask
    from mantagrid.runtime.reach_job import ReachJobOptions, run_reach_job
    from mantagrid.runtime.tuning import tuned_reach_config

    with create_platform("mock", LAYOUT, {}) as platform:
        options = ReachJobOptions(
            task=ReachTask(BALL, (-0.25, 0.25), (-0.25, -0.25)),
            config=tuned_reach_config(None, timeout_s=30.0),
            runs_dir=tmp_path,
            show_progress=False,
            figures=False,
        )
        result, run_dir = run_reach_job(platform, options)
    replay = load_replay(run_dir)
    assert replay.setup.routes == {"sphere": (0, 2)}
    assert replay.setup.backend == "MockPlatform"
    assert replay.sheet_source == "reconstructed"
    assert replay.frame(-1).time_s == pytest.approx(result.time_s)
    last = replay.frame(-1).objects["sphere"].position
    assert np.hypot(last[0] + 0.25, last[1] + 0.25) == pytest.approx(result.final_error_m)
    kinds = [e.kind for i in range(len(replay)) for e in replay.frame(i).events]
    assert kinds[0] == "route" and kinds[-1] == "reached"


# ---------------------------------------------------------------------- unfinished folders
def test_an_interrupted_folder_with_missing_parts_shows_what_is_there(tmp_path: Path) -> None:
    path = tmp_path / "run"
    with (
        pytest.raises(KeyboardInterrupt),
        RunFolder(path, config=reach_config(), flush_interval_s=0.0) as folder,
    ):
        recorder = RunRecorder(folder)
        for k in range(5):
            recorder.record_step(step(k))
        raise KeyboardInterrupt
    for part in sorted((path / "trajectory").glob("part-*.parquet"))[3:]:
        part.unlink()  # the trailing parts lost
    replay = load_replay(path)
    assert len(replay) == 3
    assert replay.frame(-1).time_s == pytest.approx(0.3)
    assert replay.status == "interrupted: SIGINT"
    assert any("interrupted" in n and "3 recorded periods" in n for n in replay.notes)
    assert any("no summary.json" in n for n in replay.notes)


def test_a_folder_left_running_says_so(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path / "run", config=reach_config())
    for k in range(3):
        RunRecorder(folder).record_step(step(k))
    folder.trajectory.flush()  # the process died here: metadata still says running
    replay = load_replay(folder.path)
    assert len(replay) == 3
    assert any("never closed" in n for n in replay.notes)


# ---------------------------------------------------------------------- bad folders
def _one_line_error(path: Path) -> str:
    with pytest.raises(RunFolderError) as info:
        load_replay(path)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_bad_folders_are_one_line_errors(tmp_path: Path) -> None:
    assert "does not exist" in _one_line_error(tmp_path / "nowhere")
    plain = tmp_path / "plain"
    plain.mkdir()
    assert "not a run folder" in _one_line_error(plain)
    empty = tmp_path / "empty"
    with RunFolder(empty, config=reach_config()):
        pass
    assert "no trajectory parts" in _one_line_error(empty)
    broken = write_run(tmp_path / "broken")
    part = sorted((broken / "trajectory").glob("part-*.parquet"))[0]
    part.write_bytes(b"not parquet at all")
    assert "cannot read trajectory part" in _one_line_error(broken)
    wrong_grid = write_run(tmp_path / "grid", config=reach_config())
    config = (wrong_grid / "config.yaml").read_text().replace("grid: 2x2", "grid: 3x3")
    (wrong_grid / "config.yaml").write_text(config)
    assert "9 actuator columns" in _one_line_error(wrong_grid)
    (wrong_grid / "config.yaml").write_text("platform: [unclosed\n")
    assert "config" in _one_line_error(wrong_grid)


def test_the_cli_prints_one_line_and_exits_2_on_a_bad_folder(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mantagrid.cli", "replay", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "not a run folder" in lines[0]


def test_without_viser_replay_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util

    from typer.testing import CliRunner

    from mantagrid.cli import app
    from mantagrid.errors import MissingExtraError

    real = importlib.util.find_spec

    def no_viser(name: str, *args: Any, **kwargs: Any) -> Any:
        return None if name == "viser" else real(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", no_viser)
    result = CliRunner().invoke(app, ["replay", str(write_run(tmp_path / "run"))])
    assert isinstance(result.exception, MissingExtraError)
    assert "pip install 'mantagrid[view]'" in str(result.exception)


# ---------------------------------------------------------------------- the sheet
def test_the_recorded_sheet_reads_back_and_is_interpolated_between_samples(
    tmp_path: Path,
) -> None:
    path = write_run(tmp_path / "run", n_steps=7, sheet_every=3)  # samples at steps 0, 3, 6
    recorded = read_sheet(path)
    assert recorded is not None
    np.testing.assert_allclose(recorded.time_s, [0.1, 0.4, 0.7])
    for j, k in enumerate((0, 3, 6)):
        np.testing.assert_allclose(recorded.vertices[j], fake_vertices(k), atol=1e-6)
    np.testing.assert_array_equal(recorded.faces, FACES)
    replay = load_replay(path)
    assert replay.sheet_source == "recorded"
    np.testing.assert_array_equal(replay.setup.faces, FACES)
    for i in range(7):  # the fake sheet moves linearly in k, so interpolation recovers it
        sheet = replay.frame(i).sheet
        assert sheet is not None and sheet.source == "recorded"
        np.testing.assert_allclose(sheet.vertices, fake_vertices(i), atol=1e-6)
    np.testing.assert_array_equal(replay.frame(3).sheet.vertices, recorded.vertices[1])  # type: ignore[union-attr]


def test_frames_past_the_last_recorded_mesh_are_rebuilt(tmp_path: Path) -> None:
    path = write_run(tmp_path / "run", n_steps=12, sheet_every=2)
    parts = sorted((path / "sheet").glob("part-*.npz"))
    assert len(parts) == 1
    data = dict(np.load(parts[0]))
    keep = data["time_s"] < 0.55  # samples at 0.1, 0.3, 0.5 survive
    parts[0].unlink()
    np.savez(parts[0], time_s=data["time_s"][keep], vertices=data["vertices"][keep])
    replay = load_replay(path)
    sources = [replay.frame(i).sheet.source for i in range(len(replay))]  # type: ignore[union-attr]
    assert sources[:7] == ["recorded"] * 7  # held up to 1.5 intervals (0.3 s) past 0.5
    assert sources[8:] == ["reconstructed"] * 4


def _vertex_at(vertices: np.ndarray, x: float, y: float) -> np.ndarray:
    hits = np.flatnonzero((vertices[:, 0] == x) & (vertices[:, 1] == y))
    assert hits.size == 1, (x, y)
    return vertices[hits[0]]


@pytest.mark.parametrize("grid", ["2x2", "1x3", "3x2"])
@pytest.mark.parametrize("params", ["fitted", "bilinear"])
def test_the_rebuilt_sheet_passes_through_every_actuator_top(grid: str, params: str) -> None:
    layout = Layout.from_grid(grid)
    rebuild = SheetRebuild(layout, 0.7, default_params() if params == "fitted" else BILINEAR)
    heights = np.random.default_rng(3).uniform(-0.2, 0.2, layout.n_actuators)
    vertices = rebuild.vertices(heights)
    assert np.isfinite(vertices).all()
    for (x, y), h in zip(layout.actuator_positions, heights, strict=True):
        assert _vertex_at(vertices, x, y)[2] == pytest.approx(0.7 + h, abs=1e-12)
    assert rebuild.faces.max() == vertices.shape[0] - 1


def test_the_bilinear_sheet_is_the_mean_of_the_corners_at_a_module_centre() -> None:
    rebuild = SheetRebuild(LAYOUT, 0.7, BILINEAR)
    heights = np.arange(N, dtype=float) * 0.01
    cx, cy = LAYOUT.module_center(0)
    corners = heights[list(LAYOUT.actuators_of(0))]
    centre = _vertex_at(rebuild.vertices(heights), cx, cy)
    assert centre[2] == pytest.approx(0.7 + corners.mean(), abs=1e-12)
    fitted = _vertex_at(SheetRebuild(LAYOUT, 0.7, default_params()).vertices(heights), cx, cy)
    assert fitted[2] < centre[2]  # the fitted sheet sags below the plane of its corners
