"""``mantagrid experiment target-reaching --quick`` end to end (the CI-sized experiment)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim


def test_target_reaching_quick(tmp_path: Path) -> None:
    out = tmp_path / "tr"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mantagrid.cli",
            "experiment",
            "target-reaching",
            "--quick",
            "--out",
            str(out),
            "--jobs",
            "2",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "success_rate" in result.stdout and "Paper" in result.stdout
    with (out / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {(r["mode"], r["object"]) for r in rows} == {
        (m, o) for m in ("timed", "closed-loop") for o in ("sphere", "puck")
    }
    # the closed-loop transfer gets both objects there (the paper's timed passing loses the
    # puck on this fabric model: docs/results/taut/target-reaching); a success is always within
    # the threshold, and every row says how the trial ended
    outcomes = {"reached", "lost", "stale_tracking", "timeout", "retries_exhausted"}
    for row in rows:
        assert row["outcome"] in outcomes, row
        assert (row["success"] == "True") == (row["outcome"] == "reached")
        if row["success"] == "True":
            assert float(row["final_error_m"]) < 0.03
    assert all(r["success"] == "True" for r in rows if r["mode"] == "closed-loop")
    assert (out / "target-reaching.png").stat().st_size > 20_000
    assert len(list((out / "rows").glob("*.json"))) == 4
    assert len(list((out / "runs").iterdir())) == 4
