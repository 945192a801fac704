"""Output paths checked before the work (mantagrid.outputs): nothing is created here."""

from __future__ import annotations

from pathlib import Path

import pytest

from mantagrid.errors import ConfigError
from mantagrid.outputs import check_output_file, check_output_folder


def test_missing_folders_are_allowed_and_not_created(tmp_path: Path) -> None:
    deep = tmp_path / "a" / "b"
    assert check_output_folder(deep, "--out") == deep
    assert check_output_file(deep / "model.xml", "--xml") == deep / "model.xml"
    assert check_output_file(tmp_path / "model.xml", "--xml") == tmp_path / "model.xml"
    assert check_output_folder(tmp_path, "--out") == tmp_path  # an existing folder
    assert list(tmp_path.iterdir()) == []


def test_a_file_where_a_folder_goes_and_the_reverse(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match=r"--out .*notes\.txt is a file: give a folder"):
        check_output_folder(tmp_path / "notes.txt", "--out")
    with pytest.raises(ConfigError, match=r"notes\.txt is a file, not a folder"):
        check_output_folder(tmp_path / "notes.txt" / "runs", "--runs-dir")
    with pytest.raises(ConfigError, match=r"notes\.txt is a file, not a folder"):
        check_output_file(tmp_path / "notes.txt" / "deeper" / "model.xml", "--xml")
    with pytest.raises(ConfigError, match="is a folder: give the name of a file"):
        check_output_file(tmp_path, "--xml")
    check_output_file(tmp_path / "notes.txt", "--out")  # an existing file is overwritten
