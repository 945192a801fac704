"""The live viewer on a running simulation (no browser): the scene follows the steps, pause
blocks the loop, and the page's requests reach the executor."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE
from mantagrid.platform.base import PlacedObject, Platform, Scene
from mantagrid.platform.mock import MockPlatform
from mantagrid.runtime.loop import run_episode
from mantagrid.runtime.programs import GeneratorProgram, ProgramGenerator, request
from mantagrid.runtime.tuning import platform_sheet, tuned_reach_config

viser = pytest.importorskip("viser")

from mantagrid.viewer.live import LiveViewer  # noqa: E402
from mantagrid.viewer.session import ViewSession  # noqa: E402

pytestmark = pytest.mark.sim

SPHERE = CATALOGUE["sphere"]


@pytest.fixture
def server() -> Iterator[Any]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


def _fabric(grid: str) -> Platform:
    from mantagrid.platform.fabric import FabricPlatform

    return FabricPlatform(Layout.from_grid(grid))


def _raise(actuator: int, height: float, periods: int) -> ProgramGenerator:
    yield request("test", "position", {})
    for _ in range(periods):
        yield request("test", "position", {actuator: height})


def _wait_for(condition: Callable[[], bool], timeout_s: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_the_scene_follows_the_fabric_as_it_steps(server: Any) -> None:
    with _fabric("1x1") as platform:
        layout = platform.layout
        observation = platform.reset(Scene((PlacedObject(SPHERE, *layout.module_center(0)),)))
        viewer = LiveViewer(server, platform, [SPHERE], speed=None)
        viewer.show(observation)
        scene = viewer.scene
        assert scene.sheet is not None and scene.frame is not None
        assert scene.frame.sheet is not None and scene.frame.sheet.source == "simulated"
        assert len(scene.posts) == 4 and list(scene.objects) == ["sphere"]
        before = scene.sheet.vertices.copy()
        sphere_before = np.array(scene.objects["sphere"].position)
        post_before = scene.posts[0].height
        run_episode(
            platform,
            [GeneratorProgram("test", _raise(0, 0.1, 5))],
            observation,
            max_steps=10,
            recorders=[viewer],
        )
        assert viewer.steps == 5
        assert scene.frame.time_s == pytest.approx(0.5)
        moved = np.abs(scene.sheet.vertices - before).max()
        assert moved > 0.01  # the corner rose by up to 10 cm
        np.testing.assert_allclose(scene.sheet.vertices, platform.fabric_vertices(), atol=1e-6)
        assert scene.posts[0].height > post_before + 0.02
        assert scene.command_marks[0].position[2] == pytest.approx(0.8)
        sphere_after = np.array(scene.objects["sphere"].position)
        assert np.linalg.norm(sphere_after - sphere_before) > 1e-3
        np.testing.assert_allclose(sphere_after, platform.true_positions()["sphere"], atol=0.01)
        viewer.close()


def test_pause_blocks_the_loop_until_step_or_resume(server: Any) -> None:
    layout = Layout.from_grid("2x2")
    platform = MockPlatform(layout)
    observation = platform.reset(Scene((PlacedObject(SPHERE, *layout.module_center(0)),)))
    viewer = LiveViewer(server, platform, [SPHERE], speed=None)
    viewer.pause()
    done = threading.Event()

    def loop() -> None:
        run_episode(
            platform,
            [GeneratorProgram("test", _raise(4, 0.05, 6))],
            observation,
            max_steps=10,
            recorders=[viewer],
        )
        done.set()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        assert _wait_for(lambda: viewer.steps == 1)
        time.sleep(0.3)  # a loop that ignored the pause would have run all six periods
        assert viewer.steps == 1 and platform.time_s == pytest.approx(0.1)
        viewer.step_once()
        assert _wait_for(lambda: viewer.steps == 2)
        time.sleep(0.2)
        assert viewer.steps == 2 and not done.is_set()
        viewer.resume()
        assert _wait_for(done.is_set)
        assert viewer.steps == 6
    finally:
        viewer.close()
        thread.join(timeout=10)


def test_a_target_from_the_page_reaches_the_executor(server: Any) -> None:
    with _fabric("2x2") as platform:
        layout = platform.layout
        viewer = LiveViewer(server, platform, [SPHERE], speed=None, interactive=True)
        config = tuned_reach_config(platform_sheet(platform))
        session = ViewSession(platform, viewer, config)
        session.start([PlacedObject(SPHERE, *layout.module_center(0))])
        session.run(0.2)  # nothing to do: parked, the physics goes on
        assert session.supervisor is not None
        assert session.supervisor.by_name["sphere"].parked
        target = (0.3, 0.2)  # in M1
        viewer.send_target("sphere", target)
        viewer.set_compensation("mirror")
        session.run(0.5)
        supervisor = session.supervisor
        task = supervisor.by_name["sphere"]
        assert not task.parked and task.target == target
        assert supervisor.plans[-1].paths["sphere"][0] == 0
        assert supervisor.plans[-1].paths["sphere"][-1] == 1
        assert session.compensator is not None and session.compensator.strategy.name == "mirror"
        assert sorted(viewer.scene.target_marks) == ["sphere"]
        assert "sphere" in viewer.scene.route_lines
        assert any(e.kind == "target" for e in viewer.scene.events)
        assert viewer.scene.frame is not None
        assert viewer.scene.frame.time_s == pytest.approx(0.7)
        viewer.close()


def test_adding_an_object_resets_the_platform_with_everything_where_it_is(server: Any) -> None:
    layout = Layout.from_grid("2x2")
    platform = MockPlatform(layout)
    viewer = LiveViewer(server, platform, [SPHERE], speed=None, interactive=True)
    session = ViewSession(platform, viewer, tuned_reach_config(None))
    session.start([PlacedObject(SPHERE, *layout.module_center(0))])
    session.run(0.3)
    viewer.add_object(CATALOGUE["cube"])
    session.run(0.3)
    assert platform.scene is not None and platform.scene.names == ("sphere", "cube")
    assert sorted(viewer.scene.objects) == ["cube", "sphere"]
    cube = platform.scene.objects[1]
    assert layout.module_of(cube.x, cube.y) == 1  # the first free module
    assert session.elapsed_s == pytest.approx(0.3)
    assert any(e.kind == "added" for e in viewer.scene.events)
    viewer.close()


def test_closing_the_viewer_while_the_loop_runs_stops_drawing_safely(server: Any) -> None:
    layout = Layout.from_grid("2x2")
    platform = MockPlatform(layout)
    observation = platform.reset(Scene((PlacedObject(SPHERE, *layout.module_center(0)),)))
    viewer = LiveViewer(server, platform, [SPHERE], speed=4.0)
    errors: list[BaseException] = []

    def loop() -> None:
        try:
            run_episode(
                platform,
                [GeneratorProgram("test", _raise(4, 0.05, 40))],
                observation,
                max_steps=50,
                recorders=[viewer],
            )
        except BaseException as err:  # what the thread would die of
            errors.append(err)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    assert _wait_for(lambda: viewer.steps >= 2)
    viewer.close()
    thread.join(timeout=30)
    assert errors == []
    assert viewer.steps < 40  # it stopped drawing when closed
    assert server.scene.get_handle_by_name("/mantagrid/sheet") is None


def test_the_surface_backend_shows_its_computed_sheet(server: Any) -> None:
    from mantagrid.platform.surface import SurfacePlatform

    with SurfacePlatform(Layout.from_grid("1x1")) as platform:
        observation = platform.reset(Scene((PlacedObject(SPHERE, 0.0, 0.0),)))
        viewer = LiveViewer(server, platform, [SPHERE], speed=None)
        viewer.show(observation)
        assert viewer.scene.frame is not None and viewer.scene.frame.sheet is not None
        assert viewer.scene.frame.sheet.source == "computed"
        run_episode(
            platform,
            [GeneratorProgram("test", _raise(0, 0.1, 5))],
            observation,
            max_steps=10,
            recorders=[viewer],
        )
        sheet = viewer.scene.sheet
        assert sheet is not None
        corner = np.argmin(np.hypot(sheet.vertices[:, 0] + 0.25, sheet.vertices[:, 1] - 0.25))
        assert sheet.vertices[corner, 2] == pytest.approx(
            platform.surface_height(-0.25, 0.25), abs=1e-5
        )
        assert sheet.vertices[corner, 2] > platform.limits.rest_height_m + 0.02
        viewer.close()
