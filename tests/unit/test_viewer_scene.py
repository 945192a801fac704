"""The viewer's 3D scene (viewer/scene.py) built from plain frames, on a real viser server
(no browser): what it holds, and what it would send to a page when a new frame comes."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from mantagrid.events import Event
from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE, ObjectSpec
from mantagrid.viewer.frames import ObjectPose, SceneSetup, SheetFrame, ViewerFrame
from mantagrid.viewer.live_frames import bilinear_sheet, grid_faces

viser = pytest.importorskip("viser")

from mantagrid.viewer.scene import ViewerScene  # noqa: E402

LAYOUT = Layout.from_grid("2x2")
SHAPES: tuple[ObjectSpec, ...] = (
    CATALOGUE["sphere"],
    CATALOGUE["cube"],
    CATALOGUE["puck"],
    ObjectSpec("roller", "cylinder", (0.02, 0.04), 0.05, lying=True),
    ObjectSpec("egg", "ellipsoid", (0.02, 0.025, 0.03), 0.05),
)


@pytest.fixture
def server() -> Iterator[Any]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


def _setup(**kwargs: Any) -> SceneSetup:
    return SceneSetup(LAYOUT, 0.7, SHAPES, "mock", faces=grid_faces(17, 17), **kwargs)


def _frame(time_s: float, shift: float, events: tuple[Event, ...] = ()) -> ViewerFrame:
    heights = np.full(LAYOUT.n_actuators, shift)
    objects = {
        spec.name: ObjectPose(
            np.array([*LAYOUT.module_center(i % 4), 0.75 + shift]), np.array([1.0, 0, 0, 0])
        )
        for i, spec in enumerate(SHAPES)
    }
    return ViewerFrame(
        time_s,
        heights + 0.01,
        heights,
        objects,
        SheetFrame(bilinear_sheet(LAYOUT, heights, 0.7), "computed"),
        events,
    )


def _updates(server: Any, name: str) -> list[dict[str, Any]]:
    """The property updates of node ``name`` that the server holds for its pages."""
    buffer = server._websock_server.get_message_buffer()
    return [
        m.updates
        for m in list(buffer.message_from_id.values())
        if type(m).__name__ == "SceneNodeUpdateMessage" and m.name == name
    ]


def test_the_scene_holds_the_sheet_every_actuator_and_object_and_the_labels(server: Any) -> None:
    scene = ViewerScene(
        server, _setup(targets={"sphere": (0.3, -0.3)}, routes={"sphere": (0, 1, 3)})
    )
    scene.update(_frame(0.0, 0.0))
    assert scene.sheet is not None
    assert scene.sheet.vertices.shape == (17 * 17, 3)
    assert len(scene.posts) == len(scene.command_marks) == LAYOUT.n_actuators == 9
    assert sorted(scene.objects) == sorted(s.name for s in SHAPES)
    assert {f"M{m}" for m in range(4)} <= set(scene.labels)
    assert {s.name for s in SHAPES} <= set(scene.labels)
    assert scene.labels["M3"].text == "M3"
    assert sorted(scene.target_marks) == ["sphere"]
    np.testing.assert_allclose(scene.target_marks["sphere"].position[:2], (0.3, -0.3))
    assert sorted(scene.route_lines) == ["sphere"]
    assert scene.route_lines["sphere"].points.shape == (2, 2, 3)  # M0 -> M1 -> M3


def test_objects_have_their_true_shapes_and_sizes(server: Any) -> None:
    scene = ViewerScene(server, _setup())
    shape = {
        n: server.scene.get_handle_by_name(f"/mantagrid/objects/{n}/shape")
        for n in ("sphere", "cube", "puck", "roller", "egg")
    }
    assert isinstance(shape["sphere"], viser.IcosphereHandle)
    assert shape["sphere"].radius == pytest.approx(CATALOGUE["sphere"].size[0])
    assert isinstance(shape["cube"], viser.BoxHandle)
    np.testing.assert_allclose(shape["cube"].dimensions, [0.042] * 3)
    assert isinstance(shape["puck"], viser.CylinderHandle)
    assert shape["puck"].height == pytest.approx(0.025)
    np.testing.assert_allclose(shape["puck"].wxyz, [1, 0, 0, 0])
    np.testing.assert_allclose(shape["roller"].wxyz, [np.sqrt(0.5), 0, np.sqrt(0.5), 0])
    np.testing.assert_allclose(shape["egg"].scale, [0.02, 0.025, 0.03])
    assert scene.summary()["objects"] == sorted(s.name for s in SHAPES)


def test_a_new_frame_moves_sheet_posts_marks_and_objects_and_is_sent(server: Any) -> None:
    scene = ViewerScene(server, _setup())
    scene.update(_frame(0.0, 0.0))
    assert scene.sheet is not None
    z0 = scene.sheet.vertices[:, 2].copy()
    scene.update(_frame(0.1, 0.05))
    np.testing.assert_allclose(scene.sheet.vertices[:, 2], z0 + 0.05, atol=1e-6)
    assert scene.posts[4].height == pytest.approx(0.75)
    assert scene.command_marks[4].position[2] == pytest.approx(0.76)
    assert scene.objects["sphere"].position[2] == pytest.approx(0.8)
    sent = _updates(server, "/mantagrid/sheet")
    assert sent, "no update of the sheet for the page"
    np.testing.assert_allclose(sent[-1]["vertices"][:, 2], z0 + 0.05, atol=1e-6)


def test_trails_are_bounded_and_events_listed(server: Any) -> None:
    scene = ViewerScene(server, _setup(), trail_points=5)
    for k in range(12):
        events = (Event(0.1 * k, "pass", f"pass {k}"),) if k % 3 == 0 else ()
        scene.update(_frame(0.1 * k, 0.01 * k, events))
    assert len(scene.trails["sphere"]) == 5
    assert scene.trail_lines["sphere"].points.shape == (4, 2, 3)
    assert len(scene.events) == 4
    assert "pass 9" in scene.timeline.content and "t=   0.90 s" in scene.timeline.content


def test_targets_change_and_a_rebuild_draws_the_new_objects(server: Any) -> None:
    scene = ViewerScene(server, _setup(targets={"sphere": (0.3, -0.3)}))
    scene.set_targets({"cube": (-0.2, 0.2)})
    assert sorted(scene.target_marks) == ["cube"]
    assert server.scene.get_handle_by_name("/mantagrid/targets/sphere") is None
    more = SceneSetup(LAYOUT, 0.7, (*SHAPES, CATALOGUE["apple"]), "mock", faces=grid_faces(17, 17))
    scene.rebuild(more)
    assert "apple" in scene.objects and len(scene.posts) == 9
    assert server.scene.get_handle_by_name("/mantagrid/objects/apple/shape") is not None
