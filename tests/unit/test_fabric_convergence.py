"""The convergence study's arithmetic: changes between resolutions and the one chosen."""

from __future__ import annotations

from pathlib import Path

from mantagrid.experiments.fabric.convergence import (
    CONVERGENCE,
    TOLERANCE,
    chosen_resolution,
    relative_change,
)
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ReportContext


def test_relative_change_is_measured_against_the_finer_value() -> None:
    assert (
        relative_change(0.9, 1.0) == 0.09999999999999998
        or abs(relative_change(0.9, 1.0) - 0.1) < 1e-12
    )
    assert relative_change(None, None) == 0.0  # neither moved: no change
    assert relative_change(None, 12.0) is None  # one moved, the other held: unbounded
    assert relative_change(1.0, 0.0) is None


def test_the_coarsest_resolution_within_tolerance_is_chosen() -> None:
    values = {
        "sag": {4: 0.20, 8: 0.215, 16: 0.216},  # 7 % then 0.5 %
        "rmse": {4: 0.010, 8: 0.050, 16: 0.052},  # 80 % then 4 %
    }
    assert chosen_resolution(values, [4, 8, 16]) == 8
    values["rmse"][16] = 0.07  # 8 -> 16 is now 29 %
    assert chosen_resolution(values, [4, 8, 16]) is None
    assert chosen_resolution({"tilt": {4: None, 8: 7.5}}, [4, 8]) is None


def test_the_report_tabulates_every_measure_and_names_the_choice(tmp_path: Path) -> None:
    rows = [
        {"cells": n, "quantity": q, "value": v}
        for q, by_n in {
            "sag": {4: 0.2, 8: 0.21, 16: 0.211},
            "tilt_puck": {4: 8.0, 8: 15.0, 16: 15.5},
        }.items()
        for n, v in by_n.items()
    ]
    options = ExperimentOptions(out_dir=tmp_path)
    report = CONVERGENCE.report(rows, ReportContext(tmp_path, options, "mantagrid experiment x"))
    text = (tmp_path / "convergence.md").read_text()
    assert "Chosen: N = 8" in text and report.table_markdown in text
    assert "| 47% |" in report.table_markdown  # puck: |8 - 15| / 15
    assert f"{TOLERANCE:.0%}" in text
