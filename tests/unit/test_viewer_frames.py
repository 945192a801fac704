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
