"""``mantagrid view`` and ``--view``: one-line errors, the extra, a short run on the mock."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from typing import Any

import pytest
from typer.testing import CliRunner

from mantagrid.cli import app
from mantagrid.commands.view import parse_speed
from mantagrid.errors import ConfigError, MissingExtraError

runner = CliRunner()


def test_the_base_cli_does_not_import_viser() -> None:
    code = (
        "import sys, mantagrid.cli; from mantagrid.cli import app; "
        "assert 'viser' not in sys.modules, 'viser imported'"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("view", "--backend", "mock"),
        ("demo", "--view"),
        ("reach", "--backend", "mock", "--target", "0.3,-0.3", "--view"),
    ],
)
def test_without_viser_the_viewer_names_the_extra(
    args: tuple[str, ...], monkeypatch: pytest.MonkeyPatch
) -> None:
    real = importlib.util.find_spec

    def no_viser(name: str, *a: Any, **k: Any) -> Any:
        return None if name == "viser" else real(name, *a, **k)

    monkeypatch.setattr(importlib.util, "find_spec", no_viser)
    result = runner.invoke(app, list(args))
    assert isinstance(result.exception, MissingExtraError)
    assert "pip install 'mantagrid[view]'" in str(result.exception)


def test_speed_is_a_factor_or_max() -> None:
    assert parse_speed("max") is None
    assert parse_speed("0.25") == 0.25
    for bad in ("fast!", "8", "0", "nan"):
        with pytest.raises(ConfigError, match="--speed"):
            parse_speed(bad)


def test_bad_view_options_are_one_line_errors() -> None:
    pytest.importorskip("viser")
    for args, needle in (
        (("view", "--backend", "mock", "--speed", "10"), "--speed"),
        (("view", "--backend", "mock", "--seconds", "-1"), "--seconds"),
        (
            (
                "view",
                "--backend",
                "mock",
                "--grid",
                "1x1",
                "--object",
                "sphere",
                "--object",
                "cube",
            ),
            "2 objects for 1 module",
        ),
        (("view", "--backend", "nonsense", "--port", "0", "--seconds", "1"), "nonsense"),
    ):
        result = runner.invoke(app, list(args))
        assert isinstance(result.exception, ConfigError) or needle in str(result.exception), args
        assert needle in str(result.exception), (args, result.exception)


def test_view_runs_the_demo_scene_on_the_mock_for_a_given_time() -> None:
    pytest.importorskip("viser")
    result = runner.invoke(
        app, ["view", "--backend", "mock", "--port", "0", "--seconds", "0.5", "--speed", "max"]
    )
    assert result.exit_code == 0, (result.output, result.exception)
    assert "viewed 0.5 s simulated (5 periods)" in result.stdout
    assert "viewer: http://127.0.0.1:" in result.stderr
