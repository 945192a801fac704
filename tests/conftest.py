"""Shared test configuration.

Tests that need MuJoCo carry the ``sim`` marker (a whole module: ``pytestmark``). Without
MuJoCo installed (``pip install '.[dev]'`` minus the ``sim`` extra) they are skipped, so the
pure suite runs on its own; modules that import a MuJoCo backend at the top also call
``pytest.importorskip("mujoco")`` first, so that collecting them does not fail.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest

HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture
def load_script(monkeypatch: pytest.MonkeyPatch) -> Callable[..., ModuleType]:
    """Import ``scripts/<name>.py`` (or ``<folder>/<name>.py`` of the repository, for
    instance ``benchmarks``: neither is a package) as a module, registered in
    ``sys.modules`` for the test (its dataclasses look their module up there)."""

    def load(name: str, folder: str = "scripts") -> ModuleType:
        path = SCRIPTS.parent / folder / f"{name}.py"
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        monkeypatch.setitem(sys.modules, name, module)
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
