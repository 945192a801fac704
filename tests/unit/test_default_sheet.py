"""The default sheet is the paper's draped one as fitted to its Table II, and the shipped
file of the fitted sheet holds the same values (so that its tables describe the default)."""

from __future__ import annotations

from pathlib import Path

from mantagrid.experiments.options import DEFAULT_FABRIC
from mantagrid.platform.fabric.config import (
    DEFAULT_SHEET,
    DrapedSheet,
    FabricPlatformConfig,
    load_config,
)

FITTED = Path(__file__).parents[2] / "src" / "mantagrid" / "data" / "fabric-draped-fitted.yaml"


def test_the_default_is_the_fitted_draped_sheet() -> None:
    assert DEFAULT_SHEET == DEFAULT_FABRIC == "draped"
    config = FabricPlatformConfig()
    assert isinstance(config.fabric, DrapedSheet)
    assert config == FabricPlatformConfig.draped() == FabricPlatformConfig.for_sheet(None)
    assert config == load_config(FITTED)


def test_the_uncalibrated_sheet_is_the_papers_geometry() -> None:
    sheet = DrapedSheet.uncalibrated()
    assert sheet.slack_ratio == 1.2  # 0.6 m of cloth per 0.5 m module
    assert DrapedSheet().slack_ratio == 1.3  # the fit's value, within the paper's 1.1-1.3
    assert DrapedSheet.uncalibrated(cells_per_module=4).cells_per_module == 4
    assert FabricPlatformConfig.draped_uncalibrated().fabric == sheet


def test_the_surface_backend_defaults_to_the_fabric_defaults_sheet() -> None:
    from mantagrid.platform.fabric.config import DEFAULT_SHEET
    from mantagrid.surface.params import DEFAULT_SURFACE_SHEET, default_params, sheet_params

    assert DEFAULT_SURFACE_SHEET == DEFAULT_SHEET
    assert default_params() == sheet_params(DEFAULT_SHEET)


def test_the_default_draped_surface_has_the_cloths_motion() -> None:
    """The draped sheet's default surface (data/surface-draped-carry-2x2.yaml, since 0.7)
    has the fitted cloth motion, made by the command its provenance names; the one without
    it (data/surface-draped-2x2.yaml, the default until 0.6) is shipped beside it."""
    from importlib import resources

    from mantagrid.surface.params import SHEET_PARAMS_PATHS, default_params, load_params

    assert SHEET_PARAMS_PATHS["draped"] == "data/surface-draped-carry-2x2.yaml"
    carry = default_params()
    path = resources.files("mantagrid").joinpath("data/surface-draped-2x2.yaml")
    without = load_params(str(path))
    assert carry.slack_ratio == without.slack_ratio == 1.3
    assert carry.cloth_carry_gain > 0.0 and without.cloth_carry_gain == 0.0
    assert "--cloth-carry" in carry.provenance["made_by"]
    assert (
        carry.provenance["cloth_carry"]["rmse_m"]
        < carry.provenance["cloth_carry"]["rmse_nothing_moving_m"]
    )
