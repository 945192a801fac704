"""Control tunings: a sheet's values over the code's defaults, validated when loaded."""

from __future__ import annotations

from pathlib import Path

import pytest

from mantagrid.control.passing import PassingSchedule, timed_schedule_for
from mantagrid.control.position import PositionGains, gains_for
from mantagrid.errors import ConfigError
from mantagrid.experiments.trials import sheet_of, tuning_digest
from mantagrid.objects import CATALOGUE
from mantagrid.runtime.reach_config import ReachConfig
from mantagrid.runtime.tuning import (
    SHEET_TUNINGS,
    load_tuning,
    merged,
    sheet_tuning,
    tuned_reach_config,
)


def test_the_taut_sheet_runs_the_code_defaults() -> None:
    assert sheet_tuning("taut") == {}
    assert sheet_tuning(None) == {}
    config = tuned_reach_config("taut", mode="timed")
    assert config == ReachConfig(mode="timed")
    assert config.schedule_for("puck") == timed_schedule_for("puck")


def test_the_draped_tuning_validates_and_names_every_catalogue_object() -> None:
    tuning = sheet_tuning("draped")
    config = tuned_reach_config("draped")
    names = set(CATALOGUE)
    assert names <= set(tuning["schedules"]), names - set(tuning["schedules"])
    for name in names:
        assert config.schedule_for(name) == PassingSchedule(**tuning["schedules"][name])
    # it differs from the taut defaults where the draped sheet needs it to
    assert config.schedule_for("sphere") != timed_schedule_for("sphere")


def test_overrides_win_over_the_tuning_and_nested_keys_merge() -> None:
    config = tuned_reach_config("draped", mode="timed", closed_loop={"window_s": 7.0})
    base = tuned_reach_config("draped")
    assert config.mode == "timed"
    assert config.closed_loop.window_s == 7.0
    # the tuning's other closed-loop keys survive the nested override
    assert config.closed_loop.pass_speed_mps == base.closed_loop.pass_speed_mps
    assert merged({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}}) == {"a": {"b": 1, "c": 3}}


def test_explicit_schedule_and_gains_beat_the_per_object_ones() -> None:
    mine = PassingSchedule(h_raise_m=0.07, t_raise_s=1.0)
    gains = PositionGains(kp=0.1)
    config = ReachConfig(
        schedule=mine,
        gains=gains,
        schedules={"puck": PassingSchedule(h_raise_m=0.15, t_raise_s=1.0)},
        object_gains={"puck": PositionGains(kp=0.9)},
    )
    assert config.schedule_for("puck") == mine
    assert config.gains_for("puck") == gains
    per_object = ReachConfig(
        schedules={"puck": PassingSchedule(h_raise_m=0.15, t_raise_s=1.0)},
        object_gains={"puck": PositionGains(kp=0.9)},
    )
    assert per_object.schedule_for("puck").h_raise_m == 0.15
    assert per_object.gains_for("puck").kp == 0.9
    assert per_object.gains_for("sphere") == gains_for("sphere")


def test_a_bad_tuning_file_names_the_key(tmp_path: Path) -> None:
    path = tmp_path / "tuning.yaml"
    path.write_text("closed_loop:\n  pass_speed_mps: -1\n")
    with pytest.raises(ConfigError, match="pass_speed_mps"):
        load_tuning(path)
    path.write_text("tuning:\n  schedules:\n    puck: {h_raise_m: 0.1, t_raise_s: 1.0}\n")
    assert load_tuning(path)["schedules"]["puck"]["h_raise_m"] == 0.1
    with pytest.raises(ConfigError, match="no control tuning"):
        sheet_tuning("velvet")
    assert set(SHEET_TUNINGS) == {"taut", "draped"}


def test_a_trial_runs_with_its_sheets_tuning() -> None:
    assert sheet_of({}) == "draped"  # the default sheet
    assert sheet_of({"fabric": "taut"}) == "taut"
    assert sheet_of({"fabric_config": {"fabric": {"kind": "taut"}}}) == "taut"
    assert sheet_of({"fabric_config": {}}) == "draped"
    assert sheet_of({"backend": "surface"}) == "draped"  # the surface of the default sheet
    assert sheet_of({"backend": "surface", "fabric": "taut"}) == "taut"
    assert sheet_of({"backend": "mock"}) is None
    assert tuning_digest({"fabric": "taut"}) == ""  # the code's defaults are the taut sheet's
    assert tuning_digest({}) != "" and tuning_digest({}) == tuning_digest({"fabric": "draped"})


def test_the_surface_backend_runs_its_own_tuning_over_the_draped_sheets() -> None:
    fabric = tuned_reach_config("draped")
    surface = tuned_reach_config("draped", backend="surface")
    assert sheet_tuning("draped", "fabric") == sheet_tuning("draped")
    assert sheet_tuning("taut", "surface") == {}  # no overlay for the taut sheet
    for name in CATALOGUE:
        mine, base = surface.gains_for(name), fabric.gains_for(name)
        assert mine.max_tilt_rad > base.max_tilt_rad
        assert mine.kp == base.kp and mine.ki == base.ki  # merged key by key
        assert surface.schedule_for(name) == fabric.schedule_for(name)


def test_a_platform_says_which_tuning_it_runs() -> None:
    from mantagrid.runtime.tuning import platform_backend, platform_reach_config, platform_sheet

    class Fabric:
        sheet = "draped"

    class Surface(Fabric):
        tuning_backend = "surface"

    assert platform_sheet(Surface()) == "draped" and platform_backend(Surface()) == "surface"
    assert platform_backend(Fabric()) is None and platform_sheet(object()) is None
    assert platform_reach_config(Surface()) == tuned_reach_config("draped", backend="surface")
    assert platform_reach_config(Fabric(), mode="timed") == tuned_reach_config(
        "draped", mode="timed"
    )
    assert platform_reach_config(object()) == ReachConfig()


def test_an_object_not_in_the_tuning_takes_the_gains_of_its_kind() -> None:
    from mantagrid.objects import parse_object, with_name

    config = tuned_reach_config("draped")
    box = parse_object("box:size=0.04,mass=0.05")
    standing = with_name(parse_object("puck"), "my-tin")
    lying = with_name(parse_object("cylinder"), "my-bottle")
    assert box.name == "box"
    assert config.gains_for(box) == config.gains_for("cube")
    assert config.gains_for(standing) == config.gains_for("puck")
    assert config.schedule_for(lying) == config.schedule_for("cylinder")
    assert config.gains_for(with_name(parse_object("egg"), "quail")) == config.gains_for("egg")
    # by name only, as before, a name the table lacks gets the code's default
    assert config.gains_for("box") != config.gains_for("cube")
    # without a table (the taut sheet's code defaults) an object keeps its name's default:
    # a custom box's friction is not the printed cube's
    taut = tuned_reach_config("taut")
    assert taut.gains_for(box) == gains_for("box") == gains_for("sphere")
