"""``mantagrid plan``: the JSON shape, the table, and errors that name the entry."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from mantagrid.cli import app, main
from mantagrid.errors import ConfigError, InfeasiblePlanError, PlanRequestError

runner = CliRunner()

# 3x3 grid at the default 0.5 m pitch: module centres at x, y in {-0.5, 0, 0.5}
CROSSING = [
    {"object": "egg", "start": [-0.5, 0.5], "target": [0.5, -0.5]},
    {"object": "cube", "start": [0.5, -0.5], "target": [-0.5, 0.5]},
    {"object": "sphere", "name": "rock", "start": [0.0, 0.0], "parked": True},
]


def write(tmp_path: Path, data: Any, name: str = "tasks.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def invoke(*args: str) -> Any:
    return runner.invoke(app, ["plan", *args])


def test_json_is_exactly_the_documented_shape(tmp_path: Path) -> None:
    path = write(tmp_path, CROSSING)
    result = invoke("--grid", "3x3", "--tasks", str(path), "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert list(data) == ["policy", "makespan", "sum_of_costs", "paths"]
    assert data["policy"] == "same-module"
    assert (data["makespan"], data["sum_of_costs"]) == (4, 8)
    assert [p["object"] for p in data["paths"]] == ["egg", "cube", "rock"]
    for entry in data["paths"]:
        assert list(entry) == ["object", "modules"]
        assert len(entry["modules"]) == data["makespan"] + 1
    by_name = {p["object"]: p["modules"] for p in data["paths"]}
    assert by_name["egg"][0] == 0 and by_name["egg"][-1] == 8
    assert by_name["cube"][0] == 8 and by_name["cube"][-1] == 0
    assert by_name["rock"] == [4] * 5


def test_policy_option_and_table(tmp_path: Path) -> None:
    path = write(tmp_path, CROSSING)
    result = invoke("--grid", "3x3", "--tasks", str(path), "--policy", "diagonal", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["policy"] == "diagonal"
    table = invoke("--grid", "3x3", "--tasks", str(path))
    assert table.exit_code == 0, table.output
    for needle in ("egg", "cube", "rock", "parked", "M0 ", "M8", "makespan 4", "sum of costs 8"):
        assert needle in table.stdout


def test_follow_flag(tmp_path: Path) -> None:
    queue = [
        {"object": "sphere", "name": "a", "start": [-0.75, 0.0], "target": [-0.25, 0.0]},
        {"object": "sphere", "name": "b", "start": [-0.25, 0.0], "target": [0.25, 0.0]},
    ]
    path = write(tmp_path, queue)
    base = ["--grid", "1x4", "--tasks", str(path), "--json"]
    assert json.loads(invoke(*base).stdout)["makespan"] == 2
    assert json.loads(invoke(*base, "--follow").stdout)["makespan"] == 1


@pytest.mark.parametrize(
    ("data", "error", "needle"),
    [
        ("[{", ConfigError, "not valid JSON"),
        ({"object": "a"}, ConfigError, "expected a non-empty JSON list"),
        ([42], ConfigError, "entry 0: expected a mapping"),
        ([{"start": [0, 0], "target": [0, 0]}], ConfigError, "entry 0: object: Field required"),
        (
            [{"object": "sphere", "name": "a", "target": [0, 0]}],
            ConfigError,
            r"entry 0 \('a'\): start: Field required",
        ),
        (
            [{"object": "sphere", "name": "a", "start": [0, 0]}],
            ConfigError,
            r"'a'\): target is missing",
        ),
        (
            [
                {"object": "sphere", "name": "a", "start": [0.1, 0.1], "target": [0, 0]},
                {"object": "sphere", "name": "b", "start": 3, "target": [0, 0]},
            ],
            ConfigError,
            r"entry 1 \('b'\): start: must be \[x, y\]",
        ),
        (
            [{"object": "sphere", "name": "a", "start": [0, 0], "target": [0, 0], "colour": "red"}],
            ConfigError,
            "unknown key",
        ),
        (
            [{"object": "sphere", "name": "a", "start": [0, 0], "target": [9, 0]}],
            PlanRequestError,
            r"entry 0 \('a'\): target \(9, 0\) is outside the 3x3 workspace",
        ),
        (
            [
                {
                    "object": "sphere",
                    "name": "p",
                    "start": [0, 0],
                    "target": [0.5, 0.5],
                    "parked": True,
                }
            ],
            PlanRequestError,
            "parked object starts in M4 but its target is in M2",
        ),
        (
            [
                {"object": "sphere", "name": "a", "start": [-0.5, 0.5], "target": [0, 0]},
                {"object": "sphere", "name": "b", "start": [0.5, 0.5], "target": [0.1, 0.1]},
            ],
            PlanRequestError,
            "'a' and 'b' both target M4",
        ),
    ],
)
def test_bad_task_files_name_the_entry(
    tmp_path: Path, data: Any, error: type[Exception], needle: str
) -> None:
    path = write(tmp_path, data)
    result = invoke("--grid", "3x3", "--tasks", str(path))
    assert isinstance(result.exception, error), result.output
    assert re.search(needle, str(result.exception)), str(result.exception)


def test_missing_file_and_bad_policy(tmp_path: Path) -> None:
    result = invoke("--grid", "3x3", "--tasks", str(tmp_path / "nope.json"))
    assert isinstance(result.exception, ConfigError)
    assert "cannot read tasks file" in str(result.exception)
    path = write(tmp_path, CROSSING)
    result = invoke("--grid", "3x3", "--tasks", str(path), "--policy", "far")
    assert isinstance(result.exception, PlanRequestError)
    assert "unknown separation policy 'far'" in str(result.exception)


def test_infeasible_request_is_an_error(tmp_path: Path) -> None:
    swap = [
        {"object": "sphere", "name": "a", "start": [-0.5, 0.0], "target": [0.5, 0.0]},
        {"object": "sphere", "name": "b", "start": [0.5, 0.0], "target": [-0.5, 0.0]},
    ]
    result = invoke("--grid", "1x3", "--tasks", str(write(tmp_path, swap)))
    assert isinstance(result.exception, InfeasiblePlanError)
    assert "'a', 'b'" in str(result.exception)


def test_errors_print_as_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, [{"object": "sphere", "name": "a", "start": [0, 0], "target": [9, 9]}])
    monkeypatch.setattr(sys, "argv", ["mantagrid", "plan", "--grid", "2x2", "--tasks", str(path)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: tasks file ")
    assert "entry 0 ('a'): target (9, 9) is outside the 2x2 workspace" in err
    assert err.count("\n") == 1


def test_plan_reads_the_task_files_run_reads(tmp_path: Path) -> None:
    """One format for plan and run: names, repeated objects numbered, object specs (plan
    used to refuse "name" and a repeated object)."""
    tasks = [
        {"object": "sphere", "start": [-0.5, 0.5], "target": [0.5, 0.5]},
        {"object": "sphere", "start": [0.5, -0.5], "target": [-0.5, -0.5]},
        {"object": "sphere:radius=0.03", "name": "big", "start": [0, 0], "parked": True},
    ]
    path = write(tmp_path, tasks)
    result = invoke("--grid", "3x3", "--tasks", str(path), "--json")
    assert result.exit_code == 0, result.output
    paths = {p["object"]: p["modules"] for p in json.loads(result.stdout)["paths"]}
    assert set(paths) == {"sphere", "sphere-2", "big"}
    assert paths["sphere"][0] == 0 and paths["sphere"][-1] == 2
    assert paths["sphere-2"][0] == 8 and paths["sphere-2"][-1] == 6
    assert set(paths["big"]) == {4} and 4 not in paths["sphere"] + paths["sphere-2"]
