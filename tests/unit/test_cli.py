"""The command line: JSON shapes, and one-line errors without tracebacks for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mantagrid.objects import catalogue_names, get_object


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mantagrid.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_layout_json_is_the_documented_shape() -> None:
    result = run_cli("layout", "--grid", "2x2", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) == {"rows", "cols", "pitch_m", "actuators", "modules"}
    assert (data["rows"], data["cols"], data["pitch_m"]) == (2, 2, 0.5)
    assert data["actuators"][0] == {"id": 0, "x": -0.5, "y": 0.5}
    assert data["actuators"][4] == {"id": 4, "x": 0.0, "y": 0.0}
    assert data["modules"][0] == {"id": 0, "actuators": [0, 1, 3, 4], "center": [-0.25, 0.25]}
    assert [m["actuators"] for m in data["modules"]] == [
        [0, 1, 3, 4],
        [1, 2, 4, 5],
        [3, 4, 6, 7],
        [4, 5, 7, 8],
    ]


def test_layout_json_for_a_large_grid() -> None:
    result = run_cli("layout", "--grid", "16x3", "--pitch", "0.25", "--json")
    data = json.loads(result.stdout)
    assert len(data["actuators"]) == 17 * 4 and len(data["modules"]) == 48


def _table_rows(text: str) -> list[list[str]]:
    """The cells of the first line of each row of a rich table (rows wrap onto more lines)."""
    rows = []
    for line in text.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("│").split("│")]
        if line.startswith("│") and cells[0]:
            rows.append(cells)
    return rows


def test_objects_lists_the_catalogue() -> None:
    result = run_cli("objects", "--json")
    assert result.returncode == 0
    entries = json.loads(result.stdout)
    assert [entry["name"] for entry in entries] == catalogue_names()
    for entry in entries:  # SI units, as the catalogue holds them
        spec = get_object(entry["name"])
        assert (entry["shape"], entry["mass_kg"]) == (spec.shape, spec.mass_kg)
        assert entry["size_m"] == list(spec.size)
    table = run_cli("objects")
    assert table.returncode == 0
    rows = _table_rows(table.stdout)
    assert [row[0] for row in rows] == catalogue_names()
    for name, shape, mass_g, *_ in rows:  # the table in grams
        spec = get_object(name)
        assert shape == spec.shape
        assert float(mass_g) == pytest.approx(spec.mass_kg * 1000)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("layout", "--grid", "2y2"), "bad grid"),
        (("layout", "--grid", "0x3"), "bad grid"),
        (("layout", "--grid", "99x2"), "bad grid"),
        (("layout", "--grid", "x"), "bad grid"),
        (("demo", "--grid", "two"), "bad grid"),
        (("demo", "--object", "banana"), "unknown object"),
        (("demo", "--object", "sphere:radius"), "malformed object spec"),
        (("demo", "--object", "sphere:radius=abc"), "radius: Input should be a valid number"),
        (("demo", "--object", "box:size=0.04"), "needs mass"),
        (("demo", "--object", "sphere:radius=-1"), "out of range"),
        (("demo", "--grid", "1x1"), "at least a 2x2"),
        (("demo", "--mode", "fast"), "mode: Input should be 'timed' or 'closed-loop'"),
        (("reach", "--target", "3,3"), "--target"),
        (("reach", "--start", "0.1", "--target", "0,0"), "bad point"),
        (("reach",), "give a target"),
        (
            ("reach", "--target", "0,0", "--direction", "up"),
            "direction: Input should be 'center', 'left' or 'right'",
        ),
        (("reach", "--target", "0,0", "--backend", "warp"), "unknown backend"),
        (("model", "--object", "nope"), "unknown object"),
        (("layout", "--point", "0.7,0"), "outside the 2x2 workspace"),
        (("layout", "--point", "1,2,3"), "bad point"),
        (("layout", "--point", "nan,0"), "finite"),
        (("fabric", "calibrate", "--jobs", "0"), "--jobs and --seeds must be at least 1"),
        pytest.param(
            ("fabric", "calibrate", "--cells", "1"), "cells_per_module", marks=pytest.mark.sim
        ),
        pytest.param(
            ("experiment", "interference", "--fabric-config", "nowhere.yaml"),
            "nowhere.yaml",
            marks=pytest.mark.sim,
        ),
    ],
)
def test_bad_input_gives_one_line_error(args: tuple[str, ...], needle: str) -> None:
    result = run_cli(*args)
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ") and needle in lines[0], lines[0]
    assert "Traceback" not in result.stderr + result.stdout


def test_point_query_uses_the_boundary_rule() -> None:
    assert run_cli("layout", "--point", "-0.25,0.25").stdout.strip() == "M0"
    assert run_cli("layout", "--point", "0,0").stdout.strip() == "M1"  # right of x=0, above y=0
    result = run_cli("layout", "--grid", "3x3", "--point", "0.1,-0.6", "--json")
    assert json.loads(result.stdout) == {"x": 0.1, "y": -0.6, "module": 7}


@pytest.mark.sim
def test_model_reports_the_sheet_and_sizes() -> None:
    result = run_cli("model", "--grid", "1x1", "--json")  # the default sheet
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    sheet = report["sheet"]
    # the draped sheet as fitted to the paper's Table II: 0.65 m of cloth per 0.5 m module
    assert sheet["kind"] == "draped" and sheet["slack_ratio"] == 1.3
    assert sheet["cloth_m"] == pytest.approx([0.65, 0.65])
    n = sheet["cells_per_module"]
    assert sheet["vertices"] == (n + 1) ** 2 == report["nflexvert"]
    assert report["nu"] == 4 and report["nflex"] == 1
    taut = json.loads(run_cli("model", "--grid", "1x1", "--fabric", "taut", "--json").stdout)
    assert taut["sheet"]["kind"] == "taut" and taut["nflexvert"] == 49
    assert taut["sheet"]["cloth_m"] == [0.7, 0.7]  # the span and a 0.1 m margin


@pytest.mark.sim
def test_model_xml_into_a_missing_folder(tmp_path: Path) -> None:
    """The folders of --xml are created (it used to be a FileNotFoundError traceback)."""
    xml = tmp_path / "new" / "model.xml"
    result = run_cli("model", "--grid", "1x1", "--xml", str(xml))
    assert result.returncode == 0, result.stderr
    assert xml.read_text().startswith("<mujoco")
