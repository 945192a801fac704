"""Loading and validating the hardware YAML (the actuator boards part)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from mantagrid.drivers.config import (
    HardwareConfig,
    load_hardware_config,
    parse_hardware_config,
)
from mantagrid.errors import HardwareConfigError
from mantagrid.layout import Layout

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "hardware" / "platform-2x2.yaml"


def base() -> dict[str, Any]:
    return {
        "boards": [
            {"id": "A0", "port": "/dev/ttyACM0", "axes": {0: {"actuator": 0}}},
            {
                "id": "A1",
                "port": "socket://127.0.0.1:7001",
                "axes": {0: {"actuator": 1}, 1: {"actuator": 2, "direction": -1}},
            },
        ]
    }


def test_example_file_loads_and_covers_the_2x2_grid() -> None:
    config = load_hardware_config(EXAMPLE)
    assert [b.id for b in config.boards] == [f"A{i}" for i in range(9)]
    assert [b.port for b in config.boards] == [f"/dev/ttyACM{i}" for i in range(9)]
    assert config.actuator_ids == tuple(range(9))
    config.check_layout(Layout(2, 2))
    board, axis = config.locate(4)
    assert (board.id, axis) == ("A4", 0)


def test_defaults() -> None:
    config = parse_hardware_config(base())
    axis = config.boards[0].axes[0]
    assert (axis.metres_per_rev, axis.direction, axis.offset_m) == (0.04, 1, -0.2)
    assert axis.soft_limits_m == (0.005, 0.395)
    assert axis.height_of(0.2) == pytest.approx(0.0)
    assert axis.position_of(-0.2) == pytest.approx(0.0)
    assert axis.height_limits_m == pytest.approx((-0.195, 0.195))
    assert config.boards[0].baud == 115200 and config.boards[0].resets_on_open
    assert (config.timeouts.ready_s, config.timeouts.reply_s, config.timeouts.retries) == (
        3.0,
        0.25,
        2,
    )
    assert (config.watchdog_s, config.poll_rate_hz) == (0.5, 20.0)


def test_mocap_section_is_left_alone() -> None:
    data = base()
    data["mocap"] = {"server": "192.0.2.1", "anything": [1, 2]}
    assert parse_hardware_config(data).mocap == {"server": "192.0.2.1", "anything": [1, 2]}


def test_yaml_string_axis_keys_are_accepted(tmp_path: Path) -> None:
    path = tmp_path / "hw.yaml"
    path.write_text(
        "boards:\n  - id: B1\n    port: /dev/ttyUSB0\n    axes:\n      '0': {actuator: 3}\n"
    )
    assert load_hardware_config(path).actuator_ids == (3,)


def mutate(path: str, value: Any) -> dict[str, Any]:
    """base() with the value at a dotted path set (a missing last key is added)."""
    data = copy.deepcopy(base())
    *parents, last = path.split(".")
    node: Any = data
    for part in parents:
        node = node[int(part)] if isinstance(node, list) or part.isdigit() else node[part]
    key: Any = int(last) if last.isdigit() else last
    node[key] = value
    return data


@pytest.mark.parametrize(
    ("path", "value", "named"),
    [
        ("bords", [], "bords"),
        ("boards", [], "boards"),
        ("boards.0.id", "A 0", "boards[0].id"),
        ("boards.0.id", "TOOLONGID", "boards[0].id"),
        ("boards.1.id", "A0", "boards[1].id"),
        ("boards.1.port", "/dev/ttyACM0", "boards[1].port"),
        ("boards.0.port", "", "boards[0].port"),
        ("boards.0.baud", 0, "boards[0].baud"),
        ("boards.0.axes", {}, "boards[0].axes"),
        ("boards.0.axes", {0: {"actuator": 0}, 2: {"actuator": 5}}, "boards[0].axes"),
        ("boards.0.axes", {i: {"actuator": 10 + i} for i in range(4)}, "boards[0].axes"),
        ("boards.1.axes.1.actuator", 0, "boards[1].axes[1].actuator"),
        ("boards.0.axes.0.actuator", -1, "boards[0].axes[0].actuator"),
        ("boards.0.axes.0.actuatr", 3, "boards[0].axes[0].actuatr"),
        ("boards.0.axes.0.direction", 2, "boards[0].axes[0].direction"),
        ("boards.0.axes.0.metres_per_rev", 0.0, "boards[0].axes[0].metres_per_rev"),
        ("boards.0.axes.0.soft_limits_m", [0.3, 0.1], "boards[0].axes[0].soft_limits_m"),
        ("boards.0.axes.0.soft_limits_m", [0.2, 0.2], "boards[0].axes[0].soft_limits_m"),
        ("boards.0.axes.0.soft_limits_m", [-0.01, 0.2], "boards[0].axes[0].soft_limits_m"),
        ("boards.0.axes.0.soft_limits_m", [0.0, 0.45], "boards[0].axes[0].soft_limits_m"),
        ("boards.0.axes.0.soft_limits_m", [0.1], "boards[0].axes[0].soft_limits_m"),
        ("timeouts", {"reply_s": -1}, "timeouts.reply_s"),
        ("timeouts", {"retry": 1}, "timeouts.retry"),
        ("watchdog_s", 0.01, "watchdog_s"),
        ("watchdog_s", 0.08, "watchdog_s"),  # shorter than two 20 Hz poll periods
        ("poll_rate_hz", 0, "poll_rate_hz"),
    ],
)
def test_validation_errors_name_the_key(path: str, value: Any, named: str) -> None:
    with pytest.raises(HardwareConfigError) as error:
        parse_hardware_config(mutate(path, value))
    assert named in str(error.value), str(error.value)


def test_duplicate_actuator_message_names_both() -> None:
    with pytest.raises(HardwareConfigError, match=r"actuator 0 is also driven by board A0 axis 0"):
        parse_hardware_config(mutate("boards.1.axes.0.actuator", 0))


@pytest.mark.parametrize("data", [None, [], "boards", 3])
def test_top_level_must_be_a_mapping(data: Any) -> None:
    with pytest.raises(HardwareConfigError, match="top level must be a mapping"):
        parse_hardware_config(data)


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(HardwareConfigError, match="cannot read"):
        load_hardware_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("boards:\n  - id: A0\n    port: [unclosed\n")
    with pytest.raises(HardwareConfigError, match=r"not valid YAML \(line \d+"):
        load_hardware_config(bad)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(yaml.safe_dump(mutate("boards.0.axes.0.direction", 0)))
    with pytest.raises(
        HardwareConfigError, match=r"wrong\.yaml: boards\[0\]\.axes\[0\]\.direction"
    ):
        load_hardware_config(wrong)


def test_check_layout() -> None:
    config = parse_hardware_config(base())
    with pytest.raises(HardwareConfigError, match=r"no board drives actuator\(s\) 3, 4, 5"):
        config.check_layout(Layout(1, 2))
    extra = parse_hardware_config(mutate("boards.1.axes.1.actuator", 7))
    with pytest.raises(HardwareConfigError, match=r"2, 3; actuator\(s\) 7 do not exist on a 1x1"):
        extra.check_layout(Layout(1, 1))
    with pytest.raises(HardwareConfigError, match="actuator 7 is not in the hardware"):
        config.locate(7)


def test_config_is_frozen() -> None:
    config = parse_hardware_config(base())
    assert isinstance(config, HardwareConfig)
    with pytest.raises(ValueError):
        config.boards[0].axes[0].actuator = 5  # type: ignore[misc]


KEY = object()
"""In a leaf's path: the dict's first key itself (not its value)."""


def _numeric_leaves(annotation: Any, path: tuple[Any, ...]) -> list[tuple[Any, ...]]:
    """Paths of every number in a field's type (descending into models and containers)."""
    import types
    import typing

    from pydantic import BaseModel

    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Annotated:
        return _numeric_leaves(args[0], path)
    if annotation in (int, float):
        return [path]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [
            leaf
            for name, info in annotation.model_fields.items()
            for leaf in _numeric_leaves(info.annotation, (*path, name))
        ]
    if origin is typing.Literal:
        return [path] if all(isinstance(a, int) for a in args) else []
    if origin in (typing.Union, types.UnionType):
        found = [leaf for a in args for leaf in _numeric_leaves(a, path)]
        return list(dict.fromkeys(found))
    if origin is tuple:
        return [leaf for i, a in enumerate(args) for leaf in _numeric_leaves(a, (*path, i))]
    if origin is list:
        return _numeric_leaves(args[0], (*path, 0))
    if origin is dict:
        keys = [(*path, KEY)] if _numeric_leaves(args[0], ()) else []
        return keys + _numeric_leaves(args[1], (*path, None))
    return []


