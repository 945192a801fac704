"""Replay on the simulated fabric (1x1 taut, two seconds): the sheet recorder's parts read
back equal the platform's vertices at those times, and a replay server's scene holds the
sheet, the actuators and the object and moves them when the timeline is set (no browser)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform, FabricPlatformConfig
from mantagrid.recording import RunFolder, RunRecorder, StepRecord
from mantagrid.recording.sheet import SheetRecorder, read_sheet
from mantagrid.viewer.replay_frames import load_replay

pytestmark = pytest.mark.sim

LAYOUT = Layout(1, 1)
PERIODS = 20
EVERY = 3


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[float, np.ndarray]]:
    """A 1x1 run folder with the mesh recorded every 3 periods while one corner rises, and
    the platform's own vertices at every period."""
    path = tmp_path_factory.mktemp("replay") / "run"
    truth: dict[float, np.ndarray] = {}
    with FabricPlatform(LAYOUT, FabricPlatformConfig.taut()) as platform:
        config = {"job": "reach", "object": get_object("sphere").to_dict(), "target": [0, 0]}
        config["platform"] = platform.describe()
        platform.reset(Scene((PlacedObject(get_object("sphere"), 0.0, 0.0),)))
        with RunFolder(path, config=config, flush_interval_s=0.0) as folder:
            sheet = SheetRecorder(
                folder.path / "sheet",
                platform.fabric_vertices,
                platform.built.sheet.triangles,
                every=EVERY,
                flush_interval_s=0.0,
            )
            recorders = [RunRecorder(folder), sheet]
            for k in range(PERIODS):
                command = np.zeros(LAYOUT.n_actuators)
                command[0] = min(0.1, 0.01 * k)
                obs = platform.apply(command)
                truth[round(obs.time_s, 6)] = platform.fabric_vertices()
                for recorder in recorders:
                    recorder.record_step(StepRecord(obs, command))
            sheet.close()
    return path, truth


def test_the_recorded_parts_equal_the_platform_vertices(
    recorded: tuple[Path, dict[float, np.ndarray]],
) -> None:
    path, truth = recorded
    sheet = read_sheet(path)
    assert sheet is not None
    times = sorted(truth)
    sampled = [*times[::EVERY], times[-1]]  # every third period, and the last at close
    assert len(list((path / "sheet").glob("part-*.npz"))) == len(sampled)
    np.testing.assert_allclose(sheet.time_s, sampled)
    for t, vertices in zip(sheet.time_s, sheet.vertices, strict=True):
        np.testing.assert_allclose(vertices, truth[round(float(t), 6)], atol=1e-6)
    assert sheet.vertices.shape[1] == 49
    moved = sheet.vertices[-1] - sheet.vertices[0]
    assert np.abs(moved[:, 2]).max() > 0.02  # the raised corner shows in the mesh


@pytest.fixture
def server() -> Iterator[Any]:
    viser = pytest.importorskip("viser")
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


def test_a_replay_page_holds_the_scene_and_moves_it_with_the_timeline(
    recorded: tuple[Path, dict[float, np.ndarray]], server: Any
) -> None:
    from mantagrid.viewer.replay_page import ReplayPage

    path, _ = recorded
    replay = load_replay(path)
    assert replay.sheet_source == "recorded"
    page = ReplayPage(server, replay)
    scene = page.scene
    assert scene.summary()["sheet"] is True
    assert scene.summary()["actuators"] == 4
    assert scene.summary()["objects"] == ["sphere"]
    assert page.index == 0
    first = np.array(scene.sheet.vertices)  # type: ignore[union-attr]
    post_before = float(scene.posts[0].height)
    page.seek(float(replay.times[-1]))
    assert page.index == len(replay) - 1
    frame = replay.frame(-1)
    last = np.array(scene.sheet.vertices)  # type: ignore[union-attr]
    np.testing.assert_allclose(last, frame.sheet.vertices, atol=1e-6)  # type: ignore[union-attr]
    assert np.abs(last - first).max() > 0.02
    np.testing.assert_allclose(scene.objects["sphere"].position, frame.objects["sphere"].position)
    assert float(scene.posts[0].height) == pytest.approx(0.7 + frame.measured[0], abs=1e-6)
    assert float(scene.posts[0].height) > post_before + 0.05
    page.step(-1)
    assert page.index == len(replay) - 2
    assert float(page.slider.value) == pytest.approx(replay.times[-2], abs=1e-3)
