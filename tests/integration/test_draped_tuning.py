"""The draped sheet's control tuning against the sheet it was derived on.

The draped sheet holds an object in a well about 0.2 m deep at its module's centre: the taut
sheet's timed schedule for the sphere (0.05 m for 0.9 s) cannot lift it out, the schedule
derived with Algorithm 1's ladder (``data/control-draped.yaml``) passes it, and levelling
lets the well bring it to the destination's centre.
"""

from __future__ import annotations

import math
from importlib import resources

import pytest

pytest.importorskip("mujoco")

from mantagrid.control.passing import PassingSchedule, passing_commands, timed_schedule_for
from mantagrid.layout import Layout
from mantagrid.objects import get_object
from mantagrid.platform.base import PlacedObject, Scene
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.platform.fabric.config import load_config
from mantagrid.runtime.tuning import tuned_reach_config

pytestmark = pytest.mark.sim


def _fitted() -> FabricPlatform:
    path = resources.files("mantagrid").joinpath("data/fabric-draped-fitted.yaml")
    with resources.as_file(path) as file:
        return FabricPlatform(Layout(2, 2), load_config(file))


def _timed_pass(schedule: PassingSchedule) -> tuple[int | None, float]:
    layout = Layout(2, 2)
    sphere = get_object("sphere")
    with _fitted() as platform:
        platform.reset(Scene((PlacedObject(sphere, *layout.module_center(0)),)))
        level = platform.level()
        slope = passing_commands(layout, 0, 1, schedule.h_raise_m)
        for _ in range(int(round(schedule.t_raise_s / platform.control_period_s))):
            platform.apply(slope)
        for _ in range(int(round(schedule.t_settle_s / platform.control_period_s))):
            platform.apply(level)
        x, y = platform.true_positions()[sphere.name][:2]
    cx, cy = layout.module_center(1)
    return layout.module_at(float(x), float(y)), math.hypot(float(x) - cx, float(y) - cy)


def test_the_taut_schedule_leaves_the_sphere_in_the_draped_well() -> None:
    module, _ = _timed_pass(timed_schedule_for("sphere"))
    assert module == 0


def test_the_derived_schedule_passes_the_sphere_to_the_destinations_centre() -> None:
    schedule = tuned_reach_config("draped").schedule_for("sphere")
    assert schedule.h_raise_m > timed_schedule_for("sphere").h_raise_m
    module, error = _timed_pass(schedule)
    assert module == 1
    assert error < 0.03
