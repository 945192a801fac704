"""The step sample a job's figures are drawn from: bounded, evenly spread, first and last kept."""

from __future__ import annotations

import numpy as np
import pytest

from mantagrid.errors import RunFolderError
from mantagrid.platform.base import Observation, TrackedPose
from mantagrid.recording import StepRecord, StepSample

N_ACTUATORS = 5


def _step(k: int) -> StepRecord:
    pose = TrackedPose(
        "puck", np.array([0.01 * k, -0.02 * k, 0.7]), np.array([1.0, 0, 0, 0]), True, 0.1 * k
    )
    heights = np.full(N_ACTUATORS, 0.001 * k)
    return StepRecord(Observation(0.1 * k, {"puck": pose}, heights, heights), heights)


def _fed(n: int, capacity: int) -> StepSample:
    sample = StepSample(capacity)
    for k in range(n):
        sample.record_step(_step(k))
    return sample


@pytest.mark.parametrize("n", [1, 2, 99, 100, 101, 1000, 10_007])
def test_the_sample_is_bounded_and_keeps_the_first_and_the_latest_step(n: int) -> None:
    capacity = 100
    sample = _fed(n, capacity)
    idx = sample.indices()
    assert sample.steps_seen == n
    if n <= capacity:
        assert len(idx) == n  # all of a short run
    else:
        assert capacity // 2 < len(idx) <= capacity + 1  # thinned, not emptied
    assert idx[0] == 0 and idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)
    # evenly spread: every kept step but the latest one is a multiple of one stride
    assert np.all(idx[:-1] % sample.stride == 0)
    assert np.all(np.diff(idx[:-1]) == sample.stride)


def test_the_sample_holds_each_kept_step_s_values() -> None:
    sample = _fed(777, 50)
    idx = sample.indices()
    np.testing.assert_allclose(sample.times(), 0.1 * idx)
    np.testing.assert_allclose(sample.track("puck"), np.column_stack([0.01 * idx, -0.02 * idx]))
    heights = sample.heights()
    assert heights.shape == (len(idx), N_ACTUATORS)
    np.testing.assert_allclose(heights[:, 2], 0.001 * idx)


def test_an_object_not_tracked_is_nan_and_an_empty_sample_is_empty() -> None:
    sample = _fed(3, 10)
    assert np.isnan(sample.track("box")).all() and sample.track("box").shape == (3, 2)
    empty = StepSample()
    assert empty.times().shape == (0,)
    assert empty.track("puck").shape == (0, 2)
    assert empty.heights().shape == (0, 0)


def test_a_sample_needs_room_for_two_steps() -> None:
    with pytest.raises(RunFolderError, match="at least 2"):
        StepSample(1)
