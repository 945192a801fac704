"""Shared test configuration.

Tests that need MuJoCo carry the ``sim`` marker (a whole module: ``pytestmark``). Without
MuJoCo installed (``pip install '.[dev]'`` minus the ``sim`` extra) they are skipped, so the
pure suite runs on its own; modules that import a MuJoCo backend at the top also call
``pytest.importorskip("mujoco")`` first, so that collecting them does not fail.
"""

from __future__ import annotations

import importlib.util

import pytest

HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if HAVE_MUJOCO:
        return
    skip = pytest.mark.skip(reason="needs MuJoCo: pip install 'mantagrid[sim]'")
    for item in items:
        if "sim" in item.keywords:
            item.add_marker(skip)