def _with_true_at(data: Any, path: tuple[Any, ...]) -> None:
    """Put ``True`` at ``path`` (None: the dict's first key; KEY: that key itself)."""
    node = data
    for i, part in enumerate(path[:-1]):
        if path[i + 1] is KEY:
            first = next(iter(node[part]))
            node[part] = {True if k == first else k: v for k, v in node[part].items()}
            return
        if part is None:
            part = next(iter(node))
        if isinstance(node, dict) and part not in node:
            node[part] = {}
        node = node[part]
    last = path[-1]
    if last is None:
        last = next(iter(node))
    node[last] = True


def _platform_leaves() -> list[tuple[Any, ...]]:
    from mantagrid.mocap.tracker import MocapConfig
    from mantagrid.platform.hardware.config import PlatformSettings

    leaves: list[tuple[Any, ...]] = []
    for model, prefix in (
        (HardwareConfig, ()),  # boards, their axes, timeouts (mocap and platform: below)
        (PlatformSettings, ("platform",)),
        (MocapConfig, ("mocap",)),
    ):
        for name, info in model.model_fields.items():
            leaves += _numeric_leaves(info.annotation, (*prefix, name))
    return sorted(set(leaves), key=repr)


def _lists(value: Any) -> Any:
    """YAML's view: tuples as lists (so that leaves can be replaced)."""
    if isinstance(value, dict):
        return {k: _lists(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_lists(v) for v in value]
    return value


PLATFORM_LEAVES = _platform_leaves()


def test_every_number_of_the_platform_yaml_is_found() -> None:
    """The walk below finds the numbers it is meant to (so the test covers them all)."""
    named = {
        ".".join("*" if p is None else "KEY" if p is KEY else str(p) for p in leaf)
        for leaf in PLATFORM_LEAVES
    }
    for expected in (
        "poll_rate_hz",
        "watchdog_s",
        "timeouts.retries",
        "boards.0.baud",
        "boards.0.axes.KEY",
        "boards.0.axes.*.direction",
        "boards.0.axes.*.soft_limits_m.1",
        "platform.pitch_m",
        "mocap.data_port",
        "mocap.objects.*",
        "mocap.calibration.rotation.2.1",
        "mocap.calibration.scale",
    ):
        assert expected in named, sorted(named)
    assert len(PLATFORM_LEAVES) > 30


@pytest.mark.parametrize("leaf", PLATFORM_LEAVES, ids=[repr(leaf) for leaf in PLATFORM_LEAVES])
def test_a_boolean_is_not_a_number(leaf: tuple[Any, ...]) -> None:
    """``poll_rate_hz: true`` used to read as 1 Hz (pydantic's lax bool-to-number)."""
    from mantagrid.platform.hardware.config import parse_platform_config

    data = _lists(yaml.safe_load(EXAMPLE.read_text()))
    parse_platform_config(copy.deepcopy(data))  # the example itself is fine
    _with_true_at(data, leaf)
    with pytest.raises(HardwareConfigError) as error:
        parse_platform_config(data)
    field = next(p for p in reversed(leaf) if isinstance(p, str))
    assert field in str(error.value), str(error.value)
