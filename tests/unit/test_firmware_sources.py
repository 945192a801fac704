"""Where the firmware sources are found and built (nothing is compiled here)."""

from __future__ import annotations

import fnmatch
import importlib.resources
import shutil
from pathlib import Path

import pytest

from mantagrid.errors import HardwareError
from mantagrid.testing.firmware import default_build_dir, firmware_dir, main

PACKAGED = Path(str(importlib.resources.files("mantagrid") / "firmware"))
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def no_firmware_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("MANTAGRID_FIRMWARE_DIR", "MANTAGRID_EMULATOR_BUILD_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)


def test_the_firmware_is_package_data_found_through_importlib_resources() -> None:
    found = firmware_dir()
    assert found == PACKAGED
    for part in (
        "src/board.cpp",
        "host/emulator_main.cpp",
        "host/test_firmware.cpp",
        "mantagrid_actuator/mantagrid_actuator.ino",
        "PROTOCOL.md",
    ):
        assert (found / part).is_file(), part


def test_the_sketch_and_the_checkout_links_resolve_for_the_arduino_tools() -> None:
    # The Arduino tools compile a sketch's src/ folder: a link to the shared sources.
    assert (PACKAGED / "mantagrid_actuator" / "src").resolve() == (PACKAGED / "src").resolve()
    top = REPO / "firmware"
    if top.is_symlink():  # a checkout: firmware/ points at the packaged sources
        assert top.resolve() == PACKAGED.resolve()
        assert (top / "mantagrid_actuator" / "src" / "board.cpp").is_file()


def test_package_data_globs_take_every_firmware_file() -> None:
    tomllib = pytest.importorskip("tomllib")
    pyproject = REPO / "pyproject.toml"
    if not pyproject.is_file():
        pytest.skip("not a checkout")
    globs = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-data"]["mantagrid"]
    sketch_link = PACKAGED / "mantagrid_actuator" / "src"
    files = [
        p.relative_to(PACKAGED.parent).as_posix()
        for p in PACKAGED.rglob("*")
        if p.is_file() and sketch_link not in p.parents and p.parent != sketch_link
    ]
    assert any(f.endswith("src/board.cpp") for f in files)
    missed = [f for f in files if not any(fnmatch.fnmatchcase(f, g) for g in globs)]
    assert missed == [], f"firmware files a wheel would not carry: {missed}"


def test_an_other_firmware_folder_is_taken_from_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    copy = tmp_path / "firmware"
    shutil.copytree(PACKAGED, copy, symlinks=True)
    monkeypatch.setenv("MANTAGRID_FIRMWARE_DIR", str(copy))
    assert firmware_dir() == copy
    monkeypatch.setenv("MANTAGRID_FIRMWARE_DIR", str(tmp_path / "nowhere"))
    with pytest.raises(HardwareError, match=r"MANTAGRID_FIRMWARE_DIR.*src/board\.cpp"):
        firmware_dir()


def test_the_build_cache_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert default_build_dir() == Path.home() / ".cache" / "mantagrid" / "firmware-emulator"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert default_build_dir() == tmp_path / "cache" / "mantagrid" / "firmware-emulator"
    monkeypatch.setenv("MANTAGRID_EMULATOR_BUILD_DIR", str(tmp_path / "here"))
    assert default_build_dir() == tmp_path / "here"


def test_the_command_line_prints_the_sources_or_one_error_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["path"]) == 0
    assert capsys.readouterr().out.strip() == str(PACKAGED)
    monkeypatch.setenv("MANTAGRID_FIRMWARE_DIR", str(tmp_path))
    assert main(["build"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: firmware sources not found") and err.count("\n") == 1
    with pytest.raises(SystemExit):
        main(["flash"])
