"""MuJoCo's warnings reach Python's logging once per kind (the repeats counted), and a
handler the process already has is left in place."""

from __future__ import annotations

import logging

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from mantagrid.layout import Layout  # noqa: E402
from mantagrid.platform import mujoco_warnings  # noqa: E402
from mantagrid.platform.mujoco_warnings import (  # noqa: E402
    route_mujoco_warnings,
    warning_counts,
    warning_kind,
)
from mantagrid.platform.surface import SurfacePlatform  # noqa: E402

pytestmark = pytest.mark.sim

BALL = "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"


@pytest.fixture
def no_handler():
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(None)
    yield
    mujoco.set_mju_user_warning(previous)


def _unstable_steps(n: int) -> None:
    """``n`` simulations that make MuJoCo warn once each (MuJoCo warns of a kind once per
    MjData): a NaN velocity, which it resets."""
    model = mujoco.MjModel.from_xml_string(BALL)
    for _ in range(n):
        data = mujoco.MjData(model)
        data.qvel[0] = np.nan
        mujoco.mj_step(model, data)


def test_a_kind_is_logged_once_and_its_repeats_counted(no_handler, caplog) -> None:
    SurfacePlatform(Layout(1, 1))  # a MuJoCo backend installs the handler
    assert mujoco.get_mju_user_warning() is not None
    before = dict(warning_counts())
    with caplog.at_level(logging.WARNING, logger="mantagrid.mujoco"):
        _unstable_steps(3)
    records = [r for r in caplog.records if r.name == "mantagrid.mujoco"]
    new = {k: v - before.get(k, 0) for k, v in warning_counts().items() if v != before.get(k, 0)}
    assert sum(new.values()) == 3 and len(new) == 1
    kind = next(iter(new))
    assert "QVEL" in kind and "#" in kind
    assert len(records) == (1 if kind not in before else 0)


def test_the_kind_ignores_the_numbers() -> None:
    a = "Nan, Inf or huge value in QVEL at DOF 0. The simulation is unstable. Time = 0.0100."
    b = "Nan, Inf or huge value in QVEL at DOF 3. The simulation is unstable. Time = 2.5000."
    assert warning_kind(a) == warning_kind(b)
    assert warning_kind(a) != warning_kind(a.replace("QVEL", "QACC"))


def test_a_handler_of_the_process_is_left_in_place(no_handler) -> None:
    seen: list[str] = []
    mujoco.set_mju_user_warning(seen.append)
    assert route_mujoco_warnings() is False
    _unstable_steps(1)
    assert seen and "QVEL" in seen[0]
    mujoco.set_mju_user_warning(None)
    assert route_mujoco_warnings() is True
    assert mujoco.get_mju_user_warning() is mujoco_warnings._handle
