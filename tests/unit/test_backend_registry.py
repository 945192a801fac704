"""The backend registry: built-in names, the old alias, and backends from other packages
found through the ``mantagrid.backends`` entry-point group (a real installed-package layout
on sys.path, read by importlib.metadata)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from mantagrid.errors import ConfigError
from mantagrid.layout import Layout
from mantagrid.platform import registry
from mantagrid.platform.mock import MockPlatform
from mantagrid.platform.registry import backend_names, canonical_name, create_platform

PLUGIN = """
from mantagrid.platform.mock import MockPlatform

CALLS = []


def make(layout, options):
    CALLS.append(dict(options))
    return MockPlatform(layout)


not_a_factory = 42
"""


@pytest.fixture
def plugin_on_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """An installed distribution ``toyplug`` with three entry points."""
    (tmp_path / "toyplug").mkdir()
    (tmp_path / "toyplug" / "__init__.py").write_text(PLUGIN)
    info = tmp_path / "toyplug-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toyplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[mantagrid.backends]\n"
        "toy = toyplug:make\n"
        "broken = toyplug:missing\n"
        "number = toyplug:not_a_factory\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    # the registry caches a plug-in's factory once loaded: forget it afterwards, so that
    # later tests (the bad-input table lists the backends) see only the real ones
    monkeypatch.setattr(registry, "_BACKENDS", dict(registry._BACKENDS))
    yield tmp_path
    sys.modules.pop("toyplug", None)


def test_built_in_names_and_the_old_alias() -> None:
    assert {"fabric", "surface", "mock", "hardware", "sim"} <= set(backend_names())
    assert canonical_name("sim") == "fabric"
    assert canonical_name("surface") == "surface"
    with create_platform("mock", Layout(2, 2)) as platform:
        assert isinstance(platform, MockPlatform)


def test_a_backend_from_another_package_is_found_and_built(plugin_on_path: Path) -> None:
    assert {"toy", "broken", "number"} <= set(backend_names())
    platform = create_platform("toy", Layout(1, 2), {"config": "lab.yaml"})
    assert isinstance(platform, MockPlatform)
    assert platform.layout.grid == "1x2"
    import toyplug  # the package was imported by the lookup, not before

    assert toyplug.CALLS == [{"config": "lab.yaml"}]
    platform.close()


def test_broken_plugins_and_unknown_names_are_one_line_errors(plugin_on_path: Path) -> None:
    with pytest.raises(ConfigError, match="backend 'broken' from toyplug:missing cannot be"):
        create_platform("broken", Layout(2, 2))
    with pytest.raises(ConfigError, match="is not a factory"):
        create_platform("number", Layout(2, 2))
    with pytest.raises(ConfigError, match=r"unknown backend 'nope'; available: .*toy"):
        create_platform("nope", Layout(2, 2))
