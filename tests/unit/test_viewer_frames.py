"""The viewer's plain data (viewer/frames.py) and the viser-free conversion from a platform
(viewer/live_frames.py): no viser, no MuJoCo."""

from __future__ import annotations

import numpy as np

from mantagrid.layout import Layout
from mantagrid.objects import CATALOGUE
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.mock import MockPlatform
from mantagrid.viewer.frames import SceneSetup
from mantagrid.viewer.live_frames import (
    SheetSource,
    bilinear_sheet,
    frame_from_observation,
    grid_faces,
    scene_setup,
)


def test_actuator_tops_are_the_actuator_positions_at_absolute_heights() -> None:
    layout = Layout.from_grid("2x2")
    setup = SceneSetup(layout, 0.7, (), "mock")
    heights = np.linspace(-0.1, 0.1, layout.n_actuators)
    tops = setup.actuator_tops(heights)
    assert tops.shape == (9, 3)
    np.testing.assert_allclose(tops[:, :2], layout.actuator_positions)
    np.testing.assert_allclose(tops[:, 2], 0.7 + heights)


def test_grid_faces_cover_every_cell_with_two_triangles() -> None:
    faces = grid_faces(3, 4)
    assert faces.shape == (2 * 2 * 3, 3)
    assert faces.min() == 0 and faces.max() == 11
    assert len({tuple(sorted(f)) for f in faces.tolist()}) == len(faces)


def test_the_bilinear_sheet_passes_through_the_actuator_tops() -> None:
    layout = Layout.from_grid("2x3")
    heights = np.arange(layout.n_actuators, dtype=float) / 100
    vertices = bilinear_sheet(layout, heights, 0.7, cells=4)
    assert vertices.shape == ((2 * 4 + 1) * (3 * 4 + 1), 3)
    for actuator, (x, y) in enumerate(layout.actuator_positions):
        at = np.flatnonzero(np.hypot(vertices[:, 0] - x, vertices[:, 1] - y) < 1e-9)
        assert len(at) == 1
        assert vertices[at[0], 2] == np.float64(0.7 + heights[actuator])
    # half-way between A0 and A1: the mean of the two
    mid = np.flatnonzero(
        np.hypot(vertices[:, 0] - layout.module_center(0)[0], vertices[:, 1] - layout.y_max) < 1e-9
    )
    assert vertices[mid[0], 2] == np.float64(0.7 + (heights[0] + heights[1]) / 2)


def test_a_mock_run_gives_frames_with_its_bilinear_sheet_and_poses() -> None:
    layout = Layout.from_grid("2x2")
    platform = MockPlatform(layout)
    sphere = CATALOGUE["sphere"]
    observation = platform.reset(Scene((PlacedObject(sphere, *layout.module_center(0)),)))
    sheet = SheetSource(platform)
    assert sheet.kind == "computed"
    setup = scene_setup(platform, [sphere], sheet, targets={"sphere": (0.3, -0.3)})
    assert setup.backend == "mock" and setup.faces is not None
    commands = np.zeros(layout.n_actuators)
    commands[4] = 0.05
    observation = platform.apply(commands)
    frame = frame_from_observation(observation, sheet)
    assert frame.sheet is not None and frame.sheet.source == "computed"
    assert frame.sheet.vertices.shape[0] == int(setup.faces.max()) + 1
    np.testing.assert_allclose(frame.commanded, commands)
    centre = np.flatnonzero(np.hypot(frame.sheet.vertices[:, 0], frame.sheet.vertices[:, 1]) < 1e-9)
    assert frame.sheet.vertices[centre[0], 2] == np.float64(0.7 + frame.measured[4])
    assert frame.measured[4] > 0.0
    np.testing.assert_allclose(
        frame.objects["sphere"].position, observation.objects["sphere"].position
    )
