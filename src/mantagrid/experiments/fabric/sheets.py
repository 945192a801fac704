"""The sheets the fabric studies compare, named in a trial's params and built from them."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from typing import Any

from mantagrid.layout import Layout
from mantagrid.platform.base import Platform

TAUT_CELLS = 4
"""The taut sheet's resolution (its only one: the results made on it use 4 cells)."""


def sheet_params(sheet: str, cells: int | None = None) -> dict[str, Any]:
    """Trial params naming a sheet: ``taut``, or ``draped`` at ``cells`` per module (None:
    the draped sheet's default). The studies' draped sheet is the paper's geometry before
    the fit (``DrapedSheet.uncalibrated``): they are what the fit and the default resolution
    were chosen from."""
    if sheet == "taut":
        return {"sheet": "taut", "cells": TAUT_CELLS}
    from mantagrid.platform.fabric.config import DrapedSheet

    return {"sheet": "draped", "cells": cells or DrapedSheet().cells_per_module}


def sheet_label(params: Mapping[str, Any]) -> str:
    return "taut" if params["sheet"] == "taut" else f"draped N={params['cells']}"


def _config(params: Mapping[str, Any]) -> Any:
    from mantagrid.platform.fabric.config import DrapedSheet, FabricPlatformConfig

    if params["sheet"] == "taut":
        return FabricPlatformConfig.taut()
    cells = int(params["cells"])
    default = DrapedSheet()
    sheet = DrapedSheet.uncalibrated(
        cells_per_module=cells,
        drape_cells_per_module=max(cells, default.drape_cells_per_module),
    )
    return FabricPlatformConfig(fabric=sheet)


def sheet_fingerprint(params: Mapping[str, Any]) -> str:
    """A hash of the whole config the params build (rows on other physics run again)."""
    return hashlib.sha1(_config(params).model_dump_json().encode()).hexdigest()[:10]


def sheet_platform(params: Mapping[str, Any], layout: Layout) -> Platform:
    """The fabric platform of the sheet the params name."""
    from mantagrid.platform.fabric import FabricPlatform

    return FabricPlatform(layout, _config(params))


def sheet_config_mapping(params: Mapping[str, Any]) -> dict[str, Any]:
    """The config as a mapping (what the registry's ``config`` option takes)."""
    data: dict[str, Any] = _config(params).model_dump(mode="json")
    return data
