"""The fabric calibration's loss and search, checked on functions whose answer is known."""

from __future__ import annotations

import math

import pytest

from mantagrid.calibration.fabric_search import (
    LOST_PENALTY,
    Parameter,
    coordinate_search,
    fit_loss,
    log_error,
)

PAPER = {("target_adjacent", "sphere"): {"rmse": 0.2, "d_max": 0.4, "d_final": 0.4}}


def test_the_loss_is_zero_on_the_paper_and_ln2_squared_at_a_factor_of_two() -> None:
    assert fit_loss(PAPER, PAPER) == 0.0
    doubled = {k: {m: 2 * v for m, v in row.items()} for k, row in PAPER.items()}
    halved = {k: {m: v / 2 for m, v in row.items()} for k, row in PAPER.items()}
    assert fit_loss(doubled, PAPER) == pytest.approx(math.log(2) ** 2)
    assert fit_loss(halved, PAPER) == pytest.approx(fit_loss(doubled, PAPER))  # symmetric


def test_a_lost_object_costs_a_factor_of_ten_and_tiny_motions_are_floored() -> None:
    assert log_error(None, 0.2) == LOST_PENALTY == pytest.approx(math.log(10) ** 2)
    assert log_error(0.0, 1e-4) == 0.0


def test_coordinate_search_finds_the_grid_minimum_of_a_separable_cost() -> None:
    space = (Parameter("a", (1.0, 2.0, 3.0)), Parameter("b", ("x", "y")))
    calls: list[tuple[dict[str, object], float]] = []

    def cost(point: dict[str, object]) -> float:
        value = (float(str(point["a"])) - 2.9) ** 2 + (0.0 if point["b"] == "y" else 1.0)
        calls.append((dict(point), value))
        return value

    result = coordinate_search(cost, {"a": 1.0, "b": "x"}, space, sweeps=3)
    assert result.best == {"a": 3.0, "b": "y"}
    assert result.loss == pytest.approx(0.01)
    keys = [tuple(sorted(p.items())) for p, _ in calls]
    assert len(keys) == len(set(keys)), "a point was evaluated twice"
    assert result.history == calls  # every evaluation recorded, in order


def test_coordinate_search_keeps_the_start_when_nothing_is_better() -> None:
    space = (Parameter("a", (0.0, 1.0)),)
    result = coordinate_search(lambda p: abs(float(p["a"]) - 0.5), {"a": 0.5}, space)
    assert result.best == {"a": 0.5} and len(result.history) == 3


@pytest.mark.sim  # imports the fabric backend's config
def test_fit_rows_are_averaged_over_seeds_and_a_lost_seed_counts_as_the_worst() -> None:
    from mantagrid.calibration.fabric import FIT_ROWS, mean_rows

    def row(key: tuple[str, str], rmse: float | None) -> dict[str, object]:
        return {"scenario": key[0], "object": key[1], "rmse": rmse, "d_max": rmse, "d_final": rmse}

    first, second = FIT_ROWS[0], FIT_ROWS[1]
    rows = [row(first, 0.1), row(first, 0.3), row(first, None), row(second, None)]
    means = mean_rows(rows)
    assert means[first]["rmse"] == pytest.approx((0.1 + 0.3 + 0.3) / 3)
    assert means[first]["lost"] == 1 and means[first]["seeds"] == 3
    assert means[second]["rmse"] is None and means[second]["lost"] == 1


@pytest.mark.sim
def test_the_shipped_calibration_is_a_draped_sheet_within_the_fitted_ranges() -> None:
    from importlib import resources

    import yaml

    from mantagrid.calibration.fabric import FIT_ROWS, SPACE
    from mantagrid.platform.fabric.config import load_config

    path = resources.files("mantagrid").joinpath("data/fabric-calibration-2x2.yaml")
    config = load_config(str(path))
    assert config.fabric.kind == "draped"
    for parameter in SPACE:  # every fitted value is one the search may choose
        assert getattr(config.fabric, parameter.name) in parameter.candidates
    provenance = yaml.safe_load(path.read_text())["provenance"]
    assert [(r["scenario"], r["object"]) for r in provenance["rows"]] == list(FIT_ROWS)
