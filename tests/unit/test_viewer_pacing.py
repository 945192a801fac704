"""Pacing a run to a speed (viewer/pacing.py) with a fake clock, and the click geometry
(viewer/page_commands.py). No viser."""

from __future__ import annotations

import pytest

from mantagrid.viewer.pacing import MAX_LAG_S, Pacer
from mantagrid.viewer.page_commands import ray_to_plane


class FakeClock:
    """A wall clock that moves only when told: each sim period costs ``cost_s``."""

    def __init__(self, cost_s: float) -> None:
        self.now = 100.0
        self.cost_s = cost_s
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def _run(pacer: Pacer, clock: FakeClock, periods: int) -> None:
    for k in range(periods + 1):
        pacer.tick(0.1 * k)
        clock.now += clock.cost_s


def test_a_fast_backend_is_slowed_to_the_asked_speed() -> None:
    clock = FakeClock(cost_s=0.01)
    pacer = Pacer(2.0, clock=clock, sleep=clock.sleep)
    _run(pacer, clock, 30)
    assert sum(clock.slept) == pytest.approx(30 * (0.05 - 0.01))
    assert pacer.factor == pytest.approx(2.0)
    assert pacer.keeps_up is True
    assert "keeps up" in pacer.describe()


def test_a_slow_backend_says_it_cannot_keep_up_and_does_not_sprint() -> None:
    clock = FakeClock(cost_s=0.2)  # half real time
    pacer = Pacer(1.0, clock=clock, sleep=clock.sleep)
    _run(pacer, clock, 30)
    assert clock.slept == []
    assert pacer.factor == pytest.approx(0.5)
    assert pacer.keeps_up is False
    assert "cannot keep up" in pacer.describe()
    # 3 s behind after 30 periods, but re-anchored within MAX_LAG_S: when the backend gets
    # fast, the pacing holds real time again within a few periods instead of sprinting 3 s
    clock.cost_s = 0.0
    for k in range(31, 41):
        pacer.tick(0.1 * k)
    assert 1.0 - MAX_LAG_S <= sum(clock.slept) <= 1.0


def test_as_fast_as_possible_never_sleeps_and_a_restart_forgets() -> None:
    clock = FakeClock(cost_s=0.01)
    pacer = Pacer(None, clock=clock, sleep=clock.sleep)
    _run(pacer, clock, 10)
    assert clock.slept == [] and pacer.factor == pytest.approx(10.0)
    assert pacer.keeps_up is None and "as fast as" in pacer.describe()
    pacer.set_speed(1.0)
    assert pacer.factor is None
    pacer.tick(0.0)  # a reset: time went back, the pacer re-anchors and does not sleep
    assert clock.slept == []


def test_a_click_ray_meets_the_rest_plane() -> None:
    assert ray_to_plane((0.0, 0.0, 2.0), (0.5, -0.25, -1.0), 0.7) == pytest.approx((0.65, -0.325))
    assert ray_to_plane((0.0, 0.0, 2.0), (1.0, 0.0, 0.0), 0.7) is None  # parallel
    assert ray_to_plane((0.0, 0.0, 2.0), (0.0, 0.0, 1.0), 0.7) is None  # looking up
