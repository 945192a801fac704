"""One way to read a config a user wrote: a file (YAML or JSON) into a pydantic model.

Every config a user can write (reach options, gains, experiment options, object mappings,
task files, backend parameters, hardware files) is a pydantic model; these helpers read the
file and turn a :class:`pydantic.ValidationError` into one line that names the key, the
problem and where it is, raised as the caller's :class:`~mantagrid.errors.ConfigError`
subclass. Pure (pydantic, pyyaml, json); no I/O beyond reading the named file.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from mantagrid.errors import ConfigError

Model = TypeVar("Model", bound=BaseModel)


def location(loc: tuple[int | str, ...]) -> str:
    """A pydantic error location as ``key.sub[2].leaf``."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text


def describe_validation_error(error: ValidationError, source: str) -> str:
    """``source: key: problem; other.key: problem``."""
    lines = []
    for item in error.errors(include_url=False):
        loc = tuple(p for p in item["loc"] if not str(p).startswith("function-"))
        message = str(item["msg"]).removeprefix("Value error, ")
        if item["type"] == "extra_forbidden":
            message = "unknown key (misspelt, or in the wrong section?)"
        where = location(loc)
        lines.append(f"{where}: {message}" if where else message)
    return f"{source}: " + "; ".join(lines)


def validate(
    model: type[Model],
    data: Any,
    source: str,
    error: type[ConfigError] = ConfigError,
) -> Model:
    """``data`` (a mapping) validated as ``model``; ``error`` naming the bad key otherwise."""
    if not isinstance(data, Mapping):
        raise error(f"{source}: expected a mapping of keys, got {type(data).__name__}")
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        raise error(describe_validation_error(exc, source)) from None


def read_text(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> str:
    """The UTF-8 text of ``path``; ``error`` if it cannot be read or is not UTF-8."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{what} {path} is not UTF-8 text (byte {exc.start}): save it as UTF-8"
        ) from None
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None


def read_yaml(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> Any:
    """The decoded YAML of ``path``; ``error`` naming line and column if it is not YAML."""
    import yaml

    text = read_text(path, what, error)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise error(f"{path}: not valid YAML{where}: {exc}") from None


def read_json(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> Any:
    """The decoded JSON of ``path``; ``error`` naming line and column if it is not JSON."""
    text = read_text(path, what, error)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(
            f"{what} {path} is not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
