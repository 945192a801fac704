"""scripts/judge_claims.py: a part may take several folders (a case run into a folder of
its own), and their rows are judged together."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results" / "draped-calibrated"


def test_a_part_takes_several_folders(
    tmp_path: Path, load_script: Callable[[str], ModuleType]
) -> None:
    script = load_script("judge_claims")
    for name in ("a", "b"):
        (tmp_path / name / "rows").mkdir(parents=True)
    spec = f"multi-object={tmp_path / 'a'},{tmp_path / 'b'}"
    assert script._parse([spec]) == {"multi-object": [tmp_path / "a", tmp_path / "b"]}
    with pytest.raises(SystemExit, match="is not a folder"):
        script._parse([f"multi-object={tmp_path / 'a'},{tmp_path / 'missing'}"])
    with pytest.raises(SystemExit, match="expected PART=FOLDER"):
        script._parse(["nonsense=" + str(tmp_path / "a")])


def test_the_3x3_case_is_judged_from_its_own_folder(
    load_script: Callable[[str], ModuleType],
) -> None:
    script = load_script("judge_claims")
    folders = [RESULTS / "multi-object", RESULTS / "multi-object-3x3"]
    rows = [r for f in folders for r in script._rows(f, "multi-object")]
    verdicts = {r.claim.statement: r for r in script.judge_all({"multi-object": rows})}
    three = next(r for s, r in verdicts.items() if "3x3 in simulation" in s)
    # the folder's own rows, counted here: the runs in which every object reached
    stored = [
        json.loads(p.read_text()) for p in (RESULTS / "multi-object-3x3" / "rows").glob("*.json")
    ]
    assert len(stored) == 4
    every = sum(row["reached"] == row["objects"] for row in stored)
    assert f"{every} of 4 runs" in three.judgement.ours
    assert three.verdict_text == ("holds" if every == 4 else "does not hold")
