"""Shared test configuration.

Tests that need MuJoCo carry the ``sim`` marker (a whole module: ``pytestmark``). Without
MuJoCo installed (``pip install '.[dev]'`` minus the ``sim`` extra) they are skipped, so the
pure suite runs on its own; modules that import a MuJoCo backend at the top also call
``pytest.importorskip("mujoco")`` first, so that collecting them does not fail.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest

HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture
def load_script() -> Callable[[str], ModuleType]:
    """Import ``scripts/<name>.py`` (the scripts are not a package) as a module."""

    def load(name: str) -> ModuleType:
        spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if HAVE_MUJOCO:
        return
    skip = pytest.mark.skip(reason="needs MuJoCo: pip install 'mantagrid[sim]'")
    for item in items:
        if "sim" in item.keywords:
            item.add_marker(skip)
