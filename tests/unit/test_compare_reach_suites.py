"""scripts/compare_reach_suites.py: tasks matched across backends' key prefixes, agreement
counted, other draws refused."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest


def _folder(root: Path, prefix: str, results: dict[str, tuple[bool, float]]) -> Path:
    rows = root / prefix / "rows"
    rows.mkdir(parents=True)
    for key, (success, error) in results.items():
        row = {
            "start": [0.0, 0.1],
            "target": [0.2, 0.3],
            "success": success,
            "outcome": "reached" if success else "timeout",
            "final_error_m": error,
        }
        (rows / f"{prefix}{key}.json").write_text(json.dumps(row))
    return root / prefix


def test_tasks_are_matched_and_agreement_counted(
    tmp_path: Path, load_script: Callable[[str], ModuleType]
) -> None:
    script = load_script("compare_reach_suites")
    fabric = _folder(
        tmp_path,
        "cfg-0cb9150f37-",
        {
            "t000-2x2-cube-closed-loop": (True, 0.02),
            "t001-2x2-puck-closed-loop": (True, 0.01),
            "t002-2x2-egg-closed-loop": (False, 0.2),
        },
    )
    surface = _folder(
        tmp_path,
        "surface-",
        {
            "t000-2x2-cube-closed-loop": (True, 0.025),
            "t001-2x2-puck-closed-loop": (True, 0.029),
            "t002-2x2-egg-closed-loop": (True, 0.01),
        },
    )
    text = script.compare(script.task_rows(fabric), script.task_rows(surface), ["f", "s"])
    assert text.splitlines()[0] == (
        "Success agrees in 2 of 3 tasks; f reaches 2, s 3; where both reach (2), the final "
        "errors are within 1 cm of each other in 1."
    )


def test_other_draws_are_refused(tmp_path: Path, load_script: Callable[[str], ModuleType]) -> None:
    script = load_script("compare_reach_suites")
    a = _folder(tmp_path, "surface-", {"t000-2x2-cube-closed-loop": (True, 0.02)})
    b = _folder(tmp_path, "taut-", {"t000-2x2-cube-closed-loop": (True, 0.02)})
    moved = json.loads((b / "rows" / "taut-t000-2x2-cube-closed-loop.json").read_text())
    moved["target"] = [0.0, 0.0]
    (b / "rows" / "taut-t000-2x2-cube-closed-loop.json").write_text(json.dumps(moved))
    with pytest.raises(SystemExit, match="differs"):
        script.compare(script.task_rows(a), script.task_rows(b), ["a", "b"])
    with pytest.raises(SystemExit, match="no reach-suite rows"):
        script.task_rows(tmp_path / "empty")
