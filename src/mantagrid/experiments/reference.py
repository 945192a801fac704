"""The paper's reference values, packaged with mantagrid (``data/paper-reference.yaml``)."""

from __future__ import annotations

from importlib import resources
from typing import Any

import yaml

from mantagrid.errors import ExperimentError


def paper_reference() -> dict[str, Any]:
    """The paper's reference values (``mantagrid/data/paper-reference.yaml``)."""
    text = resources.files("mantagrid").joinpath("data/paper-reference.yaml").read_text()
    data = yaml.safe_load(text)
    if not isinstance(data, dict):
        raise ExperimentError("paper-reference.yaml is not a mapping")
    return data
