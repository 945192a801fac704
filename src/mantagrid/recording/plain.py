"""Plain JSON/YAML values and atomic file writes, shared by the run-folder writers."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from mantagrid.errors import RunFolderError


def to_plain(value: Any, *, where: str = "value") -> Any:
    """``value`` as plain JSON/YAML data (dict, list, str, int, float, bool, None).

    numpy scalars and arrays become Python numbers and lists, tuples and sets become lists,
    paths become strings, non-finite floats become ``None``. Raises :class:`RunFolderError`
    for anything else.
    """
    # exact conversions: np.float64 subclasses float and np.str_ subclasses str
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, str):
        return str(value)
    if isinstance(value, np.ndarray):
        return [to_plain(item, where=where) for item in value.tolist()]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, Mapping):
        return {str(key): to_plain(item, where=f"{where}.{key}") for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(item, where=where) for item in value]
    if isinstance(value, (set, frozenset)):
        return [to_plain(item, where=where) for item in sorted(value, key=repr)]
    raise RunFolderError(
        f"cannot write {where} of type {type(value).__name__}: "
        "only numbers, strings, booleans, None, lists, dicts and numpy values are allowed"
    )


def dumps(value: Any, where: str, *, indent: int | None = None) -> str:
    """Strict JSON of :func:`to_plain` of ``value``."""
    return json.dumps(to_plain(value, where=where), allow_nan=False, indent=indent)


def dump_yaml(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` through a temporary file, so
    ``path`` is always complete."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            tmp.write_text(data, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:
        raise RunFolderError(f"cannot write {path}: {err.strerror or err}") from None


def one_line(text: str) -> str:
    """The first non-empty line of ``text``, stripped."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[0] if lines else ""


def run_path(run_dir: str | os.PathLike[str]) -> Path:
    """``run_dir`` as a path; :class:`RunFolderError` unless it is an existing folder."""
    path = Path(run_dir)
    if not path.is_dir():
        raise RunFolderError(f"run folder {path} does not exist or is not a folder")
    return path
