"""The tracker's frame as a lazy mapping: the same poses a dict would hold, made on lookup."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from mantagrid.platform.base import TrackedPose, TrackedPoses
from mantagrid.platform.tracking import SimulatedTracker, TrackerConfig

NAMES = ("egg", "puck", "s2")
POSITIONS = np.array([[0.1, 0.2, 0.7], [-0.3, 0.0, 0.71], [0.0, -0.25, 0.69]])
QUATERNIONS = np.array([[2.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 3.0]])


def _frame(time_s: float = 0.5) -> tuple[SimulatedTracker, TrackedPoses]:
    tracker = SimulatedTracker(TrackerConfig(), NAMES, seed=0)
    tracker.capture_arrays(time_s, POSITIONS, QUATERNIONS)
    return tracker, tracker.latest()


def test_the_frame_holds_every_object_in_scene_order_with_its_pose() -> None:
    _, frame = _frame()
    assert list(frame) == list(NAMES) and len(frame) == 3
    for i, name in enumerate(NAMES):
        pose = frame[name]
        assert isinstance(pose, TrackedPose) and pose.name == name
        np.testing.assert_array_equal(pose.position, POSITIONS[i])
        norm = QUATERNIONS[i] / np.linalg.norm(QUATERNIONS[i])
        np.testing.assert_array_equal(pose.quaternion, norm)
        assert pose.valid and pose.timestamp_s == 0.5
    np.testing.assert_array_equal(frame.positions, POSITIONS)


def test_a_pose_is_made_once_and_the_next_frame_does_not_change_it() -> None:
    tracker, frame = _frame()
    first = frame["puck"]
    assert frame["puck"] is first
    tracker.capture_arrays(0.6, POSITIONS + 1.0, QUATERNIONS)
    np.testing.assert_array_equal(first.position, POSITIONS[1])
    np.testing.assert_array_equal(tracker.latest()["puck"].position, POSITIONS[1] + 1.0)


def test_it_behaves_as_the_dict_it_stands_for() -> None:
    _, frame = _frame()
    plain = {name: frame[name] for name in NAMES}
    assert frame == plain and dict(frame) == plain
    assert "egg" in frame and "apple" not in frame
    assert frame.get("apple") is None
    with pytest.raises(KeyError):
        frame["apple"]
    restored = pickle.loads(pickle.dumps(frame))
    assert list(restored) == list(NAMES)
    np.testing.assert_array_equal(restored["s2"].position, POSITIONS[2])


def test_before_the_first_frame_it_is_empty() -> None:
    tracker = SimulatedTracker(TrackerConfig(), NAMES, seed=0)
    frame = tracker.latest()
    assert len(frame) == 0 and dict(frame) == {} and frame.positions.shape == (0, 3)
